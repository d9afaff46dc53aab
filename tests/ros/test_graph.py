"""End-to-end: the Rust nodes in a ROS 2 graph, driven from Jazzy rclpy as a user's script would."""

from __future__ import annotations

import signal
import time

import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from conftest import ROOT, call, deadline, spin_for, spin_until
from drill_experiments.live.topics import (ACTIVE_SCHEDULE, BRAKE_RELIEF, DRIVE_COMMAND, CLOCK, JOINT_STATES,
                                          SPECTRUM_BIT_SPEED, SPEED_SETPOINT, STRING_PROFILE,
                                          TORQUE_ON_BIT, TRIGGER_BRAKE, WOB_COMMAND)

FIELD = str(ROOT / "params/field.yaml")
LAB = str(ROOT / "params/lab_rig.yaml")
AS_BUILT = str(ROOT / "params/lab_rig_as_built.yaml")
WELL_B = str(ROOT / "params/aarsnes_shor_well_b.yaml")


def latest(node, msg_type, topic, qos=10):
    box = {"msgs": []}
    node.create_subscription(msg_type, topic, lambda m: box["msgs"].append(m), qos)
    return box


def test_plant_publishes_joint_states_at_its_rate(graph, node):
    from sensor_msgs.msg import JointState
    graph.start("drill_plant", "--params-file", FIELD, "-p", "node.publish_rate:=100.0")
    box = latest(node, JointState, JOINT_STATES)
    assert spin_until(node, lambda: len(box["msgs"]) >= 5, 15), graph.log(0)
    n0, t0 = len(box["msgs"]), time.monotonic()
    spin_for(node, 2.0)
    rate = (len(box["msgs"]) - n0) / (time.monotonic() - t0)
    assert 80 <= rate <= 120, f"{rate:.1f} Hz"
    m = box["msgs"][-1]
    assert list(m.name) == ["top_drive_joint", "bit_joint"]
    assert len(m.position) == len(m.velocity) == len(m.effort) == 2
    stamps = [x.header.stamp.sec + x.header.stamp.nanosec * 1e-9 for x in box["msgs"]]
    assert all(b > a for a, b in zip(stamps, stamps[1:])), "stamps must increase"


def test_closed_loop_graph_holds_the_setpoint_under_load(graph, node):
    """Plant at 5x real time and the gain-scheduled controller: setpoint 6 rad/s, then the WOB of
    the field set; the bit settles within 2 % as in `drill_sim scenario closed_loop_load_2s`.
    In lockstep (the plant waits for each answer, as `make demo` runs it): free-running, a plant
    descheduled on a busy machine catches up 0.5 s of sim time on a stale command, and the loop's
    quality would be the machine's, not the controller's."""
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64
    graph.start("drill_plant", "--params-file", FIELD, "-p", "node.real_time_factor:=5.0",
                "-p", "node.publish_rate:=200.0", "-p", "node.lockstep:=true")
    graph.start("drill_controller", "--params-file", FIELD)
    box = latest(node, JointState, JOINT_STATES)
    sp = node.create_publisher(Float64, SPEED_SETPOINT, 10)
    wob = node.create_publisher(Float64, WOB_COMMAND, 10)
    assert spin_until(node, lambda: len(box["msgs"]) > 0 and sp.get_subscription_count() > 0
                      and wob.get_subscription_count() > 0, 20), graph.log(0) + graph.log(1)

    def sim_t():
        s = box["msgs"][-1].header.stamp
        return s.sec + s.nanosec * 1e-9

    # The setpoint counts from when the controller has it: a reader that matched this writer
    # later than the writer matched it takes the sample only at a later heartbeat, seconds of
    # sim time at 5x. So it is sent until the top drive moves, and timed from there.
    def moving():
        sp.publish(Float64(data=6.0))
        return abs(box["msgs"][-1].velocity[0]) > 0.05

    assert spin_until(node, moving, 20), graph.log(0) + graph.log(1)
    start = sim_t()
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
    out_of_range = call(node, setp, SetParameters.Request(parameters=[Parameter(
        name="wob_regulation.threshold", value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=5.0))]))
    assert not out_of_range.results[0].successful and "outside" in out_of_range.results[0].reason, out_of_range
    assert list(call(node, get, GetParameters.Request(names=["schedule.kp"])).values[0].double_array_value) == list(before)

    good = call(node, setp, SetParameters.Request(parameters=[arr("schedule.kp", [1.0, 2.0, 3.0, 4.0])]))
    assert good.results[0].successful, good.results[0].reason
    assert list(call(node, get, GetParameters.Request(names=["schedule.kp"])).values[0].double_array_value) == [1.0, 2.0, 3.0, 4.0]
    assert spin_until(node, lambda: any(e.node == fq and any(p.name == "schedule.kp" for p in e.changed_parameters)
                                        for e in events["msgs"]), 10)
    # A subscriber that comes late still gets the active schedule (transient-local).
    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL, reliability=ReliabilityPolicy.RELIABLE)
    sched = latest(node, String, ACTIVE_SCHEDULE, latched)
    assert spin_until(node, lambda: any("kp: [1, 2, 3, 4]" in m.data for m in sched["msgs"]), 10), sched["msgs"]


