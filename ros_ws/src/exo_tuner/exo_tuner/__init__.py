"""exo_tuner: the recorder, bag scoring and replay, the headless and graph runners, and ``exo``."""

__version__ = "0.1.0"
