"""The one entry-point pattern every exostack executable uses (ros2/examples' Jazzy idiom)."""

from __future__ import annotations

import contextlib
import os
import pathlib
import signal
import sys
import time
from collections.abc import Callable
from types import FrameType
from typing import NoReturn

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.impl.implementation_singleton import rclpy_implementation
from rclpy.node import Node

from exo_core.errors import ExoError
from exo_core.ros.params import params_file_refusal, refuse_given_parameters
from exo_core.ros.signal_wake import main_thread_wake

DISCOVERY_RANGE = "ROS_AUTOMATIC_DISCOVERY_RANGE"
PROFILE_VARIABLES = ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_DEFAULT_PROFILES_FILE")
"""Where Fast DDS looks for a user's profile file (the first is Fast DDS 2's, Jazzy's)."""
FASTDDS_PROFILE = pathlib.Path(__file__).with_name("fastdds_profile.xml")


def keep_dds_local(label: str) -> None:
    """Keep DDS discovery on this machine unless the user chose otherwise, and say so once.

    ROS 2's default discovery multicasts to the network; every exostack process sets
    ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` before rclpy starts (rcl reads it at init),
    unless the variable is set, and prints one line when it did. An empty value counts as
    unset: rcl reads it as the default, the network (``SUBNET``).
    """
    if os.environ.get(DISCOVERY_RANGE, "").strip():
        return
    os.environ[DISCOVERY_RANGE] = "LOCALHOST"
    print(
        f"{label}: DDS discovery stays on this machine ({DISCOVERY_RANGE}=LOCALHOST; "
        "set the variable to choose otherwise)",
        file=sys.stderr,
    )


def prompt_acknowledgements() -> None:
    """Have reliable writers ask for acknowledgements every 50 ms (Fast DDS's default: 3 s).

    A plant started alone waits, before it exits, until its subscribers have acknowledged its
    last messages (``PlantNode.wait_for_delivery``: discovery is asymmetric, a subscriber may
    match late). Readers acknowledge when a writer's heartbeat asks, every 3 s by default, so
    each ``ros2 run`` of the plant ended some 3 s after its last step: 2.5 s of its 8.2-9.0 s
    (a 789-step ssp4 run with lqr and the recorder, 2026-12-23; 5.8-6.6 s with this). So
    ``FASTRTPS_DEFAULT_PROFILES_FILE`` names ``fastdds_profile.xml`` here, unless the user has
    set a profile file of their own (either variable) or another middleware. It changes that
    period, and how soon a participant that stopped announcing itself counts as gone: 5 s
    instead of 20 s (a plant whose controller was killed, SIGKILL, ended 20.4-20.6 s after the
    kill; 3.6 s with a 3 s lease, measured). Every QoS a node asks for is still its own.
    """
    if any(os.environ.get(name, "").strip() for name in PROFILE_VARIABLES):
        return
    if os.environ.get("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp") != "rmw_fastrtps_cpp":
        return
    os.environ[PROFILE_VARIABLES[0]] = str(FASTDDS_PROFILE)


def exit_on_help(label: str, args: list[str] | None, text: str) -> None:
    """``EXECUTABLE -h``/``--help`` (before ``--ros-args``): print ``usage`` and exit 0.

    A node takes no options of its own, so rclpy would ignore the flag and start the node.
    """
    argv = sys.argv[1:] if args is None else list(args)
    own = argv[: argv.index("--ros-args")] if "--ros-args" in argv else argv
    if "-h" in own or "--help" in own:
        with contextlib.suppress(BrokenPipeError):  # piped into head
            print(usage(label, text), flush=True)
        raise SystemExit(0)


def usage(label: str, text: str) -> str:
    """What ``EXECUTABLE --help`` prints: how to run the node, then its description."""
    return (
        f"usage: {label} [--ros-args [-p NAME:=VALUE ...] [--params-file FILE] "
        f"[-r __node:=NAME]]\n(ros2 run <package> {label} ...; ros2 param describe /NODE NAME "
        "describes each parameter once it runs)\n\n" + text.strip()
    )


