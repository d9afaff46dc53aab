//! Round trips through the writer and both readers (metadata.yaml, bare MCAP), and the damage a
//! reader must name instead of panicking on.

use super::metadata::{MetadataFile, Qos};
use super::*;
use drill_msgs::builtin_interfaces::msg::Time;
use drill_msgs::sensor_msgs::msg::JointState;
use drill_msgs::std_msgs::msg::{Float64, Header};
use drill_msgs::RosMessage;
use std::path::Path;

const T0: u64 = 1_765_757_419_000_000_000;

fn joint_state(i: u32) -> JointState {
    JointState {
        header: Header {
            stamp: Time {
                sec: 0,
                nanosec: i * 10_000_000,
            },
            frame_id: String::new(),
        },
        name: vec!["top_drive_joint".into(), "bit_joint".into()],
        position: vec![f64::from(i), 0.5],
        velocity: vec![6.0, 5.9],
        effort: vec![1.0, 2.0],
    }
}

/// Three JointStates and two Float64s, 10 ms apart in log time.
fn write_bag(dir: &Path) -> BagWriter {
    fill(BagWriter::create(dir).unwrap())
}

fn fill(mut w: BagWriter) -> BagWriter {
    let js = w
        .add_topic(TopicInfo::of::<JointState>(
            "/joint_states",
            vec![Qos::reliable(10, false)],
        ))
        .unwrap();
    let f = w
        .add_topic(TopicInfo::of::<Float64>(
            "/drill/weight_on_bit",
            vec![Qos::reliable(10, false)],
        ))
        .unwrap();
    for i in 0..3u32 {
        let m = joint_state(i);
        let log = T0 + u64::from(i) * 20_000_000;
        w.write(js, log, m.header.stamp.as_nanos(), &drill_msgs::to_cdr(&m))
            .unwrap();
        if i < 2 {
            let m = Float64 {
                data: 100.0 * f64::from(i),
            };
            w.write(
                f,
                log + 10_000_000,
                log + 10_000_000,
                &drill_msgs::to_cdr(&m),
            )
            .unwrap();
        }
    }
    w
}

#[test]
fn a_finished_bag_round_trips_messages_and_metadata() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run1");
    let meta = write_bag(&dir).finish().unwrap();
    let m = &meta.rosbag2_bagfile_information;
    assert_eq!((m.version, m.message_count), (9, 5));
    assert_eq!(m.relative_file_paths, vec!["run1_0.mcap"]);
    assert_eq!(m.starting_time.nanoseconds_since_epoch, T0);
    assert_eq!(m.duration.nanoseconds, 40_000_000);
    let t = &m.topics_with_message_count[0];
    assert_eq!(t.topic_metadata.type_name, "sensor_msgs/msg/JointState");
    assert_eq!(
        t.topic_metadata.type_description_hash,
        JointState::TYPE_HASH
    );
    assert_eq!(t.message_count, 3);

    // metadata.yaml on disk is what finish returned, with rosbag2's key names.
    let text = std::fs::read_to_string(dir.join("metadata.yaml")).unwrap();
    assert!(text.starts_with("rosbag2_bagfile_information:\n  version: 9\n"));
    assert!(text.contains("type: sensor_msgs/msg/JointState"));
    assert!(text.contains("history: keep_last"));
    assert_eq!(MetadataFile::from_yaml(&text).unwrap(), meta);

    let c = read_mcap(&dir.join("run1_0.mcap")).unwrap();
    assert!(c.complete);
    assert_eq!(c.messages.len(), 5);
    let js: Vec<_> = c
        .messages
        .iter()
        .filter(|m| m.topic == "/joint_states")
        .collect();
    assert_eq!(js.len(), 3);
    for (i, m) in js.iter().enumerate() {
        assert_eq!(m.type_name, "sensor_msgs/msg/JointState");
        assert_eq!(m.publish_ns, i as u64 * 10_000_000);
        let back: JointState = drill_msgs::from_cdr(&m.data).unwrap();
        assert_eq!(back, joint_state(i as u32));
    }

    let i = info(&dir).unwrap();
    assert_eq!(i.message_count, 5);
    assert!(i.recovered.is_none());
    let text = format::info_text(&i);
    assert!(text.contains("Files:             run1_0.mcap\n"), "{text}");
    assert!(text.contains(
        "Topic: /drill/weight_on_bit | Type: std_msgs/msg/Float64 | Count: 2 | Serialization Format: cdr"
    ));
}

