"""The ROS 2 graph under test: the real Rust nodes, started as a user starts them, and a real
Jazzy rclpy node that talks to them.

Run through `make test-ros`, which puts this session in its own network namespace (loopback
only) where the machine allows it, sets ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and picks a
ROS_DOMAIN_ID for the run. The fixtures refuse to run without LOCALHOST, so no test can put DDS
traffic on a real network."""

from __future__ import annotations

import os
import signal
import subprocess
import time
from pathlib import Path
from typing import Callable

import pytest

ROOT = Path(__file__).resolve().parents[2]
BIN = ROOT / "target" / "release"  # "examples/x" reaches the test tools


def pytest_configure(config):
    if os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE") != "LOCALHOST":
        raise pytest.UsageError("ROS tests need ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST (use `make test-ros`)")
    if "ROS_DOMAIN_ID" not in os.environ:
        raise pytest.UsageError("ROS tests need a ROS_DOMAIN_ID of their own (use `make test-ros`)")


class Graph:
    """Node processes started by one test, through the product's launcher
    (drill_experiments.live.launch); each is ended by its PID when the test ends. Nodes are
    numbered in start order: `log(i)` is the i-th started's output."""

    def __init__(self, tmp: Path):
        from drill_experiments.live.launch import Graph as Launcher
        self.tmp = tmp
        self.launcher = Launcher(tmp, bin_dir=BIN)
        self.procs: list[tuple[str, subprocess.Popen]] = []

    def start(self, node: str, *ros_args: str) -> subprocess.Popen:
        return self.start_cmd(node, "--ros-args", *ros_args)

    def start_cmd(self, node: str, *argv: str) -> subprocess.Popen:
        """Like `start`, for a tool whose own arguments come first (`drill_bag record -o DIR`)."""
        p = self.launcher.start(self.name(node, len(self.procs)), node, *argv)
        self.procs.append((node, p))
        return p

    @staticmethod
    def name(node: str, index: int) -> str:
        return f"{node.replace('/', '_')}-{index}"

    def log(self, index: int) -> str:
        node, _ = self.procs[index]
        return self.launcher.log(self.name(node, index))

    def stop(self, p: subprocess.Popen, sig=signal.SIGINT, timeout=10.0) -> int:
        i = next(i for i, (_, q) in enumerate(self.procs) if q is p)
        return self.launcher.stop(self.name(self.procs[i][0], i), sig, timeout)

    def close(self):
        self.launcher.close()


@pytest.fixture
def graph(tmp_path: Path):
    g = Graph(tmp_path)
    yield g
    g.close()


@pytest.fixture(scope="session")
def rclpy_ctx():
    import rclpy
    rclpy.init()
    yield rclpy
    rclpy.shutdown()


@pytest.fixture
def node(rclpy_ctx, request):
    from rclpy.node import Node
    n = Node("test_" + request.node.name.replace("[", "_").replace("]", "").replace("-", "_")[:40])
    yield n
    n.destroy_node()


# The product's own rclpy helpers, as a user's script uses them, with the tests' deadlines scaled.
from drill_experiments.live import rclpy_tools  # noqa: E402

# A test awaits a condition until it holds or a wall-clock deadline passes, so a longer deadline
# costs time only when the test fails. The deadlines are written for a quiet two-core machine;
# shared CI runners have been several times slower (one built the workspace 5x slower), and there
# discovery and service matching missed 10-20 s deadlines, so each is multiplied by this.
DEADLINE_SCALE = float(os.environ.get("DRILL_TEST_DEADLINE_SCALE", "3"))


def deadline(seconds: float) -> float:
    return seconds * DEADLINE_SCALE


def spin_until(node, cond: Callable[[], bool], timeout: float) -> bool:
    """rclpy_tools.spin_until with the deadline scaled."""
    return rclpy_tools.spin_until(node, cond, deadline(timeout))


def spin_for(node, seconds: float) -> None:
    """Spins `node` for exactly `seconds` (a measurement window, not a deadline: not scaled)."""
    rclpy_tools.spin_until(node, lambda: False, seconds)


def call(node, client, request, timeout: float = 10.0, **kw):
    """rclpy_tools.call with the deadline scaled."""
    return rclpy_tools.call(node, client, request, deadline(timeout), **kw)
