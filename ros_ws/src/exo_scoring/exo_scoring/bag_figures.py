"""The figures of a recorded run, from its bag alone (``exo plot``; matplotlib, headless).

Each figure is a PNG titled with the run's model, controller, seed (the bag's ``exostack``
metadata record; ``unknown`` for a bag without it) and the sim time it covers, and each time
axis marks where the plant said the model fell (``/diagnostics``, ``plant/fall``):

==============  ==========================================  ===============================
file            what                                        needs
==============  ==========================================  ===============================
tracking.png    each coordinate against its reference       /joint_states, /reference
torques.png     each coordinate's applied effort            /joint_states
power.png       each coordinate's power ``effort * qd``     /joint_states
energy.png      each coordinate's absolute work             /joint_states
                ``int |effort qd| dt`` and their sum
capacitor.png   prosthesis3: the capacitor's voltage and    /capacitor
                stored energy ``y V / 2``
skeleton.gif    (``animate``) the skeleton, side view       /skeleton
==============  ==========================================  ===============================

The true states come from ``/ground_truth/joint_states`` when the bag has it
(``exo_scoring.from_bag``); prosthesis3's knee effort is the torque on the link
(``link_efforts``), as in its scores. A figure whose topic the bag lacks is not drawn: its
``Outcome`` says which topic, and the others are drawn all the same. The capacitor figure is
expected of prosthesis3 bags (by their metadata, or a ``/capacitor`` topic) only.
"""

from __future__ import annotations

import math
import pathlib
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Final

import numpy as np

from exo_bag.reader import read_messages, read_metadata, topic_counts
from exo_core.errors import BagError
from exo_core.joint_state_cdr import CdrError
from exo_core.stamped_cdr import decode_battery
from exo_core.units import FloatArray
from exo_scoring.from_bag import run_data_from_bag
from exo_scoring.skeleton_frames import SKELETON_TOPIC, SkeletonFrame, skeleton_frames

if TYPE_CHECKING:
    from exo_core.records import RunData

STATES: Final = "/joint_states"
REFERENCE: Final = "/reference"
CAPACITOR: Final = "/capacitor"
FIGURES: Final = ("tracking", "torques", "power", "energy", "capacitor")
NEEDS: Final = {
    "tracking": (STATES, REFERENCE),
    "torques": (STATES,),
    "power": (STATES,),
    "energy": (STATES,),
    "capacitor": (CAPACITOR,),
    "skeleton": (SKELETON_TOPIC,),
}
MAX_FRAMES: Final = 250  # an animation keeps at most this many frames, evenly spaced
UNKNOWN: Final = "unknown"


@dataclass(frozen=True)
class Outcome:
    """What became of one figure.

    Attributes:
        figure: Its name (``FIGURES``, or ``skeleton``).
        path: The file written, or None.
        reason: Why it was not drawn (None: it was).
    """

    figure: str
    path: pathlib.Path | None
    reason: str | None = None

    @property
    def line(self) -> str:
        """One line for the user."""
        if self.path is not None:
            return f"{self.figure}: {self.path}"
        return f"{self.figure}: not drawn, {self.reason}"


@dataclass(frozen=True)
class RunTitle:
    """What a figure's title says of the run (``unknown`` where the bag does not say)."""

    model: str = UNKNOWN
    controller: str = UNKNOWN
    seed: str = UNKNOWN
    duration_s: float | None = None

    def text(self, what: str) -> str:
        """``what`` and the run, in one line."""
        duration = UNKNOWN if self.duration_s is None else f"{self.duration_s:.4g} s"
        return f"{what}: {self.model}, {self.controller}, seed {self.seed}, duration {duration}"


def run_title(bag: pathlib.Path, duration_s: float | None) -> RunTitle:
    """The bag's ``exostack`` metadata record's model, controller and seed (else unknown)."""
    try:
        meta = read_metadata(bag)
    except BagError:
        return RunTitle(duration_s=duration_s)
    return RunTitle(
        meta.get("model", UNKNOWN) or UNKNOWN,
        meta.get("controller", UNKNOWN) or UNKNOWN,
        meta.get("seed", UNKNOWN) or UNKNOWN,
        duration_s,
    )


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _mark_fall(axes: Sequence[Any], fall_s: float | None) -> None:
    if fall_s is None:
        return
    for ax in axes:
        ax.axvline(fall_s, color="C3", lw=1.0, ls="--")
    axes[0].annotate(
        f"fell at {fall_s:.3f} s",
        (fall_s, 1.0),
        xycoords=("data", "axes fraction"),
        ha="right",
        va="bottom",
        color="C3",
        fontsize=8,
    )


def _save(fig: Any, path: pathlib.Path) -> pathlib.Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    _pyplot().close(fig)
    return path


def _per_joint(
    run: RunData,
    title: str,
    series: FloatArray,
    unit: str,
    path: pathlib.Path,
    reference: FloatArray | None = None,
) -> pathlib.Path:
    """One row per coordinate of ``series`` (``(N, n)``), the reference under it if given."""
    plt = _pyplot()
    n = len(run.joint_names)
    fig, axes = plt.subplots(n, 1, figsize=(9, 1.6 * n + 0.8), sharex=True, squeeze=False)
    column = [row[0] for row in axes]
    for j, (ax, name) in enumerate(zip(column, run.joint_names, strict=True)):
        if reference is not None:
            ax.plot(run.t_s, reference[:, j], color="0.65", lw=2.5, label="reference")
        ax.plot(run.t_s, series[:, j], color="C0", lw=1.0, label="state")
        ax.set_ylabel(f"{name}\n{unit}", fontsize=8)
        ax.tick_params(labelsize=8)
    if reference is not None:
        column[0].legend(loc="upper right", fontsize=8)
    _mark_fall(column, run.time_to_fall_s)
    column[-1].set_xlabel("sim time (s)")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return _save(fig, path)


def _energy(run: RunData, title: str, path: pathlib.Path) -> pathlib.Path:
    plt = _pyplot()
    power = np.abs(run.effort * run.qd)
    steps = np.diff(run.t_s)[:, np.newaxis] * 0.5 * (power[1:] + power[:-1])
    work = np.vstack((np.zeros((1, power.shape[1])), np.cumsum(steps, axis=0)))
    fig, ax = plt.subplots(figsize=(9, 4))
    for j, name in enumerate(run.joint_names):
        ax.plot(run.t_s, work[:, j], lw=1.0, label=name)
    ax.plot(run.t_s, work.sum(axis=1), color="k", lw=1.5, ls="--", label="total")
    ax.set_ylabel("absolute work (J)")
    ax.set_xlabel("sim time (s)")
    ax.legend(loc="upper left", fontsize=8, ncol=2)
    _mark_fall([ax], run.time_to_fall_s)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return _save(fig, path)


def _capacitor(
    bag: pathlib.Path, title: str, fall_s: float | None, path: pathlib.Path
) -> pathlib.Path:
    t, volts, joules = [], [], []
    for message in read_messages(bag, (CAPACITOR,)):
        try:
            t_ns, voltage, _current, charge_ah = decode_battery(message.data)
        except CdrError as err:
            raise BagError(f"bag {bag}: a {CAPACITOR} message does not decode: {err}") from None
        t.append(t_ns * 1e-9)
        volts.append(voltage)
        joules.append(0.5 * charge_ah * 3600.0 * voltage)  # y V / 2
    plt = _pyplot()
    fig, axes = plt.subplots(2, 1, figsize=(9, 4.5), sharex=True)
    axes[0].plot(t, volts, color="C2")
    axes[0].set_ylabel("voltage (V)")
    axes[1].plot(t, joules, color="C1")
    axes[1].set_ylabel("stored energy (J)")
    axes[1].set_xlabel("sim time (s)")
    _mark_fall(list(axes), fall_s)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return _save(fig, path)


def animate_skeleton(
    frames: Sequence[SkeletonFrame], title: RunTitle, path: pathlib.Path
) -> pathlib.Path:
    """A GIF of the skeleton seen from the side (world x forward, z up), in sim time.

    At most ``MAX_FRAMES`` frames, evenly spaced, at the rate that keeps sim time (a 10 s walk
    plays in 10 s); the view follows the skeleton forward, its height is the run's.

    Raises:
        BagError: pillow, which writes the GIF, is not installed.
    """
    from matplotlib.animation import FuncAnimation, PillowWriter

    if not PillowWriter.isAvailable():
        raise BagError("pillow is not installed: it writes the GIF (pip install pillow)")
    stride = max(1, math.ceil(len(frames) / MAX_FRAMES))
    shown = list(frames[::stride])
    times = [f.t_s for f in shown]
    dt = float(np.median(np.diff(times))) if len(times) > 1 else 1.0
    fps = max(1, round(1.0 / dt)) if dt > 0.0 else 10
    everything = np.concatenate([f.extent for f in shown])
    z_low, z_high = float(everything[:, 2].min()), float(everything[:, 2].max())
    width = max(float(np.ptp(f.extent[:, 0])) for f in shown) + 0.4
    height = z_high - z_low + 0.4
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6, 6 * min(2.0, max(0.5, height / width))))

    def draw(i: int) -> list[Any]:
        frame = shown[i]
        ax.clear()
        for line in frame.lines:
            ax.plot(line[:, 0], line[:, 2], color="0.5", lw=2)
        for a, b in frame.segments:
            ax.plot([a[0], b[0]], [a[2], b[2]], color="C0", lw=3, solid_capstyle="round")
        if len(frame.points):
            ax.plot(frame.points[:, 0], frame.points[:, 2], "o", color="C1", ms=5)
        for tail, head in frame.arrows:
            ax.annotate(
                "",
                xy=(head[0], head[2]),
                xytext=(tail[0], tail[2]),
                arrowprops={"arrowstyle": "->", "color": "C2", "lw": 1.5},
            )
        centre = float(np.mean(frame.segments[:, :, 0])) if len(frame.segments) else 0.0
        ax.set_xlim(centre - width / 2, centre + width / 2)
        ax.set_ylim(z_low - 0.2, z_high + 0.2)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("z (m)")
        ax.set_title(f"{title.text('skeleton')}\nt = {frame.t_s:.3f} s", fontsize=9)
        return []

    animation = FuncAnimation(fig, draw, frames=len(shown), blit=False)
    path.parent.mkdir(parents=True, exist_ok=True)
    animation.save(str(path), writer=PillowWriter(fps=fps))
    plt.close(fig)
    return path


def _missing(counts: dict[str, int], figure: str) -> str | None:
    absent = [topic for topic in NEEDS[figure] if not counts.get(topic)]
    if not absent:
        return None
    return f"the bag has no {' and no '.join(absent)} messages"


def _is_prosthesis(bag: pathlib.Path, counts: dict[str, int]) -> bool:
    if counts.get(CAPACITOR):
        return True
    try:
        return read_metadata(bag).get("model") == "prosthesis3"
    except BagError:
        return False


def plot_bag(bag: pathlib.Path, out_dir: pathlib.Path, animate: bool = False) -> list[Outcome]:
    """Draw every figure the bag can give into ``out_dir``; say what became of each one.

    The figures are the module docstring's; ``animate`` adds ``skeleton.gif``.

    Raises:
        BagError: The bag is unreadable.
    """
    counts = topic_counts(bag)
    expected = [f for f in FIGURES if f != "capacitor" or _is_prosthesis(bag, counts)]
    if animate:
        expected.append("skeleton")
    run = None
    reason = _missing(counts, "torques")
    if reason is None:
        try:
            run = run_data_from_bag(bag)
        except BagError as err:
            reason = str(err)
    if run is not None and counts.get(CAPACITOR):
        from exo_scoring.prosthesis import link_efforts

        run = link_efforts(run)
    frames = skeleton_frames(bag) if animate and counts.get(SKELETON_TOPIC) else []
    duration = None
    if run is not None:
        duration = float(run.t_s[-1] - run.t_s[0])
    elif frames:
        duration = frames[-1].t_s - frames[0].t_s
    title = run_title(bag, duration)
    fall_s = None if run is None else run.time_to_fall_s
    outcomes = []
    for figure in expected:
        why = _missing(counts, figure)
        if why is None and run is None and STATES in NEEDS[figure]:
            why = reason
        if why is not None:
            outcomes.append(Outcome(figure, None, why))
            continue
        if figure == "capacitor":
            path = _capacitor(bag, title.text("capacitor"), fall_s, out_dir / "capacitor.png")
        elif figure == "skeleton":
            path = animate_skeleton(frames, title, out_dir / "skeleton.gif")
        else:
            assert run is not None
            path = _joint_figure(figure, run, title, out_dir)
        outcomes.append(Outcome(figure, path))
    return outcomes


def _joint_figure(
    figure: str, run: RunData, title: RunTitle, out_dir: pathlib.Path
) -> pathlib.Path:
    path = out_dir / f"{figure}.png"
    if figure == "tracking":
        return _per_joint(run, title.text("tracking"), run.q, "position", path, run.q_ref)
    if figure == "torques":
        return _per_joint(run, title.text("effort"), run.effort, "effort", path)
    if figure == "power":
        return _per_joint(run, title.text("power"), run.effort * run.qd, "W", path)
    return _energy(run, title.text("absolute work"), path)
