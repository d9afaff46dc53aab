"""Machine protection in the live graph: the plant's watchdog when the controller dies (kill -9)
and comes back, the interlocks that trip the drive, the trip reset, and commands refused by
the machine limits. Each is driven as an operator's rclpy script would."""

from __future__ import annotations

import math
import signal
import time

import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from conftest import ROOT, call, spin_until
from drill_experiments.live.topics import (BRAKE_RELIEF, DRIVE_COMMAND, JOINT_STATES, RESET_TRIP, SAFETY,
                                          SPECTRUM_BIT_SPEED, SPEED_SETPOINT, TRIGGER_BRAKE,
                                          WOB_COMMAND)

FIELD = str(ROOT / "params/field.yaml")
LAB = str(ROOT / "params/lab_rig.yaml")
LATCHED = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)


def stamp(m):
    return m.header.stamp.sec + m.header.stamp.nanosec * 1e-9


def subscribe(node, msg_type, topic, qos=10):
    box = []
    node.create_subscription(msg_type, topic, box.append, qos)
    return box


def set_params(node, target, **values):
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters
    params = [Parameter(name=k.replace("__", "."), value=ParameterValue(
        type=ParameterType.PARAMETER_DOUBLE, double_value=float(v))) for k, v in values.items()]
    r = call(node, node.create_client(SetParameters, f"/{target}/set_parameters"),
             SetParameters.Request(parameters=params))
    return [x.successful for x in r.results]


def test_watchdog_ramps_the_drive_down_when_the_controller_is_killed_and_recovers(graph, node):
    """kill -9 of the controller mid-run: within watchdog.timeout of plant time the plant reports
    WATCHDOG on /drill/safety and ramps the top drive down; a restarted controller (nothing else
    restarted) brings normal service and the setpoint back. No output carries NaN."""
    from drill_msgs.msg import SafetyState
    from sensor_msgs.msg import JointState
    graph.start("drill_plant", "--params-file", FIELD, "-p", "node.real_time_factor:=5.0")
    ctrl = graph.start("drill_controller", "--params-file", FIELD, "-p", "node.initial_setpoint:=6.0")
    js = subscribe(node, JointState, JOINT_STATES)
    safety = subscribe(node, SafetyState, SAFETY, LATCHED)
    assert spin_until(node, lambda: js and stamp(js[-1]) > 25.0, 40), graph.log(0) + graph.log(1)
    assert abs(js[-1].velocity[0] - 6.0) < 0.2 and safety and safety[-1].state == SafetyState.STATE_NORMAL
    ctrl.send_signal(signal.SIGKILL)
    ctrl.wait(10)
    t_kill = stamp(js[-1])
    assert spin_until(node, lambda: safety[-1].state == SafetyState.STATE_WATCHDOG, 10), graph.log(0)
    w = safety[-1]
    assert w.state_name == "watchdog" and "no command" in w.reason and w.command_age > 0.2
    # The ramp (5 s in the field set) takes the top drive well below its setpoint.
    assert spin_until(node, lambda: stamp(js[-1]) > t_kill + 8.0, 20)
    assert min(m.velocity[0] for m in js if stamp(m) > t_kill) < 3.0
    assert "WATCHDOG" in graph.log(0)

    graph.start("drill_controller", "--params-file", FIELD, "-p", "node.initial_setpoint:=6.0")
    assert spin_until(node, lambda: safety[-1].state == SafetyState.STATE_NORMAL, 20), graph.log(2)
    t_back = stamp(js[-1])
    assert spin_until(node, lambda: stamp(js[-1]) > t_back + 40.0, 40)
    assert abs(js[-1].velocity[1] - 6.0) < 0.12, js[-1].velocity
    assert all(math.isfinite(x) for m in js for x in (*m.position, *m.velocity, *m.effort))
    assert "controller back" in graph.log(0)