def test_brake_service_refuses_bad_requests_with_a_reason(graph, node):
    from drill_msgs.srv import TriggerBrake
    graph.start("drill_plant", "--params-file", LAB)
    c = node.create_client(TriggerBrake, TRIGGER_BRAKE)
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
        end = time.monotonic() + deadline(15)
        while "plant ready:" not in graph.log(i) and time.monotonic() < end:
            time.sleep(0.05)  # polling the log for the running state, not waiting it out
        assert "plant ready:" in graph.log(i), graph.log(i)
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
    spectra = latest(node, Spectrum, SPECTRUM_BIT_SPEED)
    wob = node.create_publisher(Float64, WOB_COMMAND, 10)
    assert spin_until(node, lambda: wob.get_subscription_count() > 0, 20), graph.log(1)
    wob.publish(Float64(data=97347.0))
    # The first window that starts after the load has settled into the limit cycle.
    assert spin_until(node, lambda: len(spectra["msgs"]) >= 12, 60), graph.log(2)
    last = spectra["msgs"][-1]
    assert last.window == "hann" and last.window_length == 2048 and len(last.frequencies) == len(last.magnitudes)
    assert 90 <= last.sample_rate <= 110, last.sample_rate
    assert 0.1 <= last.peak_frequency <= 0.35, last.peak_frequency
    assert last.stick_slip_severity > 0.5, last.stick_slip_severity


def stamp(m):
    return m.header.stamp.sec + m.header.stamp.nanosec * 1e-9


