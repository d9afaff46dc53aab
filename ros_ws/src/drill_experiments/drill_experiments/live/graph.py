"""A running drill graph as an experiment script sees it: setpoints, the WOB command, the brake
service and parameters going in; `/joint_states` coming out, on the plant's simulated clock.

Nothing here knows the model: every action is what a user's own rclpy script would do against
the plant, controller and spectrum nodes (or against the rig, which offers the same interface).
Time is the plant's: the stamps of `/joint_states`, so a script waits the same simulated
seconds at any `node.real_time_factor`.
"""

from __future__ import annotations

import math
import os
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable

from drill_msgs.srv import TriggerBrake
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import GetParameters, ListParameters, SetParametersAtomically
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from . import launch, topics
from .launch import READY_LINES  # noqa: F401 (where scripts have found it)
from .rclpy_tools import call, spin_until

PLANT = "drill_plant"
CONTROLLER = "drill_controller"


class GraphError(RuntimeError):
    """The graph did not do what an experiment needs (a node missing, a request refused)."""


@dataclass
class State:
    """The latest `/joint_states` sample."""
    t: float = math.nan
    omega_top: float = math.nan
    omega_bit: float = math.nan


def _param_value(v):
    if isinstance(v, bool):
        return ParameterValue(type=ParameterType.PARAMETER_BOOL, bool_value=v)
    if isinstance(v, int):
        return ParameterValue(type=ParameterType.PARAMETER_INTEGER, integer_value=v)
    if isinstance(v, float):
        return ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=v)
    if isinstance(v, str):
        return ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=v)
    if isinstance(v, (list, tuple)) and all(isinstance(x, (int, float)) for x in v):
        return ParameterValue(type=ParameterType.PARAMETER_DOUBLE_ARRAY,
                              double_array_value=[float(x) for x in v])
    raise TypeError(f"no ROS parameter type for {v!r}")


def _from_param_value(p):
    T = ParameterType
    return {T.PARAMETER_BOOL: lambda: p.bool_value,
            T.PARAMETER_INTEGER: lambda: p.integer_value,
            T.PARAMETER_DOUBLE: lambda: p.double_value,
            T.PARAMETER_STRING: lambda: p.string_value,
            T.PARAMETER_DOUBLE_ARRAY: lambda: list(p.double_array_value),
            T.PARAMETER_INTEGER_ARRAY: lambda: list(p.integer_array_value),
            T.PARAMETER_STRING_ARRAY: lambda: list(p.string_array_value),
            T.PARAMETER_BOOL_ARRAY: lambda: list(p.bool_array_value),
            }.get(p.type, lambda: None)()


class DrillGraph:
    """An rclpy node connected to the drill graph in `namespace` ("" for the root)."""

    def __init__(self, node, namespace: str = ""):
        self.node = node
        self.ns = namespace.rstrip("/")
        self.state = State()
        self._setpoint = node.create_publisher(Float64, self.topic(topics.SPEED_SETPOINT), 10)
        self._wob = node.create_publisher(Float64, self.topic(topics.WOB_COMMAND), 10)
        self._brake = node.create_client(TriggerBrake, self.topic(topics.TRIGGER_BRAKE))
        node.create_subscription(JointState, self.topic(topics.JOINT_STATES), self._on_joints, 10)
        self._clients: dict[tuple[str, str], object] = {}

    def topic(self, name: str) -> str:
        """A name of the topic table (`topics.JOINT_STATES`, ...) in this graph's namespace."""
        return topics.in_namespace(name, self.ns)

    def _on_joints(self, m) -> None:
        try:
            i_top, i_bit = m.name.index("top_drive_joint"), m.name.index("bit_joint")
        except ValueError:
            return  # not the drill's joints; a user's graph may carry others on the topic
        self.state = State(m.header.stamp.sec + m.header.stamp.nanosec * 1e-9,
                           m.velocity[i_top], m.velocity[i_bit])

    # -- connection --------------------------------------------------------------------------

    def wait_ready(self, timeout: float = 30.0) -> None:
        """Waits until the plant publishes and the controller listens to setpoints and WOB."""
        ok = spin_until(self.node, lambda: not math.isnan(self.state.t)
                        and self._setpoint.get_subscription_count() > 0
                        and self._wob.get_subscription_count() > 0, timeout)
        if not ok:
            missing = []
            if math.isnan(self.state.t):
                missing.append(f"no {self.topic(topics.JOINT_STATES)} from {PLANT}")
            if self._setpoint.get_subscription_count() == 0:
                missing.append(f"nobody subscribes to {self.topic(topics.SPEED_SETPOINT)} "
                               f"({CONTROLLER})")
            raise GraphError(f"the drill graph is not up after {timeout:.0f} s: " + "; ".join(missing)
                             + f" (ROS_DOMAIN_ID={os.environ.get('ROS_DOMAIN_ID', '0')})")

    # -- inputs ------------------------------------------------------------------------------

    def set_speed(self, rad_per_s: float) -> None:
        self._setpoint.publish(Float64(data=float(rad_per_s)))

    def set_wob(self, newton: float) -> None:
        self._wob.publish(Float64(data=float(newton)))

    def brake(self, mode: str, force: float = 0.0, ramp_time: float = 0.0) -> str:
        """`mode` is sudden, ramp or release; returns the plant's message, raises if refused."""
        R = TriggerBrake.Request
        modes = {"sudden": R.MODE_SUDDEN, "ramp": R.MODE_RAMP, "release": R.MODE_RELEASE}
        if mode not in modes:
            raise GraphError(f"unknown brake mode {mode!r} (one of {', '.join(modes)})")
        r = call(self.node, self._brake, R(mode=modes[mode], force=float(force),
                                            ramp_time=float(ramp_time)))
        if not r.success:
            raise GraphError(f"brake {mode} {force} N refused: {r.message}")
        return r.message

    def _client(self, node_name: str, srv: str, srv_type):
        key = (node_name, srv)
        if key not in self._clients:
            self._clients[key] = self.node.create_client(srv_type, f"{self.ns}/{node_name}/{srv}")
        return self._clients[key]

    def set_params(self, node_name: str, values: dict) -> None:
        """Sets `values` on `node_name` all at once; raises with the node's reason if refused
        (the node then keeps every old value)."""
        if not values:
            return
        req = SetParametersAtomically.Request(
            parameters=[Parameter(name=k, value=_param_value(v)) for k, v in values.items()])
        r = call(self.node, self._client(node_name, "set_parameters_atomically", SetParametersAtomically), req)
        if not r.result.successful:
            raise GraphError(f"{node_name} refused {values}: {r.result.reason}")

    def get_params(self, node_name: str, names: Iterable[str] | None = None) -> dict:
        """The node's parameter values (all of them if `names` is None)."""
        if names is None:
            r = call(self.node, self._client(node_name, "list_parameters", ListParameters),
                     ListParameters.Request())
            names = list(r.result.names)
        names = list(names)
        r = call(self.node, self._client(node_name, "get_parameters", GetParameters),
                 GetParameters.Request(names=names))
        return {n: _from_param_value(v) for n, v in zip(names, r.values)}

    # -- waiting on the simulated clock ------------------------------------------------------

    def spin(self, seconds: float) -> None:
        spin_until(self.node, lambda: False, seconds)

    def wait_until(self, t_sim: float, slack: float = 120.0) -> None:
        """Spins until the plant's clock reaches `t_sim`; raises if it stops advancing for
        `slack` wall seconds (a stopped or vanished plant), and says so after 5 s."""
        last, last_wall, warned = self.state.t, time.monotonic(), False
        while self.state.t < t_sim:
            spin_until(self.node, lambda: self.state.t >= t_sim, 0.5)
            if self.state.t != last:
                last, last_wall = self.state.t, time.monotonic()
            elif time.monotonic() - last_wall > slack:
                raise GraphError(f"the plant's clock stopped at {self.state.t:.3f} s "
                                 f"(waiting for {t_sim:.3f} s)")
            elif not warned and time.monotonic() - last_wall > 5.0:
                warned = True
                print(f"warning: no {self.topic(topics.JOINT_STATES)} for 5 s at plant time {self.state.t:.3f} s; "
                      "waiting", file=sys.stderr)

    def wait_for(self, seconds: float) -> float:
        """Waits `seconds` of simulated time; returns the time reached."""
        self.wait_until(self.state.t + seconds)
        return self.state.t

    def wait_settled(self, setpoint: float, band: float = 0.02, hold: float = 2.0,
                     horizon: float = 60.0, of: str = "bit") -> tuple[bool, float]:
        """Waits until the bit (or top-drive) speed has stayed within `band`·|setpoint| of
        `setpoint` for `hold` simulated seconds, as `drill_sim scenario` measures settling.
        Returns (settled, time the hold was confirmed); gives up after `horizon` s."""
        tol = max(band * abs(setpoint), 1e-3)
        t_end = self.state.t + horizon
        since = None

        def check() -> bool:
            nonlocal since
            s = self.state
            w = s.omega_bit if of == "bit" else s.omega_top
            if abs(w - setpoint) <= tol:
                since = s.t if since is None else since
                return s.t - since >= hold
            since = None
            return s.t >= t_end

        last = self.state.t
        while not check():
            spin_until(self.node, check, 0.5)
            if self.state.t == last:
                self.wait_until(last + 1e-6)  # raises if the clock has stopped
            last = self.state.t
        settled = since is not None and self.state.t - since >= hold
        return settled, self.state.t

    def come_to_rest(self, tol: float = 0.02, hold: float = 0.5, horizon: float = 60.0) -> float:
        """Setpoint 0, no WOB, brake released; waits until both inertias are still."""
        self.set_wob(0.0)
        self.set_speed(0.0)
        self.brake("release")
        t_end = self.state.t + horizon
        since = None

        def still() -> bool:
            nonlocal since
            s = self.state
            if abs(s.omega_top) < tol and abs(s.omega_bit) < tol:
                since = s.t if since is None else since
                return s.t - since >= hold
            since = None
            return False

        while not still():
            if self.state.t > t_end:
                raise GraphError(f"the string did not come to rest within {horizon:.0f} s "
                                 f"(top {self.state.omega_top:.3f}, bit {self.state.omega_bit:.3f} rad/s)")
            spin_until(self.node, still, 0.5)
        return self.state.t


def _recorded(graph: DrillGraph) -> list[str]:
    """What a run records: every stream of the graph and the latched gain schedule (the run's
    provenance); not /clock, which the stamps already carry."""
    return [graph.topic(t) for t in topics.TOPICS if t != topics.CLOCK]


class Recorder:
    """`drill_bag record -o DIR` for one run, started by the graph launcher and stopped with
    SIGINT (its clean finish) by PID. `binary` is a name on PATH or a path."""

    def __init__(self, graph: DrillGraph, out: Path, topics: list[str] | None = None,
                 binary: str = "drill_bag"):
        self.graph, self.out = graph, out
        self.topics = topics or _recorded(graph)
        self.binary = binary
        self.proc: subprocess.Popen | None = None
        self.name = f"{out.name}.record"
        self.log = out.parent / f"{self.name}.log"
        self._launcher: launch.Graph | None = None

    def __enter__(self) -> "Recorder":
        self.out.parent.mkdir(parents=True, exist_ok=True)
        node_name = "record_" + "".join(c if c.isalnum() else "_" for c in self.out.name)
        exe = str(Path(shutil.which(self.binary) or self.binary).resolve())
        self._launcher = launch.Graph(self.out.parent, stop_timeout=20.0, log=None)
        self.proc = self._launcher.start(self.name, exe, "record", "-o", str(self.out), *self.topics,
                                         "--ros-args", "-r", f"__node:={node_name}")
        # Ready once the recorder logs that its readers exist, not once this node sees its
        # subscription (READY_LINES says why); the recorder hears the plant directly. The run's
        # first second (before any action) is recorded as its baseline anyway.
        ok = spin_until(self.graph.node, lambda: self.proc.poll() is not None
                        or self._launcher.is_ready(self.name), 20)
        if self.proc.poll() is not None or not ok:
            self.stop()
            raise GraphError(f"drill_bag record did not start: {self.log.read_text().strip()}")
        return self

    def stop(self) -> None:
        if self._launcher is None:
            return
        self._launcher.stop(self.name)
        if self._launcher.nodes[self.name].run.killed:
            raise GraphError(f"drill_bag record did not stop on SIGINT; see {self.log}")
        if self.proc.returncode != 0:
            raise GraphError(f"drill_bag record exited {self.proc.returncode}: "
                             f"{self.log.read_text().strip()[-500:]}")

    def __exit__(self, *exc) -> None:
        self.stop()