def test_overspeed_trips_the_rig_and_a_reset_is_refused_until_the_cause_has_gone(graph, node):
    """Lab rig at 100 rpm, open loop: lowering limits.max_top_drive_speed below the running speed
    trips the plant: drive cut and brake applied (the rig's trip_action), the reason on
    /drill/safety. While the speed is still over the limit a reset is refused; once the limit is
    back and the brake released, a reset restores the drive."""
    from drill_msgs.msg import SafetyState
    from drill_msgs.srv import ResetTrip, TriggerBrake
    from sensor_msgs.msg import JointState
    graph.start("drill_plant", "--params-file", LAB)
    graph.start("drill_controller", "--params-file", LAB, "-p", "controller.mode:=open_loop",
                "-p", "node.initial_setpoint:=10.472")
    js = subscribe(node, JointState, JOINT_STATES)
    safety = subscribe(node, SafetyState, SAFETY, LATCHED)
    reset = node.create_client(ResetTrip, RESET_TRIP)
    assert spin_until(node, lambda: js and stamp(js[-1]) > 4.0 and safety, 30), graph.log(0)
    assert js[-1].velocity[0] > 10.0 and safety[-1].state == SafetyState.STATE_NORMAL
    r = call(node, reset, ResetTrip.Request(reason="nothing tripped"))
    assert r.success and "no trip" in r.message

    assert set_params(node, "drill_plant", limits__max_top_drive_speed=5.0) == [True]
    assert spin_until(node, lambda: safety[-1].state == SafetyState.STATE_TRIPPED, 10), graph.log(0)
    assert "max_top_drive_speed" in safety[-1].reason and safety[-1].drive_command == 0.0
    # Refused while a cause is there. With the limit at its 1e-9 rad/s minimum the top drive,
    # cut and swinging on the braked string, stays beyond it for some ten seconds of decay
    # (time constant about 0.4 s from 10 rad/s), against the milliseconds this call takes.
    assert set_params(node, "drill_plant", limits__max_top_drive_speed=1e-9) == [True]
    r = call(node, reset, ResetTrip.Request(reason="too early"))
    assert not r.success and "trip stays" in r.message, r.message
    assert safety[-1].state == SafetyState.STATE_TRIPPED
    t_trip = stamp(js[-1])
    assert spin_until(node, lambda: stamp(js[-1]) > t_trip + 2.0, 10)
    assert abs(js[-1].velocity[0]) < 0.5, "drive cut and disc braked: the string stops"
    assert "TRIP" in graph.log(0) and "brake applied" in graph.log(0)

    assert set_params(node, "drill_plant", limits__max_top_drive_speed=50.0) == [True]
    release = call(node, node.create_client(TriggerBrake, TRIGGER_BRAKE),
                   TriggerBrake.Request(mode=TriggerBrake.Request.MODE_RELEASE))
    assert release.success, release.message
    r = call(node, reset, ResetTrip.Request(reason="limit restored, test"))
    assert r.success and "cleared" in r.message, r.message
    assert spin_until(node, lambda: safety[-1].state == SafetyState.STATE_NORMAL, 10)
    t_reset = stamp(js[-1])
    assert spin_until(node, lambda: stamp(js[-1]) > t_reset + 3.0, 10)
    assert js[-1].velocity[0] > 9.0, js[-1].velocity


BAD_SETPOINTS = [math.nan, math.inf, -math.inf, -1.0, 26.0, 1e300]
BAD_WOB = [math.nan, math.inf, -5.0, 1e9]


def test_bad_setpoints_and_wob_commands_are_refused_and_the_loop_keeps_its_values(graph, node):
    """NaN, +-inf, negative and absurdly large setpoints and WOB commands: each refused with a
    logged reason naming the limit; the loop keeps driving its old setpoint, nothing is NaN."""
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64
    graph.start("drill_plant", "--params-file", FIELD, "-p", "node.real_time_factor:=5.0")
    graph.start("drill_controller", "--params-file", FIELD, "-p", "node.initial_setpoint:=6.0")
    js = subscribe(node, JointState, JOINT_STATES)
    volts = subscribe(node, Float64, DRIVE_COMMAND)
    sp = node.create_publisher(Float64, SPEED_SETPOINT, 10)
    wob = node.create_publisher(Float64, WOB_COMMAND, 10)
    assert spin_until(node, lambda: js and stamp(js[-1]) > 25.0 and sp.get_subscription_count()
                      and wob.get_subscription_count(), 40), graph.log(1)
    for v in BAD_SETPOINTS:
        sp.publish(Float64(data=v))
    for v in BAD_WOB:
        wob.publish(Float64(data=v))
    log = lambda: graph.log(1)  # noqa: E731
    assert spin_until(node, lambda: log().count("refused, keeping 6 rad/s") == len(BAD_SETPOINTS)
                      and log().count("refused, keeping 0 N") == len(BAD_WOB), 15), log()
    assert "above limits.max_top_drive_speed 25 rad/s" in log() and "negative" in log()
    assert "above limits.max_weight_on_bit 300000 N" in log()
    t0 = stamp(js[-1])
    assert spin_until(node, lambda: stamp(js[-1]) > t0 + 5.0, 10)
    recent = [m for m in js if stamp(m) > t0]
    assert all(abs(m.velocity[1] - 6.0) < 0.12 for m in recent)
    assert all(math.isfinite(v.data) for v in volts)


