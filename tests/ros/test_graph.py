"""End-to-end: the Rust nodes in a ROS 2 graph, driven from Jazzy rclpy as a user's script would."""

from __future__ import annotations

import signal
import time

import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from conftest import ROOT, call, spin_until

FIELD = str(ROOT / "params/field.yaml")
LAB = str(ROOT / "params/lab_rig.yaml")


def latest(node, msg_type, topic, qos=10):
    box = {"msgs": []}
    node.create_subscription(msg_type, topic, lambda m: box["msgs"].append(m), qos)
    return box


def test_plant_publishes_joint_states_at_its_rate(graph, node):
    from sensor_msgs.msg import JointState
    graph.start("drill_plant", "--params-file", FIELD, "-p", "node.publish_rate:=100.0")
    box = latest(node, JointState, "/joint_states")
    assert spin_until(node, lambda: len(box["msgs"]) >= 5, 15), graph.log(0)
    n0, t0 = len(box["msgs"]), time.monotonic()
    spin_until(node, lambda: False, 2.0)
    rate = (len(box["msgs"]) - n0) / (time.monotonic() - t0)
    assert 80 <= rate <= 120, f"{rate:.1f} Hz"
    m = box["msgs"][-1]
    assert list(m.name) == ["top_drive_joint", "bit_joint"]
    assert len(m.position) == len(m.velocity) == len(m.effort) == 2
    stamps = [x.header.stamp.sec + x.header.stamp.nanosec * 1e-9 for x in box["msgs"]]
    assert all(b > a for a, b in zip(stamps, stamps[1:])), "stamps must increase"


def test_closed_loop_graph_holds_the_setpoint_under_load(graph, node):
    """Plant at 5x real time and the gain-scheduled controller: setpoint 6 rad/s, then the WOB of
    the field set; the bit settles within 2 % as in `drill_sim scenario closed_loop_load_2s`."""
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64
    graph.start("drill_plant", "--params-file", FIELD, "-p", "node.real_time_factor:=5.0",
                "-p", "node.publish_rate:=200.0")
    graph.start("drill_controller", "--params-file", FIELD)
    box = latest(node, JointState, "/joint_states")
    sp = node.create_publisher(Float64, "/drill/speed_setpoint", 10)
    wob = node.create_publisher(Float64, "/drill/wob_command", 10)
    assert spin_until(node, lambda: len(box["msgs"]) > 0 and sp.get_subscription_count() > 0
                      and wob.get_subscription_count() > 0, 20), graph.log(0) + graph.log(1)

    def sim_t():
        s = box["msgs"][-1].header.stamp
        return s.sec + s.nanosec * 1e-9

    start = sim_t()
    sp.publish(Float64(data=6.0))
    assert spin_until(node, lambda: sim_t() > start + 25, 30)
    assert abs(box["msgs"][-1].velocity[1] - 6.0) < 0.12, box["msgs"][-1]
    wob.publish(Float64(data=97347.0))
    t_load = sim_t()
    assert spin_until(node, lambda: sim_t() > t_load + 40, 30)
    window = [m.velocity[1] for m in box["msgs"]
              if m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 > t_load + 20]
    assert window and min(window) > 5.88 and max(window) < 6.12, (min(window), max(window))
    assert all(abs(m.effort[0]) <= 12474.0 for m in box["msgs"])


def test_parameters_have_descriptors_and_refused_sets_keep_the_old_value(graph, node):
    from rcl_interfaces.msg import Parameter, ParameterEvent, ParameterType, ParameterValue
    from rcl_interfaces.srv import DescribeParameters, GetParameters, ListParameters, SetParameters
    from std_msgs.msg import String
    graph.start("drill_controller", "--params-file", FIELD)
    fq = "/drill_controller"
    listed = call(node, node.create_client(ListParameters, f"{fq}/list_parameters"), ListParameters.Request())
    assert "schedule.kp" in listed.result.names and "wob_regulation.threshold" in listed.result.names
    d = call(node, node.create_client(DescribeParameters, f"{fq}/describe_parameters"),
             DescribeParameters.Request(names=["wob_regulation.threshold", "controller.mode"]))
    thr, mode = d.descriptors
    assert thr.type == ParameterType.PARAMETER_DOUBLE and thr.description
    assert len(thr.floating_point_range) == 1 and thr.floating_point_range[0].to_value <= 1.0
    assert "gain_scheduled" in mode.additional_constraints

    events = latest(node, ParameterEvent, "/parameter_events")
    setp = node.create_client(SetParameters, f"{fq}/set_parameters")
    get = node.create_client(GetParameters, f"{fq}/get_parameters")

    def arr(name, values):
        return Parameter(name=name, value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE_ARRAY,
                                                         double_array_value=values))

    before = call(node, get, GetParameters.Request(names=["schedule.kp"])).values[0].double_array_value
    bad = call(node, setp, SetParameters.Request(parameters=[arr("schedule.kp", [1.0, 2.0])]))
    assert not bad.results[0].successful and "schedule.breakpoints" in bad.results[0].reason
    wrong_type = call(node, setp, SetParameters.Request(parameters=[Parameter(
        name="schedule.kp", value=ParameterValue(type=ParameterType.PARAMETER_STRING, string_value="x"))]))
    assert not wrong_type.results[0].successful
    assert list(call(node, get, GetParameters.Request(names=["schedule.kp"])).values[0].double_array_value) == list(before)

    good = call(node, setp, SetParameters.Request(parameters=[arr("schedule.kp", [1.0, 2.0, 3.0, 4.0])]))
    assert good.results[0].successful, good.results[0].reason
    assert list(call(node, get, GetParameters.Request(names=["schedule.kp"])).values[0].double_array_value) == [1.0, 2.0, 3.0, 4.0]
    assert spin_until(node, lambda: any(e.node == fq and any(p.name == "schedule.kp" for p in e.changed_parameters)
                                        for e in events["msgs"]), 10)
    # A subscriber that comes late still gets the active schedule (transient-local).
    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL, reliability=ReliabilityPolicy.RELIABLE)
    sched = latest(node, String, "/drill/active_schedule", latched)
    assert spin_until(node, lambda: any("kp: [1, 2, 3, 4]" in m.data for m in sched["msgs"]), 10), sched["msgs"]


