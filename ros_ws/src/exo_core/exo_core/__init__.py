"""exo_core.

The shared core of exostack: one error hierarchy, units, configuration as data, run records, the
CDR wire codec, provenance, and the ROS node kit (entry point, parameters, QoS).
"""