def test_the_rig_as_built_runs_in_the_graph_from_two_params_files(graph, node):
    """The plant and the controller take lab_rig.yaml, then lab_rig_as_built.yaml over it, as
    rcl applies repeated --params-file: the plant runs the speed-loop drive on the GJ/L string
    (11.06 Hz, against 22.17 on Table 4.5's stiffness), and open loop at 100 rpm the controller
    asks for V_in = 10.472 / 96.85 V, which the drive's speed loop turns into 100 rpm at the bit;
    switched live to our gain schedule, the rig stays there."""
    from sensor_msgs.msg import JointState
    both = ("--params-file", LAB, "--params-file", AS_BUILT)
    graph.start("drill_plant", *both, "-p", "node.real_time_factor:=5.0", "-p", "node.lockstep:=true")
    graph.start("drill_controller", *both, "-p", "controller.mode:=open_loop",
                "-p", "node.initial_setpoint:=10.472")
    js = latest(node, JointState, JOINT_STATES)
    assert spin_until(node, lambda: js["msgs"] and stamp(js["msgs"][-1]) > 20.0, 30), graph.log(0) + graph.log(1)
    assert "natural frequency 11.0588 Hz" in graph.log(0), graph.log(0)
    late = [m.velocity[1] for m in js["msgs"] if stamp(m) > 15.0]
    assert late and abs(sum(late) / len(late) - 10.472) < 0.01 * 10.472, late[-5:]
    # A torque controller cannot command this drive: the change is refused with the reason and
    # the loop keeps its mode; pid_pwm, which sends the drive's setpoint, is taken, and so is our
    # gain schedule, which sends it a speed reference and holds 100 rpm live.
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import GetParameters, SetParameters
    setp = node.create_client(SetParameters, "/drill_controller/set_parameters")
    get = node.create_client(GetParameters, "/drill_controller/get_parameters")

    def mode(name):
        return SetParameters.Request(parameters=[Parameter(name="controller.mode", value=ParameterValue(
            type=ParameterType.PARAMETER_STRING, string_value=name))])

    r = call(node, setp, mode("stiff_pi")).results[0]
    assert not r.successful and "cannot command drive.kind 'speed_loop'" in r.reason, r
    assert call(node, get, GetParameters.Request(names=["controller.mode"])).values[0].string_value == "open_loop"
    assert call(node, setp, mode("pid_pwm")).results[0].successful
    from std_msgs.msg import Float64
    volts = latest(node, Float64, DRIVE_COMMAND)
    assert call(node, setp, mode("gain_scheduled")).results[0].successful
    switched = stamp(js["msgs"][-1])
    assert spin_until(node, lambda: stamp(js["msgs"][-1]) > switched + 15.0, 30), graph.log(1)
    late = [m.velocity[1] for m in js["msgs"] if stamp(m) > switched + 10.0]
    assert late and abs(sum(late) / len(late) - 10.472) < 0.02 * 10.472, late[-5:]
    # The loop sees the rig's chain: it steps at the encoders' 30 Hz polls and holds its answer
    # between them, so the 100 Hz samples get a new V_in at most every third one.
    assert "measurement chain: polls at 30 Hz" in graph.log(1), graph.log(1)
    v = [m.data for m in volts["msgs"][-500:]]
    changes = sum(a != b for a, b in zip(v, v[1:]))
    assert len(v) > 300 and 0 < changes <= 0.4 * len(v), (len(v), changes)
    # Started with a mode that cannot command the drive, the controller exits 2 with the reason.
    bad = graph.start("drill_controller", *both, "-p", "controller.mode:=stiff_pi", "-r",
                      "__node:=drill_controller_bad")
    assert bad.wait(deadline(10)) == 2 and "cannot command drive.kind" in graph.log(2), graph.log(2)


def test_wob_regulation_eases_the_rig_brake_in_the_graph(graph, node):
    """On the rig WOB regulation eases the brake (thesis L1043): at the linear actuator's pace
    and 150 rpm under a 1 N brake, where the motor's steady torque is over the regulator's
    threshold, the controller sends /drill/brake_relief and the plant's TorqueOnBit shows the
    brake commanded at 1 N pressing with less, never under the regulator's 20 % floor."""
    from drill_msgs.msg import TorqueOnBit
    from drill_msgs.srv import TriggerBrake
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64
    both = ("--params-file", LAB, "--params-file", AS_BUILT)
    graph.start("drill_plant", *both, "-p", "node.real_time_factor:=5.0", "-p", "node.lockstep:=true")
    graph.start("drill_controller", *both, "-p", "controller.mode:=gain_scheduled",
                "-p", "node.initial_setpoint:=15.708", "-p", "wob_regulation.reduce_rate:=0.143",
                "-p", "wob_regulation.restore_rate:=0.1")
    js = latest(node, JointState, JOINT_STATES)
    tob = latest(node, TorqueOnBit, TORQUE_ON_BIT, 1000)
    relief = latest(node, Float64, BRAKE_RELIEF, 1000)
    assert spin_until(node, lambda: js["msgs"] and stamp(js["msgs"][-1]) > 20.0, 30), graph.log(0) + graph.log(1)
    assert not relief["msgs"], "eased before any brake"
    r = call(node, node.create_client(TriggerBrake, TRIGGER_BRAKE),
             TriggerBrake.Request(mode=TriggerBrake.Request.MODE_SUDDEN, force=1.0))
    assert r.success, r.message
    t0 = stamp(js["msgs"][-1])
    assert spin_until(node, lambda: stamp(js["msgs"][-1]) > t0 + 8.0, 30), graph.log(0) + graph.log(1)
    braked = [m for m in tob["msgs"] if stamp(m) > t0 + 1.0]
    assert braked and all(m.brake_command == 1.0 for m in braked), braked[-3:]
    lowest = min(m.brake_force for m in braked)
    assert 0.2 - 1e-9 <= lowest < 0.9, lowest
    assert relief["msgs"] and max(m.data for m in relief["msgs"]) > 0.1, relief["msgs"][-3:]


