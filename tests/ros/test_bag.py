"""drill_bag record against the running plant; the bag read back by two third-party readers
(rosbags, and mcap with mcap-ros2-support) and by `drill_bag info`."""

from __future__ import annotations

import re
import signal
import subprocess
import time
from collections import Counter
from pathlib import Path

from conftest import BIN, ROOT, spin_until
from drill_experiments.live import topics
from drill_experiments.live.topics import (JOINT_STATES, SPECTRUM_BIT_SPEED, STRING_TORSION,
                                          TORQUE_ON_BIT, WEIGHT_ON_BIT)

FIELD = str(ROOT / "params/field.yaml")
PLANT_TOPICS = {JOINT_STATES: "sensor_msgs/msg/JointState",
                TORQUE_ON_BIT: "drill_msgs/msg/TorqueOnBit",
                STRING_TORSION: "drill_msgs/msg/StringTorsion",
                WEIGHT_ON_BIT: "std_msgs/msg/Float64",
                topics.SAFETY: "drill_msgs/msg/SafetyState"}
TOPIC_LINE = re.compile(r"Topic: (\S+) \| Type: (\S+) \| Count: (\d+) \| Serialization Format: cdr")


def info(bag: Path) -> tuple[int, str, dict[str, int]]:
    r = subprocess.run([str(BIN / "drill_bag"), "info", str(bag)], capture_output=True, text=True)
    return r.returncode, r.stdout + r.stderr, {m[1]: int(m[3]) for m in TOPIC_LINE.finditer(r.stdout)}


def record_from_plant(graph, node, bag: Path, *topics: str, joint_states: int):
    """Starts the plant at 5x real time and the recorder, and returns the recorder once the bag's
    flushed chunks hold `joint_states` messages (the recorder flushes twice a second)."""
    graph.start("drill_plant", "--params-file", FIELD, "-p", "node.real_time_factor:=5.0")
    rec = graph.start_cmd("drill_bag", "record", "-o", str(bag), *topics)
    assert spin_until(node, lambda: node.count_subscribers(JOINT_STATES) >= 1
                      and node.count_publishers(JOINT_STATES) >= 1, 20), graph.log(1)
    mcap = bag / f"{bag.name}_0.mcap"
    # spin_until's own spinning paces this poll; the condition is the bag's content, not a time.
    assert spin_until(node, lambda: mcap.exists() and info(bag)[2].get(JOINT_STATES, 0) >= joint_states, 30), \
        graph.log(0) + graph.log(1)
    assert rec.poll() is None, graph.log(1)
    return rec, mcap


def mcap_messages(path: Path, finished: bool = True):
    """(topic, schema name, log time, decoded message) of every message mcap-ros2-support reads.
    A finished file is read through its summary and index; an unfinished one (a killed recorder)
    as a stream, which yields the messages before the file's cut-off end and then raises."""
    from mcap.exceptions import McapError
    from mcap.reader import NonSeekingReader, make_reader
    from mcap_ros2.decoder import DecoderFactory
    out = []
    with path.open("rb") as f:
        reader = (make_reader(f, decoder_factories=[DecoderFactory()]) if finished
                  else NonSeekingReader(f, decoder_factories=[DecoderFactory()]))
        try:
            # In file order: a stream sorted by log time would be read whole before the first.
            for schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=False):
                out.append((channel.topic, schema.name, message.log_time, decoded))
        except McapError as e:
            out.append(("error", type(e).__name__, 0, str(e)))
    return out


def stamp(m) -> float:
    return m.header.stamp.sec + m.header.stamp.nanosec * 1e-9


