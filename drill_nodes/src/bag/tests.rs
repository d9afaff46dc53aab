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
    let qos: Vec<Qos> = serde_yaml::from_str(&ch.metadata["offered_qos_profiles"]).unwrap();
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