def _slip_period(t, w, level, after):
    """Mean time between up-crossings of `level` after `after` [s], interpolated."""
    ups = [t[i] + (level - w[i]) / (w[i + 1] - w[i]) * (t[i + 1] - t[i])
           for i in range(len(w) - 1) if w[i] < level <= w[i + 1]]
    ups = [u for u in ups if u > after]
    assert len(ups) >= 3, ups
    return (ups[-1] - ups[0]) / (len(ups) - 1)


def test_the_plant_runs_the_distributed_string_live(graph, node, tmp_path):
    """The Aarsnes-Shor Well B file in the graph: the plant integrates the distributed string
    in its CFL sub-steps, the controller sends the torque source its torque, the string sticks
    and slips off bottom at the period drill_sim run gives the same file, and
    /drill/string_profile carries the string cell by cell. A brake it does not have is refused
    with a reason, and its grid is read-only while it runs."""
    import csv
    import subprocess
    from drill_msgs.msg import StringProfile
    from drill_msgs.srv import TriggerBrake
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64
    setpoint, until = 4.18879, 45.0
    graph.start("drill_plant", "--params-file", WELL_B, "-p", "node.real_time_factor:=20.0",
                "-p", "node.lockstep:=true")
    graph.start("drill_controller", "--params-file", WELL_B)
    js = latest(node, JointState, JOINT_STATES, 1000)
    profiles = latest(node, StringProfile, STRING_PROFILE, 1000)
    drive = latest(node, Float64, DRIVE_COMMAND, 1000)
    # The setpoint goes out once the controller answers each sample (lockstep): from there the
    # live loop is the batch loop, shifted in time. (A setpoint given at the controller's start
    # would act on the samples the plant runs free before its first answer, and a stuck string
    # remembers its start-up.)
    assert spin_until(node, lambda: len(drive["msgs"]) > 100, 30), graph.log(0) + graph.log(1)
    pub = node.create_publisher(Float64, SPEED_SETPOINT, 10)
    assert spin_until(node, lambda: pub.get_subscription_count() > 0, 10)
    t_rest = stamp(js["msgs"][-1])

    def moving():
        pub.publish(Float64(data=setpoint))
        return js["msgs"][-1].velocity[0] > 1e-3

    assert spin_until(node, moving, 10), graph.log(1)
    t_set = max(stamp(m) for m in js["msgs"] if m.velocity[0] == 0.0)
    assert t_set >= t_rest
    assert spin_until(node, lambda: stamp(js["msgs"][-1]) > t_set + until, 60), \
        graph.log(0) + graph.log(1)
    assert "1000 cells" in graph.log(0) and "12 sub-steps" in graph.log(0), graph.log(0)

    # Stick-slip: the bit stands still for over a second in each cycle and slips past the
    # setpoint; the period is the batch run's.
    t = [stamp(m) - t_set for m in js["msgs"] if stamp(m) >= t_set]
    w = [m.velocity[1] for m in js["msgs"] if stamp(m) >= t_set]
    assert max(w) > 1.5 * setpoint, max(w)
    longest, since = 0.0, None
    for ti, wi in zip(t, w):
        if wi == 0.0 and ti > 10.0:
            since = ti if since is None else since
            longest = max(longest, ti - since)
        else:
            since = None
    assert longest >= 1.0, longest
    out = tmp_path / "well_b.csv"
    subprocess.run([str(ROOT / "target/release/drill_sim"), "run", "--params", WELL_B,
                    "--setpoint", str(setpoint), "--duration", str(until), "--csv", str(out)],
                   check=True, capture_output=True)
    rows = list(csv.DictReader(out.open()))
    batch = _slip_period([float(r["t"]) for r in rows], [float(r["omega_bit"]) for r in rows],
                         setpoint, 10.0)
    live = _slip_period(t, w, setpoint, 10.0)
    assert abs(live - batch) < 0.01 * batch, (live, batch)
    # The drive command is the motor torque [N m]: kN m, not volts.
    assert max(m.data for m in drive["msgs"]) > 1e4, max(m.data for m in drive["msgs"])

    # The profile: 10 Hz, 1000 cells down to 2500 m, still where the wall holds the string,
    # and its top cell turning with the top drive.
    p = profiles["msgs"]
    assert len(p) >= 10 * until * 0.9, len(p)
    gaps = {round(stamp(b) - stamp(a), 6) for a, b in zip(p, p[1:])}
    assert gaps == {0.1}, gaps
    last = p[-1]
    assert len(last.measured_depth) == len(last.angular_speed) == len(last.torque) == 1000
    assert 0 < last.measured_depth[0] < last.measured_depth[-1] < 2500.0
    assert any(m.stuck[k] for m in p for k in range(1000)), "no cell ever stuck"
    for m in p:
        assert all(m.angular_speed[k] == 0.0 for k in range(1000) if m.stuck[k])
    by_t = {round(stamp(m), 6): m.velocity[0] for m in js["msgs"]}
    top = [(m.angular_speed[0], by_t[round(stamp(m), 6)]) for m in p if round(stamp(m), 6) in by_t]
    assert top and max(abs(a - b) for a, b in top) < 0.5, top[-3:]

    # Refused, with a reason, and nothing changes.
    r = call(node, node.create_client(TriggerBrake, TRIGGER_BRAKE),
             TriggerBrake.Request(mode=TriggerBrake.Request.MODE_SUDDEN, force=1.0))
    assert not r.success and "no brake" in r.message, r.message
    cells = Parameter(name="distributed.cells", value=ParameterValue(
        type=ParameterType.PARAMETER_INTEGER, integer_value=500))
    r = call(node, node.create_client(SetParameters, "/drill_plant/set_parameters"),
             SetParameters.Request(parameters=[cells]))
    assert not r.results[0].successful and "read-only" in r.results[0].reason, r.results[0]


