"""An outside controller for exostack: rclpy and message packages only (see node.py)."""
