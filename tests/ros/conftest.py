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
    """Node processes started by one test; each is ended by its PID when the test ends."""

    def __init__(self, tmp: Path):
        self.tmp = tmp
        self.procs: list[tuple[str, subprocess.Popen]] = []

    def start(self, node: str, *ros_args: str) -> subprocess.Popen:
        return self.start_cmd(node, "--ros-args", *ros_args)

    def start_cmd(self, node: str, *argv: str) -> subprocess.Popen:
        """Like `start`, for a tool whose own arguments come first (`drill_bag record -o DIR`)."""
        log = self.logfile(node, len(self.procs)).open("w")
        p = subprocess.Popen([str(BIN / node), *argv], cwd=ROOT, stdout=log,
                             stderr=subprocess.STDOUT, text=True)
        self.procs.append((node, p))
        return p

    def logfile(self, node: str, index: int) -> Path:
        return self.tmp / f"{node.replace('/', '_')}-{index}.log"

    def log(self, index: int) -> str:
        node, _ = self.procs[index]
        return self.logfile(node, index).read_text()

    def stop(self, p: subprocess.Popen, sig=signal.SIGINT, timeout=10.0) -> int:
        if p.poll() is None:
            p.send_signal(sig)
            try:
                p.wait(timeout)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        return p.returncode

    def close(self):
        for _, p in self.procs:
            self.stop(p)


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


# The product's own rclpy helpers, as a user's script uses them.
from drill_experiments.live.rclpy_tools import call, spin_until  # noqa: E402,F401