def test_unsorted_breakpoints_are_refused_and_the_schedule_kept(graph, node):
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import GetParameters, SetParameters
    graph.start("drill_controller", "--params-file", FIELD)
    bad = Parameter(name="schedule.breakpoints", value=ParameterValue(
        type=ParameterType.PARAMETER_DOUBLE_ARRAY, double_array_value=[0.0, 400.0, 100.0, 1000.0]))
    r = call(node, node.create_client(SetParameters, "/drill_controller/set_parameters"),
             SetParameters.Request(parameters=[bad]))
    assert not r.results[0].successful and "increase strictly" in r.results[0].reason
    got = call(node, node.create_client(GetParameters, "/drill_controller/get_parameters"),
               GetParameters.Request(names=["schedule.breakpoints"]))
    assert list(got.values[0].double_array_value) == [0.0, 100.0, 400.0, 1000.0]


def test_out_of_order_and_non_finite_joint_states_are_ignored_by_the_controller(graph, node):
    """A lone controller fed by this script: a stamp that goes backwards (a /clock or bag
    replayed backwards) and a sample with NaN are ignored with a warning; only good samples
    produce commands, and no command is NaN."""
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64
    graph.start("drill_controller", "--params-file", FIELD, "-p", "node.initial_setpoint:=6.0")
    volts = subscribe(node, Float64, DRIVE_COMMAND)
    js = node.create_publisher(JointState, JOINT_STATES, 10)
    assert spin_until(node, lambda: js.get_subscription_count() > 0, 20), graph.log(0)

    def sample(t, w_bit=6.0):
        m = JointState(name=["top_drive_joint", "bit_joint"], position=[0.0, 0.0],
                       velocity=[6.0, w_bit], effort=[1000.0, 500.0])
        m.header.stamp.sec, m.header.stamp.nanosec = int(t), int(round((t % 1) * 1e9))
        return m

    # 10.00 starts the loop (no command yet), 10.01 and 10.02 are steps; 10.005 goes back in
    # time and the NaN sample is unusable: two commands in all.
    for t, w in [(10.0, 6.0), (10.01, 6.0), (10.005, 6.0), (10.02, math.nan), (10.02, 6.0)]:
        js.publish(sample(t, w))
    assert spin_until(node, lambda: "not after" in graph.log(0) and "not finite" in graph.log(0)
                      and len(volts) >= 2, 15), graph.log(0)
    spin_until(node, lambda: len(volts) > 2, 1.0)  # a third command would be a failure
    assert len(volts) == 2 and all(math.isfinite(v.data) for v in volts), [v.data for v in volts]


def test_a_non_finite_voltage_is_refused_by_the_plant(graph, node):
    """And so is a brake easing that is not a finite force >= 0 (the rig's WOB regulation)."""
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64
    graph.start("drill_plant", "--params-file", FIELD)
    js = subscribe(node, JointState, JOINT_STATES)
    va = node.create_publisher(Float64, DRIVE_COMMAND, 10)
    relief = node.create_publisher(Float64, BRAKE_RELIEF, 10)
    assert spin_until(node, lambda: js and va.get_subscription_count() > 0
                      and relief.get_subscription_count() > 0, 20), graph.log(0)
    for v in (math.nan, math.inf):
        va.publish(Float64(data=v))
    for v in (math.nan, -0.5):
        relief.publish(Float64(data=v))
    assert spin_until(node, lambda: graph.log(0).count("refused: not finite;") == 2
                      and graph.log(0).count("refused: not a finite force >= 0") == 2, 10), graph.log(0)
    n0 = len(js)
    assert spin_until(node, lambda: len(js) > n0 + 50, 10)
    assert all(math.isfinite(x) for m in js for x in (*m.velocity, *m.effort))


