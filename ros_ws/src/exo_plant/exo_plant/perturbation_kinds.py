"""The kinds of perturbation (``PerturbationConfig.kind``), in a module of their own.

Apart from ``exo_plant.perturbation`` (which needs NumPy) so that a command line can offer
them as choices without importing NumPy (``exo --help``).
"""

KINDS = ("none", "type1", "type2", "step", "impulse")
"""``none``; the paper's fore-aft hip force types 1 and 2; a step; an impulse."""
