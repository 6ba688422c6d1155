"""The executables of exo_plant (``ros2 run exo_plant NAME``), started by ``exo_core.launcher``.

This module imports nothing heavy, so that a signal while the node's own module imports ends
the process in one line (``exo_core.launcher``); setup.py's ``console_scripts`` name these.
"""

from __future__ import annotations

from exo_core.launcher import executable

plant = executable("plant", "exo_plant.nodes.plant_node:main")
perturbation = executable("perturbation", "exo_plant.nodes.perturbation_node:main")
