"""The executables of exo_bag (``ros2 run exo_bag NAME``), started by ``exo_core.launcher``.

This module imports nothing heavy, so that a signal while the node's own module imports ends
the process in one line (``exo_core.launcher``); setup.py's ``console_scripts`` name these.
"""

from __future__ import annotations

from exo_core.launcher import executable

recorder = executable("recorder", "exo_bag.nodes.recorder_node:main")
replay = executable("replay", "exo_bag.nodes.replay_node:main")