def test_a_brake_trigger_raises_tob_and_slows_the_bit(graph, node):
    """Lab rig, open loop at 100 rpm: a sudden 1.5 N brake puts contact torque on the bit and
    the bit slows down (the rig's way of emulating bit-rock contact)."""
    from drill_msgs.msg import TorqueOnBit
    from drill_msgs.srv import TriggerBrake
    from sensor_msgs.msg import JointState
    graph.start("drill_plant", "--params-file", LAB)
    graph.start("drill_controller", "--params-file", LAB, "-p", "controller.mode:=open_loop",
                "-p", "node.initial_setpoint:=10.472")
    js = latest(node, JointState, JOINT_STATES)
    tob = latest(node, TorqueOnBit, TORQUE_ON_BIT)
    assert spin_until(node, lambda: js["msgs"] and stamp(js["msgs"][-1]) > 4.0, 30), graph.log(0)
    before = [m.velocity[1] for m in js["msgs"][-100:]]
    tob_before = max(abs(m.torque_on_bit) for m in tob["msgs"][-100:])
    r = call(node, node.create_client(TriggerBrake, TRIGGER_BRAKE),
             TriggerBrake.Request(mode=TriggerBrake.Request.MODE_SUDDEN, force=1.5))
    assert r.success, r.message
    n0, t0 = len(js["msgs"]), stamp(js["msgs"][-1])
    assert spin_until(node, lambda: stamp(js["msgs"][-1]) > t0 + 2.0, 10)
    after = [m.velocity[1] for m in js["msgs"][n0:]][-100:]
    tob_after = [m.torque_on_bit for m in tob["msgs"][-100:]]
    assert sum(before) / len(before) > 9.0, before[-5:]
    assert sum(after) / len(after) < 0.9 * sum(before) / len(before), (before[-3:], after[-3:])
    assert tob_before < 1e-6 and min(tob_after) > 0.02, (tob_before, tob_after[-3:])


