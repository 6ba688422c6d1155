"""Extract the ``RunData`` of a recorded run from its bag.

Topics used (all ``sensor_msgs/msg/JointState`` except the diagnostics):

* ``/ground_truth/joint_states``: the true q and qd (``/joint_states`` when the bag has no
  ground truth, i.e. the measured state is then taken as true).
* ``/joint_states``: the effort the plant applied. The plant publishes state k together with
  the effort applied over the interval ending at k, so it is used at the same stamp, unshifted.
  Its message count is the number of plant steps.
* ``/reference``: position = desired q, velocity = desired qd (effort, the feedforward, unused).
* ``/diagnostics`` (``diagnostic_msgs/msg/DiagnosticArray``): each status named
  ``plant/command`` reports one step whose command was not used as is; its ``reason`` value
  ``late`` counts as late, ``timeout`` or a rejection (``nan``, ``joint_count``,
  ``unknown_joint``) as unanswered; messages that were no answer (``malformed``,
  ``wrong_sender``, ``stale``) consumed no step and count as neither; the summary's count of
  them (``plant/summary``, ``fault_<reason>``) becomes a note, so that scores of a run with an
  intruder or a flood of garbage say so.

Samples are matched by ``header.stamp``; only stamps present in the state, effort and reference
topics alike are kept. A bag without any ``/reference`` (a controller that tracks nothing) still
yields its effort, power and step figures: q_ref and qd_ref are then NaN, and so are the
tracking metrics computed from them. The joint order is that of the first state message's
``name`` list.
"""

from __future__ import annotations

import pathlib
from collections.abc import Mapping
from dataclasses import dataclass
from types import SimpleNamespace
from typing import Final

import numpy as np

from exo_bag.reader import BagMessage, is_complete, read_messages
from exo_core.errors import BagError, ScoringError
from exo_core.joint_state_cdr import CdrError, decode_joint_state
from exo_core.records import RunData
from exo_core.units import FloatArray
from exo_plant.plant_core import (
    FAULT_KEY_PREFIX,
    IGNORED_REASONS,
    LATE_REASON,
    SUMMARY_STATUS,
    UNANSWERED_REASONS,
)

STATE_TOPIC: Final = "/joint_states"
TRUTH_TOPIC: Final = "/ground_truth/joint_states"
REFERENCE_TOPIC: Final = "/reference"
COMMAND_TOPIC: Final = "/joint_commands"
DIAGNOSTICS_TOPIC: Final = "/diagnostics"
JOINT_STATE_TYPE: Final = "sensor_msgs/msg/JointState"
DIAGNOSTIC_ARRAY_TYPE: Final = "diagnostic_msgs/msg/DiagnosticArray"
COMMAND_STATUS: Final = "plant/command"
FALL_STATUS: Final = "plant/fall"
LATE_REASONS: Final = frozenset({LATE_REASON})
UNANSWERED: Final = frozenset(UNANSWERED_REASONS)


@dataclass(frozen=True)
class _Sample:
    """One JointState reduced to named float columns."""

    names: tuple[str, ...]
    position: tuple[float, ...]
    velocity: tuple[float, ...]
    effort: tuple[float, ...]


def _stamp_ns(msg: SimpleNamespace) -> int:
    """``header.stamp`` in nanoseconds."""
    stamp = msg.header.stamp
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def _sample(message: BagMessage) -> tuple[int, _Sample]:
    """Decode a JointState message into its stamp and columns."""
    if message.type_name != JOINT_STATE_TYPE:
        raise BagError(
            f"topic {message.topic} holds {message.type_name}, expected {JOINT_STATE_TYPE}"
        )
    # The JointState codec of the nodes: several times faster than the general decoder.
    try:
        js = decode_joint_state(message.data)
    except CdrError as err:
        raise BagError(f"topic {message.topic}: a message does not decode: {err}") from None
    sample = _Sample(
        names=js.names,
        position=tuple(js.position.tolist()),
        velocity=tuple(js.velocity.tolist()),
        effort=tuple(js.effort.tolist()),
    )
    return js.t_ns, sample


def _columns(
    samples: dict[int, _Sample],
    stamps: list[int],
    order: tuple[str, ...],
    field: str,
    topic: str,
    *,
    required: bool,
) -> FloatArray:
    """Stack one field of the samples at ``stamps`` into an (N, n) array in joint ``order``.

    Args:
        samples: Samples by stamp.
        stamps: The stamps to take, in order.
        order: Joint names, the column order.
        field: ``position``, ``velocity`` or ``effort``.
        topic: For error messages.
        required: Whether an empty field is an error; otherwise it becomes NaN.

    Raises:
        BagError: A sample lacks a joint or has a field of the wrong length.
    """
    out = np.full((len(stamps), len(order)), np.nan)
    for row, stamp in enumerate(stamps):
        sample = samples[stamp]
        values: tuple[float, ...] = getattr(sample, field)
        when = f"{topic} at {stamp * 1e-9:.9f} s"
        if not values:
            if required:
                raise BagError(f"{when} has no {field} values")
            continue
        if len(values) != len(sample.names):
            raise BagError(
                f"{when} has {len(values)} {field} values for {len(sample.names)} joints"
            )
        index = {name: i for i, name in enumerate(sample.names)}
        missing = [name for name in order if name not in index]
        if missing:
            raise BagError(f"{when} lacks joints {missing}")
        out[row] = [values[index[name]] for name in order]
    return out


