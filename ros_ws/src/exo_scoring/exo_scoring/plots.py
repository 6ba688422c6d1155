"""Figures of a prosthesis run (matplotlib, headless backend)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from exo_bag.reader import read_messages
from exo_core.stamped_cdr import decode_wrench_force
from exo_scoring.prosthesis import ProsthesisSeries


def _ground_reaction(bag: Path) -> tuple[np.ndarray, np.ndarray]:
    """``(t_s, fz)`` of a bag's ``/ground_reaction``."""
    t, fz = [], []
    for message in read_messages(bag, ("/ground_reaction",)):
        if message.topic == "/ground_reaction":
            t_ns, _fx, _fy, force_z = decode_wrench_force(message.data)
            t.append(t_ns * 1e-9)
            fz.append(force_z)
    return np.array(t), np.array(fz)


def plot_prosthesis(
    series: ProsthesisSeries,
    out: Path,
    ground_reaction: tuple[np.ndarray, np.ndarray] | None = None,
    ground_reaction_from: Path | None = None,
) -> None:
    """Knee angle against its reference, capacitor voltage and vertical ground reaction.

    The ground reaction comes as ``(t_s, fz)`` or from a bag's ``/ground_reaction``.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if ground_reaction is None and ground_reaction_from is not None:
        ground_reaction = _ground_reaction(ground_reaction_from)
    rows = 3 if ground_reaction is not None else 2
    fig, axes = plt.subplots(rows, 1, figsize=(9, 2.6 * rows), sharex=True)
    t = series.t_s
    axes[0].plot(t, np.degrees(series.knee_ref_rad), color="0.6", lw=3, label="reference")
    axes[0].plot(t, np.degrees(series.knee_rad), color="C0", lw=1, label="knee")
    axes[0].axhline(math.degrees(math.radians(-2.3)), color="C3", lw=0.8, ls="--")
    axes[0].set_ylabel("knee angle (deg)")
    axes[0].legend(loc="upper right")
    axes[1].plot(t, series.capacitor_v, color="C2")
    axes[1].set_ylabel("capacitor (V)")
    if ground_reaction is not None:
        axes[2].plot(*ground_reaction, color="C1")
        axes[2].set_ylabel("vertical GRF (N)")
    axes[-1].set_xlabel("time (s)")
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