def test_gain_schedule_parameters_change_the_loop_live_and_bumplessly(graph, node):
    """With its tuned schedule the controller holds 6 rad/s under the field WOB (see the
    closed-loop test); with the schedule's gains set to zero at run time it can no longer react,
    and the same load stalls the bit. The change itself does not bump the motor command."""
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParametersAtomically
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64
    graph.start("drill_plant", "--params-file", FIELD, "-p", "node.real_time_factor:=5.0",
                "-p", "node.publish_rate:=200.0")
    graph.start("drill_controller", "--params-file", FIELD, "-p", "node.initial_setpoint:=6.0")
    js = latest(node, JointState, JOINT_STATES)
    volts = latest(node, Float64, DRIVE_COMMAND)
    wob = node.create_publisher(Float64, WOB_COMMAND, 10)
    assert spin_until(node, lambda: js["msgs"] and stamp(js["msgs"][-1]) > 30.0, 40), graph.log(1)
    assert abs(js["msgs"][-1].velocity[1] - 6.0) < 0.12

    def zeros(name):
        return Parameter(name=name, value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE_ARRAY,
                                                         double_array_value=[0.0] * 4))

    v_before = [m.data for m in volts["msgs"][-20:]]
    n0 = len(volts["msgs"])
    r = call(node, node.create_client(SetParametersAtomically, "/drill_controller/set_parameters_atomically"),
             SetParametersAtomically.Request(parameters=[zeros("schedule.kp"), zeros("schedule.ki"), zeros("schedule.kd")]))
    assert r.result.successful, r.result.reason
    assert spin_until(node, lambda: len(volts["msgs"]) > n0 + 50, 10)
    v_after = [m.data for m in volts["msgs"][n0:n0 + 50]]
    mean = sum(v_before) / len(v_before)
    assert all(abs(v - mean) < 0.05 * abs(mean) for v in v_after), (mean, v_after[:5])
    assert spin_until(node, lambda: wob.get_subscription_count() > 0, 10)
    wob.publish(Float64(data=97347.0))
    t_load = stamp(js["msgs"][-1])
    assert spin_until(node, lambda: stamp(js["msgs"][-1]) > t_load + 20.0, 20)
    assert min(m.velocity[1] for m in js["msgs"] if stamp(m) > t_load) < 3.0


def test_nodes_started_in_any_order_find_each_other(graph, node):
    from sensor_msgs.msg import JointState
    graph.start("drill_spectrum")
    graph.start("drill_controller", "--params-file", FIELD, "-p", "node.initial_setpoint:=6.0")
    graph.start("drill_plant", "--params-file", FIELD, "-p", "node.real_time_factor:=5.0")
    js = latest(node, JointState, JOINT_STATES)
    assert spin_until(node, lambda: js["msgs"] and stamp(js["msgs"][-1]) > 25.0, 40), graph.log(2)
    assert abs(js["msgs"][-1].velocity[1] - 6.0) < 0.12, js["msgs"][-1].velocity


