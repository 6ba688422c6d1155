"""Two ``tune impedance`` fronts compared: Table VII's figures and Fig. 9."""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from exo_core.units import FloatArray
from exo_tuner.errors import ExoTunerError
from exo_tuner.impedance.evaluation import OBJECTIVES, SCORE_FIELDS
from exo_tuner.optim.fronts import (
    HV_REFERENCE,
    normalized_hypervolume,
    paper_normalized_hypervolume,
    weakly_dominated_count,
)


@dataclass(frozen=True)
class FrontComparison:
    """Table VII for two fronts: per front ``(constant, spline)``.

    Attributes:
        names: The fronts' labels.
        n_points: NP, the points of each front.
        dominated_points: Points of each front weakly dominated by a point of the other.
        relative_coverage: Those as a share of the front, in [0, 1] (Table VII: percent).
        paper_hypervolume: Eq. 35 on the raw objectives (smaller is "better" in the paper).
        normalized_hypervolume: pymoo's hypervolume on objectives scaled to [0, 1] by the
            union's ideal and worst points, reference ``hv_reference`` on every axis; larger is
            better.
        hv_reference: That reference coordinate.
    """

    names: tuple[str, str]
    n_points: tuple[int, int]
    dominated_points: tuple[int, int]
    relative_coverage: tuple[float, float]
    paper_hypervolume: tuple[float, float]
    normalized_hypervolume: tuple[float, float]
    hv_reference: float

    def to_dict(self) -> dict[str, Any]:
        """Plain data (JSON), one entry per front."""
        out: dict[str, Any] = {"hv_reference": self.hv_reference}
        for i, name in enumerate(self.names):
            out[name] = {
                "n_points": self.n_points[i],
                "dominated_points": self.dominated_points[i],
                "relative_coverage": self.relative_coverage[i],
                "paper_hypervolume_eq35": self.paper_hypervolume[i],
                "normalized_hypervolume": self.normalized_hypervolume[i],
            }
        return out

    def format_table(self) -> str:
        """Table VII's layout."""
        head = (
            f"{'front':<10} {'NP':>5} {'dominated':>10} {'coverage':>9} {'eq. 35':>12} "
            f"{'HV (ref ' + format(self.hv_reference, 'g') + ')':>14}"
        )
        rows = [head]
        for i, name in enumerate(self.names):
            rows.append(
                f"{name:<10} {self.n_points[i]:>5} {self.dominated_points[i]:>10} "
                f"{100 * self.relative_coverage[i]:>8.1f}% {self.paper_hypervolume[i]:>12.5g} "
                f"{self.normalized_hypervolume[i]:>14.5f}"
            )
        return "\n".join(rows)


def compare_fronts(
    constant: ArrayLike,
    spline: ArrayLike,
    reference: float = HV_REFERENCE,
    names: tuple[str, str] = ("constant", "spline"),
) -> FrontComparison:
    """Table VII's figures for two fronts of eq. 28's objectives (rows of ``[phi+f1, -f2, f3]``).

    "Dominated points" of a front are those weakly dominated by at least one point of the other
    (Table VII: 128 of PF_C's 134 by PF_V, none of PF_V's by PF_C); relative coverage is that
    share. The normalized hypervolume is ``exo_tuner.optim.fronts.normalized_hypervolume``.

    Args:
        constant: First front (the paper's PF_C), shape (N_c, 3).
        spline: Second front (PF_V), shape (N_v, 3).
        reference: Hypervolume reference coordinate on the normalized axes, > 1.
        names: Labels of the two fronts.

    Returns:
        The comparison.

    Raises:
        ParameterError: A front is not a finite 2-D array, the objectives differ in number, or
            ``reference`` is not > 1.
    """
    a, b = np.asarray(constant, dtype=float), np.asarray(spline, dtype=float)
    hv = normalized_hypervolume(a, b, reference)
    dominated = (weakly_dominated_count(b, a), weakly_dominated_count(a, b))
    n = (len(a), len(b))
    return FrontComparison(
        names=names,
        n_points=n,
        dominated_points=dominated,
        relative_coverage=(dominated[0] / n[0], dominated[1] / n[1]),
        paper_hypervolume=(paper_normalized_hypervolume(a), paper_normalized_hypervolume(b)),
        normalized_hypervolume=hv,
        hv_reference=float(reference),
    )


class SavedFront(NamedTuple):
    """A ``tune impedance`` run's front as its JSON summary holds it."""

    kind: str
    f: FloatArray  # eq. 28's objectives, (N, 3)
    f1: FloatArray  # knee RMS error, rad
    energy_change_j: FloatArray
    f3: FloatArray
    rate_converged: NDArray[np.bool_]  # all True for a run without the control-rate check


def _number(value: object) -> float:
    """A score read back: null (or absent) is NaN."""
    return math.nan if value is None else float(value)  # type: ignore[arg-type]


def load_front(path: Path) -> SavedFront:
    """The front of a ``tune impedance`` summary (the JSON written next to ``--out``).

    Raises:
        ExoTunerError: The file is missing, not JSON, or holds no front of eq. 28's objectives.
    """
    try:
        doc = json.loads(path.read_text())
        front = doc["front"]
        f = np.array([point["f"] for point in front], dtype=float)
        kind = str(doc["kind"])
        scores = [point.get("scores", {}) for point in front]
        # A failed walk's scores are null (written by report.report; NaN is not JSON).
        column = [[_number(s.get(k)) for s in scores] for k in SCORE_FIELDS[:5]]
        held = np.array([bool(point.get("rate_converged", True)) for point in front])
    except FileNotFoundError:
        raise ExoTunerError(f"{path}: no such file") from None
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
        raise ExoTunerError(f"{path}: not a 'tune impedance' summary ({exc})") from None
    if f.ndim != 2 or f.shape[1] != len(OBJECTIVES) or not len(f):
        raise ExoTunerError(f"{path}: its front is not rows of {len(OBJECTIVES)} objectives")
    f1, _, _, change, f3 = (np.array(c, dtype=float) for c in column)
    return SavedFront(kind, f, f1, change, f3, held)


def plot_fronts(fronts: Sequence[SavedFront], names: Sequence[str], path: Path) -> None:
    """Fig. 9: the fronts' energy lost ``E0 - f2`` against the knee error f1, f3 as colour.

    Points that did not hold at the faster control rate are drawn hollow.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5))
    finite = np.concatenate([fr.f3[np.isfinite(fr.f3)] for fr in fronts] + [np.zeros(1)])
    vmax = max(float(finite.max()), 1e-9)
    for fr, name, marker in zip(fronts, names, "os^v", strict=False):
        held = fr.rate_converged
        art = ax.scatter(
            fr.f1[held],
            -fr.energy_change_j[held],
            c=fr.f3[held],
            vmin=0.0,
            vmax=vmax,
            marker=marker,
            s=22,
            label=f"{name} ({int(held.sum())} hold)",
        )
        ax.scatter(
            fr.f1[~held],
            -fr.energy_change_j[~held],
            marker=marker,
            s=22,
            facecolors="none",
            edgecolors="0.5",
            label=f"{name}: not at 2x the rate ({int((~held).sum())})",
        )
    fig.colorbar(art, ax=ax, label="f3: hyperextension penalty")
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.set_xlabel("f1: knee RMS error [rad]")
    ax.set_ylabel("E0 - f2: energy lost [J]")
    ax.legend(fontsize=7)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
