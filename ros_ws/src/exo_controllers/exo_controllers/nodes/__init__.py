"""ROS 2 adapters of the control laws."""
