"""The graph's two launchers without DDS: the ROS 2 launch file for a full Jazzy install
(drill_nodes/launch/drill.launch.xml), read as launch_ros would read it, and the suite's own
launcher (drill_experiments.live.launch, `drill_launch`) supervising stand-in nodes: small
shell scripts that log a node's ready line and exit 0 on SIGINT, so that start, death, respawn
and stop are checked in a second or two. The real nodes under kill -9 are tests/ros/test_launch.py."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
import tomllib
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import yaml

from drill_experiments.live import launch

ROOT = Path(__file__).resolve().parent.parent
LAUNCH = ROOT / "drill_nodes" / "launch" / "drill.launch.xml"
RELEASE = ROOT / "target" / "release"


def parsed():
    root = ET.parse(LAUNCH).getroot()
    args = {a.get("name"): a for a in root.findall("arg")}
    return root, args, root.findall("node")


def resolve(text: str, args) -> Path:
    """The launch file's default path, with $(dirname) and $(var NAME) substituted."""
    text = text.replace("$(dirname)", str(LAUNCH.parent))
    for name, a in args.items():
        text = text.replace(f"$(var {name})", a.get("default", ""))
    assert "$(" not in text, text
    return Path(text)


def test_launch_file_starts_the_graphs_nodes_from_binaries_the_workspace_builds():
    root, _, nodes = parsed()
    assert root.tag == "launch"
    assert [n.get("exec") for n in nodes] == [launch.ROLES[r] for r in launch.DEFAULT_NODES]
    for n in nodes:
        assert n.get("pkg") == "drill_nodes", n.attrib
        exe = RELEASE / n.get("exec")
        assert exe.is_file() and os.access(exe, os.X_OK), f"{exe} is not built (cargo build --release)"
        # `ros2 run drill_nodes EXEC` finds the binaries of drill_nodes' crate.
        assert (ROOT / "drill_nodes" / "src" / "bin" / f"{n.get('exec')}.rs").is_file(), n.get("exec")


def test_every_node_takes_the_params_file_argument_whose_default_exists():
    _, args, nodes = parsed()
    assert "params_file" in args
    default = resolve(args["params_file"].get("default"), args)
    assert default.is_file(), default
    # The default is the repository's field set (installed as a copy beside the launch file).
    assert default.read_text() == (ROOT / "params" / "field.yaml").read_text()
    sections = yaml.safe_load(default.read_text())
    for n in nodes:
        params = n.findall("param")
        assert [p.attrib for p in params] == [{"from": "$(var params_file)"}], n.attrib
        # Named as the binaries name themselves: the params file's sections are keyed so.
        assert n.get("name") == n.get("exec"), n.attrib
    assert {"drill_plant", "drill_controller"} <= set(sections), sorted(sections)


def test_respawn_is_wired_to_the_respawn_argument_off_by_default():
    _, args, nodes = parsed()
    assert args["respawn"].get("default") == "false"
    for n in nodes:
        assert n.get("respawn") == "$(var respawn)", n.attrib
        assert float(n.get("respawn_delay")) > 0, n.attrib


def test_colcon_installs_the_launch_folder_to_share():
    meta = tomllib.loads((ROOT / "drill_nodes" / "Cargo.toml").read_text())["package"]["metadata"]["ros"]
    assert "launch" in meta["install_to_share"]
    assert LAUNCH.parent.name == "launch" and LAUNCH.parent.parent == ROOT / "drill_nodes"


def test_drill_launch_is_a_console_script_of_the_package():
    text = (ROOT / "ros_ws" / "src" / "drill_experiments" / "setup.py").read_text()
    assert '"drill_launch = drill_experiments.live.launch:main"' in text
    assert callable(launch.main)


# -- the launcher, with stand-in nodes --------------------------------------------------------

STAND_IN = """#!/usr/bin/env bash
trap 'echo "shutting down"; exit 0' INT TERM
echo "{ready} (args: $*)"
while true; do sleep 0.05; done
"""
STUBBORN = """#!/usr/bin/env bash
trap 'echo "ignoring SIGINT"' INT
echo "{ready}"
while true; do sleep 0.05; done
"""


@pytest.fixture
def bin_dir(tmp_path: Path) -> Path:
    d = tmp_path / "bin"
    d.mkdir()
    lines = {"drill_plant": "plant ready: natural frequency 0.42 Hz",
             "drill_controller": "controller gain_scheduled ready (setpoint 6 rad/s)",
             "drill_spectrum": "spectrum ready: window 4096 samples"}
    for exe, line in lines.items():
        assert launch.READY_LINES[exe] in line
        (d / exe).write_text(STAND_IN.format(ready=line))
        (d / exe).chmod(0o755)
    return d


def until(cond, timeout: float = 10.0) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return True
        time.sleep(0.02)  # polling a process's state or a log file
    return cond()


