"""drill_topic, drill_param and drill_service (drill_experiments.cli) against the real Rust
nodes, each run as a subprocess the way a user runs it, after the nodes are ready (the order
docs/graph.md's known issue asks for). The console scripts are what `make setup` installs; here
each runs as `python -m drill_experiments.cli.X`, the same `main`, so the tests need no install
and test the tree they are in."""

from __future__ import annotations

import importlib
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from conftest import ROOT, deadline
from drill_experiments.live import topics as table

FIELD = str(ROOT / "params/field.yaml")
LAB = str(ROOT / "params/lab_rig.yaml")
TOOLS = {"drill_topic": ("topic", ["list", "info", "echo", "hz", "pub"]),
         "drill_param": ("param", ["list", "get", "set", "describe"]),
         "drill_service": ("service", ["list", "call"])}


def tool(name: str, *args: str, wall: float = 60.0) -> subprocess.CompletedProcess:
    module = TOOLS[name][0]
    r = subprocess.run([sys.executable, "-m", f"drill_experiments.cli.{module}", *args],
                       capture_output=True, text=True, timeout=deadline(wall))
    assert "Traceback" not in r.stderr, r.stderr
    return r


def t(seconds: float) -> str:
    """A --timeout for the tools, scaled like the tests' own deadlines."""
    return f"{deadline(seconds):g}"


def up(graph, *nodes: str, params: str = FIELD, extra: tuple[str, ...] = ()) -> None:
    for exe in nodes:
        graph.start(exe, "--params-file", params, *extra)
    graph.launcher.wait_ready(deadline(20))


def documents(out: str) -> list:
    """What echo printed: one YAML document per message, each ended by ---."""
    assert out.endswith("---\n"), out
    return [yaml.safe_load(d) for d in out.split("---\n")[:-1]]


def response(out: str) -> dict:
    return yaml.safe_load(out.split("response:\n", 1)[1])


def field_value(name: str):
    return yaml.safe_load(open(FIELD))["drill_controller"]["ros__parameters"][name]


# -- without a graph -------------------------------------------------------------------------

def test_setup_py_registers_each_tool_as_a_console_script():
    setup = (ROOT / "ros_ws/src/drill_experiments/setup.py").read_text()
    for script, (module, _) in TOOLS.items():
        assert f'"{script} = drill_experiments.cli.{module}:main"' in setup, script
        assert callable(importlib.import_module(f"drill_experiments.cli.{module}").main)


def test_the_tools_run_from_this_tree():
    # colcon's develop install links to the checkout it was built from, which need not be this
    # one (a git worktree); run_ros_tests.sh keeps a PYTHONPATH given for that in front.
    r = subprocess.run([sys.executable, "-c", "import drill_experiments.cli.topic as m; print(m.__file__)"],
                       capture_output=True, text=True, check=True)
    src = (ROOT / "ros_ws/src/drill_experiments").resolve()
    assert src in Path(r.stdout.strip()).resolve().parents, (r.stdout, src)


@pytest.mark.parametrize("script", TOOLS)
def test_each_tool_and_verb_has_help(script):
    r = tool(script, "--help")
    assert r.returncode == 0 and r.stdout.startswith(f"usage: {script} "), r.stdout
    for verb in TOOLS[script][1]:
        r = tool(script, verb, "--help")
        assert r.returncode == 0 and f"usage: {script} {verb}" in r.stdout, (verb, r.stdout, r.stderr)
        assert "--timeout" in r.stdout, verb


def test_param_values_are_read_as_yaml():
    from rcl_interfaces.msg import ParameterType as T
    from drill_experiments.cli.param import parameter_value, plain_value
    cases = [("0.5", None, T.PARAMETER_DOUBLE, 0.5), ("true", None, T.PARAMETER_BOOL, True),
             ("3", None, T.PARAMETER_INTEGER, 3), ("gain_scheduled", None, T.PARAMETER_STRING, "gain_scheduled"),
             ("[1, 2]", None, T.PARAMETER_INTEGER_ARRAY, [1, 2]), ("[1, 2.5]", None, T.PARAMETER_DOUBLE_ARRAY, [1.0, 2.5]),
             ("[a, b]", None, T.PARAMETER_STRING_ARRAY, ["a", "b"]), ("'1'", None, T.PARAMETER_STRING, "1"),
             # What the node declares decides for an integer: rclcpp would refuse 1 for a double.
             ("1", T.PARAMETER_DOUBLE, T.PARAMETER_DOUBLE, 1.0),
             ("[1, 2]", T.PARAMETER_DOUBLE_ARRAY, T.PARAMETER_DOUBLE_ARRAY, [1.0, 2.0])]
    for text, declared, kind, value in cases:
        v = parameter_value(text, declared)
        assert (v.type, plain_value(v)) == (kind, value), text
        assert type(plain_value(v)) is type(value) or isinstance(value, list), text