def test_sim_time_follows_clock(graph, node):
    """With node.publish_clock the plant publishes rosgraph_msgs/Clock on /clock: sim time runs
    at the real-time factor and the joint_states stamps are that time."""
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    graph.start("drill_plant", "--params-file", FIELD, "-p", "node.publish_clock:=true",
                "-p", "node.real_time_factor:=4.0")
    clock = latest(node, Clock, CLOCK)
    js = latest(node, JointState, JOINT_STATES)
    assert spin_until(node, lambda: len(clock["msgs"]) > 10 and js["msgs"], 20), graph.log(0)
    c0, w0 = clock["msgs"][-1].clock, time.monotonic()
    spin_for(node, 2.0)
    c1, w1 = clock["msgs"][-1].clock, time.monotonic()
    rate = ((c1.sec - c0.sec) + (c1.nanosec - c0.nanosec) * 1e-9) / (w1 - w0)
    assert 3.0 < rate < 4.5, rate
    ts = [(m.clock.sec, m.clock.nanosec) for m in clock["msgs"]]
    assert ts == sorted(ts), "clock must not go backwards"
    last_clock = clock["msgs"][-1].clock.sec + clock["msgs"][-1].clock.nanosec * 1e-9
    assert abs(stamp(js["msgs"][-1]) - last_clock) < 0.1


def test_every_drill_msgs_type_round_trips_between_rclpy_and_rust(graph, node):
    """rclpy publishes each message type to the Rust test node `drill_echo`, which decodes and
    re-encodes it; the copy must come back field for field. TriggerBrake's request and response
    cross in the brake-service test."""
    from drill_msgs.msg import Spectrum, StringTorsion, TorqueOnBit
    graph.start("examples/drill_echo")
    cases = {
        "torque_on_bit": TorqueOnBit(torque_on_bit=-1234.5, weight_on_bit=97347.0, friction_coefficient=0.4,
                                     bit_speed=6.25),
        "string_torsion": StringTorsion(twist_angle=-2.5, string_torque=1182.5),
        "spectrum": Spectrum(signal=Spectrum.SIGNAL_STRING_TORSION, signal_name="string_torque",
                             sample_rate=100.0, window="hann", window_length=3,
                             frequencies=[0.0, 33.3, 66.6], magnitudes=[1.0, 2.5, -0.0],
                             peak_frequency=33.3, peak_magnitude=2.5, stick_slip_severity=0.125),
    }
    for i, (name, msg) in enumerate(cases.items()):
        msg.header.stamp.sec, msg.header.stamp.nanosec, msg.header.frame_id = 17 + i, 999_999_999, "bit_link"
        got = latest(node, type(msg), f"/echo_out/{name}")
        pub = node.create_publisher(type(msg), f"/echo_in/{name}", 10)
        assert spin_until(node, lambda: pub.get_subscription_count() > 0, 20), graph.log(0)
        # Resent until the echo arrives: the first sample may precede the reader's match (pitfall 6).
        end = time.monotonic() + deadline(10)
        while not got["msgs"] and time.monotonic() < end:
            pub.publish(msg)
            spin_until(node, lambda: bool(got["msgs"]), 0.5)
        assert got["msgs"], f"{name}: no echo"
        assert got["msgs"][0] == msg, (name, got["msgs"][0], msg)


