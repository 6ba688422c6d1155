"""ROS 2 nodes of exo_tuner (thin adapters over the bag and scoring code)."""
