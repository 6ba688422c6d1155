"""``exo run`` stopped from outside (issue 14): SIGINT and SIGTERM of the run, SIGTERM and
SIGKILL of its bag writer, SIGKILL of the run. Each ends in one line (no traceback from either
process) with a documented status, and leaves a bag a standard reader opens or one that
``exo bag repair`` mends."""

from __future__ import annotations

import os
import re
import signal
from pathlib import Path

import pytest
from graph_helpers import HANG_S, start_exo_run, wait_until_bag_holds, writer_of
from rosbags.highlevel import AnyReader

from exo_bag.reader import is_complete, topic_counts

LONG_RUN = ("--duration", "60", "--phases", "153")  # always stopped long before; on the gait
STEPPING = 100_000  # bytes on disk: more than one chunk, so the run is stepping


def _own_lines(stderr: str) -> list[str]:
    """What the processes said besides the nodes' INFO log lines."""
    return [line for line in stderr.splitlines() if not line.startswith("[INFO]")]


def _rosbags_counts(bag: Path) -> dict[str, int]:
    """Messages per topic as rosbags reads them, every message deserialized on the way."""
    with AnyReader([bag]) as reader:
        for connection, _, raw in reader.messages():
            reader.deserialize(raw, connection.msgtype)
        return {c.topic: c.msgcount for c in reader.connections}


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_stops_exo_run_in_one_line_and_the_bag_is_finished(
    tmp_path: Path, signum: int
) -> None:
    bag = tmp_path / "run.mcap"
    proc = start_exo_run(bag, *LONG_RUN)
    wait_until_bag_holds(proc, bag, STEPPING)
    proc.send_signal(signum)
    stderr = proc.communicate(timeout=HANG_S)[1]
    assert proc.returncode == 128 + signum, stderr
    assert "Traceback" not in stderr
    lines = _own_lines(stderr)
    assert len(lines) == 1, stderr
    name = signal.Signals(signum).name
    match = re.fullmatch(
        rf"exo run: interrupted \({name}\) at step (\d+) of 60000; bag {re.escape(str(bag))} "
        r"kept, (\d+) steps \((\d+) states, (\d+) answers\)",
        lines[0],
    )
    assert match is not None, lines[0]
    steps = int(match[1])
    assert int(match[2]) == steps > 0
    assert is_complete(bag)
    counts = topic_counts(bag)
    # The line says what the bag holds (the trial read "N steps" as the count of states).
    assert (int(match[3]), int(match[4])) == (counts["/joint_states"], counts["/joint_commands"])
    # Every step the plant completed is in the bag: its state and its command, and the state
    # it stopped at (answered or not).
    assert (
        counts["/joint_states"]
        == counts["/ground_truth/joint_states"]
        == counts["/reference"]  # the plant's, with every state
        == steps + 1
    )
    assert steps <= counts["/joint_commands"] <= steps + 1
    assert _rosbags_counts(bag) == counts


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGKILL])
def test_a_stopped_writer_ends_exo_run_in_one_line(tmp_path: Path, signum: int) -> None:
    """SIGTERM of the writer finishes the bag; SIGKILL leaves it without a footer."""
    bag = tmp_path / "run.mcap"
    proc = start_exo_run(bag, *LONG_RUN)
    wait_until_bag_holds(proc, bag, STEPPING)
    writer = writer_of(proc.pid)
    os.kill(writer, signum)
    stderr = proc.communicate(timeout=HANG_S)[1]
    assert proc.returncode == 1, stderr
    assert "Traceback" not in stderr and "RCLError" not in stderr
    lines = _own_lines(stderr)
    assert len(lines) == 1, stderr
    assert re.match(r"exo run: recording stopped at step \d+ of 60000: the bag writer", lines[0])
    if signum == signal.SIGTERM:
        assert "stopped on SIGTERM; it finished the bag" in lines[0]
        assert is_complete(bag)
        assert _rosbags_counts(bag) == topic_counts(bag)
    else:
        assert "killed by SIGKILL; the bag has no footer" in lines[0]
        assert not is_complete(bag)
        assert topic_counts(bag)["/joint_states"] > 0  # up to its last complete chunk


def test_sigkill_of_exo_run_leaves_the_writer_to_finish_the_bag_in_one_line(
    tmp_path: Path,
) -> None:
    bag = tmp_path / "run.mcap"
    proc = start_exo_run(bag, *LONG_RUN)
    wait_until_bag_holds(proc, bag, STEPPING)
    proc.kill()
    # The writer inherited exo run's stderr: communicate() reads it to its end, the writer's.
    stderr = proc.communicate(timeout=HANG_S)[1]
    assert proc.returncode == -signal.SIGKILL
    assert "Traceback" not in stderr and "BrokenPipeError" not in stderr
    lines = _own_lines(stderr)
    assert len(lines) == 1, stderr
    counts = topic_counts(bag)
    assert lines[0] == (
        f"exo_bag writer: the recorder stopped without closing the bag; {bag} finished, "
        f"{sum(counts.values())} messages"
    )
    assert is_complete(bag)
    assert _rosbags_counts(bag) == counts


