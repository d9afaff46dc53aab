//! The streaming reader against the whole-file reader: the same messages in the same order as a
//! stable sort by log time, in memory bounded by a chunk, and damage reported after everything
//! that comes before it.

use super::*;
use mcap::records::{ChunkIndex, MessageHeader};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// An MCAP file of small chunks with two topics, written in arrival order: `/late` arrives
/// `lag_ns` after its log time, so consecutive chunks overlap in log time.
fn write_file(path: &Path, start_ns: u64, n: u64, lag_ns: u64) {
    let file = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    let mut w = mcap::WriteOptions::new()
        .profile("ros2")
        .chunk_size(Some(2048))
        .create(file)
        .unwrap();
    let schema = w
        .add_schema("std_msgs/msg/Float64", "ros2msg", b"float64 data")
        .unwrap();
    let on_time = w
        .add_channel(schema, "/on_time", "cdr", &BTreeMap::new())
        .unwrap();
    let late = w
        .add_channel(schema, "/late", "cdr", &BTreeMap::new())
        .unwrap();
    for i in 0..n {
        let t = start_ns + i * 1_000_000;
        for (ch, log) in [(on_time, t), (late, t.saturating_sub(lag_ns))] {
            let header = MessageHeader {
                channel_id: ch,
                sequence: i as u32,
                log_time: log,
                publish_time: log,
            };
            // `/late` shares its log time with an earlier `/on_time`: ties keep file order.
            let data = (i * 2 + u64::from(ch)).to_le_bytes();
            w.write_to_known_channel(&header, &data).unwrap();
        }
    }
    w.finish().unwrap();
}

/// What `play` did before streaming: every file's messages, then a stable sort by log time.
fn sorted_whole(files: &[PathBuf], topics: &[String]) -> Vec<StoredMessage> {
    let mut all: Vec<StoredMessage> = files
        .iter()
        .flat_map(|f| read_mcap(f).unwrap().messages)
        .filter(|m| topics.is_empty() || topics.contains(&m.topic))
        .collect();
    all.sort_by_key(|m| m.log_ns);
    all
}

/// The chunk indexes of a finished file's summary.
fn chunk_indexes(path: &Path) -> Vec<ChunkIndex> {
    let bytes = std::fs::read(path).unwrap();
    mcap::Summary::read(&bytes).unwrap().unwrap().chunk_indexes
}

/// Flips a byte in the middle of the chunk's compressed data.
fn damage(path: &Path, chunk: &ChunkIndex) {
    let mut bytes = std::fs::read(path).unwrap();
    bytes[(chunk.chunk_start_offset + chunk.chunk_length / 2) as usize] ^= 0x55;
    std::fs::write(path, &bytes).unwrap();
}

fn two_overlapping_files(dir: &Path) -> Vec<PathBuf> {
    let files = vec![dir.join("b_0.mcap"), dir.join("b_1.mcap")];
    write_file(&files[0], 1_000_000_000, 3000, 7_000_000);
    // The second file starts before the first one ends (a split with late messages).
    write_file(&files[1], 3_990_000_000, 2000, 3_000_000);
    files
}

#[test]
fn a_stream_is_the_stable_sort_of_every_file_in_bounded_memory() {
    let tmp = tempfile::tempdir().unwrap();
    let files = two_overlapping_files(tmp.path());
    for topics in [vec![], vec!["/late".to_string()]] {
        let want = sorted_whole(&files, &topics);
        let mut s = messages(&files, &topics).unwrap();
        let got: Vec<StoredMessage> = s.by_ref().map(Result::unwrap).collect();
        assert_eq!(got.len(), want.len());
        assert!(got == want, "order differs from a stable sort by log time");
        // Each chunk of 2 KiB holds about 100 of these messages; the 10,000 never all at once.
        let chunks = chunk_indexes(&files[0]).len();
        assert!(chunks > 20, "{chunks} chunks: the test needs many");
        assert!(
            s.peak_buffered() < 600,
            "{} messages buffered at once of {}",
            s.peak_buffered(),
            want.len()
        );
    }
}

