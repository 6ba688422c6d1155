"""ROS 2 adapters of the plant core (the only modules of exo_plant that import rclpy)."""