def test_a_recorded_bag_reads_the_same_in_rosbags_mcap_and_metadata(graph, node, tmp_path):
    bag = tmp_path / "bag"
    rec, mcap = record_from_plant(graph, node, bag, joint_states=1000)  # ~2 s at 500 Hz wall
    assert graph.stop(rec, signal.SIGINT) == 0, graph.log(1)

    import yaml
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 9 and meta["storage_identifier"] == "mcap"
    assert meta["relative_file_paths"] == ["bag_0.mcap"]
    by_meta = {t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]}
    # The default topics (the table's `record` ones, the safety state among them), recorded or not.
    assert set(by_meta) == {t.name for t in topics.TOPICS.values() if t.record}, by_meta
    assert topics.SAFETY in by_meta, by_meta
    assert all(by_meta[t] > 0 for t in PLANT_TOPICS), by_meta
    assert sum(by_meta.values()) == meta["message_count"] == meta["files"][0]["message_count"]

    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore
    store = get_typestore(Stores.ROS2_JAZZY)
    with Reader(bag) as r:
        for c in r.connections:  # drill_msgs types from the definitions stored in the bag
            store.register(get_types_from_msg(c.msgdef.data, c.msgtype))
        by_rosbags = Counter(c.topic for c, _, _ in r.messages())
        conns = {c.topic: c for c in r.connections}
        js = [store.deserialize_cdr(raw, c.msgtype) for c, _, raw in r.messages()
              if c.topic == JOINT_STATES]
    assert {t: by_rosbags.get(t, 0) for t in by_meta} == by_meta
    for topic, msgtype in PLANT_TOPICS.items():
        assert conns[topic].msgtype == msgtype
        assert conns[topic].digest.startswith("RIHS01_") and conns[topic].ext.offered_qos_profiles
    assert all(list(m.name) == ["top_drive_joint", "bit_joint"] for m in js)
    stamps = [stamp(m) for m in js]
    # The plant stamps every 10 ms of sim time (node.publish_rate 100 Hz): none may be missing.
    steps = [b - a for a, b in zip(stamps, stamps[1:])]
    assert all(abs(d - 0.01) < 1e-6 for d in steps), (min(steps), max(steps))

    from_mcap = mcap_messages(mcap)
    assert "error" not in {t for t, *_ in from_mcap}, from_mcap[-1]
    assert {t: n for t, n in Counter(t for t, *_ in from_mcap).items()} == {t: n for t, n in by_meta.items() if n}
    assert {t: s for t, s, *_ in from_mcap} == {t: s for t, s in PLANT_TOPICS.items()}
    tob = [m for t, _, _, m in from_mcap if t == TORQUE_ON_BIT]
    assert [stamp(m) for m in tob] == sorted(stamp(m) for m in tob) and tob[-1].weight_on_bit >= 0
    assert info(bag)[2] == by_meta


