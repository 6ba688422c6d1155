"""``exo_plant.connection``: when the plant may start, and what it names when it may not."""

from __future__ import annotations

from exo_plant.connection import GraphView, matched_counts, unmatched

NODES = frozenset({"plant", "pd", "recorder", "recorder_taps"})
SUBS = {
    "/clock": ["plant", "pd", "recorder_taps"],
    "/joint_states": ["pd", "recorder_taps"],
    "/joint_commands": ["plant", "recorder_taps"],
}
PUBS = {"/clock": ["plant"], "/joint_states": ["plant"], "/joint_commands": ["pd"]}


def _view(**changes: object) -> GraphView:
    values: dict[str, object] = {
        "nodes": NODES,
        "subscribers": SUBS,
        "publishers": PUBS,
        "matched_subscriptions": {"/clock": 3, "/joint_states": 2},
        "matched_publishers": {"/joint_commands": 1},
        "reports": {"recorder": {"/clock": 1, "/joint_states": 1, "/joint_commands": 1}},
    }
    values.update(changes)
    return GraphView(**values)  # type: ignore[arg-type]


def test_everything_connected_starts() -> None:
    assert unmatched(_view(), ["pd", "recorder"], controller="pd") == []


def test_a_node_not_running_is_named() -> None:
    view = _view(nodes=frozenset({"plant", "pd"}))
    assert "recorder is not running" in unmatched(view, ["pd", "recorder"], controller="pd")


def test_the_asked_controller_missing_names_the_one_that_runs_instead() -> None:
    """A plant asking lqr while pd answers says so, and how to ask pd."""
    view = _view(nodes=frozenset({"plant", "pd", "recorder", "recorder_taps"}))
    missing = unmatched(view, ["lqr", "recorder"], controller="lqr")
    assert (
        "lqr is not running (the controller the plant asks; pd runs: -p controller:=pd asks it)"
        in missing
    )
    alone = _view(nodes=frozenset({"plant"}), subscribers={}, publishers={})
    assert unmatched(alone, ["lqr"], controller="lqr") == [
        "lqr is not running (the controller the plant asks; -p controller:=NAME asks another)"
    ]
    # Not the asked one: no hint.
    assert "recorder is not running" in unmatched(alone, ["lqr", "recorder"], controller="lqr")
    # An endpoint discovery has not named yet is not offered as a node to ask.
    unnamed = _view(
        nodes=frozenset({"plant"}),
        subscribers={"/joint_states": ["_NODE_NAME_UNKNOWN_"]},
        publishers={"/joint_states": ["plant"], "/joint_commands": ["_NODE_NAME_UNKNOWN_"]},
    )
    assert (
        "lqr is not running (the controller the plant asks; -p controller:=NAME asks another)"
        in (unmatched(unnamed, ["lqr"], controller="lqr"))
    )


def test_the_recorder_owns_its_taps_and_a_short_match_is_named() -> None:
    view = _view(matched_subscriptions={"/clock": 3, "/joint_states": 1})
    assert unmatched(view, ["pd", "recorder"]) == [
        "/joint_states: 1 of 2 subscriptions matched (pd, recorder)"
    ]


def test_a_controller_that_does_not_answer_is_named() -> None:
    view = _view(
        publishers={"/clock": ["plant"], "/joint_states": ["plant"]},
        matched_publishers={"/joint_commands": 0},
    )
    assert unmatched(view, ["pd", "recorder"], controller="pd") == [
        "pd does not publish /joint_commands"
    ]


def test_a_node_with_no_endpoint_yet_is_named_and_a_stranger_matched_is_not() -> None:
    view = _view(
        nodes=NODES | {"perturbation", "echo"},
        subscribers={**SUBS, "/joint_states": ["pd", "recorder_taps", "echo"]},
        matched_subscriptions={"/clock": 3, "/joint_states": 3},
    )
    missing = unmatched(view, ["pd", "recorder", "perturbation"])
    assert missing == ["perturbation has no endpoint on the plant's topics yet"]


