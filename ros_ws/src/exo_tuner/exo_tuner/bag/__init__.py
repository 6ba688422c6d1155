"""Rosbag2-compatible MCAP bags: message definitions, writing and crash-tolerant reading."""
