"""The ``exo`` commands, one module each: ``add_parser`` registers it, its ``cmd_*`` runs it."""
