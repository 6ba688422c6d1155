"""``exo plot`` (issue 13, item 5): the figures of a bag of each model, and what a bag lacks."""

from __future__ import annotations

import contextlib
import io
from collections.abc import Callable
from pathlib import Path

import pytest

from exo_bag.reader import read_messages
from exo_bag.writer import BagWriter
from exo_bringup.cli import main
from exo_bringup.graph import run_scenario
from exo_bringup.scenario import load_scenario
from exo_scoring.bag_figures import run_title

DURATIONS = {"ssp4": 0.05, "leg7": 0.05, "walker9": 0.05, "prosthesis3": 0.01}
PNG = b"\x89PNG\r\n\x1a\n"
GIF = b"GIF89a"


@pytest.fixture(scope="module")
def bags(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("bags")
    out = {}
    for model, duration in DURATIONS.items():
        out[model] = folder / f"{model}.mcap"
        run_scenario(load_scenario(None, {"model": model, "duration_s": duration}), out[model])
    return out


def _plot(*argv: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = main(["plot", *argv])
    return status, out.getvalue(), err.getvalue()


def _copy(src: Path, dst: Path, keep: Callable[[str], bool], metadata: bool = True) -> Path:
    """``src`` with only the topics ``keep`` accepts (and its metadata record, or none)."""
    from exo_bag.reader import read_metadata

    seen: set[str] = set()
    with BagWriter(dst, read_metadata(src) if metadata else None) as writer:
        for m in read_messages(src):
            if not keep(m.topic):
                continue
            if m.topic not in seen:
                writer.add_topic(m.topic, m.type_name)
                seen.add(m.topic)
            writer.write(m.topic, m.data, m.log_time_ns)
    return dst


@pytest.mark.parametrize("model", sorted(DURATIONS))
def test_exo_plot_writes_every_figure_of_a_bag_of_each_model(
    model: str, bags: dict[str, Path], tmp_path: Path
) -> None:
    out = tmp_path / "figures"
    status, stdout, stderr = _plot(str(bags[model]), "--out", str(out), "--animate")
    assert status == 0, stderr
    assert stderr == ""
    names = ["tracking", "torques", "power", "energy"]
    names += ["capacitor"] if model == "prosthesis3" else []
    for name in names:
        path = out / f"{name}.png"
        assert path.read_bytes().startswith(PNG), name
        assert f"exo plot: {name}: {path}" in stdout.splitlines()
    gif = out / "skeleton.gif"
    assert gif.read_bytes().startswith(GIF)
    assert sorted(p.name for p in out.iterdir()) == sorted([*(f"{n}.png" for n in names), gif.name])


def test_a_bag_without_a_topic_names_the_figure_it_cannot_draw(
    bags: dict[str, Path], tmp_path: Path
) -> None:
    bag = _copy(bags["ssp4"], tmp_path / "no_reference.mcap", lambda t: t != "/reference")
    out = tmp_path / "figures"
    status, stdout, stderr = _plot(str(bag), "--out", str(out))
    assert status == 0
    assert stderr.splitlines() == [
        "exo plot: tracking: not drawn, the bag has no /reference messages"
    ]
    assert not (out / "tracking.png").exists()
    for name in ("torques", "power", "energy"):
        assert (out / f"{name}.png").read_bytes().startswith(PNG)
    assert len(stdout.splitlines()) == 3
    # Without /skeleton, only the animation is missing.
    bare = _copy(bags["prosthesis3"], tmp_path / "no_skeleton.mcap", lambda t: t != "/skeleton")
    status, _, stderr = _plot(str(bare), "--out", str(tmp_path / "p3"), "--animate")
    assert status == 0
    assert stderr.splitlines() == [
        "exo plot: skeleton: not drawn, the bag has no /skeleton messages"
    ]


def test_a_bag_with_no_figure_to_draw_exits_2_saying_why(
    bags: dict[str, Path], tmp_path: Path
) -> None:
    bag = _copy(bags["prosthesis3"], tmp_path / "clock.mcap", lambda t: t == "/clock")
    status, stdout, stderr = _plot(str(bag), "--out", str(tmp_path / "none"), "--animate")
    assert status == 2
    assert stdout == ""
    lines = stderr.splitlines()
    assert lines[0] == (
        "exo plot: tracking: not drawn, the bag has no /joint_states and no /reference messages"
    )
    assert "exo plot: capacitor: not drawn, the bag has no /capacitor messages" in lines
    assert lines[-1] == f"exo plot: no figure could be drawn from {bag}"
    assert "Traceback" not in stderr
    assert not (tmp_path / "none").exists()


def test_a_bag_from_elsewhere_is_titled_unknown_where_it_does_not_say(
    bags: dict[str, Path], tmp_path: Path
) -> None:
    bag = _copy(bags["leg7"], tmp_path / "anonymous.mcap", lambda t: True, metadata=False)
    title = run_title(bag, 0.05)
    assert title.text("torques") == "torques: unknown, unknown, seed unknown, duration 0.05 s"
    known = run_title(bags["leg7"], None).text("torques")
    assert known == "torques: leg7, lqr, seed 0, duration unknown"
    status, _, stderr = _plot(str(bag), "--out", str(tmp_path / "figures"))
    assert status == 0, stderr


def test_a_missing_bag_is_one_line(tmp_path: Path) -> None:
    status, _, stderr = _plot(str(tmp_path / "missing.mcap"))
    assert status == 2
    assert stderr.strip().splitlines() == [
        f"exo plot: bag {tmp_path / 'missing.mcap'} does not exist"
    ]
