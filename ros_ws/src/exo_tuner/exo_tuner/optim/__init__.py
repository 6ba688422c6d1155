"""Optimisers that tune controllers (pure: no rclpy; pymoo is the framework)."""