def start3(g: launch.Graph) -> None:
    g.start_node("plant", ROOT / "params/field.yaml", {"node.real_time_factor": 5.0, "node.lockstep": True})
    g.start_node("controller", ROOT / "params/field.yaml")
    g.start_node("spectrum")
    g.wait_ready(timeout=10)


def test_a_dead_node_is_logged_and_the_others_keep_running(tmp_path, bin_dir):
    said: list[str] = []
    with launch.Graph(tmp_path / "logs", "t", bin_dir=bin_dir, log=said.append) as g:
        start3(g)
        assert "--params-file" in g.log("plant") and "-p node.real_time_factor:=5.0 -p node.lockstep:=true" in g.log("plant")
        assert (tmp_path / "logs" / "t-controller.log").is_file()
        pid = g.pid("controller")
        os.kill(pid, signal.SIGKILL)
        assert until(lambda: any(e.kind == "exit" for e in g.events))
        assert f"controller (pid {pid}) exited with signal SIGKILL; not respawned, the other nodes keep running" in said
        assert g.procs["plant"].poll() is None and g.procs["spectrum"].poll() is None
        with pytest.raises(launch.GraphError, match="controller"):
            g.check_alive()
        assert sorted(g.running()) == ["plant", "spectrum"]
    assert [e.kind for e in g.events if e.name == "controller"] == ["start", "exit"]
    assert g.procs["plant"].returncode == 0 and "shutting down" in g.log("plant")


def test_respawn_restarts_a_dead_node_with_the_same_arguments_but_not_a_stopped_one(tmp_path, bin_dir):
    said: list[str] = []
    with launch.Graph(tmp_path, bin_dir=bin_dir, respawn=True, respawn_delay=0.2, log=said.append) as g:
        start3(g)
        first = g.pid("plant")
        os.kill(first, signal.SIGTERM)  # a clean exit is respawned too: the node was not asked to stop
        second = g.wait_respawned("plant", first, timeout=10)
        # The respawn is logged before wait_respawned can see the new process.
        assert any(f"plant respawned (pid {second}" in m for m in said), said
        g.wait_ready(names=["plant"], timeout=10)
        os.kill(second, signal.SIGKILL)
        third = g.wait_respawned("plant", second, timeout=10)
        g.wait_ready(names=["plant"], timeout=10)
        assert len({first, second, third}) == 3
        runs = g.log("plant").split("--- drill_launch: respawn")
        assert len(runs) == 3 and len({r.split("(args: ")[1].splitlines()[0] for r in runs}) == 1, runs
        assert any(f"plant (pid {second}) exited with signal SIGKILL; respawning in 0.2 s" in m for m in said)
        assert g.run_log("plant").count("natural frequency") == 1
        assert g.stop("spectrum") == 0
        # Once the supervisor has logged the stop it has decided: a stopped node stays stopped.
        assert until(lambda: any(e.kind == "stop" and e.name == "spectrum" for e in g.events))
        assert not g.nodes["spectrum"].pending and "spectrum" not in g.running()
    assert [e.name for e in g.events if e.kind == "respawn"] == ["plant", "plant"]
    assert all(p.returncode == 0 for p in g.procs.values())


def test_close_sends_sigint_then_sigkill_after_the_stop_timeout(tmp_path, bin_dir):
    (bin_dir / "drill_spectrum").write_text(STUBBORN.format(ready="spectrum ready"))
    said: list[str] = []
    g = launch.Graph(tmp_path, bin_dir=bin_dir, stop_timeout=0.5, log=said.append)
    start3(g)
    t0 = time.monotonic()
    g.close()
    assert time.monotonic() - t0 < 5
    assert g.procs["plant"].returncode == 0 and g.procs["controller"].returncode == 0
    assert g.procs["spectrum"].returncode == -signal.SIGKILL and g.nodes["spectrum"].run.killed
    assert "ignoring SIGINT" in g.log("spectrum")
    assert any("spectrum" in m and "SIGKILL" in m for m in said), said


def test_a_node_that_exits_before_its_ready_line_fails_wait_ready(tmp_path, bin_dir):
    (bin_dir / "drill_controller").write_text("#!/usr/bin/env bash\necho 'bad params file'; exit 2\n")
    with launch.Graph(tmp_path, bin_dir=bin_dir, log=None) as g:
        g.start_node("controller", ROOT / "params/field.yaml")
        with pytest.raises(launch.GraphError, match="controller .* exited with status 2 before it was ready"):
            g.wait_ready(timeout=10)
        with pytest.raises(launch.GraphError, match="missing"):
            g.start("x", "no_such_binary")


