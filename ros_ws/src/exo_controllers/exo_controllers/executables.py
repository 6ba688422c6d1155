"""The executables of exo_controllers (``ros2 run exo_controllers NAME``), via the launcher.

This module imports nothing heavy, so that a signal while the node's own module imports ends
the process in one line (``exo_core.launcher``); setup.py's ``console_scripts`` name these.
"""

from __future__ import annotations

from exo_core.launcher import executable

lqr = executable("lqr", "exo_controllers.nodes.lqr_node:main")
pd = executable("pd", "exo_controllers.nodes.pd_node:main")
fl_lqr = executable("fl_lqr", "exo_controllers.nodes.fl_lqr_node:main")
pid = executable("pid", "exo_controllers.nodes.pid_node:main")
ctc = executable("ctc", "exo_controllers.nodes.ctc_node:main")
smc = executable("smc", "exo_controllers.nodes.smc_node:main")
impedance = executable("impedance", "exo_controllers.nodes.impedance_node:main")
periodic_lqr = executable("periodic_lqr", "exo_controllers.nodes.periodic_lqr_node:main")
controller = executable("controller", "exo_controllers.nodes.controller_node:main")
