"""exo_bag.

Bags of exostack runs: the recorder (rosbag2-compatible MCAP) and its writer process, the
reader, replay, and the message definitions.
"""