def test_brake_service_refuses_bad_requests_with_a_reason(graph, node):
    from drill_msgs.srv import TriggerBrake
    graph.start("drill_plant", "--params-file", LAB)
    c = node.create_client(TriggerBrake, "/drill/trigger_brake")
    r = call(node, c, TriggerBrake.Request(mode=7, force=1.0))
    assert not r.success and "mode" in r.message
    r = call(node, c, TriggerBrake.Request(mode=TriggerBrake.Request.MODE_RAMP, force=1.0, ramp_time=-1.0))
    assert not r.success and "ramp" in r.message
    r = call(node, c, TriggerBrake.Request(mode=TriggerBrake.Request.MODE_SUDDEN, force=-2.0))
    assert not r.success and "force" in r.message
    r = call(node, c, TriggerBrake.Request(mode=TriggerBrake.Request.MODE_SUDDEN, force=1.0))
    assert r.success, r.message
    r = call(node, c, TriggerBrake.Request(mode=TriggerBrake.Request.MODE_RELEASE))
    assert r.success, r.message


def test_nodes_exit_cleanly_on_sigint_and_sigterm(graph):
    for sig in (signal.SIGINT, signal.SIGTERM):
        p = graph.start("drill_plant", "--params-file", FIELD)
        i = len(graph.procs) - 1
        end = time.monotonic() + 15
        while "plant: natural frequency" not in graph.log(i) and time.monotonic() < end:
            time.sleep(0.05)  # polling the log for the running state, not waiting it out
        assert "plant: natural frequency" in graph.log(i), graph.log(i)
        assert graph.stop(p, sig) == 0, graph.log(i)
        assert "shutting down" in graph.log(i)


@pytest.mark.parametrize("args, expect", [
    (["--params-file", "/nonexistent.yaml"], "nonexistent.yaml"),
    (["-p", "string.stiffness:=-3"], "string.stiffness"),
    (["-p", "sim.dt"], "NAME:=VALUE"),
    (["--frobnicate"], "unknown argument"),
])
def test_bad_start_arguments_exit_2_with_the_reason(graph, args, expect):
    p = graph.start("drill_plant", *args)
    assert p.wait(10) == 2
    assert expect in graph.log(0)


def test_spectrum_node_finds_the_stick_slip_frequency(graph, node):
    """Open loop with the field WOB sticks and slips at ~0.2 Hz (Fig. 3.13); the spectrum node,
    fed by the live graph on sim time, reports that peak and a severity above 0.5."""
    from drill_msgs.msg import Spectrum
    from std_msgs.msg import Float64
    graph.start("drill_plant", "--params-file", FIELD, "-p", "node.real_time_factor:=10.0")
    graph.start("drill_controller", "--params-file", FIELD, "-p", "controller.mode:=open_loop",
                "-p", "node.initial_setpoint:=6.0")
    graph.start("drill_spectrum", "-p", "spectrum.window_length:=2048", "-p", "spectrum.period:=2.0")
    spectra = latest(node, Spectrum, "/drill/spectrum/bit_speed")
    wob = node.create_publisher(Float64, "/drill/wob_command", 10)
    assert spin_until(node, lambda: wob.get_subscription_count() > 0, 20), graph.log(1)
    wob.publish(Float64(data=97347.0))
    # The first window that starts after the load has settled into the limit cycle.
    assert spin_until(node, lambda: len(spectra["msgs"]) >= 12, 60), graph.log(2)
    last = spectra["msgs"][-1]
    assert last.window == "hann" and last.window_length == 2048 and len(last.frequencies) == len(last.magnitudes)
    assert 90 <= last.sample_rate <= 110, last.sample_rate
    assert 0.1 <= last.peak_frequency <= 0.35, last.peak_frequency
    assert last.stick_slip_severity > 0.5, last.stick_slip_severity
