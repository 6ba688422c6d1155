"""exo_bag.nodes."""
