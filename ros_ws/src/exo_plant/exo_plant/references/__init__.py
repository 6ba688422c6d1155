"""Reference trajectories derived from Winter's normal walking data."""

from exo_plant.references.base import Reference, ReferenceSample
from exo_plant.references.ssp4 import Ssp4Reference
from exo_plant.references.winter import FourierSeries, WinterGait, load_winter

__all__ = [
    "FourierSeries",
    "Reference",
    "ReferenceSample",
    "Ssp4Reference",
    "WinterGait",
    "load_winter",
]