STEP_NS = 1_000_000


def test_sigint_inside_a_controller_callback_stops_the_run_after_it(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Where the KeyboardInterrupt traceback came from: the signal is noted in the callback,
    and the run stops once the callback has returned, with every step so far in the bag."""
    from exo_bringup.graph import RunInterrupted, SignalStop, run_scenario
    from exo_bringup.scenario import load_scenario
    from exo_controllers.laws.lqr import GainScheduledLqr

    original = GainScheduledLqr.command

    def interrupted(self: GainScheduledLqr, t_ns: int, q: object, qd: object) -> object:
        if t_ns == 30 * STEP_NS:
            os.kill(os.getpid(), signal.SIGINT)  # as a Ctrl-C lands in the callback
        return original(self, t_ns, q, qd)  # type: ignore[arg-type]

    monkeypatch.setattr(GainScheduledLqr, "command", interrupted)
    bag = tmp_path / "stopped.mcap"
    with SignalStop() as stop, pytest.raises(RunInterrupted) as info:
        run_scenario(load_scenario(None, {"duration_s": 0.1}), bag, stop=stop)
    stopped = info.value
    step = stopped.step
    # The turn that ran the callback may have run the plant's next one too (the executor
    # takes what is ready), never the rest of the run.
    assert 30 <= step < 100
    assert (stopped.signum, stopped.n_steps, stopped.status) == (signal.SIGINT, 100, 130)
    assert stopped.complete
    assert is_complete(bag)
    counts = topic_counts(bag)
    assert str(stopped) == (
        f"interrupted (SIGINT) at step {step} of 100; bag {bag} kept, {step} steps "
        f"({counts['/joint_states']} states, {counts['/joint_commands']} answers)"
    )
    assert counts["/joint_states"] == step + 1  # states 0..step
    assert step <= counts["/joint_commands"] <= step + 1  # the last state answered or not
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # handlers restored


def test_a_signal_while_the_nodes_are_built_stops_at_once(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """No callback runs yet: the construction is cut short, and no bag is made."""
    from exo_bringup import graph
    from exo_bringup.scenario import load_scenario

    original = graph.compose

    def interrupted(*args: object) -> object:
        os.kill(os.getpid(), signal.SIGTERM)  # lands while the graph is being composed
        return original(*args)  # type: ignore[arg-type]

    monkeypatch.setattr(graph, "compose", interrupted)
    bag = tmp_path / "never.mcap"
    with graph.SignalStop() as stop, pytest.raises(graph.RunInterrupted) as info:
        graph.run_scenario(load_scenario(None, {"duration_s": 0.1}), bag, stop=stop)
    assert str(info.value) == "interrupted (SIGTERM) while starting"
    assert info.value.status == 143
    assert not bag.exists()


TGKILL = {"x86_64": 234, "aarch64": 131}.get(os.uname().machine)


@pytest.mark.skipif(TGKILL is None, reason="tgkill's number is known for x86_64 and aarch64")
def test_a_signal_another_thread_takes_while_the_nodes_are_built_stops_at_once(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The kernel may give a signal to one of rmw's threads; while the main thread computes in
    Python (a long design), CPython noticed it only when stepping began
    (``exo_core.ros.signal_wake``). Sent to such a thread here, it stops the construction."""
    import ctypes
    import time

    from exo_bringup import graph
    from exo_bringup.scenario import load_scenario

    libc = ctypes.CDLL(None, use_errno=True)
    original = graph.compose
    ran_out = {"loop": False}

    def designing(*args: object) -> object:
        me = os.getpid()
        takers = []
        for tid in sorted(int(t) for t in os.listdir(f"/proc/{me}/task")):
            status = Path(f"/proc/{me}/task/{tid}/status").read_text()
            blocked = int(status.split("SigBlk:")[1].split()[0], 16)
            if tid != me and not blocked & (1 << (signal.SIGTERM - 1)):
                takers.append(tid)
        assert takers  # rclpy.init has started them
        assert libc.syscall(TGKILL, me, takers[0], int(signal.SIGTERM)) == 0
        start = time.monotonic()
        while time.monotonic() - start < HANG_S:  # bounds a hang only: it stops at once
            sum(range(1000))  # a design computing without letting the GIL go
        ran_out["loop"] = True  # a store, no call: the signal may be noticed only after it
        return original(*args)  # type: ignore[arg-type]

    monkeypatch.setattr(graph, "compose", designing)
    bag = tmp_path / "never.mcap"
    with graph.SignalStop() as stop, pytest.raises(graph.RunInterrupted) as info:
        graph.run_scenario(load_scenario(None, {"duration_s": 0.1}), bag, stop=stop)
    assert not ran_out["loop"]  # the design was cut short, not run to its bound
    assert str(info.value) == "interrupted (SIGTERM) while starting"
    assert not bag.exists()
