"""What drill_topic, drill_param and drill_service share: one short-lived rclpy node, the
`--timeout` every tool takes, and errors that end the tool with a message and exit status 1
instead of a traceback.

Each tool joins the graph as a participant of its own, after the nodes are up (the order
docs/graph.md's known issue asks for), and looks at the graph only through rclpy.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import time
from contextlib import contextmanager
from typing import Callable, Iterator

DEFAULT_TIMEOUT = 10.0


class ToolError(Exception):
    """A failure the user can act on: printed as `PROG: message`, exit status 1."""


def add_timeout(ap: argparse.ArgumentParser, default: float | None = DEFAULT_TIMEOUT,
                what: str = "a node, a service or an answer") -> None:
    shown = "wait forever" if default is None else f"{default:g}"
    ap.add_argument("--timeout", type=float, default=default, metavar="S",
                    help=f"seconds to wait for {what} (default: {shown})")


def split_ros_args(argv: list[str]) -> tuple[list[str], list[str]]:
    """The tool's own arguments, and `--ros-args ...` (for rclpy: remaps, a domain's
    enclave) from where it starts."""
    if "--ros-args" in argv:
        i = argv.index("--ros-args")
        return argv[:i], argv[i:]
    return argv, []


def absolute(name: str) -> str:
    """A node, topic or service name as the graph spells it: relative names are in the root
    namespace, as for the nodes this suite starts."""
    name = name.strip()
    return name if name.startswith("/") else "/" + name


@contextmanager
def session(prog: str, ros_args: list[str]) -> Iterator[object]:
    """An rclpy node for one run of a tool. rclpy's own SIGINT handler is off, so that Ctrl-C
    is a KeyboardInterrupt the tool handles (echo, hz and pub without --once end on it)."""
    try:
        import rclpy
        from rclpy.signals import SignalHandlerOptions
    except ImportError as e:
        raise ToolError(f"rclpy is not importable ({e}); `source env.sh` first") from None
    # SIGINT and SIGTERM both end the tool through KeyboardInterrupt, so its participant leaves
    # the graph cleanly; set explicitly because a tool started with `&` from a script inherits
    # SIGINT ignored, and Python then never raises it.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, signal.default_int_handler)
    rclpy.init(args=["drill_cli", *ros_args], signal_handler_options=SignalHandlerOptions.NO)
    node = None
    try:
        # The PID keeps two runs of a tool at once from sharing a node name.
        node = rclpy.create_node(f"{prog}_{os.getpid()}", start_parameter_services=False)
        yield node
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


def other_nodes(node) -> list[str]:
    """Fully qualified names of the graph's nodes, this tool's own left out."""
    me = node.get_fully_qualified_name()
    names = (f"{ns.rstrip('/')}/{n}" for n, ns in node.get_node_names_and_namespaces())
    return sorted(n for n in set(names) if n != me)


def spin_until(node, cond: Callable[[], bool], timeout: float | None) -> bool:
    """rclpy_tools.spin_until, or until Ctrl-C when `timeout` is None."""
    from ..live.rclpy_tools import spin_until as bounded
    if timeout is not None:
        return bounded(node, cond, timeout)
    import rclpy
    while not cond():
        rclpy.spin_once(node, timeout_sec=0.1)
    return True


def settle(node, timeout: float, quiet: float = 0.5) -> None:
    """Spins until another node has been discovered and the graph's names have stopped
    changing for `quiet` s, or `timeout` s pass: discovery of a fresh participant takes a
    moment (about 0.1 s on loopback), and what a listing prints is what was seen by then."""
    end = time.monotonic() + timeout
    last, since = None, time.monotonic()

    def view():
        return (tuple(other_nodes(node)), tuple(n for n, _ in node.get_topic_names_and_types()),
                tuple(n for n, _ in node.get_service_names_and_types()))

    import rclpy
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.02)
        now = view()
        if now != last:
            last, since = now, time.monotonic()
        elif now[0] and time.monotonic() - since >= quiet:
            return


def run(prog: str, body: Callable[[argparse.Namespace, object], int], args: argparse.Namespace,
        ros_args: list[str], on_interrupt: int = 130) -> int:
    """Runs `body(args, node)` in a session; a ToolError is the message and status 1, Ctrl-C
    status `on_interrupt` (0 for the tools that run until it), a closed pipe (`| head`) 0."""
    try:
        with session(prog, ros_args) as node:
            return body(args, node)
    except ToolError as e:
        print(f"{prog}: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return on_interrupt
    except BrokenPipeError:
        # The reader is gone; Python would report the failed flush of stdout at exit.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
