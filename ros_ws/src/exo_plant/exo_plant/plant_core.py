"""The plant core: state, lockstep stepping, command checks, hip-force hold. No ROS here.

Protocol (the same in the ROS graph and in the headless loop):

1. ``measure()`` gives the state at sim time ``t_k = k * dt`` (positions with seeded sensor
   noise, true velocities, and the effort applied over the previous period; zero at ``k = 0``).
2. The controller answers with an effort for ``t_k``; ``check_command`` accepts it whole or
   raises ``CommandError`` (NaN/inf, wrong count, unknown names).
3. ``advance(effort)`` holds the effort (or zero, if the step went unanswered) over one control
   period, integrating ``substeps`` steps of the configured integrator (RK4, or walker9's
   Rosenbrock-W step), then ``k += 1``. Where the model has the integrator compiled (ssp4's
   and prosthesis3's RK4, walker9's Rosenbrock step) the plant steps in that form; RK4 on the
   model's ``rhs`` (Pinocchio, or prosthesis3's closed form) stays the reference it is tested
   against (``compiled=False``).

Hip force: ``set_hip_force(stamp_ns, fx)`` stores forces by stamp; over the period starting at
``t_k`` the plant applies the latest force whose stamp is not later than ``t_k`` (zero-order
hold), so a force published ahead of time takes effect exactly at its stamp.

Phases: when the reference has several single support phases, the double support between them
is skipped; at the first step at or after a phase boundary the state is re-seated by the
reference's jump (``x += x_ref(start) - x_ref(end)``), carrying the tracking error over.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable, Mapping, Sequence
from typing import NamedTuple

import numpy as np

from exo_core.config import STATE_LIMIT
from exo_core.errors import CommandError
from exo_core.units import NS_PER_S, FloatArray
from exo_plant.config import PlantConfig, check_steps
from exo_plant.integrators import INTEGRATORS, rk4_step
from exo_plant.models import make_model
from exo_plant.models.base import Model, actuated_indices, default_integrator, default_substeps
from exo_plant.models.leg7 import Leg7Model, with_paper_friction
from exo_plant.models.prosthesis3 import Prosthesis3Model
from exo_plant.references.base import Reference
from exo_plant.references.factory import make_reference
from exo_plant.references.table import ReferenceTable
from exo_plant.sensors import NO_DRIVE_INPUT, DriveInput, GroundReaction, KneeEnergy
from exo_plant.skeleton import Skeleton, SkeletonPose, make_skeleton

# Why a step did not use its command as sent, as reported on /diagnostics (status
# ``plant/command``, key ``reason``) and counted by the scoring.
LATE_REASON = "late"  # an answer for a step that had already gone by: dropped
# A message that is not the step's answer (undecodable, signed by a controller the step was not
# addressed to, stamped for a later step): counted, dropped, and the step waits on.
IGNORED_REASONS = ("malformed", "wrong_sender", "stale")
# The step's answer, rejected whole: the step runs with zero effort.
REJECTION_REASONS = ("nan", "joint_count", "unknown_joint")
UNANSWERED_REASONS = ("timeout", *REJECTION_REASONS)  # the step ran with zero effort
# The plant's last word on /diagnostics (the run finished): its step counts, and each fault
# reason's count of the whole run under FAULT_KEY_PREFIX + reason (read by the scoring).
SUMMARY_STATUS = "plant/summary"
FAULT_KEY_PREFIX = "fault_"


def run_verdict(
    stats: Mapping[str, int], max_unanswered_share: float, diverged_ns: int | None = None
) -> str | None:
    """Why a run failed, or None; the plant node, ``exo run`` and ``exo sim`` all say this.

    Failed: the model diverged (``PlantCore.diverged_ns``: its state left ``STATE_LIMIT`` or
    became non-finite, and the run stopped at the last usable state), or more than
    ``max_unanswered_share`` of its steps ran at zero effort (no answer, or one rejected whole).
    """
    if diverged_ns is not None:
        return (
            f"the model diverged at t={diverged_ns * 1e-9:.6g} s: its state left "
            f"+-{STATE_LIMIT:g} or became non-finite, the run stopped at the last usable state "
            "(a shorter control_period_s or more substeps may help): the run failed"
        )
    steps = stats["answered"] + stats["unanswered"]
    unanswered = stats["unanswered"]
    if steps and unanswered / steps > max_unanswered_share:
        return (
            f"{unanswered} of {steps} steps had no valid command "
            f"({100 * unanswered / steps:.0f} %, more than max_unanswered_share "
            f"{100 * max_unanswered_share:g} %): the run failed"
        )
    return None


class Measurement(NamedTuple):
    """What the plant publishes at one step.

    A named tuple: one is made every control step, and a frozen dataclass of these nine fields
    took 2.2 us to construct where the named tuple takes 0.5 (``timeit``, 2026-12-23).
    """

    step: int
    t_ns: int
    q_measured: FloatArray  # rad, with sensor noise
    q_true: FloatArray  # rad
    qd: FloatArray  # rad/s
    effort_applied: FloatArray  # N m, held over the period that ended at t_ns
    # The model's own sensors (prosthesis3: the belt's force, the knee's capacitor) and what
    # its knee drive realised over the last period; None for the models without them.
    ground_reaction: GroundReaction | None = None
    knee_energy: KneeEnergy | None = None
    drive: DriveInput | None = None


class PlantCore:
    """One simulated plant; deterministic given its ``PlantConfig``."""

    def __init__(
        self, config: PlantConfig, model: Model | None = None, compiled: bool = True
    ) -> None:
        """A plant of ``config`` (on ``model`` when given, else the config's own).

        ``compiled``: step in the model's compiled form where it has one for the integrator
        (ssp4's and prosthesis3's RK4, walker9's Rosenbrock step); False steps RK4 on the
        model's ``rhs``, the reference the compiled forms are tested against.
        """
        self.config = config
        model = (
            model
            if model is not None
            else make_model(config.model, 1.0, config.subject_height_m, config.subject_mass_kg)
        )
        if config.capacitor_initial_v and isinstance(model, Prosthesis3Model):
            model = model.with_capacitor_voltage(config.capacitor_initial_v)
        self.reference: Reference = make_reference(
            model,
            config.phases,
            config.reference_amplitudes_deg,
            config.reference_period_s,
            config.gait,
        )
        # What any controller tracks (/reference): the reference and its nominal effort on the
        # plant's model as a controller sees it, without the joint friction that only the plant
        # has (the papers' controllers do not know it). Tabulated when first asked for: the
        # batch engines never do (prosthesis3's 10 s at 20 kHz take 0.7 s, measured).
        self._frictionless = model
        self._reference_table: ReferenceTable | None = None
        if config.friction and isinstance(model, Leg7Model) and model.friction is None:
            grid = self.reference.sample_many(
                np.arange(0.0, self.reference.phase_duration_s, config.control_period_s)
            )
            model = with_paper_friction(model, grid.q, grid.qd, grid.qdd)
        self.model: Model = model
        self.joint_names = self.model.joint_names
        # Commands name the actuated joints only (all of them but for walker9's free base).
        self.actuated = actuated_indices(model)
        self.command_names = tuple(self.joint_names[i] for i in self.actuated)
        self._index = {name: i for i, name in enumerate(self.command_names)}
        self.integrator = config.integrator or default_integrator(model)
        self.substeps = config.substeps or default_substeps(model, self.integrator)
        # A compiled step (x, u, hip force, h, steps) -> x where the model has one for the
        # integrator (``compiled_integrators``), else the integrator on the model's own ``rhs``
        # (Pinocchio; ``compiled=False`` asks for it wherever the integrator has that form).
        self.compiled = self.integrator in getattr(model, "compiled_integrators", ()) and (
            compiled or self.integrator != INTEGRATORS[0]
        )
        self._compiled_step: (
            Callable[[FloatArray, FloatArray, float, float, int], FloatArray] | None
        ) = model.compiled_step(self.integrator) if self.compiled else None  # type: ignore[attr-defined]
        self.dt_ns = config.control_period_ns
        if config.duration_s > 0.0:
            duration, key = config.duration_s, "duration_s"
        else:  # the reference's whole duration
            duration, key = self.reference.duration_s, "phases"
        self.n_steps = check_steps(key, duration, self.dt_ns / NS_PER_S)
        offset_seq, noise_seq = np.random.SeedSequence(config.seed).spawn(2)
        self._noise_rng = np.random.default_rng(noise_seq)
        start = self.reference.sample(0.0)
        offset = np.random.default_rng(offset_seq).normal(
            0.0, config.initial_offset_std_rad, self.model.nq
        )
        self._x = self.model.internal_state(start.q + offset, start.qd)
        self.q, self.qd = self.model.generalized_state(self._x)
        self.step_index = 0
        self._effort = np.zeros(len(self.actuated))
        # Per-input saturation: the configured limit, scaled per input where the model says so
        # (prosthesis3: the hip force in N may be 10 times larger; its knee is limited by r3).
        factors = getattr(model, "effort_limit_factors", (1.0,) * len(self.actuated))
        self._limit = config.effort_limit_n_m * np.asarray(factors, dtype=float)
        self._lowest_limit = float(self._limit.min())  # the per-step fast check
        # Models with a drive between command and joint (prosthesis3's regenerative knee) turn
        # the command into the physical input held over the period and report what it realised.
        self._drive = getattr(model, "drive_input", None)
        self._sensors: Callable[[FloatArray], tuple[GroundReaction, KneeEnergy]] | None = getattr(
            model, "sensors", None
        )
        self._drive_info = NO_DRIVE_INPUT
        self.backup_since_ns: int | None = None
        self._noise: FloatArray | None = None
        self._hip_stamps: list[int] = []
        self._hip_values: list[float] = []
        self._phase_ns = round(self.reference.phase_duration_s * NS_PER_S)
        self._jump = self.reference.phase_jump()
        self._phase = 0
        self._h_s = config.control_period_s / self.substeps
        self.stats = {"answered": 0, "unanswered": 0, "saturated": 0}
        if self._drive is not None:
            self.stats["drive_limited"] = 0
        # Models with a free base fall: the first time the hip is below this height ends the run.
        self._fall_height = getattr(model, "fall_height_m", None)
        self.fallen_ns: int | None = None
        # A state past STATE_LIMIT or non-finite (a period the model cannot follow) ends the run
        # at the last usable state: the sim time of the first state that was not.
        self.diverged_ns: int | None = None
        self._skeleton: Skeleton | None = None
        self._skeleton_built = False

    @property
    def skeleton(self) -> Skeleton | None:
        """The model's skeleton (``exo_plant.skeleton``; None: the model defines none).

        Built on first use: only the plant node draws it.
        """
        if not self._skeleton_built:
            self._skeleton, self._skeleton_built = make_skeleton(self.model), True
        return self._skeleton

    def skeleton_pose(self) -> SkeletonPose | None:
        """The skeleton at the current true state, with the hip force held from now on."""
        skeleton = self.skeleton
        if skeleton is None:
            return None
        return skeleton.pose(self.q, self.qd, self.hip_force_at(self.t_ns))

    @property
    def reference_table(self) -> ReferenceTable:
        """The reference and its nominal effort on the control grid (built on first use)."""
        if self._reference_table is None:
            self._reference_table = ReferenceTable(
                self._frictionless, self.reference, self.config.control_period_s
            )
        return self._reference_table

    def reference_at(self, t_ns: int) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The reference ``q0``, ``qd0`` and nominal effort ``u0`` (actuated joints) at ``t_ns``."""
        return self.reference_table.at(t_ns)

    @property
    def t_ns(self) -> int:
        """Current sim time, ns."""
        return self.step_index * self.dt_ns

    @property
    def past_reference(self) -> str | None:
        """A note when the run is longer than the reference, else None.

        The reference is defined on ``[0, duration_s]``; past its end ``reference_at`` holds
        the final sample (pose, zero velocity). The papers' controllers are designed along the
        gait, not for a held pose: ssp4's lqr, whose gains are scheduled over the reference,
        lets the model fall away from it (a new user's trial: 83 rad RMS at the shank over
        3 s), so a run that goes past the end says so, once, where it starts (the plant
        node's log, ``exo sim``), rather than scoring the held pose silently. More than one
        control period past the end counts; ``phases`` (or a repeating reference) gives more.
        """
        run_s = self.n_steps * self.dt_ns / NS_PER_S
        end_s = self.reference.duration_s
        if run_s <= end_s + self.dt_ns / NS_PER_S:
            return None
        return (
            f"duration_s {run_s:g} s is past the end of {self.config.model}'s reference "
            f"({end_s:.4g} s, {self.config.phases} phase(s)): for its last {run_s - end_s:.4g} s "
            "the reference holds its final pose, which the gait's controllers were not "
            "designed to hold (lqr's gains are scheduled over the gait), so the scores of that "
            "part say little; more phases, or a shorter duration_s, keep the run on the gait"
        )

    @property
    def done(self) -> bool:
        """True once the last control period has been integrated, the model fell or diverged."""
        return (
            self.step_index >= self.n_steps
            or self.fallen_ns is not None
            or self.diverged_ns is not None
        )

    def draw_noise(self) -> FloatArray:
        """The next joint-angle noise vector of this plant's seeded stream, rad."""
        std = self.config.sensor_noise_std_rad
        if std > 0.0:
            return self._noise_rng.normal(0.0, std, self.model.nq)
        return np.zeros(self.model.nq)

    def measure(self) -> Measurement:
        """The state at the current step (the noise draw is made once per step)."""
        if self._noise is None:
            self._noise = self.draw_noise()
        return Measurement(
            self.step_index,
            self.t_ns,
            self.q + self._noise,
            self.q.copy(),
            self.qd.copy(),
            self.on_every_coordinate(self._effort),
            *self._own_sensors(),
        )

    def _own_sensors(self) -> tuple[GroundReaction | None, KneeEnergy | None, DriveInput | None]:
        """The model's own sensors at the current state, and the drive's last input."""
        if self._sensors is None:
            return None, None, None
        ground, knee = self._sensors(self._x)
        return ground, knee, self._drive_info

    def on_every_coordinate(self, u: FloatArray) -> FloatArray:
        """An effort on the actuated joints as one on every coordinate (zero where none acts).

        What ``/joint_states`` and ``/reference`` carry in ``effort``: the applied effort and
        the reference's nominal one.
        """
        if len(self.actuated) == self.model.nq:
            return u.copy()
        out = np.zeros(self.model.nq)
        out[list(self.actuated)] = u
        return out

    def verdict(self, max_unanswered_share: float) -> str | None:
        """Why the run failed, or None (``run_verdict`` of this plant's counts)."""
        return run_verdict(self.stats, max_unanswered_share, self.diverged_ns)

    def check_command(self, names: Sequence[str], efforts: Sequence[float]) -> FloatArray:
        """The command as an effort vector in model order, or ``CommandError`` (rejected whole)."""
        n = len(self.command_names)
        if tuple(names) == self.command_names and len(efforts) == n:
            u = np.array(efforts, dtype=float)
            if all(map(math.isfinite, efforts)):
                return u
            raise CommandError("nan", f"non-finite effort {u.tolist()}")
        if len(efforts) != len(names):
            raise CommandError("joint_count", f"{len(names)} names but {len(efforts)} efforts")
        if len(names) != n:
            raise CommandError("joint_count", f"expected {n} joints, got {len(names)}")
        unknown = [name for name in names if name not in self._index]
        if unknown or len(set(names)) != n:
            raise CommandError(
                "unknown_joint",
                f"names {list(names)} are not a permutation of {list(self.command_names)}",
            )
        u = np.empty(n)
        for name, value in zip(names, efforts, strict=True):
            u[self._index[name]] = value
        if not np.all(np.isfinite(u)):
            raise CommandError("nan", f"non-finite effort {u.tolist()}")
        return u

    def set_hip_force(self, stamp_ns: int, force_x_n: float) -> None:
        """Schedule a fore-aft hip force (N) from ``stamp_ns`` on; a repeated stamp replaces."""
        if not math.isfinite(force_x_n):
            raise CommandError("nan", f"non-finite hip force {force_x_n}")
        i = bisect.bisect_left(self._hip_stamps, stamp_ns)
        if i < len(self._hip_stamps) and self._hip_stamps[i] == stamp_ns:
            self._hip_values[i] = force_x_n
        else:
            self._hip_stamps.insert(i, stamp_ns)
            self._hip_values.insert(i, force_x_n)

    @property
    def hip_forces_scheduled(self) -> int:
        """How many hip-force changes the plant holds."""
        return len(self._hip_stamps)

    def hip_force_at(self, t_ns: int) -> float:
        """The latest scheduled hip force with stamp <= ``t_ns`` (0 before any)."""
        i = bisect.bisect_right(self._hip_stamps, t_ns)
        return self._hip_values[i - 1] if i else 0.0

    def advance(self, effort: FloatArray | None) -> None:
        """Integrate one control period holding ``effort`` (``None``: unanswered, zero effort)."""
        if effort is None:
            self.stats["unanswered"] += 1
            u = np.zeros(len(self.actuated))
        else:
            self.stats["answered"] += 1
            u = effort
            peak = max(map(abs, effort.tolist()))  # finite (check_command); a few values
            if peak > self._lowest_limit and np.any(np.abs(effort) > self._limit):
                self.stats["saturated"] += 1
                u = np.clip(effort, -self._limit, self._limit)
        drive_in = u
        if self._drive is not None:
            drive_in, u = self._drive(u, self._x)
            self._note_drive(drive_in, u, effort)
        x = self._x
        if self._compiled_step is not None:
            x = self._compiled_step(
                x, drive_in, self.hip_force_at(self.t_ns), self._h_s, self.substeps
            )
        else:
            f = self.model.rhs(drive_in, self.hip_force_at(self.t_ns))
            # A diverging integration overflows; the check below ends the run and says so, so
            # numpy's own warnings would only repeat it (about 3 us a step, measured).
            with np.errstate(over="ignore", invalid="ignore"):
                for _ in range(self.substeps):
                    x = rk4_step(f, x, self._h_s)
        q, qd = self.model.generalized_state(x)
        t_next = self.t_ns + self.dt_ns
        phase = min(t_next // self._phase_ns, self.config.phases - 1)
        if phase > self._phase and (np.any(self._jump[0]) or np.any(self._jump[1])):
            q, qd = q + self._jump[0], qd + self._jump[1]
            x = self.model.internal_state(q, qd)
        # NaN fails the comparisons too (and an infinite x makes q or qd NaN or infinite);
        # compared as Python floats: a few values, where numpy's reductions cost 1.5 us each.
        lim = STATE_LIMIT
        usable = all(-lim <= v <= lim for v in q.tolist()) and all(
            -lim <= v <= lim for v in qd.tolist()
        )
        if usable and x.size != q.size + qd.size:  # states beyond (q, qd): prosthesis3's drive
            usable = all(map(math.isfinite, x.tolist()))
        if not usable:  # the run ends at the state of t_k
            self.diverged_ns = t_next
            return
        self._effort = u
        self.step_index += 1
        self._noise = None
        self._phase = max(self._phase, phase)
        self._x, self.q, self.qd = x, q, qd
        if self._fall_height is not None and float(q[1]) < self._fall_height:
            self.fallen_ns = self.t_ns

    def _note_drive(
        self, drive_in: FloatArray, realised: FloatArray, command: FloatArray | None
    ) -> None:
        """Record the knee drive's modulation ratio, its limit and the backup mode."""
        r3, supply_v = float(drive_in[2]), float(drive_in[3])
        limited = command is not None and abs(float(realised[2]) - float(command[2])) > 1e-9 * (
            1.0 + abs(float(command[2]))
        )
        if limited:
            self.stats["drive_limited"] += 1
        if supply_v > 0.0 and self.backup_since_ns is None:
            self.backup_since_ns = self.t_ns
        self._drive_info = DriveInput(r3, limited, supply_v > 0.0)