def _reference(
    references: dict[int, _Sample], stamps: list[int], order: tuple[str, ...], field: str
) -> FloatArray:
    """Reference columns: positions are required when there is a reference, velocities not."""
    if not references:
        return np.full((len(stamps), len(order)), np.nan)
    required = field == "position"
    return _columns(references, stamps, order, field, REFERENCE_TOPIC, required=required)


def _ignored_counts(status: SimpleNamespace) -> dict[str, int]:
    """The plant summary's counts of messages that were no answer (``IGNORED_REASONS``).

    Its ``fault_<reason>`` values count every such message of the run; ``plant/command``
    reports only the first of each reason in a step. A value that is not a count is left out.
    """
    counts = {}
    for pair in status.values:
        reason = str(pair.key).removeprefix(FAULT_KEY_PREFIX)
        if (
            pair.key.startswith(FAULT_KEY_PREFIX)
            and reason in IGNORED_REASONS
            and pair.value.isdigit()
        ):
            counts[reason] = int(pair.value)
    return {r: counts[r] for r in IGNORED_REASONS if counts.get(r)}


def _reason(status: SimpleNamespace) -> str | None:
    """The ``reason`` value of a diagnostic status, if it has one."""
    for pair in status.values:
        if pair.key == "reason":
            return str(pair.value)
    return None


def run_data_from_bag(path: pathlib.Path | str) -> RunData:
    """Build the run data of a recorded run.

    Args:
        path: The bag (``.mcap``); a bag cut off by a killed recorder is read up to its last
            complete chunk.

    Returns:
        The aligned time series and step counters.

    Raises:
        BagError: The bag is unreadable, lacks a required topic, or its messages are
            inconsistent (joint sets, field lengths, no common stamps).
    """
    states: dict[int, _Sample] = {}
    truth: dict[int, _Sample] = {}
    references: dict[int, _Sample] = {}
    steps_total = steps_late = steps_unanswered = 0
    fall_s: float | None = None
    commands = 0  # counted, never decoded
    finished = False
    ignored: dict[str, int] = {}  # messages that were no step's answer, by reason (the summary)
    wanted = (STATE_TOPIC, TRUTH_TOPIC, REFERENCE_TOPIC, DIAGNOSTICS_TOPIC, COMMAND_TOPIC)
    for message in read_messages(path, wanted):
        if message.topic == COMMAND_TOPIC:
            commands += 1
        elif message.topic == STATE_TOPIC:
            stamp, sample = _sample(message)
            states[stamp] = sample
            steps_total += 1
        elif message.topic == TRUTH_TOPIC:
            stamp, sample = _sample(message)
            truth[stamp] = sample
        elif message.topic == REFERENCE_TOPIC:
            stamp, sample = _sample(message)
            references[stamp] = sample
        elif message.topic == DIAGNOSTICS_TOPIC:
            if message.type_name != DIAGNOSTIC_ARRAY_TYPE:
                raise BagError(
                    f"topic {DIAGNOSTICS_TOPIC} holds {message.type_name}, "
                    f"expected {DIAGNOSTIC_ARRAY_TYPE}"
                )
            for status in message.msg.status:
                if status.name == FALL_STATUS:
                    fall_s = _stamp_ns(message.msg) * 1e-9
                if status.name == SUMMARY_STATUS:
                    finished = True
                    ignored = _ignored_counts(status)
                if status.name != COMMAND_STATUS:
                    continue
                reason = _reason(status)
                if reason in LATE_REASONS:
                    steps_late += 1
                elif reason in UNANSWERED:
                    steps_unanswered += 1
    if not states:
        raise BagError(f"bag {path} has no {STATE_TOPIC} messages")
    true_states, true_topic = (truth, TRUTH_TOPIC) if truth else (states, STATE_TOPIC)
    common = set(true_states) & set(states)
    if references:
        common &= set(references)
    stamps = sorted(common)
    if not stamps:
        topics = {true_topic, STATE_TOPIC} | ({REFERENCE_TOPIC} if references else set())
        raise BagError(f"bag {path}: no header stamp is common to {', '.join(sorted(topics))}")
    order = true_states[stamps[0]].names
    if len(set(order)) != len(order) or not order:
        raise BagError(f"{true_topic} names its joints ambiguously: {list(order)}")
    notes = _notes(
        path, steps_total, max(states), bool(truth), bool(references), bool(commands), finished
    )
    notes += _unmatched(states, {true_topic: true_states, REFERENCE_TOPIC: references})
    if ignored:
        counts = ", ".join(f"{reason} {n}" for reason, n in ignored.items())
        notes.append(
            f"the plant dropped {sum(ignored.values())} messages on {COMMAND_TOPIC} that were "
            f"no step's answer ({counts}; wrong_sender: signed by another node than the "
            "controller it asked): the scores are those of the answers it took"
        )
    columns = {
        "q": _columns(true_states, stamps, order, "position", true_topic, required=True),
        "qd": _columns(true_states, stamps, order, "velocity", true_topic, required=True),
        "effort": _columns(states, stamps, order, "effort", STATE_TOPIC, required=True),
        "q_ref": _reference(references, stamps, order, "position"),
        "qd_ref": _reference(references, stamps, order, "velocity"),
    }
    # A sample with a non-finite value would turn every tracking score NaN: it is dropped.
    needed = ("q", "qd", "effort", "q_ref") if references else ("q", "qd", "effort")
    keep = np.all([np.isfinite(columns[k]).all(axis=1) for k in needed], axis=0)
    if not keep.all():
        dropped = [stamps[i] * 1e-9 for i in np.flatnonzero(~keep)]
        notes.append(
            f"{len(dropped)} of {len(stamps)} samples dropped: a non-finite position, velocity, "
            f"effort or reference (first at {dropped[0]:.6f} s)"
        )
        if not keep.any():
            raise BagError(f"bag {path}: every sample has a non-finite value; nothing to score")
    try:
        return RunData(
            t_s=np.asarray(stamps, dtype=np.float64)[keep] * 1e-9,
            joint_names=order,
            **{k: v[keep] for k, v in columns.items()},
            steps_total=steps_total,
            steps_late=steps_late,
            steps_unanswered=steps_unanswered,
            time_to_fall_s=fall_s,
            notes=tuple(notes),
        )
    except ScoringError as exc:
        raise BagError(f"bag {path}: {exc}") from None