#[test]
fn the_mcap_file_has_the_ros2_profile_schema_and_channel_metadata() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("b");
    write_bag(&dir).finish().unwrap();
    let bytes = std::fs::read(dir.join("b_0.mcap")).unwrap();
    let s = mcap::read::Summary::read(&bytes).unwrap().unwrap();
    let ch = s
        .channels
        .values()
        .find(|c| c.topic == "/joint_states")
        .unwrap();
    assert_eq!(ch.message_encoding, "cdr");
    let schema = ch.schema.as_ref().unwrap();
    assert_eq!(schema.encoding, "ros2msg");
    assert_eq!(&schema.data[..], JointState::DEFINITION.as_bytes());
    assert_eq!(ch.metadata["topic_type_hash"], JointState::TYPE_HASH);
    let qos: Vec<Qos> = serde_norway::from_str(&ch.metadata["offered_qos_profiles"]).unwrap();
    assert_eq!(qos, vec![Qos::reliable(10, false)]);
    assert_eq!(s.stats.unwrap().message_count, 5);
    assert!(s.chunk_indexes.iter().all(|c| c.compression == "zstd"));
}

#[test]
fn an_existing_output_folder_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let e = BagWriter::create(tmp.path()).err().unwrap();
    assert!(e.0.contains("already exists"), "{e}");
}

#[test]
fn an_unfinished_bag_reads_back_to_its_last_flush() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("killed");
    let mut w = write_bag(&dir);
    std::thread::sleep(writer::FLUSH_PERIOD);
    w.flush_if_due().unwrap();
    // One more message after the flush sits in the open chunk, as at a kill -9.
    let m = joint_state(9);
    w.write(0, T0 + 1_000_000_000, 0, &drill_msgs::to_cdr(&m))
        .unwrap();
    let path = w.file_path();
    let on_disk = std::fs::read(&path).unwrap();
    std::mem::forget(w); // no finish, no Drop: what a killed process leaves
    std::fs::write(&path, &on_disk).unwrap();

    let c = read_mcap(&path).unwrap();
    assert!(!c.complete);
    assert_eq!(c.messages.len(), 5);
    let i = info(&dir).unwrap();
    assert_eq!(i.message_count, 5);
    let counts: Vec<_> = i
        .topics
        .iter()
        .map(|t| (t.name.as_str(), t.count))
        .collect();
    assert_eq!(counts, [("/drill/weight_on_bit", 2), ("/joint_states", 3)]);
    assert!(i.recovered.unwrap().contains("was not finished"));
}

#[test]
fn damaged_files_are_errors_that_name_the_file() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("d");
    write_bag(&dir).finish().unwrap();
    let path = dir.join("d_0.mcap");
    let good = std::fs::read(&path).unwrap();

    // Finished (metadata.yaml written) but cut short afterwards.
    std::fs::write(&path, &good[..good.len() / 2]).unwrap();
    let e = info(&dir).unwrap_err();
    assert!(e.0.contains("d_0.mcap") && e.0.contains("truncated"), "{e}");

    // Not an MCAP file at all.
    std::fs::remove_file(dir.join("metadata.yaml")).unwrap();
    std::fs::write(&path, b"hello, not a bag").unwrap();
    let e = info(&dir).unwrap_err();
    assert!(
        e.0.contains("d_0.mcap") && e.0.contains("not an MCAP"),
        "{e}"
    );

    // A flipped byte inside the compressed chunk.
    let mut bad = good.clone();
    let mid = bad.len() / 3;
    bad[mid] ^= 0xff;
    std::fs::write(&path, &bad).unwrap();
    let e = info(&dir).unwrap_err();
    assert!(e.0.contains("d_0.mcap") && e.0.contains("corrupt"), "{e}");

    // A bad metadata.yaml names itself.
    std::fs::write(dir.join("metadata.yaml"), "rosbag2_bagfile_information: [").unwrap();
    let e = info(&dir).unwrap_err();
    assert!(e.0.contains("metadata.yaml"), "{e}");
}

#[test]
fn a_bag_split_by_duration_lists_every_file_and_reads_whole() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("s");
    // Messages at 0, 10, 20, 30 and 40 ms after T0; a new file every 25 ms of log time.
    let w = fill(
        BagWriter::create(&dir)
            .unwrap()
            .split_every(std::time::Duration::from_millis(25)),
    );
    let m = w.finish().unwrap().rosbag2_bagfile_information;
    assert_eq!(m.relative_file_paths, ["s_0.mcap", "s_1.mcap"]);
    let per_file: Vec<u64> = m.files.iter().map(|f| f.message_count).collect();
    assert_eq!(per_file, [3, 2]);
    assert_eq!(
        m.files[1].starting_time.nanoseconds_since_epoch,
        T0 + 30_000_000
    );
    assert_eq!(m.message_count, 5);
    let in_files: usize = m
        .relative_file_paths
        .iter()
        .map(|f| read_mcap(&dir.join(f)).unwrap().messages.len())
        .sum();
    assert_eq!(in_files, 5);
    let i = info(&dir).unwrap();
    assert_eq!(i.files.len(), 2);
    std::fs::remove_file(dir.join("metadata.yaml")).unwrap();
    assert_eq!(info(&dir).unwrap().message_count, 5);
}

