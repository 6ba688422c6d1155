"""The references a model offers by name (``PlantConfig.gait``), in a module of their own.

walker9's are its gaits; leg7's are its movements (``LEG7_MOVEMENTS``): ``out_and_back``, the
raised cosines (the default), and ``paper_load``, the periodic movement whose frictionless peak
torques are the paper's (``exo_plant.references.leg7``). ``REFERENCE_NAMES`` maps each model
that has a choice to its names.

Apart from ``exo_plant.references.walker9`` (which needs NumPy and SciPy) so that a command line
can offer them as choices without importing NumPy (``exo --help``). Each packaged gait has two
readings (``exo_plant.references.walker9``): its name alone takes the collocation's stored
states (the default), the name with ``SPLINE_READING`` takes the rates from the slope of a
spline through the node positions (the reading before 2026-12-23).
"""

GAIT_FILES = {
    "original": "data/walker9_original_optimal_halfcycle.csv",
    "project": "data/walker9_project_optimal_halfcycle.csv",
}
SPLINE_READING = "_spline"
GAIT_NAMES = (*GAIT_FILES, *(f"{g}{SPLINE_READING}" for g in GAIT_FILES))
"""``original``, ``project``, ``original_spline``, ``project_spline``."""

LEG7_MOVEMENTS = ("out_and_back", "paper_load")
"""leg7's references: the default raised cosines, and the movement with the paper's load."""
REFERENCE_NAMES = {"walker9": GAIT_NAMES, "leg7": LEG7_MOVEMENTS}
ALL_REFERENCE_NAMES = (*GAIT_NAMES, *LEG7_MOVEMENTS)
