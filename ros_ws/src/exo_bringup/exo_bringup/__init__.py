"""exo_bringup: scenarios, their composition into a node graph, launch files and ``exo``."""