def test_echo_and_call_refuse_what_they_cannot_do_with_a_message():
    r = tool("drill_topic", "echo", "/no_such_topic", "--once", "--timeout", "1")
    assert r.returncode == 1 and "cannot tell the type of /no_such_topic" in r.stderr, r.stderr
    r = tool("drill_topic", "echo", "/joint_states", "--field", "velocty", "--once")
    assert r.returncode == 1 and "no field 'velocty'" in r.stderr and "velocity" in r.stderr, r.stderr
    r = tool("drill_topic", "pub", "/drill/speed_setpoint", "std_msgs/msg/Float64", "{data: fast}", "--once")
    assert r.returncode == 1 and "data (double) cannot be 'fast'" in r.stderr, r.stderr
    r = tool("drill_service", "call", "/drill/trigger_brake", "drill_msgs/srv/TriggerBrake", "{mode: MODE_FAST}")
    assert r.returncode == 1 and "MODE_RAMP" in r.stderr, r.stderr
    r = tool("drill_service", "call", "/drill/trigger_brake", "drill_msgs/srv/NoSuch")
    assert r.returncode == 1 and "has no type 'NoSuch'" in r.stderr, r.stderr
    r = tool("drill_service", "call", "/drill/no_such", "drill_msgs/srv/TriggerBrake", "--timeout", "1")
    assert r.returncode == 1 and "no service /drill/no_such within 1 s" in r.stderr, r.stderr
    r = tool("drill_param", "get", "/no_such_node", "x", "--timeout", "1")
    assert r.returncode == 1 and "no node /no_such_node in the graph within 1 s" in r.stderr, r.stderr


# -- drill_topic -----------------------------------------------------------------------------

@pytest.fixture(scope="class")
def field_graph(class_graph):
    """Plant, controller and spectrum on the field set, shared by the tests that only read the
    graph or put back what they set."""
    up(class_graph, "drill_plant", "drill_controller", "drill_spectrum")
    return class_graph


