"""exo_core.ros."""
