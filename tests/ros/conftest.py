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
from rclpy.node import Node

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

    def wait_started(self, timeout: float) -> None:
        """Waits until each node started so far has logged its ready line or exited; a node
        that does neither in `timeout` is left to the test's own checks."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            waiting = [n for n in self.launcher.running() if not self.launcher.is_ready(n)]
            if not waiting:
                return
            time.sleep(0.02)  # polling the log files for a line, not waiting out a race


@pytest.fixture
def graph(tmp_path: Path):
    g = Graph(tmp_path)
    yield g
    g.close()


@pytest.fixture(scope="class")
def class_graph(tmp_path_factory, request):
    """One graph for the tests of a class, which share it (each test puts back what it
    changes); ended with the class's last test, so no other test's graph runs beside it."""
    g = Graph(tmp_path_factory.mktemp(request.cls.__name__ if request.cls else "graph"))
    yield g
    g.close()


class LateNode(Node):
    """The test's rclpy node, built on first use, once every node its graph has started so far
    has logged its ready line (or exited), in a context, so a DDS participant, of its own.
    rclpy joining while a Rust node still creates its endpoints can miss some of them for good
    (docs/graph.md, "Known issue"); a participant that joins after them sees them all. A node
    started after the first use is still exposed to that loss."""

    def __init__(self, name: str, graph: Graph):  # Node.__init__ runs on first use
        self.__dict__["_late"] = (name, graph)

    def __getattr__(self, attr):
        # Python comes here only for what the unbuilt node lacks, which every method and
        # property of Node reads first: build it, then look again.
        late = self.__dict__.pop("_late", None)
        if late is None:
            raise AttributeError(attr)
        import rclpy
        name, graph = late
        graph.wait_started(deadline(60))
        ctx = rclpy.Context()
        rclpy.init(context=ctx)
        super().__init__(name, context=ctx)
        return getattr(self, attr)

    def close(self):
        if "_late" not in self.__dict__:
            import rclpy
            ctx = self.context
            self.destroy_node()
            rclpy.try_shutdown(context=ctx)


def _node_name(name: str) -> str:
    return "test_" + name.replace("[", "_").replace("]", "").replace("-", "_").replace(".", "_")[:40]


@pytest.fixture
def node(graph, request):
    n = LateNode(_node_name(request.node.name), graph)
    yield n
    n.close()


@pytest.fixture(scope="class")
def class_node(class_graph, request):
    n = LateNode(_node_name(request.cls.__name__ if request.cls else "shared"), class_graph)
    yield n
    n.close()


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


def free_port(host: str = "127.0.0.1") -> int:
    """A TCP port nothing listens on now (the graph tests run in a network namespace of their
    own, so nothing else takes it before the station binds it)."""
    import socket
    with socket.socket() as s:
        s.bind((host, 0))
        return s.getsockname()[1]


class Station:
    """The rig as built (plant, controller, spectrum) at real time, turning at 5 rad/s until told
    otherwise, and the operator station
    (`drill_bridge`: the web panel and the Foxglove bridge) on ports of its own, started through
    the launcher and ended by PID."""

    PARAMS = [str(ROOT / "params/lab_rig.yaml"), str(ROOT / "params/lab_rig_as_built.yaml")]

    def __init__(self, graph: Graph, node, *, address: str = "127.0.0.1", env: dict | None = None,
                 params: list[str] | None = None, plant_args: tuple[str, ...] = (),
                 controller_args: tuple[str, ...] = ("-p", "node.initial_setpoint:=5.0"),
                 spectrum_args: tuple[str, ...] = ("-p", "spectrum.window_length:=512", "-p", "spectrum.period:=0.5"),
                 bridge_args: tuple[str, ...] = ()):
        self.graph, self.node = graph, node
        self.host = address
        self.token = (env or {}).get("DRILL_BRIDGE_TOKEN")
        self.panel_port, self.foxglove_port = free_port(address), free_port(address)
        self.url = f"http://{address}:{self.panel_port}/"
        self.foxglove_url = f"ws://{address}:{self.foxglove_port}"
        files = [a for f in (params or self.PARAMS) for a in ("--params-file", f)]
        graph.start("drill_plant", *files, *plant_args)
        graph.start("drill_controller", *files, *controller_args)
        graph.start("drill_spectrum", *files, *spectrum_args)
        if env:
            graph.launcher.env = {**graph.launcher.env, **env}
        self.bridge = graph.start("drill_bridge", *files, "-p", f"panel.address:={address}",
                                  "-p", f"panel.port:={self.panel_port}", "-p", f"foxglove.address:={address}",
                                  "-p", f"foxglove.port:={self.foxglove_port}",
                                  "-p", f"record.directory:={graph.tmp / 'station_bags'}", *bridge_args)
        graph.launcher.wait_ready(timeout=deadline(60))
        from sensor_msgs.msg import JointState
        self._js: list = []
        node.create_subscription(JointState, "/joint_states", self._js.append, 100)

    def command(self, body: dict, token: str | None = None, origin: str | None = None) -> tuple[int, dict]:
        """POSTs one command to /api/command; returns the HTTP status and the JSON answer."""
        import json
        import urllib.error
        import urllib.request
        req = urllib.request.Request(self.url + "api/command", data=json.dumps(body).encode(), method="POST",
                                     headers={"Content-Type": "application/json"})
        if token is not None:
            req.add_header("X-Drill-Token", token)
        if origin is not None:
            req.add_header("Origin", origin)
        try:
            with urllib.request.urlopen(req, timeout=deadline(10)) as r:
                return r.status, json.loads(r.read())
        except urllib.error.HTTPError as e:
            return e.code, json.loads(e.read())

    def read_joint_states(self, timeout: float = 5.0) -> tuple[float, float]:
        """The latest (omega_top, omega_bit) [rad/s] the plant published, from rclpy."""
        n = len(self._js)
        assert spin_until(self.node, lambda: len(self._js) > n, timeout), self.graph.log(0)
        v = self._js[-1].velocity
        return v[0], v[1]

    def wait_settled(self, target: float, tol: float, timeout: float, hold: float = 1.0) -> None:
        """Spins until the top drive has stayed within `tol` of `target` for `hold` seconds of
        the plant's stamps (the rig rings for a while after a step)."""
        def settled():
            if not self._js:
                return False
            t_end = self._stamp(self._js[-1])
            recent = [m for m in self._js[-400:] if self._stamp(m) >= t_end - hold]
            return (self._stamp(recent[0]) <= t_end - hold + 0.05
                    and all(abs(m.velocity[0] - target) < tol for m in recent))
        assert spin_until(self.node, settled, timeout), (self._js[-1].velocity if self._js else None,
                                                         self.graph.log(3)[-2000:])

    @staticmethod
    def _stamp(m) -> float:
        return m.header.stamp.sec + m.header.stamp.nanosec * 1e-9

    def window(self, seconds: float) -> list:
        """Joint states over the next `seconds` of the plant's stamps."""
        n = len(self._js)
        assert spin_until(self.node, lambda: len(self._js) > n, 10), self.graph.log(0)
        t0 = self._stamp(self._js[-1])
        assert spin_until(self.node, lambda: self._stamp(self._js[-1]) >= t0 + seconds, seconds * 2 + 10)
        return [m for m in self._js[n:] if self._stamp(m) >= t0]

    def wait_speed(self, cond: Callable[[float, float], bool], timeout: float) -> tuple[float, float]:
        """Spins until `cond(omega_top, omega_bit)` holds for the latest joint state; returns it."""
        got = [None]

        def ok():
            if not self._js:
                return False
            got[0] = tuple(self._js[-1].velocity[:2])
            return cond(*got[0])
        assert spin_until(self.node, ok, timeout), (got[0], self.graph.log(3)[-2000:])
        return got[0]


@pytest.fixture(scope="class")
def station(class_graph, class_node):
    """The operator station on the rig as built, on 127.0.0.1, shared by a class's tests:
    each puts back the brake and the mode it changed; a test that needs a setpoint sets it."""
    return Station(class_graph, class_node)