def test_overrides_name_a_node_of_the_graph():
    got = launch.parse_overrides(["plant:node.real_time_factor=5", "controller:controller.mode:=open_loop",
                                  "plant:node.lockstep=true"], launch.DEFAULT_NODES)
    assert got == {"plant": [("node.real_time_factor", "5"), ("node.lockstep", "true")],
                   "controller": [("controller.mode", "open_loop")]}
    for bad in ("node.real_time_factor=5", "rig:node.x=1", "plant:node.x", "plant:=1"):
        with pytest.raises(ValueError):
            launch.parse_overrides([bad], launch.DEFAULT_NODES)
    assert launch.ros_args("p.yaml", {"a.b": 1.5, "c": False}) == \
        ["--ros-args", "--params-file", "p.yaml", "-p", "a.b:=1.5", "-p", "c:=false"]
    # Several files, each with its --params-file, in order.
    assert launch.ros_args(["a.yaml", Path("b.yaml")]) == \
        ["--ros-args", "--params-file", "a.yaml", "--params-file", "b.yaml"]


def drill_launch(*args: str, timeout: float = 30.0) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "drill_experiments.live.launch", *args],
                          capture_output=True, text=True, timeout=timeout, cwd=ROOT)


def test_drill_launch_runs_a_command_against_the_ready_graph_and_stops_it(tmp_path, bin_dir):
    r = drill_launch("--bin", str(bin_dir), "--log-dir", str(tmp_path), "-p", "plant:node.real_time_factor=10",
                     "--", "sh", "-c", "exit 3")
    assert r.returncode == 3, r.stdout + r.stderr
    out = r.stdout
    assert out.index("every node is ready") < out.index("running sh -c 'exit 3'") < out.index("sh exited with status 3")
    assert "[plant] plant ready: natural frequency" in out and "-p node.real_time_factor:=10" in out
    assert out.count("shutting down") == 3
    assert "stopped; plant status 0, controller status 0, spectrum status 0" in out
    assert sorted(p.name for p in tmp_path.glob("*.log")) == ["controller.log", "plant.log", "spectrum.log"]


def test_drill_launch_applies_repeated_params_files_in_order(tmp_path, bin_dir):
    """The rig as built is two files; every node gets both, the overlay second, as rcl applies
    repeated --params-file (the graph test checks the real nodes' reading of them)."""
    r = drill_launch("--bin", str(bin_dir), "--log-dir", str(tmp_path), "--nodes", "plant,controller",
                     "--params", "params/lab_rig.yaml", "--params", "params/lab_rig_as_built.yaml",
                     "-p", "controller:controller.mode=open_loop", "--", "true")
    assert r.returncode == 0, r.stdout + r.stderr
    assert "with params/lab_rig.yaml + params/lab_rig_as_built.yaml" in r.stdout, r.stdout
    both = "--params-file params/lab_rig.yaml --params-file params/lab_rig_as_built.yaml"
    for node in ("plant", "controller"):
        assert both in (tmp_path / f"{node}.log").read_text(), node


def test_drill_launch_until_sigint(tmp_path, bin_dir):
    p = subprocess.Popen([sys.executable, "-m", "drill_experiments.live.launch", "--bin", str(bin_dir),
                          "--log-dir", str(tmp_path), "--nodes", "plant,spectrum", "--no-echo"],
                         stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=ROOT)
    assert until(lambda: (tmp_path / "spectrum.log").exists() and "spectrum ready" in (tmp_path / "spectrum.log").read_text())
    p.send_signal(signal.SIGINT)
    out, _ = p.communicate(timeout=20)
    assert p.returncode == 0, out
    assert "plant started" in out and "spectrum started" in out and "controller" not in out
    assert "[plant]" not in out  # --no-echo: node output in the log files only
    assert "shutting down" in (tmp_path / "plant.log").read_text()


def test_drill_launch_refuses_bad_arguments(tmp_path, bin_dir):
    for args, says in ((["--nodes", "plant,rig"], "--nodes"), (["--params", str(tmp_path / "none.yaml")], "--params"),
                       (["-p", "rig:x=1"], "no node 'rig'"), (["--record", str(tmp_path)], "exists")):
        r = drill_launch("--bin", str(bin_dir), *args)
        assert r.returncode == 2 and says in r.stderr, (args, r.stderr)


def test_nodes_stop_on_sigint_even_when_the_launcher_inherited_it_ignored(tmp_path, bin_dir):
    """A launcher started in the background of a non-interactive shell has SIGINT ignored, and
    exec keeps it ignored in the nodes unless the launcher resets it: then no node could stop
    cleanly (a shell stand-in cannot even trap it)."""
    old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with launch.Graph(tmp_path, bin_dir=bin_dir, stop_timeout=5.0) as g:
            start3(g)
        assert all(g.procs[n].returncode == 0 for n in ("plant", "controller", "spectrum")), \
            {n: g.procs[n].returncode for n in g.procs}
        assert "shutting down" in g.log("plant")
    finally:
        signal.signal(signal.SIGINT, old)