def test_a_stranger_that_matched_first_does_not_stand_in_for_the_controller() -> None:
    """The trial's lost step 0: an echo on /joint_states matched, pd not yet, two matches of
    the three endpoints seen. A count cannot say whose, so every endpoint seen counts."""
    view = _view(
        nodes=NODES | {"echo"},
        subscribers={**SUBS, "/joint_states": ["pd", "recorder_taps", "echo"]},
    )
    assert unmatched(view, ["pd", "recorder"], controller="pd") == [
        "/joint_states: 2 of 3 subscriptions matched (echo, pd, recorder)"
    ]


def test_an_endpoint_whose_qos_can_never_match_is_not_waited_for() -> None:
    """A transient-local echo on a volatile /joint_states never matches: waiting for it
    would hold step 0 for good."""
    view = _view(
        nodes=NODES | {"echo"},
        subscribers={**SUBS, "/joint_states": ["pd", "recorder_taps", "echo"]},
        unmatchable_subscriptions={"/joint_states": ["echo"]},
    )
    assert unmatched(view, ["pd", "recorder"], controller="pd") == []


def test_rosout_and_parameter_events_say_only_that_a_node_exists() -> None:
    """A recorder whose node is up but whose taps have not subscribed yet is not connected."""
    early = {t: [*SUBS.get(t, [])] for t in SUBS}
    for t in early:
        early[t] = [n for n in early[t] if n != "recorder_taps"]
    view = _view(
        nodes=frozenset({"plant", "pd", "recorder"}),
        subscribers={**early, "/parameter_events": ["plant", "pd", "recorder"]},
        publishers={**PUBS, "/rosout": ["plant", "pd", "recorder"]},
        matched_subscriptions={"/clock": 2, "/joint_states": 1, "/rosout": 0},
        matched_publishers={"/joint_commands": 1, "/parameter_events": 3},
    )
    assert unmatched(view, ["pd", "recorder"]) == [
        "recorder has no endpoint on the plant's topics yet"
    ]


def test_a_recorder_that_has_not_reported_its_matches_is_named() -> None:
    """Its taps are there, but the plant cannot see what they matched until it says so."""
    view = _view(reports={})
    assert unmatched(view, ["pd", "recorder"], controller="pd") == [
        "recorder has not reported its matches yet (recorder/status)"
    ]


def test_a_command_publisher_the_recorder_has_not_matched_keeps_step_0_back() -> None:
    """The race it closes: both ends discovered, the controller's writer not matched yet."""
    report = {"/clock": 1, "/joint_states": 1, "/joint_commands": 0}
    view = _view(reports={"recorder": report})
    assert unmatched(view, ["pd", "recorder"], controller="pd") == [
        "recorder matched 0 of 1 publishers on /joint_commands"
    ]


def test_a_strangers_publisher_is_waited_for_unless_it_can_never_match() -> None:
    """A stranger's command publisher (a hostile node) is matched before step 0 like pd's,
    by the plant and by the recorder's taps, or its match could stand in for pd's."""
    view = _view(publishers={**PUBS, "/joint_commands": ["pd", "echo"]})
    assert unmatched(view, ["pd", "recorder"], controller="pd") == [
        "/joint_commands: 1 of 2 publishers matched (echo, pd)",
        "recorder matched 1 of 2 publishers on /joint_commands",
    ]
    never = {"/joint_commands": ["echo"]}  # a best-effort publisher: never matches either
    view = _view(
        publishers={**PUBS, "/joint_commands": ["pd", "echo"]},
        unmatchable_publishers={"plant": never, "recorder": never},
    )
    assert unmatched(view, ["pd", "recorder"], controller="pd") == []


def test_matched_counts_reads_the_matched_entries_only() -> None:
    values = [
        ("/joint_states", "12"),
        ("publishers /joint_states", "1"),
        ("matched /joint_states", "1"),
        ("matched /clock", "x"),
        ("overflows", "0"),
    ]
    assert matched_counts(values) == {"/joint_states": 1}
