"""``exo bag repair`` on real recordings (issue 14): a bag of the graph cut at several fractions
of its size, and the bag a SIGKILL of the writer leaves, rewritten finished; rosbags opens each
one and ``exo score`` scores it, saying it was cut."""

from __future__ import annotations

import json
import os
import signal
import subprocess
from pathlib import Path

import pytest
from graph_helpers import EXO, HANG_S, start_exo_run, wait_until_bag_holds, writer_of
from rosbags.highlevel import AnyReader

from exo_bag.reader import BagMessage, is_complete, read_messages, topic_counts
from exo_core.errors import BagError

FRACTIONS = (0.1, 0.25, 0.5, 0.75, 0.9, 0.99)


def _exo(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [str(EXO), *args], capture_output=True, text=True, timeout=HANG_S, check=False
    )


def _by_topic(messages: list[BagMessage]) -> dict[str, list[tuple[int, bytes]]]:
    out: dict[str, list[tuple[int, bytes]]] = {}
    for m in messages:
        out.setdefault(m.topic, []).append((m.log_time_ns, m.data))
    return out


def _rosbags_counts(bag: Path) -> dict[str, int]:
    with AnyReader([bag]) as reader:
        for connection, _, raw in reader.messages():
            reader.deserialize(raw, connection.msgtype)
        return {c.topic: c.msgcount for c in reader.connections}


def _check_repair(cut: Path) -> dict[str, int]:
    """Repair ``cut`` with ``exo bag repair``; check the result; the messages kept per topic."""
    proc = _exo("bag", "repair", str(cut))
    repaired = cut.with_name(cut.name.replace(".mcap", ".repaired.mcap"))
    try:
        recovered = topic_counts(cut)
    except BagError:  # not one complete chunk: nothing to repair, one line, status 2
        assert proc.returncode == 2, proc.stderr
        assert proc.stderr.strip().endswith("nothing to repair") and not repaired.exists()
        assert len(proc.stderr.strip().splitlines()) == 1 and "Traceback" not in proc.stderr
        return {}
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    [line] = proc.stdout.splitlines()
    assert line.startswith(f"exo bag repair: {cut}: ")
    assert f"kept {sum(recovered.values())} messages" in line and line.endswith(f"in {repaired}")
    assert topic_counts(repaired) == recovered  # every message the reader recovers
    assert _by_topic(list(read_messages(repaired))) == _by_topic(list(read_messages(cut)))
    assert _rosbags_counts(repaired) == recovered
    assert not is_complete(repaired)  # finished, but it says it was cut
    score = _exo("score", "--json", str(repaired))
    if not recovered["/joint_states"]:
        # The first chunk holds every schema (the MarkerArray's definition alone is 9 KB) and
        # the first /clock: a cut inside the second keeps no state to score, and says so.
        assert score.returncode == 2
        assert score.stderr.strip() == f"exo score: bag {repaired} has no /joint_states messages"
        return recovered
    assert score.returncode == 0, score.stderr
    notes = json.loads(score.stdout)["notes"]
    steps = recovered["/joint_states"]
    # Where the scored run ends, as a time: states 0 .. steps - 1 at 1 ms.
    last = f"{steps} steps, the last state at t = {(steps - 1) * 1e-3:.6f} s"
    assert any(n.startswith("the bag was cut off") and last in n for n in notes), notes
    return recovered


@pytest.fixture(scope="module")
def recorded(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from exo_bringup.graph import run_graph
    from exo_controllers.config import ControllerConfig
    from exo_plant.config import PlantConfig

    bag = tmp_path_factory.mktemp("repair") / "full.mcap"
    run_graph(PlantConfig(duration_s=0.3), ControllerConfig.of(), bag)
    return bag


def test_a_recording_cut_at_several_fractions_is_repaired(recorded: Path, tmp_path: Path) -> None:
    data = recorded.read_bytes()
    full = _by_topic(list(read_messages(recorded)))
    kept = []
    for fraction in FRACTIONS:
        cut = tmp_path / f"cut_{fraction}.mcap"
        cut.write_bytes(data[: int(len(data) * fraction)])
        counts = _check_repair(cut)
        # What is kept of each topic is its beginning, as recorded.
        repaired = cut.with_name(f"cut_{fraction}.repaired.mcap")
        if counts:
            got = _by_topic(list(read_messages(repaired)))
            assert all(got.get(t, []) == full[t][: counts[t]] for t in full)
        kept.append(sum(counts.values()))
    assert kept == sorted(kept) and kept[-1] > 0  # the more of the file, the more is kept


def test_the_bag_a_killed_writer_leaves_is_repaired(tmp_path: Path) -> None:
    bag = tmp_path / "killed.mcap"
    proc = start_exo_run(bag, "--duration", "60")
    wait_until_bag_holds(proc, bag, 200_000)
    os.kill(writer_of(proc.pid), signal.SIGKILL)
    proc.communicate(timeout=HANG_S)
    assert proc.returncode == 1
    assert not is_complete(bag)
    counts = _check_repair(bag)
    assert counts["/joint_states"] > 0