def init_or_exit(
    label: str, args: list[str] | None, help_text: str | None = None, **kwargs: object
) -> None:
    """``rclpy.init``; a malformed command line or params file is one line and status 2.

    ``help_text`` given, ``-h``/``--help`` print it (``exit_on_help``) and start nothing.
    DDS discovery is kept on this machine first (``keep_dds_local``), and writers ask for
    acknowledgements every 50 ms (``prompt_acknowledgements``). A params file that
    cannot be read, or is not YAML, is refused before rcl sees it (``params_file_refusal``),
    in one line. rcl refuses, for instance, a list mixing integers and doubles (``Q: [1.0,
    2]``) or an override without a value (``-p Q:=``); its own log line comes before this one.
    An argument after ``--ros-args`` that is not a ROS one (``--ros-args --help``) is one line.
    """
    if help_text is not None:
        exit_on_help(label, args, help_text)
    keep_dds_local(label)
    prompt_acknowledgements()
    refusal = params_file_refusal(sys.argv if args is None else args)
    if refusal is not None:
        print(f"{label}: {refusal}", file=sys.stderr)
        raise SystemExit(2)
    try:
        rclpy.init(args=args, **kwargs)  # type: ignore[arg-type]
    except rclpy_implementation.UnknownROSArgsError as err:
        print(
            f"{label}: not ROS arguments after --ros-args: {err} (options such as --help go "
            "before --ros-args)",
            file=sys.stderr,
        )
        raise SystemExit(2) from None
    except rclpy_implementation.RCLError as err:
        reason = str(err).splitlines()[0].split(", at /")[0]  # without rcl's source locations
        print(f"{label}: {reason}", file=sys.stderr)
        raise SystemExit(2) from None


def run_node[N: Node](
    label: str,
    make: Callable[[], N],
    args: list[str] | None = None,
    prepare: Callable[[N], None] | None = None,
    errors: tuple[type[Exception], ...] = (ExoError,),
    status: Callable[[N], int] | None = None,
    done: Callable[[N], bool] | None = None,
) -> None:
    """``rclpy.init``, build the node, spin it, and shut down cleanly.

    A malformed command line (``init_or_exit``) or a construction error of the kinds in
    ``errors`` (bad parameters) prints one line naming the executable and exits with status 2,
    without a traceback. ``prepare`` runs once the node
    exists (for example to make it shut down by itself when done); ``status`` gives the exit
    status once the node has stopped spinning (0: success). ``done`` tells whether a node with
    a job of its own (the plant's run) finished it: a node stopped by SIGINT or SIGTERM before
    that says so in one line and exits with 128 + the signal's number, so that an interrupted
    run never looks like a success. Without ``done`` (a controller serves until stopped), a
    signal is the normal end.

    SIGINT and SIGTERM end the node promptly at any time: while spinning, rclpy's own handlers
    shut the context down; while the node is being built (a law's design may take seconds),
    the Python handlers installed here before ``rclpy.init``, which rclpy's chain to, interrupt
    the construction, and the process ends with one line and status 128 + the signal's number
    (130, 143). Python takes a pending signal between bytecodes, so a design computing in
    Python and NumPy stops within milliseconds, also when one of rmw's threads took the
    signal (``main_thread_wake``); one long call into C (a single blocking wait) finishes first.
    """
    module = sys.modules.get(getattr(make, "__module__", ""), None)
    exit_on_help(label, args, (module.__doc__ or "") if module is not None else "")
    starting = [True]
    stopped_by: list[int] = []

    def interrupt(signum: int, frame: FrameType | None) -> None:
        stopped_by.append(signum)
        if starting[0]:
            raise _Interrupted(signum)

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, interrupt)
    try:
        try:
            with main_thread_wake():  # a signal taken by rmw's threads interrupts the build too
                init_or_exit(label, args)
                node = make()
        except errors as err:
            print(f"{label}: {err}", file=sys.stderr)
            rclpy.try_shutdown()
            raise SystemExit(2) from None
        except Exception:
            signum = signal_that_closed(stopped_by)  # our handler may raise _Interrupted here
            if signum is None:
                raise
            raise _Interrupted(signum) from None
    except _Interrupted as stop:
        stopped_while_starting(label, stop.signum)
    try:
        refuse_given_parameters(node, sys.argv if args is None else args)
    except ExoError as err:
        print(f"{label}: {err}", file=sys.stderr)
        node.destroy_node()
        rclpy.try_shutdown()
        raise SystemExit(2) from None
    starting[0] = False
    if prepare is not None:
        prepare(node)
    try:
        spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        if rclpy.ok():
            raise  # a real error of the node's
        # A signal shut the context down under a running callback (its publish fails): the end.
    finally:
        code = status(node) if status is not None else 0
        node.destroy_node()
        rclpy.try_shutdown()
    if stopped_by and not code and done is not None and not done(node):  # cut short
        print(f"{label}: {signal.Signals(stopped_by[0]).name}; stopped", file=sys.stderr)
        code = 128 + stopped_by[0]
    if code:
        raise SystemExit(code)


