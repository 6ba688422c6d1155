"""Running scenarios: headless (no ROS) and as an in-process ROS graph."""