#[test]
fn a_damaged_chunk_ends_the_stream_after_what_comes_before_it() {
    let tmp = tempfile::tempdir().unwrap();
    let files = two_overlapping_files(tmp.path());
    let chunks = chunk_indexes(&files[0]);
    let chunk = &chunks[chunks.len() / 2];
    damage(&files[0], chunk);

    let mut got = Vec::new();
    let mut error = None;
    for m in messages(&files, &[]).unwrap() {
        match m {
            Ok(m) => got.push(m),
            Err(e) => error = Some(e),
        }
    }
    let e = error.expect("the damaged chunk is an error");
    assert!(
        e.0.contains("b_0.mcap") && e.0.contains(&format!("byte {}", chunk.chunk_start_offset)),
        "{e}"
    );
    assert!(!got.is_empty(), "messages before the damage are delivered");
    assert!(got.iter().all(|m| m.log_ns <= chunk.message_start_time));
    let want = sorted_whole(&[files[1].clone()], &[]);
    let before: Vec<_> = want
        .iter()
        .filter(|m| m.log_ns < chunk.message_start_time)
        .collect();
    assert!(
        before.iter().all(|m| got.contains(m)),
        "the other file's earlier messages"
    );
}

#[test]
fn an_index_past_the_end_of_the_file_is_refused_before_allocating() {
    let tmp = tempfile::tempdir().unwrap();
    let files = two_overlapping_files(tmp.path());
    let bytes = std::fs::read(&files[0]).unwrap();
    let first = &chunk_indexes(&files[0])[0];
    // The chunk index record repeats the chunk's offset and length; make the length absurd.
    // Its layout: start time, end time, offset, length (little-endian u64s).
    let mut needle = Vec::new();
    needle.extend_from_slice(&first.message_start_time.to_le_bytes());
    needle.extend_from_slice(&first.message_end_time.to_le_bytes());
    needle.extend_from_slice(&first.chunk_start_offset.to_le_bytes());
    let at = bytes
        .windows(needle.len())
        .rposition(|w| w == needle.as_slice())
        .expect("the chunk index in the summary");
    let mut bad = bytes.clone();
    bad[at + 24..at + 32].copy_from_slice(&(1u64 << 60).to_le_bytes());
    std::fs::write(&files[0], &bad).unwrap();
    // The summary still parses, so the absurd length reaches the stream.
    let e = match messages(&files[..1], &[]).unwrap().next() {
        Some(Err(e)) => e,
        other => panic!("expected an error, got {other:?}"),
    };
    assert!(
        e.0.contains("b_0.mcap") && e.0.contains(&format!("byte {}", first.chunk_start_offset)),
        "{e}"
    );
    assert!(e.0.contains("past the end"), "{e}");
}

#[test]
fn an_empty_file_is_an_error_that_names_it() {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("e_0.mcap");
    std::fs::write(&path, b"").unwrap();
    let e = messages(&[path], &[]).err().expect("an error");
    assert!(e.0.contains("e_0.mcap") && e.0.contains("empty"), "{e}");
}

#[test]
fn an_unfinished_file_is_read_whole_in_order() {
    let tmp = tempfile::tempdir().unwrap();
    let files = two_overlapping_files(tmp.path());
    let bytes = std::fs::read(&files[1]).unwrap();
    // Without its footer the file has no usable summary: read like a killed recorder's.
    std::fs::write(&files[1], &bytes[..bytes.len() - 40]).unwrap();
    let want = sorted_whole(&files, &[]);
    let got: Vec<StoredMessage> = messages(&files, &[]).unwrap().map(Result::unwrap).collect();
    assert!(got == want);
}

#[test]
fn a_stream_from_a_time_skips_what_comes_before_it_unread() {
    let tmp = tempfile::tempdir().unwrap();
    let files = two_overlapping_files(tmp.path());
    let from = 2_500_000_000;
    let want: Vec<StoredMessage> = sorted_whole(&files, &[])
        .into_iter()
        .filter(|m| m.log_ns >= from)
        .collect();
    let mut s = messages_from(&files, &[], from).unwrap();
    let got: Vec<StoredMessage> = s.by_ref().map(Result::unwrap).collect();
    assert!(!want.is_empty() && got == want);
    // The chunks before `from` were not read: what was buffered never exceeded what follows it.
    assert!(s.peak_buffered() < 600, "{}", s.peak_buffered());
    // Damage before the start is never seen.
    let early = &chunk_indexes(&files[0])[1];
    assert!(early.message_end_time < from);
    damage(&files[0], early);
    let again: Vec<StoredMessage> = messages_from(&files, &[], from)
        .unwrap()
        .map(Result::unwrap)
        .collect();
    assert!(again == want);
}