def test_make_up_runs_the_graph_and_the_station_until_ctrl_c(node, tmp_path):
    """`make up` (scripts/up.sh) starts plant, controller, spectrum and the operator station,
    here on the rig as built's two params files (each node gets both, in order), and prints the
    station's URLs; Ctrl-C ends all four."""
    import subprocess
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String
    log = (tmp_path / "up.log").open("w")
    p = subprocess.Popen(["make", "--no-print-directory", "up",
                          "PARAMS=params/lab_rig.yaml params/lab_rig_as_built.yaml"], cwd=ROOT,
                         stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    try:
        js = latest(node, JointState, JOINT_STATES)
        latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL, reliability=ReliabilityPolicy.RELIABLE)
        sched = latest(node, String, ACTIVE_SCHEDULE, latched)
        assert spin_until(node, lambda: js["msgs"] and sched["msgs"], 60), (tmp_path / "up.log").read_text()
        assert node.count_subscribers(JOINT_STATES) >= 2  # controller and spectrum (and us)
    finally:
        import os
        os.killpg(p.pid, signal.SIGINT)  # what Ctrl-C in the terminal sends to the group
        rc = p.wait(20)
    out = (tmp_path / "up.log").read_text()
    assert rc in (0, 2, 130, -signal.SIGINT), out  # make may die of the SIGINT itself
    assert out.count("shutting down") == 4, out
    assert "with params/lab_rig.yaml + params/lab_rig_as_built.yaml" in out, out
    assert ("drill_launch: operator station: operator panel http://127.0.0.1:8080/ "
            "Foxglove ws://127.0.0.1:8765") in out, out
    assert "natural frequency 11.0588 Hz" in out, out  # the overlay's GJ/L string


def test_node_name_namespace_and_topic_remaps_and_rosout(graph, node):
    """`-r __node:=` and `-r __ns:=` rename and move the node, relative topics follow the
    namespace, `-r FROM:=TO` remaps one; the node's log lines reach /rosout."""
    from rcl_interfaces.msg import Log
    from rcl_interfaces.srv import ListParameters, SetParameters
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from drill_msgs.msg import TorqueOnBit
    from sensor_msgs.msg import JointState
    graph.start("drill_plant", "--params-file", FIELD, "-r", "__node:=plant_b", "-r", "__ns:=/rig",
                "-r", "drill/torque_on_bit:=/tob_remapped")
    js = latest(node, JointState, "/rig/joint_states")
    tob = latest(node, TorqueOnBit, "/tob_remapped")
    logs = latest(node, Log, "/rosout", QoSProfile(depth=100, durability=DurabilityPolicy.VOLATILE,
                                                   reliability=ReliabilityPolicy.RELIABLE))
    assert spin_until(node, lambda: js["msgs"] and tob["msgs"], 20), graph.log(0)
    listed = call(node, node.create_client(ListParameters, "/rig/plant_b/list_parameters"), ListParameters.Request())
    assert "string.stiffness" in listed.result.names
    # A parameter change is logged; the log line must arrive on /rosout from the node.
    r = call(node, node.create_client(SetParameters, "/rig/plant_b/set_parameters"), SetParameters.Request(
        parameters=[Parameter(name="node.publish_rate", value=ParameterValue(
            type=ParameterType.PARAMETER_DOUBLE, double_value=50.0))]))
    assert r.results[0].successful, r.results[0].reason
    assert spin_until(node, lambda: any("node.publish_rate" in m.msg and m.name.endswith("plant_b")
                                        for m in logs["msgs"]), 10), [m.msg for m in logs["msgs"]]


def test_a_huge_parameter_value_is_refused_with_a_short_reason(graph, node):
    """A set_parameters request with a 60 kB, 100 kB or 1 MB string for controller.mode is
    answered (it was not, when the reason quoted the value whole), and the reason names the
    parameter and the value's length with a short escaped prefix; the mode is unchanged."""
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import GetParameters, SetParameters
    graph.start("drill_controller", "--params-file", FIELD)
    graph.launcher.wait_ready(timeout=deadline(30))
    set_client = node.create_client(SetParameters, "/drill_controller/set_parameters")
    for size in (60_000, 100_000, 1_000_000):
        value = "x" * (size - 1) + "\x1b"
        r = call(node, set_client, SetParameters.Request(parameters=[Parameter(
            name="controller.mode", value=ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=value))]))
        reason = r.results[0].reason
        assert not r.results[0].successful and len(reason) < 300, (size, len(reason))
        assert f"({size} characters)" in reason and "controller.mode" in reason and "\x1b" not in reason, reason
    got = call(node, node.create_client(GetParameters, "/drill_controller/get_parameters"),
               GetParameters.Request(names=["controller.mode"]))
    assert got.values[0].string_value == "gain_scheduled", got.values[0]