class TestOnOneFieldGraph:
    """Plant, controller and spectrum on the field set, shared by the tests that only read the graph or put back what they set."""

    def test_topic_list_shows_the_graphs_topics_with_their_types(self, field_graph):
        r = tool("drill_topic", "list", "-t", "--timeout", t(10))
        assert r.returncode == 0, r.stderr
        shown = dict(re.findall(r"^(\S+) \[(.*)\]$", r.stdout, re.M))
        # Every topic of the table; /clock only with node.publish_clock, which is off here, and
        # the string's profile only on a distributed string.
        absent = {table.CLOCK, table.STRING_PROFILE}
        for name, topic in table.TOPICS.items():
            if name not in absent:
                assert name in shown and topic.type in shown[name].split(", "), (name, r.stdout)
        assert table.STRING_PROFILE not in shown, r.stdout
        plain = tool("drill_topic", "list", "--timeout", t(10)).stdout.split()
        assert set(table.TOPICS) - absent <= set(plain) and not any("[" in n for n in plain), plain


    def test_topic_info_names_the_publisher_and_the_subscribers(self, field_graph):
        r = tool("drill_topic", "info", table.JOINT_STATES, "-v", "--timeout", t(10))
        assert r.returncode == 0, r.stderr
        assert r.stdout.startswith("Type: sensor_msgs/msg/JointState\nPublisher count: 1\n"), r.stdout
        assert "\nSubscription count: 2\n" in r.stdout, r.stdout
        pubs, subs = r.stdout.split("Subscription count")
        assert "  /drill_plant [sensor_msgs/msg/JointState] reliable, volatile" in pubs, r.stdout
        assert "/drill_controller " in subs and "/drill_spectrum " in subs, r.stdout
        r = tool("drill_topic", "info", "/no_such_topic", "--timeout", "1")
        assert r.returncode == 1 and "no topic /no_such_topic" in r.stderr, r.stderr


    def test_topic_echo_once_prints_a_joint_state_as_yaml(self, field_graph):
        r = tool("drill_topic", "echo", "/joint_states", "--once", "--timeout", t(10))
        assert r.returncode == 0, r.stderr
        (msg,) = documents(r.stdout)
        assert msg["name"] == ["top_drive_joint", "bit_joint"], msg
        assert len(msg["position"]) == len(msg["velocity"]) == len(msg["effort"]) == 2
        r = tool("drill_topic", "echo", "/joint_states", "-n", "3", "--field", "header.stamp", "--timeout", t(10))
        assert r.returncode == 0, r.stderr
        stamps = [(d["sec"], d["nanosec"]) for d in documents(r.stdout)]
        assert len(stamps) == 3 and stamps == sorted(set(stamps)), stamps


    def test_topic_echo_runs_until_sigint_and_exits_0(self, field_graph):
        """Without --once, echo runs until Ctrl-C; also when started in the background of a script,
        which leaves SIGINT ignored in the child (the tool sets its handler itself)."""
        p = subprocess.Popen([sys.executable, "-m", "drill_experiments.cli.topic", "echo", "/joint_states",
                              "--field", "header.stamp.sec"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
        try:
            end = time.monotonic() + deadline(10)
            lines = []
            while lines.count("---") < 2 and time.monotonic() < end and p.poll() is None:
                lines.append(p.stdout.readline().rstrip("\n"))  # blocks at most a sample period (10 ms)
            assert lines.count("---") == 2, (lines, p.poll())
            p.send_signal(signal.SIGINT)
            out, err = p.communicate(timeout=deadline(10))
        finally:
            if p.poll() is None:
                p.kill()
                p.wait()
        assert p.returncode == 0 and "Traceback" not in err, err
        secs = [x for x in lines + out.splitlines() if x != "---"]
        assert secs and all(x.isdigit() for x in secs), secs  # --field header.stamp.sec: one integer each


    def test_topic_echo_gets_a_latched_topics_current_sample(self, field_graph):
        # /drill/safety is transient local and published only on a change: this is the sample the
        # plant published at its start. The tool asks for the table's QoS (transient local); the
        # plant's RustDDS writer was seen to hand its history to a volatile reader as well, so this
        # holds the result, not which durability the tool asked for.
        r = tool("drill_topic", "echo", table.SAFETY, "--once", "--timeout", t(10))
        assert r.returncode == 0, r.stderr
        (msg,) = documents(r.stdout)
        assert msg["state_name"] == "normal" and msg["state"] == 0, msg


    def test_param_list_get_and_describe_show_the_declared_parameters(self, field_graph):
        r = tool("drill_param", "list", "/drill_controller", "--timeout", t(10))
        assert r.returncode == 0, r.stderr
        names = r.stdout.split()
        assert {"schedule.kp", "controller.mode", "wob_regulation.threshold"} <= set(names), names
        r = tool("drill_param", "list", "drill_controller", "--param-type", "--timeout", t(10))
        assert "  wob_regulation.threshold (type: double)\n" in r.stdout, r.stdout
        assert "  schedule.kp (type: double array)\n" in r.stdout, r.stdout

        r = tool("drill_param", "get", "/drill_controller", "wob_regulation.threshold", "--timeout", t(10))
        assert r.returncode == 0 and r.stdout == f"Double value is: {field_value('wob_regulation.threshold')}\n", r.stdout
        r = tool("drill_param", "get", "/drill_controller", "controller.mode", "--timeout", t(10))
        assert r.stdout == f"String value is: {field_value('controller.mode')}\n", r.stdout

        r = tool("drill_param", "describe", "/drill_controller", "wob_regulation.threshold", "--timeout", t(10))
        assert r.returncode == 0, r.stderr
        assert "  Type: double\n" in r.stdout and re.search(r"^  Description: \S.*$", r.stdout, re.M), r.stdout
        assert "    Read only: false\n    Min value: 0.0\n    Max value: 1.0\n" in r.stdout, r.stdout
        r = tool("drill_param", "describe", "/drill_plant", "sim.dt", "--timeout", t(10))
        assert "    Read only: true\n" in r.stdout, r.stdout


    def test_param_set_refused_shows_the_reason_and_get_keeps_the_old_value(self, field_graph):
        old = f"Double value is: {field_value('wob_regulation.threshold')}\n"
        r = tool("drill_param", "set", "/drill_controller", "wob_regulation.threshold", "5.0", "--timeout", t(10))
        assert r.returncode == 1 and "outside [0, 1]" in r.stderr, r.stdout + r.stderr
        r = tool("drill_param", "set", "/drill_controller", "schedule.kp", "[1.0, 2.0]", "--timeout", t(10))
        assert r.returncode == 1 and "schedule.breakpoints" in r.stderr, r.stdout + r.stderr
        r = tool("drill_param", "get", "/drill_controller", "wob_regulation.threshold", "--timeout", t(10))
        assert r.stdout == old, r.stdout
        # An integer for a double parameter (sent as a double: test_param_values_are_read_as_yaml).
        r = tool("drill_param", "set", "/drill_controller", "wob_regulation.threshold", "1", "--timeout", t(10))
        assert r.returncode == 0 and r.stdout == "Set parameter successful\n", r.stdout + r.stderr
        r = tool("drill_param", "get", "/drill_controller", "wob_regulation.threshold", "--timeout", t(10))
        assert r.stdout == "Double value is: 1.0\n", r.stdout
        r = tool("drill_param", "set", "/drill_controller", "wob_regulation.threshold",
                 str(field_value("wob_regulation.threshold")), "--timeout", t(10))
        assert r.returncode == 0, r.stdout + r.stderr


    def test_param_names_a_missing_parameter_and_the_nodes_it_sees(self, field_graph):
        r = tool("drill_param", "get", "/drill_controller", "no.such", "--timeout", t(10))
        assert r.returncode == 1 and "node /drill_controller has no parameter 'no.such'" in r.stderr, r.stderr
        r = tool("drill_param", "describe", "/drill_controller", "no.such", "--timeout", t(10))
        assert r.returncode == 1 and "no parameter 'no.such'" in r.stderr, r.stderr
        r = tool("drill_param", "get", "/drill_controler", "schedule.kp", "--timeout", "2")
        assert r.returncode == 1 and "no node /drill_controler" in r.stderr and "/drill_controller" in r.stderr, r.stderr


    # -- drill_service ---------------------------------------------------------------------------


def test_topic_echo_takes_an_unlisted_topics_type_and_qos_from_its_publishers(graph):
    # Under a namespace the plant's topics are not the table's names: the type and QoS come
    # from what its publishers announce (/rig/drill/safety is transient local).
    up(graph, "drill_plant", extra=("-r", "__ns:=/rig"))
    r = tool("drill_topic", "echo", "/rig/joint_states", "--once", "--field", "name", "--timeout", t(10))
    assert r.returncode == 0 and documents(r.stdout) == [["top_drive_joint", "bit_joint"]], r.stdout + r.stderr
    r = tool("drill_topic", "echo", "/rig/drill/safety", "--once", "--field", "state_name", "--timeout", t(10))
    assert r.returncode == 0 and documents(r.stdout) == ["normal"], r.stdout + r.stderr


def test_topic_echo_of_clock_takes_the_publishers_type(graph):
    # The graph lists /clock with a second type, each Rust node's own builtin_interfaces/msg/Time
    # subscription; decoded as that, a Clock would print sec and nanosec at the top level.
    up(graph, "drill_plant", extra=("-p", "node.publish_clock:=true"))
    r = tool("drill_topic", "echo", table.CLOCK, "--once", "--timeout", t(10))
    assert r.returncode == 0, r.stderr
    (msg,) = documents(r.stdout)
    assert set(msg) == {"clock"} and set(msg["clock"]) == {"sec", "nanosec"}, msg


def test_topic_hz_reports_the_plants_publish_rate(graph):
    up(graph, "drill_plant", extra=("-p", "node.publish_rate:=50.0"))
    r = tool("drill_topic", "hz", "/joint_states", "--duration", "3", "--timeout", t(10))
    assert r.returncode == 0, r.stderr
    m = re.findall(r"average rate: ([\d.]+)\n\tmin: ([\d.]+)s max: ([\d.]+)s std dev: ([\d.]+)s window: (\d+)",
                   r.stdout)
    assert len(m) == 3, r.stdout
    rate, lo, hi, std, window = map(float, m[-1])
    assert 40 <= rate <= 60, r.stdout
    # min and max are printed to the millisecond, as ros2 topic hz prints them.
    assert lo - 0.0005 <= 1 / rate <= hi + 0.0005 and std < 0.02 and window >= 100, r.stdout


def test_topic_pub_once_sets_the_controllers_setpoint(graph):
    graph.start("drill_plant", "--params-file", FIELD, "-p", "node.real_time_factor:=5.0")
    up(graph, "drill_controller")

    def bit_speed() -> float:
        r = tool("drill_topic", "echo", "/joint_states", "--once", "--field", "velocity", "--timeout", t(10))
        assert r.returncode == 0, r.stderr
        return documents(r.stdout)[0][1]

    assert abs(bit_speed()) < 0.1  # at rest before the setpoint
    r = tool("drill_topic", "pub", table.SPEED_SETPOINT, "std_msgs/msg/Float64", "{data: 8}", "--once",
             "--timeout", t(10))
    assert r.returncode == 0 and "data: 8.0" in r.stdout, r.stdout + r.stderr
    # The loop settles the bit on the setpoint in about 25 s of sim time (test_graph.py's
    # closed-loop test), 5 s of wall time here; each echo is one sample of it.
    end = time.monotonic() + deadline(30)
    speeds = [bit_speed()]
    while abs(speeds[-1] - 8.0) > 0.15 and time.monotonic() < end:
        speeds.append(bit_speed())
    assert abs(speeds[-1] - 8.0) <= 0.15, speeds


# -- drill_param -----------------------------------------------------------------------------

def test_service_list_and_call_trigger_brake(graph):
    up(graph, "drill_plant", params=LAB)
    r = tool("drill_service", "list", "-t", "--timeout", t(10))
    assert r.returncode == 0, r.stderr
    for name, srv in table.SERVICES.items():
        assert f"{name} [{srv.type}]\n" in r.stdout, r.stdout
    assert "/drill_plant/set_parameters [rcl_interfaces/srv/SetParameters]\n" in r.stdout

    brake = ("call", table.TRIGGER_BRAKE, "drill_msgs/srv/TriggerBrake")
    r = tool("drill_service", *brake, "{mode: 1, force: 1.0, ramp_time: 0.5}", "--timeout", t(10))
    assert r.returncode == 0, r.stderr
    assert yaml.safe_load(r.stdout.split("requester: making request:\n")[1].split("\n\n")[0]) == \
        {"mode": 1, "force": 1.0, "ramp_time": 0.5}, r.stdout
    got = response(r.stdout)
    assert got["success"] is True and got["message"], r.stdout
    r = tool("drill_service", *brake, "{mode: 7, force: 1.0}", "--timeout", t(10))
    got = response(r.stdout)
    assert r.returncode == 0 and got["success"] is False and "mode 7" in got["message"], r.stdout
    r = tool("drill_service", *brake, "{mode: MODE_RELEASE}", "--timeout", t(10))
    assert response(r.stdout)["success"] is True, r.stdout


def documented_commands() -> list[str]:
    """The lines of docs/graph.md's "Command-line tools" block (test_readme.py lists each in
    its RUN_ELSEWHERE, pointing here)."""
    section = (ROOT / "docs/graph.md").read_text().split("## Command-line tools\n", 1)[1]
    block = section.split("```bash\n", 1)[1].split("```", 1)[0]
    return [line.strip() for line in block.splitlines() if line.strip()]


def test_the_documented_commands_run(graph):
    import shlex
    up(graph, "drill_plant", "drill_controller", "drill_spectrum", params=LAB)
    cmds = documented_commands()
    assert {c.split()[0] for c in cmds} == set(TOOLS), cmds
    out = {}
    for cmd in cmds:
        script, *args = shlex.split(cmd)
        r = tool(script, *args)
        assert r.returncode == 0 and r.stdout, f"{cmd}\n{r.stdout}{r.stderr}"
        out[cmd] = r.stdout
    assert out["drill_topic echo /drill/safety --once --field state_name"] == "normal\n---\n"
    assert out["drill_param get /drill_controller wob_regulation.threshold"] == "Double value is: 0.8\n"
    call = next(o for c, o in out.items() if c.startswith("drill_service call"))
    assert response(call)["success"] is True, call
