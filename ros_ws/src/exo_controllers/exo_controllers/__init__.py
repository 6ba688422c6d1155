"""exo_controllers: control laws (pure, ``exo_controllers.laws``) and their ROS nodes."""

__version__ = "0.1.0"