def _unmatched(
    states: Mapping[int, _Sample], others: Mapping[str, Mapping[int, _Sample]]
) -> list[str]:
    """A note for each topic that lacks some of the states' stamps (those steps go unscored).

    The plant publishes ``/reference`` with every state; a bag of another tool, or of an older
    version of this one (where a controller published it with its answer, and a state it
    refused had none), may lack some, and a recording that ended first misses the last ones.
    Such steps are left out of the scores, never guessed, and said here.
    """
    notes = []
    for topic, samples in others.items():
        if not samples or samples is states:
            continue
        missing = sorted(set(states) - set(samples))
        if missing:
            notes.append(
                f"{len(missing)} of {len(states)} states have no {topic} sample (first at "
                f"{missing[0] * 1e-9:.6f} s: not published, or a recording that ended first): "
                "those steps are left out of the scores"
            )
    return notes


def _notes(
    path: pathlib.Path | str,
    steps: int,
    last_ns: int,
    truth: bool,
    reference: bool,
    commands: bool,
    finished: bool = True,
) -> list[str]:
    """What a reader of the scores must know about the bag they come from.

    ``last_ns``: the stamp of the last state read (where a cut bag's run ends for the scores).
    ``finished``: whether ``/diagnostics`` holds the plant's ``plant/summary``, its last word
    (a run stopped by a signal has none, and its bag is a whole file all the same).
    """
    notes = []
    if not is_complete(path):
        notes.append(
            "the bag was cut off (no summary, or rebuilt from a cut one by exo bag repair): "
            f"read up to its last complete chunk, {steps} steps, the last state at "
            f"t = {last_ns * 1e-9:.6f} s"
        )
    elif not finished:
        notes.append(
            f"the run did not finish (no {SUMMARY_STATUS} on {DIAGNOSTICS_TOPIC}: it was "
            f"stopped, or {DIAGNOSTICS_TOPIC} was not recorded): the scores cover its {steps} "
            f"steps, the last state at t = {last_ns * 1e-9:.6f} s"
        )
    if not truth:
        notes.append(f"no {TRUTH_TOPIC}: the measured states are taken as the true ones")
    if not reference:
        notes.append(f"no {REFERENCE_TOPIC}: tracking errors cannot be computed")
    if not commands:
        notes.append(
            f"no {COMMAND_TOPIC}: who answered is unknown; the late and unanswered counts "
            "come from /diagnostics alone"
        )
    return notes