def test_kill_9_of_the_recorder_leaves_a_bag_readable_to_its_last_second(graph, node, tmp_path):
    bag = tmp_path / "killed"
    rec, mcap = record_from_plant(graph, node, bag, JOINT_STATES, TORQUE_ON_BIT,
                                  joint_states=500)
    killed_at = time.time()
    rec.send_signal(signal.SIGKILL)
    rec.wait(10)
    assert not (bag / "metadata.yaml").exists()

    msgs = mcap_messages(mcap, finished=False)
    assert msgs[-1][0] == "error", "an unfinished file ends in its open chunk"
    ok = [(t, ns, m) for t, _, ns, m in msgs[:-1]]
    js = [(ns, m) for t, ns, m in ok if t == JOINT_STATES]
    assert len(js) >= 500
    # At most the last second is lost: the recorder closes a chunk every 0.5 s.
    assert max(ns for _, ns, _ in ok) / 1e9 > killed_at - 1.0, (killed_at, max(ns for _, ns, _ in ok) / 1e9)
    stamps = [stamp(m) for _, m in js]
    assert all(b > a for a, b in zip(stamps, stamps[1:]))

    code, text, counts = info(bag)
    assert code == 0, text
    assert counts == dict(Counter(t for t, _, _ in ok)), text
    assert "was not finished" in text

    # The documented repair: `drill_bag reindex` finishes the files and writes metadata.yaml,
    # after which a third-party reader (rosbags) reads every message that survived the kill.
    r = subprocess.run([str(BIN / "drill_bag"), "reindex", str(bag)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert (bag / "metadata.yaml").exists() and (bag / "killed_0.mcap.unfinished").exists()
    from rosbags.highlevel import AnyReader
    with AnyReader([bag]) as reader:
        got = Counter(c.topic for c, _, _ in reader.messages())
        first_js = next(reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages()
                        if c.topic == JOINT_STATES)
    assert got == Counter(t for t, _, _ in ok)
    assert stamp(first_js) == stamps[0]
    assert info(bag)[2] == dict(got)
    r = subprocess.run([str(BIN / "drill_bag"), "reindex", str(bag)], capture_output=True, text=True)
    assert r.returncode == 2 and "nothing to reindex" in r.stderr, r.stderr


def test_max_bag_size_splits_the_bag_by_bytes(graph, node, tmp_path):
    bag = tmp_path / "sized"
    rec, _ = record_from_plant(graph, node, bag, JOINT_STATES, "--max-bag-size", "20000",
                               joint_states=2000)
    assert graph.stop(rec, signal.SIGINT) == 0, graph.log(1)
    import yaml
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    sizes = [(bag / f).stat().st_size for f in meta["relative_file_paths"]]
    assert len(sizes) >= 2, sizes
    # Every file but the last was closed at the first flush that found it past the limit.
    assert all(s >= 20000 for s in sizes[:-1]), sizes
    from rosbags.rosbag2 import Reader
    with Reader(bag) as r:
        assert sum(1 for _ in r.messages()) == meta["message_count"] >= 2000


def test_max_bag_duration_splits_the_bag_into_files_that_read_as_one(graph, node, tmp_path):
    bag = tmp_path / "split"
    rec, _ = record_from_plant(graph, node, bag, JOINT_STATES, "--max-bag-duration", "1.0",
                               joint_states=1200)  # > 2 s at 500 Hz wall: at least 3 files
    assert graph.stop(rec, signal.SIGINT) == 0, graph.log(1)
    import yaml
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    files = meta["files"]
    assert len(files) >= 3 and [f["path"] for f in files] == meta["relative_file_paths"]
    assert [f["path"] for f in files] == [f"split_{i}.mcap" for i in range(len(files))]
    assert all(f["duration"]["nanoseconds"] < 1_000_000_000 for f in files)
    for f in files:
        assert len(mcap_messages(bag / f["path"])) == f["message_count"] > 0
    from rosbags.rosbag2 import Reader
    with Reader(bag) as r:
        js = [t for _, t, _ in r.messages()]
    assert len(js) == sum(f["message_count"] for f in files) == meta["message_count"]
    assert js == sorted(js)


def test_play_replays_the_bag_into_the_spectrum_node_and_gives_the_same_spectra(graph, node, tmp_path):
    """Record plant and live spectra; replay only /joint_states into a fresh drill_spectrum: every
    spectrum whose window lies inside the bag comes out the same, at the same stamp."""
    from drill_msgs.msg import Spectrum
    from rclpy.qos import QoSProfile
    bag = tmp_path / "bag"
    spec_args = ["-p", "spectrum.window_length:=256", "-p", "spectrum.period:=0.5"]
    graph.start("drill_spectrum", *spec_args)
    rec, _ = record_from_plant(graph, node, bag, joint_states=2000)
    assert graph.stop(rec, signal.SIGINT) == 0, graph.log(2)
    for _, p in graph.procs[:2]:
        graph.stop(p)
    from mcap_ros2.reader import read_ros2_messages
    recorded = {}
    first_js = None
    for m in read_ros2_messages(str(bag / "bag_0.mcap")):
        if m.channel.topic == JOINT_STATES and first_js is None:
            first_js = stamp(m.ros_msg)
        if m.channel.topic == SPECTRUM_BIT_SPEED:
            recorded[stamp(m.ros_msg)] = m.ros_msg
    # Windows of 256 samples at 100 Hz: those that start after the bag's first sample.
    inside = {t: s for t, s in recorded.items() if t - 2.55 > first_js + 0.02}
    assert len(inside) >= 3, (first_js, sorted(recorded))

    graph.start("drill_spectrum", *spec_args)
    replayed = {}
    node.create_subscription(Spectrum, SPECTRUM_BIT_SPEED,
                             lambda s: replayed.__setitem__(stamp(s), s), QoSProfile(depth=100))
    player = graph.start_cmd("drill_bag", "play", str(bag), "--topics", JOINT_STATES,
                             "--rate", "2", "--wait-for-subscribers", "20")
    assert spin_until(node, lambda: player.poll() is not None, 60), graph.log(len(graph.procs) - 1)
    assert player.returncode == 0
    spin_until(node, lambda: max(replayed, default=0) >= max(inside), 10)
    # The first samples can reach the fresh spectrum node before it has discovered the player
    # (RustDDS drops them, as any DDS reader does before matching; `ros2 bag play` has the same
    # start-up loss). Every window it did receive whole must give the live spectrum exactly.
    common = sorted(set(inside) & set(replayed))
    assert len(common) >= 3 and common[-1] == max(inside), (sorted(inside), sorted(replayed))
    for t in common:
        live, again = inside[t], replayed[t]
        assert again.peak_frequency == live.peak_frequency and again.stick_slip_severity == live.stick_slip_severity
        assert list(again.magnitudes) == list(live.magnitudes)


def test_play_from_an_offset_for_a_duration_publishes_that_window_of_log_time(graph, node, tmp_path):
    """--start-offset and --playback-duration select by log time: what arrives is the bag's
    joint states logged in [start + 1 s, first played + 1 s], up to the last of them."""
    from rclpy.qos import QoSProfile
    from sensor_msgs.msg import JointState
    bag = tmp_path / "bag"
    rec, mcap = record_from_plant(graph, node, bag, joint_states=2000)  # ~4 s of log time
    assert graph.stop(rec, signal.SIGINT) == 0, graph.log(1)
    graph.stop(graph.procs[0][1])
    from mcap_ros2.reader import read_ros2_messages
    logged = [(m.log_time_ns, stamp(m.ros_msg)) for m in read_ros2_messages(str(mcap))
              if m.channel.topic == JOINT_STATES]
    import yaml
    start = yaml.safe_load((bag / "metadata.yaml").read_text())[
        "rosbag2_bagfile_information"]["starting_time"]["nanoseconds_since_epoch"]
    window = [(t, s) for t, s in logged if t >= start + 1_000_000_000]
    want = {s for t, s in window if t - window[0][0] <= 1_000_000_000}
    assert 200 < len(want) < len(logged) - 200, (len(want), len(logged))
    got = set()
    node.create_subscription(JointState, JOINT_STATES, lambda m: got.add(stamp(m)), QoSProfile(depth=5000))
    player = graph.start_cmd("drill_bag", "play", str(bag), "--topics", JOINT_STATES, "--start-offset", "1",
                             "--playback-duration", "1", "--wait-for-subscribers", "20")
    assert spin_until(node, lambda: player.poll() is not None, 60), graph.log(len(graph.procs) - 1)
    assert player.returncode == 0, graph.log(len(graph.procs) - 1)
    spin_until(node, lambda: max(want) in got, 10)
    assert got <= want, sorted(got - want)[:5]
    # The first few can precede discovery on the rclpy side (see the spectra test above).
    assert max(got) == max(want) and len(got) >= 0.9 * len(want), (len(got), len(want))


def test_play_refuses_a_missing_bag_and_bad_options(tmp_path):
    for args, expect in [(["play", str(tmp_path / "nope")], "nope"),
                         (["play", str(tmp_path), "--rate", "0"], "rate"),
                         (["play", str(tmp_path), "--start-offset", "-1"], "start-offset"),
                         (["play", str(tmp_path), "--playback-duration", "1e300"], "playback-duration")]:
        r = subprocess.run([str(BIN / "drill_bag"), *args], capture_output=True, text=True, timeout=30)
        assert r.returncode == 2 and expect in r.stderr, (args, r.stderr)


def test_a_full_disk_stops_the_recorder_with_the_reason_and_keeps_what_was_written(graph, node, tmp_path):
    """The recorder writes onto a 300 kB tmpfs (a mount namespace of its own) until the disk is
    full: it stops with the OS's reason, and the chunks it closed before stay readable, to
    `drill_bag info` and, after `drill_bag reindex`, to rosbags."""
    if subprocess.run(["unshare", "-m", "true"], capture_output=True).returncode != 0:
        import pytest
        pytest.skip("unshare -m is not permitted here: no small disk to fill")
    mnt, out = tmp_path / "tiny", tmp_path / "saved"
    mnt.mkdir()
    out.mkdir()
    graph.start("drill_plant", "--params-file", FIELD, "-p", "node.real_time_factor:=5.0")
    script = (f"mount -t tmpfs -o size=300k tmpfs {mnt} && {BIN / 'drill_bag'} record -o {mnt}/full "
              f"/joint_states /drill/torque_on_bit; rc=$?; cp -r {mnt}/full {out}/; exit $rc")
    log = tmp_path / "recorder.log"
    with log.open("w") as f:
        rec = subprocess.Popen(["unshare", "-m", "bash", "-c", script], stdout=f, stderr=subprocess.STDOUT)
    try:
        rc = rec.wait(90)  # ~300 kB of zstd chunks at 5x real time: well under a minute
    finally:
        if rec.poll() is None:
            rec.kill()
    text = log.read_text()
    assert rc == 2 and "No space left on device" in text, text
    bag = out / "full"
    code, info_text, counts = info(bag)
    assert code == 0 and counts.get(JOINT_STATES, 0) > 1000, info_text
    r = subprocess.run([str(BIN / "drill_bag"), "reindex", str(bag)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    from rosbags.rosbag2 import Reader
    with Reader(bag) as reader:
        stamps = [t for c, t, _ in reader.messages() if c.topic == JOINT_STATES]
    assert len(stamps) == counts[JOINT_STATES]