def test_a_truncated_bag_is_refused_by_play_and_info_with_its_file_name(graph, node, tmp_path):
    import subprocess
    from conftest import BIN
    bag = tmp_path / "cut"
    graph.start("drill_plant", "--params-file", FIELD, "-p", "node.real_time_factor:=5.0")
    rec = graph.start_cmd("drill_bag", "record", "-o", str(bag), JOINT_STATES)
    mcap = bag / "cut_0.mcap"
    assert spin_until(node, lambda: node.count_subscribers(JOINT_STATES) >= 1, 20)
    assert spin_until(node, lambda: mcap.exists() and mcap.stat().st_size > 20000, 30), graph.log(1)
    assert graph.stop(rec) == 0, graph.log(1)
    data = mcap.read_bytes()
    mcap.write_bytes(data[: len(data) // 2])  # a finished bag damaged afterwards
    for cmd in (["play", str(bag)], ["info", str(bag)]):
        r = subprocess.run([str(BIN / "drill_bag"), *cmd], capture_output=True, text=True, timeout=30)
        assert r.returncode == 2 and "cut_0.mcap" in r.stderr, (cmd, r.stderr)


def finite(*values) -> bool:
    return all(math.isfinite(x) for x in values)


def test_plant_killed_and_restarted_the_others_carry_on_and_the_bag_keeps_both_runs(graph, node, tmp_path):
    """kill -9 of the plant mid-run, with controller, spectrum node and recorder running: none of
    them exits or emits NaN while it is gone; a restarted plant (nothing else restarted) starts
    again from its own t = 0, the controller resets its loop on the new time base and brings the
    bit back to the setpoint with the gains set before the fault, spectra resume on the new
    stamps, and the recorder's bag holds both runs of the plant."""
    from drill_msgs.msg import SafetyState, Spectrum
    from rcl_interfaces.srv import GetParameters
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64
    from test_bag import mcap_messages
    bag = tmp_path / "both"
    # Lockstep, so that a loaded machine cannot starve the loop into the watchdog (that is
    # another test's subject); the plant still runs alone when the controller is silent.
    plant_args = ("--params-file", FIELD, "-p", "node.real_time_factor:=5.0", "-p", "node.lockstep:=true")
    plant = graph.start("drill_plant", *plant_args)
    ctrl = graph.start("drill_controller", "--params-file", FIELD, "-p", "node.initial_setpoint:=6.0")
    spec = graph.start("drill_spectrum", "-p", "spectrum.window_length:=256", "-p", "spectrum.period:=1.0")
    rec = graph.start_cmd("drill_bag", "record", "-o", str(bag), JOINT_STATES,
                          DRIVE_COMMAND, SPECTRUM_BIT_SPEED)
    js = subscribe(node, JointState, JOINT_STATES)
    volts = subscribe(node, Float64, DRIVE_COMMAND, 1000)
    spectra = subscribe(node, Spectrum, SPECTRUM_BIT_SPEED)
    safety = subscribe(node, SafetyState, SAFETY, LATCHED)
    # A gain changed live before the fault must survive it: only the plant restarts.
    assert spin_until(node, lambda: node.count_subscribers(JOINT_STATES) >= 3, 20), graph.log(3)
    assert set_params(node, "drill_controller", pid_motor__kp=2100.0) == [True]
    assert spin_until(node, lambda: js and stamp(js[-1]) > 25.0 and spectra, 40), graph.log(0) + graph.log(2)
    assert abs(js[-1].velocity[1] - 6.0) < 0.2, js[-1].velocity
    t_kill = stamp(js[-1])

    plant.send_signal(signal.SIGKILL)
    plant.wait(10)
    # What the plant published before it died, and the controller's answers to it, may still be
    # in DDS or this node's queues: take them in until nothing has arrived for 0.5 s, and count
    # from there.
    last = {"n": -1, "at": time.monotonic()}

    def drained():
        n = len(js) + len(volts)
        if n != last["n"]:
            last.update(n=n, at=time.monotonic())
        return time.monotonic() - last["at"] > 0.5

    assert spin_until(node, drained, 10), (len(js), len(volts))
    n_js, n_volts, n_spec = len(js), len(volts), len(spectra)
    # While the plant is gone: nothing reaches the controller, so it commands nothing; the
    # others keep running. spin_until paces this 2 s observation; the condition is never true.
    spin_until(node, lambda: len(js) > n_js + 5, 2.0)
    assert len(js) <= n_js + 5 and len(volts) <= n_volts + 5
    assert [p.poll() for p in (ctrl, spec, rec)] == [None, None, None], graph.log(1) + graph.log(2) + graph.log(3)

    safety.clear()
    graph.start("drill_plant", *plant_args)
    # The new plant's clock starts again near 0: the controller logs the reset and tracks again.
    assert spin_until(node, lambda: len(js) > n_js and stamp(js[-1]) < t_kill - 10.0, 20), graph.log(4)
    assert spin_until(node, lambda: "clock reset" in graph.log(1), 10), graph.log(1)
    assert spin_until(node, lambda: stamp(js[-1]) > 30.0 and any(
        stamp(s) < t_kill - 5.0 for s in spectra[n_spec:]), 40), graph.log(4) + graph.log(2)
    assert abs(js[-1].velocity[1] - 6.0) < 0.2, js[-1].velocity
    assert safety and safety[-1].state == SafetyState.STATE_NORMAL, safety[-1:]
    got = call(node, node.create_client(GetParameters, "/drill_controller/get_parameters"),
               GetParameters.Request(names=["pid_motor.kp"]))
    assert got.values[0].double_value == 2100.0
    assert all(finite(*m.position, *m.velocity, *m.effort) for m in js)
    assert all(finite(v.data) for v in volts)
    assert all(finite(s.peak_frequency, s.stick_slip_severity, *s.magnitudes) for s in spectra)

    assert graph.stop(rec) == 0, graph.log(3)
    stamps = [stamp(m) for topic, _, _, m in mcap_messages(bag / "both_0.mcap") if topic == JOINT_STATES]
    restart = [i for i in range(1, len(stamps)) if stamps[i] < stamps[i - 1] - 10.0]
    assert len(restart) == 1, restart
    first, second = stamps[:restart[0]], stamps[restart[0]:]
    assert first[-1] >= t_kill - 1.0 and second[0] < 1.0 and second[-1] > 30.0, (first[-1], second[:1], second[-1:])


def test_spectrum_node_killed_and_restarted_the_loop_never_notices(graph, node):
    """kill -9 of the spectrum node: the plant and controller keep the loop (safety stays NORMAL,
    the bit stays on its setpoint); a restarted spectrum node publishes finite spectra again."""
    from drill_msgs.msg import SafetyState, Spectrum
    from sensor_msgs.msg import JointState
    graph.start("drill_plant", "--params-file", FIELD, "-p", "node.real_time_factor:=5.0",
                "-p", "node.lockstep:=true")
    graph.start("drill_controller", "--params-file", FIELD, "-p", "node.initial_setpoint:=6.0")
    spec_args = ("-p", "spectrum.window_length:=256", "-p", "spectrum.period:=1.0")
    spec = graph.start("drill_spectrum", *spec_args)
    js = subscribe(node, JointState, JOINT_STATES)
    spectra = subscribe(node, Spectrum, SPECTRUM_BIT_SPEED)
    safety = subscribe(node, SafetyState, SAFETY, LATCHED)
    assert spin_until(node, lambda: js and stamp(js[-1]) > 25.0 and len(spectra) >= 2, 40), graph.log(2)
    spec.send_signal(signal.SIGKILL)
    spec.wait(10)
    t_kill, n_spec = stamp(js[-1]), len(spectra)
    assert spin_until(node, lambda: stamp(js[-1]) > t_kill + 10.0, 20)
    graph.start("drill_spectrum", *spec_args)
    assert spin_until(node, lambda: len(spectra) >= n_spec + 3, 30), graph.log(3)
    assert [s.state for s in safety] == [SafetyState.STATE_NORMAL] * len(safety) and safety
    after = [m for m in js if stamp(m) > t_kill]
    assert max(abs(m.velocity[1] - 6.0) for m in after) < 0.2
    assert all(finite(s.peak_frequency, s.stick_slip_severity, *s.magnitudes) for s in spectra)
    assert all(finite(*m.position, *m.velocity, *m.effort) for m in js)