SPIN_SLICE_S = 0.1
"""Wall s ``spin`` runs in the executor's own loop between two looks at the context."""


def spin(node: Node, until: Callable[[], bool] | None = None) -> None:
    """Serve ``node`` until its context is shut down or ``until()`` holds.

    The context goes down on SIGINT, SIGTERM or by the node itself; ``until`` (looked at
    between slices) is a replay that is done, a recorder asked to stop.

    On rclpy's EventsExecutor, in its own loop (``spin_until_future_complete`` of a future
    that never completes, in slices of ``SPIN_SLICE_S``): rclpy's default executor rebuilds
    its wait set in Python for every callback, which held a separate-process plant and
    controller at 1.9 ms a step (ssp4, 2026-12-23); the graph in one process steps on this
    executor too. Its loop is not woken by a shutdown, so the context is looked at between
    slices. Every executable serves its node here (``run_node``, the recorder's and replay's
    ``main``).
    """
    from rclpy.experimental import EventsExecutor
    from rclpy.task import Future

    context = node.context
    executor = EventsExecutor(context=context)
    executor.add_node(node)
    never: Future = Future()
    try:
        while context.ok() and not (until is not None and until()):
            executor.spin_until_future_complete(never, timeout_sec=SPIN_SLICE_S)
    finally:
        executor.shutdown()


def signal_that_closed(stopped_by: list[int], wait_s: float = 1.0) -> int | None:
    """The SIGINT or SIGTERM that shut the context down under a node's construction, or None.

    rclpy's own handlers (``SignalHandlerOptions.ALL``) shut the context down from a thread of
    their own at once; the Python handler that notes the signal in ``stopped_by`` runs when the
    main thread next runs bytecode. A construction that was in rclpy's C code then, or that
    goes on after the note (the recorder's handler only notes), fails on the closed context
    (``NotInitializedException``: "cannot create node"; an ``RCLError``) instead of stopping
    for the signal. Found in a new user's trial (2026-12-24): the recorder stopped 0.6-0.8 s
    after its start ended in that traceback and status 1. Returns the signal noted, waiting up
    to ``wait_s`` for the note; None while the context is up, or when no signal came (a real
    error, for the caller to raise).
    """
    if rclpy.ok():
        return None
    deadline = time.monotonic() + wait_s
    while not stopped_by and time.monotonic() < deadline:
        time.sleep(0.01)
    return stopped_by[0] if stopped_by else None


def stopped_while_starting(label: str, signum: int) -> NoReturn:
    """End a process that a signal stopped while its node was built: one line, 128 + signum."""
    print(f"{label}: {signal.Signals(signum).name} while starting; stopped", file=sys.stderr)
    rclpy.try_shutdown()
    raise SystemExit(128 + signum) from None


class _Interrupted(BaseException):
    """A signal that arrived while the node was being built (not an error of the node's)."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum
