"""The graph launcher (drill_experiments.live.launch, `drill_launch`, `make up`) when a node dies
of `kill -9`: the other nodes keep running and publishing, the plant's watchdog acts on a dead
controller, and with respawn on the launcher starts the dead node again with the same
arguments.

Each rclpy participant here is created once the nodes it watches have logged their ready
lines, in a context of its own: rclpy joining while a node creates its endpoints can miss some
of them for good (docs/graph.md, "Known issue"), and a respawned node is such
a node for a participant that is already up."""

from __future__ import annotations

import math
import os
import re
import signal
import subprocess
import time
from contextlib import contextmanager
from pathlib import Path

from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from conftest import BIN, ROOT, deadline

from drill_experiments.live.launch import Graph

FIELD = str(ROOT / "params/field.yaml")
LATCHED = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
SPECTRUM_FAST = {"spectrum.window_length": 256, "spectrum.period": 1.0}  # a spectrum every 1 s of sim time


def stamp(m) -> float:
    return m.header.stamp.sec + m.header.stamp.nanosec * 1e-9


class Watcher:
    """An rclpy participant of its own (own context and executor) with subscriptions that
    collect messages."""

    def __init__(self, name: str):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        self.rclpy = rclpy
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx)
        self.node = rclpy.create_node(name, context=self.ctx)
        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(self.node)

    def subscribe(self, msg_type, topic: str, qos=100) -> list:
        box: list = []
        self.node.create_subscription(msg_type, topic, box.append, qos)
        return box

    def spin_until(self, cond, timeout: float) -> bool:
        end = time.monotonic() + deadline(timeout)
        while time.monotonic() < end:
            self.ex.spin_once(timeout_sec=0.02)
            if cond():
                return True
        return cond()

    def close(self) -> None:
        self.ex.shutdown()
        self.node.destroy_node()
        self.rclpy.shutdown(context=self.ctx)


@contextmanager
def watcher(name: str):
    w = Watcher(name)
    try:
        yield w
    finally:
        w.close()


def start_graph(g: Graph) -> None:
    g.start_node("plant", FIELD, {"node.real_time_factor": 5.0})
    g.start_node("controller", FIELD, {"node.initial_setpoint": 6.0})
    g.start_node("spectrum", None, SPECTRUM_FAST)
    g.wait_ready(timeout=deadline(30))


def logs(g: Graph) -> str:
    return "\n".join(f"--- {n} ---\n{g.log(n)[-3000:]}" for n in g.nodes)


def cmdline(pid: int, timeout: float = 5.0) -> list[str]:
    """The process's argv as /proc shows it. A fresh process's can read empty for a moment after
    Popen returns: the kernel closes the close-on-exec pipe Popen waits on before it sets up
    the new image's argument pages, so this polls until they are there (or `timeout`)."""
    end = time.monotonic() + timeout
    while True:
        argv = Path(f"/proc/{pid}/cmdline").read_bytes().decode().split("\0")[:-1]
        if argv or time.monotonic() > end:
            return argv
        time.sleep(0.01)  # polling /proc


def test_kill_9_of_the_controller_leaves_plant_and_spectrum_running_and_the_watchdog_acts(tmp_path):
    """Respawn off: the launcher logs the controller's death (PID, SIGKILL) and starts nothing;
    the plant goes on publishing /joint_states, reports watchdog on /drill/safety and ramps the
    drive down; the spectrum goes on publishing spectra of the running plant."""
    from drill_msgs.msg import SafetyState, Spectrum
    from sensor_msgs.msg import JointState
    said: list[str] = []
    with Graph(tmp_path, bin_dir=BIN, log=said.append) as g:
        start_graph(g)
        with watcher("launch_watch_norespawn") as w:
            js = w.subscribe(JointState, "/joint_states")
            safety = w.subscribe(SafetyState, "/drill/safety", LATCHED)
            spectra = w.subscribe(Spectrum, "/drill/spectrum/bit_speed")
            assert w.spin_until(lambda: js and stamp(js[-1]) > 20.0 and spectra and safety, 40), logs(g)
            assert safety[-1].state == SafetyState.STATE_NORMAL and abs(js[-1].velocity[0] - 6.0) < 0.3, \
                (safety[-1], js[-1].velocity)

            ctrl_pid, plant_pid, spec_pid = g.pid("controller"), g.pid("plant"), g.pid("spectrum")
            os.kill(ctrl_pid, signal.SIGKILL)
            t_kill, n_spec = stamp(js[-1]), len(spectra)
            assert w.spin_until(lambda: any(e.kind == "exit" and e.name == "controller" for e in g.events), 10), said
            exit_ev = next(e for e in g.events if e.kind == "exit" and e.name == "controller")
            assert (exit_ev.pid, exit_ev.returncode) == (ctrl_pid, -signal.SIGKILL)
            assert any(f"controller (pid {ctrl_pid}) exited with signal SIGKILL" in m for m in said), said

            assert w.spin_until(lambda: safety[-1].state == SafetyState.STATE_WATCHDOG, 10), logs(g)
            assert safety[-1].state_name == "watchdog" and "no command" in safety[-1].reason
            # The plant's clock runs on and the watchdog's ramp (5 s in the field set) takes the
            # top drive well below its setpoint; spectra of the new samples keep coming.
            assert w.spin_until(lambda: stamp(js[-1]) > t_kill + 8.0 and any(
                stamp(s) > t_kill + 2.0 for s in spectra[n_spec:]), 30), logs(g)
            assert min(m.velocity[0] for m in js if stamp(m) > t_kill) < 3.0
            assert all(math.isfinite(x) for m in js for x in (*m.velocity, *m.effort))

            assert g.procs["plant"].poll() is None and g.procs["spectrum"].poll() is None, logs(g)
            assert (g.pid("plant"), g.pid("spectrum")) == (plant_pid, spec_pid)
            # Respawn off: the controller stays down, and the launcher says the others run on.
            assert len(g.nodes["controller"].runs) == 1 and g.procs["controller"].poll() == -signal.SIGKILL
            assert not any(e.kind == "respawn" for e in g.events)
            assert any("the other nodes keep running" in m for m in said), said
    # Stopping the rest is the launcher's clean SIGINT: both exit 0.
    assert g.procs["plant"].returncode == 0 and g.procs["spectrum"].returncode == 0, logs(g)


def test_respawn_brings_back_a_killed_controller_and_a_killed_plant(tmp_path):
    """Respawn on: kill -9 of the controller, then of the plant. Each comes back under a new PID
    with its old command line; the new controller's endpoints are in the graph and the plant's
    safety returns to normal once it commands again; the new plant publishes again (its clock
    from 0, which the controller notices), and the other nodes kept their PIDs throughout."""
    from drill_msgs.msg import SafetyState
    from sensor_msgs.msg import JointState
    said: list[str] = []
    with Graph(tmp_path, bin_dir=BIN, respawn=True, respawn_delay=0.5, log=said.append) as g:
        start_graph(g)
        with watcher("launch_watch_respawn") as w:
            js = w.subscribe(JointState, "/joint_states")
            safety = w.subscribe(SafetyState, "/drill/safety", LATCHED)
            assert w.spin_until(lambda: js and stamp(js[-1]) > 10.0 and safety
                                and safety[-1].state == SafetyState.STATE_NORMAL, 40), logs(g)

            old = g.pid("controller")
            argv = cmdline(old)
            plant_pid, spec_pid = g.pid("plant"), g.pid("spectrum")
            os.kill(old, signal.SIGKILL)
            new = g.wait_respawned("controller", old, timeout=deadline(20))
            assert new != old and cmdline(new) == argv, (argv, cmdline(new))
            assert any(f"controller (pid {old}) exited with signal SIGKILL; respawning" in m for m in said), said
            assert any(f"controller respawned (pid {new}" in m for m in said), said
            # The plant noticed the silence (0.2 s of sim time, 40 ms at 5x: well inside the
            # respawn delay) and returns to normal service on the new controller's commands.
            assert w.spin_until(lambda: any(s.state == SafetyState.STATE_WATCHDOG for s in safety), 10), logs(g)
            g.wait_ready(names=["controller"], timeout=deadline(30))
            assert w.spin_until(lambda: safety[-1].state == SafetyState.STATE_NORMAL, 20), logs(g)
            assert "controller back" in g.log("plant")
            t_back = stamp(js[-1])
            assert w.spin_until(lambda: stamp(js[-1]) > t_back + 30.0, 30), logs(g)
            assert abs(js[-1].velocity[1] - 6.0) < 0.2, js[-1].velocity
        with watcher("launch_watch_controller") as w2:
            # A participant that joins now sees the respawned controller's endpoints (the dead
            # one's participant no longer announces itself).
            n = w2.node
            assert w2.spin_until(lambda: "drill_controller" in n.get_node_names()
                                 and n.count_publishers("/drill/drive_command") >= 1
                                 and n.count_subscribers("/drill/speed_setpoint") >= 1, 20), \
                (n.get_node_names(), logs(g))

        t_kill = max(stamp(m) for m in js)
        old_plant = g.pid("plant")
        argv = cmdline(old_plant)
        ctrl_pid = g.pid("controller")
        os.kill(old_plant, signal.SIGKILL)
        new_plant = g.wait_respawned("plant", old_plant, timeout=deadline(20))
        assert cmdline(new_plant) == argv
        g.wait_ready(names=["plant"], timeout=deadline(30))
        with watcher("launch_watch_plant") as w3:
            js2 = w3.subscribe(JointState, "/joint_states")
            safety2 = w3.subscribe(SafetyState, "/drill/safety", LATCHED)
            # The new plant's clock starts near 0 and runs; the controller follows it.
            assert w3.spin_until(lambda: js2 and stamp(js2[-1]) > 10.0, 30), logs(g)
            assert stamp(js2[0]) < t_kill - 5.0, (stamp(js2[0]), t_kill)
            assert w3.spin_until(lambda: "clock reset" in g.log("controller"), 10), logs(g)
            assert w3.spin_until(lambda: safety2 and safety2[-1].state == SafetyState.STATE_NORMAL, 10), \
                (safety2[-1:], logs(g))
        assert (g.pid("controller"), g.pid("spectrum")) == (ctrl_pid, spec_pid)
        assert g.procs["controller"].poll() is None and g.procs["spectrum"].poll() is None, logs(g)
        assert [e.name for e in g.events if e.kind == "respawn"] == ["controller", "plant"]
    # Nothing is respawned once the launcher stops the graph.
    assert [e.name for e in g.events if e.kind == "respawn"] == ["controller", "plant"]
    assert all(p.returncode == 0 for p in g.procs.values()), logs(g)


def test_make_up_respawn_restarts_a_killed_spectrum_and_stops_on_ctrl_c(tmp_path):
    """`scripts/up.sh PARAMS --respawn` (what `make up RESPAWN=1` runs): it prints each node's
    start with its PID; kill -9 of the spectrum is reported and the spectrum respawned while
    plant and controller run on; spectra come again; Ctrl-C stops the four (the operator
    station too)."""
    from drill_msgs.msg import Spectrum
    out = tmp_path / "up.log"
    with out.open("w") as f:
        p = subprocess.Popen([str(ROOT / "scripts/up.sh"), "params/lab_rig.yaml", "--respawn",
                              "--respawn-delay", "0.5", "--log-dir", str(tmp_path / "logs"),
                              "-p", "spectrum:spectrum.window_length=256", "-p", "spectrum:spectrum.period=1.0"],
                             cwd=ROOT, stdout=f, stderr=subprocess.STDOUT, start_new_session=True)

    def text() -> str:
        return out.read_text(errors="replace")

    def started() -> dict[str, int]:
        return {m[0]: int(m[1]) for m in re.findall(r"drill_launch: (\w+) started \(pid (\d+)\)", text())}

    try:
        end = time.monotonic() + deadline(60)
        while "every node is ready" not in text() and p.poll() is None and time.monotonic() < end:
            time.sleep(0.05)  # polling the launcher's output for a line
        assert "every node is ready" in text(), text()
        pids = started()
        assert set(pids) == {"plant", "controller", "spectrum", "bridge"}, text()
        os.kill(pids["spectrum"], signal.SIGKILL)
        end = time.monotonic() + deadline(20)
        while "spectrum respawned" not in text() and time.monotonic() < end:
            time.sleep(0.05)
        assert f"spectrum (pid {pids['spectrum']}) exited with signal SIGKILL; respawning" in text(), text()
        new = int(re.search(r"spectrum respawned \(pid (\d+)", text())[1])
        assert new != pids["spectrum"]
        for name in ("plant", "controller", "spectrum"):
            pid = new if name == "spectrum" else pids[name]
            assert Path(f"/proc/{pid}").exists(), (name, text())
        end = time.monotonic() + deadline(30)
        while text().count("spectrum ready") < 2 and time.monotonic() < end:
            time.sleep(0.05)
        assert text().count("spectrum ready") == 2, text()
        with watcher("launch_watch_up") as w:
            spectra = w.subscribe(Spectrum, "/drill/spectrum/bit_speed")
            assert w.spin_until(lambda: len(spectra) >= 2, 30), text()
    finally:
        os.killpg(p.pid, signal.SIGINT)  # what Ctrl-C in the terminal sends to the group
        rc = p.wait(30)
    assert rc == 0, text()
    assert text().count("shutting down") == 4, text()
    assert "stopped; plant status 0, controller status 0, spectrum status 0, bridge status 0" in text(), text()