/// A bag as a kill -9 leaves it: closed chunks up to the last flush, then an open one.
fn killed_bag(dir: &Path, split: Option<std::time::Duration>) -> Vec<Vec<u8>> {
    let mut w = BagWriter::create(dir).unwrap();
    if let Some(d) = split {
        w = w.split_every(d);
    }
    let mut w = fill(w);
    std::thread::sleep(writer::FLUSH_PERIOD);
    w.flush_if_due().unwrap();
    w.write(
        0,
        T0 + 1_000_000_000,
        0,
        &drill_msgs::to_cdr(&joint_state(9)),
    )
    .unwrap();
    let files: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    let on_disk: Vec<_> = files.iter().map(|p| std::fs::read(p).unwrap()).collect();
    std::mem::forget(w);
    for (p, b) in files.iter().zip(&on_disk) {
        std::fs::write(p, b).unwrap();
    }
    on_disk
}

#[test]
fn reindex_finishes_a_killed_bag_and_keeps_the_original() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("killed");
    let original = killed_bag(&dir, None);
    let r = reindex(&dir).unwrap();
    assert_eq!(r.files, [("killed_0.mcap".to_string(), 5)]);
    assert_eq!(r.messages, 5);
    // The original bytes are kept, untouched.
    assert_eq!(
        std::fs::read(dir.join("killed_0.mcap.unfinished")).unwrap(),
        original[0]
    );
    // Now a finished bag: metadata.yaml, a complete file with its summary, same messages.
    let i = info(&dir).unwrap();
    assert!(i.recovered.is_none());
    assert_eq!(i.message_count, 5);
    let c = read_mcap(&dir.join("killed_0.mcap")).unwrap();
    assert!(c.complete);
    assert_eq!(c.messages.len(), 5);
    assert_eq!(
        c.messages[0].data,
        drill_msgs::to_cdr(&joint_state(0)),
        "message bytes survive the rewrite"
    );
    assert_eq!(c.topics[0].type_name, "sensor_msgs/msg/JointState");
    assert_eq!(c.topics[0].qos, vec![Qos::reliable(10, false)]);
    assert_eq!(c.topics[0].type_hash, JointState::TYPE_HASH);
    assert!(!dir.join(".reindex").exists());
    // A second reindex refuses and changes nothing.
    let e = reindex(&dir).unwrap_err();
    assert!(e.0.contains("nothing to reindex"), "{e}");
}

#[test]
fn reindex_keeps_the_files_of_a_split_bag_in_order() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("s");
    killed_bag(&dir, Some(std::time::Duration::from_millis(25)));
    let r = reindex(&dir).unwrap();
    let names: Vec<_> = r.files.iter().map(|(n, _)| n.as_str()).collect();
    // s_0 and s_1 were finished at their splits; the message 1 s later opened s_2 and was
    // still in its open chunk at the kill, so s_2 comes back empty.
    assert_eq!(names, ["s_0.mcap", "s_1.mcap", "s_2.mcap"]);
    let counts: Vec<_> = r.files.iter().map(|(_, n)| *n).collect();
    assert_eq!(counts, [3, 2, 0]);
    assert_eq!(r.messages, 5);
    let m = info(&dir).unwrap();
    assert_eq!(m.files.len(), 3);
}

#[test]
fn reindex_of_a_damaged_bag_is_an_error_that_moves_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("d");
    killed_bag(&dir, None);
    std::fs::write(dir.join("d_0.mcap"), b"not a bag at all").unwrap();
    let e = reindex(&dir).unwrap_err();
    assert!(e.0.contains("d_0.mcap"), "{e}");
    assert!(dir.join("d_0.mcap").exists() && !dir.join("metadata.yaml").exists());
}

#[test]
fn a_bag_split_by_size_starts_a_new_file_after_a_flush_past_the_limit() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("b");
    let mut w = BagWriter::create(&dir).unwrap().split_at_size(1);
    let js = w
        .add_topic(TopicInfo::of::<JointState>(
            "/joint_states",
            vec![Qos::reliable(10, false)],
        ))
        .unwrap();
    for i in 0..2u32 {
        w.write(
            js,
            T0 + u64::from(i),
            0,
            &drill_msgs::to_cdr(&joint_state(i)),
        )
        .unwrap();
        std::thread::sleep(writer::FLUSH_PERIOD);
        w.flush_if_due().unwrap();
    }
    let m = w.finish().unwrap().rosbag2_bagfile_information;
    // Each flush found the file past 1 byte, so each message has a file of its own, and the
    // file opened by the last flush is listed though empty, as rosbag2 does.
    assert_eq!(m.relative_file_paths, ["b_0.mcap", "b_1.mcap", "b_2.mcap"]);
    let per_file: Vec<u64> = m.files.iter().map(|f| f.message_count).collect();
    assert_eq!(per_file, [1, 1, 0]);
}
