//! Reading a bag back: its summary for `drill_bag info`, from `metadata.yaml` when the recorder
//! finished, else from the MCAP records themselves (a killed recorder leaves no metadata.yaml and
//! an MCAP file without summary, whose closed chunks still hold every message up to the last
//! flush), and the messages themselves.

use super::metadata::{MetadataFile, Qos};
use super::{BagError, TopicInfo};
use mcap::read::{MessageStream, Options, Summary};
use mcap::McapError;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, PartialEq)]
pub struct TopicSummary {
    pub name: String,
    pub type_name: String,
    pub count: u64,
    pub serialization_format: String,
}

#[derive(Debug, Clone, PartialEq)]
pub struct BagInfo {
    /// File names relative to the bag, and their sizes in bytes.
    pub files: Vec<(String, u64)>,
    pub storage_id: String,
    pub ros_distro: String,
    pub start_ns: u64,
    pub duration_ns: u64,
    pub message_count: u64,
    pub topics: Vec<TopicSummary>,
    /// Set when the summary was rebuilt from unfinished MCAP files: what was found, for the user.
    pub recovered: Option<String>,
}

/// One message as stored.
#[derive(Debug, Clone, PartialEq)]
pub struct StoredMessage {
    pub topic: String,
    pub type_name: String,
    pub log_ns: u64,
    pub publish_ns: u64,
    pub data: Vec<u8>,
}

/// The summary of the bag in `dir`.
pub fn info(dir: &Path) -> Result<BagInfo, BagError> {
    let yaml = dir.join("metadata.yaml");
    if yaml.exists() {
        from_metadata(dir, &yaml)
    } else {
        from_mcap_files(dir)
    }
}

fn from_metadata(dir: &Path, yaml: &Path) -> Result<BagInfo, BagError> {
    let text = std::fs::read_to_string(yaml).map_err(|e| BagError::at(yaml, e))?;
    let m = MetadataFile::from_yaml(&text)
        .map_err(|e| BagError::at(yaml, e))?
        .rosbag2_bagfile_information;
    let mut files = Vec::new();
    for rel in &m.relative_file_paths {
        let path = dir.join(rel);
        let bytes = map_file(&path)?;
        // metadata.yaml is written after the MCAP file is finished, so a file without its
        // summary here was damaged afterwards, not cut short by a crash.
        Summary::read(&bytes)
            .map_err(|e| BagError::at(&path, format!("corrupt or truncated MCAP file: {e}")))?
            .ok_or_else(|| BagError::at(&path, "MCAP file has no summary section"))?;
        files.push((rel.clone(), bytes.len() as u64));
    }
    Ok(BagInfo {
        files,
        storage_id: m.storage_identifier,
        ros_distro: m.ros_distro,
        start_ns: m.starting_time.nanoseconds_since_epoch,
        duration_ns: m.duration.nanoseconds,
        message_count: m.message_count,
        topics: m
            .topics_with_message_count
            .into_iter()
            .map(|t| TopicSummary {
                name: t.topic_metadata.name,
                type_name: t.topic_metadata.type_name,
                count: t.message_count,
                serialization_format: t.topic_metadata.serialization_format,
            })
            .collect(),
        recovered: None,
    })
}

/// A finished bag file, mapped: reading its summary touches only the pages at its end.
fn map_file(path: &Path) -> Result<memmap2::Mmap, BagError> {
    let file = std::fs::File::open(path).map_err(|e| BagError::at(path, e))?;
    // SAFETY: a file that metadata.yaml lists is finished and nothing writes it any more; a
    // file truncated while mapped would fault, which no recorder of ours does to a finished
    // bag (a split starts a new file).
    unsafe { memmap2::Mmap::map(&file) }.map_err(|e| BagError::at(path, e))
}

pub(super) fn mcap_files(dir: &Path) -> Result<Vec<PathBuf>, BagError> {
    let mut out: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| BagError::at(dir, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "mcap"))
        .collect();
    // rosbag2's order: NAME_2.mcap before NAME_10.mcap.
    out.sort_by_key(|p| {
        let stem = p
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let index = stem
            .rsplit_once('_')
            .and_then(|(_, n)| n.parse::<u64>().ok());
        (index.is_none(), index, stem)
    });
    if out.is_empty() {
        return Err(BagError::at(
            dir,
            "not a bag: neither metadata.yaml nor any .mcap file",
        ));
    }
    Ok(out)
}

fn from_mcap_files(dir: &Path) -> Result<BagInfo, BagError> {
    let mut files = Vec::new();
    let mut topics: BTreeMap<String, TopicSummary> = BTreeMap::new();
    let (mut first, mut last) = (u64::MAX, 0u64);
    let mut notes = Vec::new();
    for path in mcap_files(dir)? {
        let rel = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let messages = read_mcap(&path)?;
        if !messages.complete {
            notes.push(format!(
                "{rel} was not finished (recorder killed?): {} messages in its closed chunks",
                messages.messages.len()
            ));
        }
        files.push((rel, messages.size));
        for m in messages.messages {
            first = first.min(m.log_ns);
            last = last.max(m.log_ns);
            topics
                .entry(m.topic.clone())
                .or_insert_with(|| TopicSummary {
                    name: m.topic,
                    type_name: m.type_name,
                    count: 0,
                    serialization_format: "cdr".into(),
                })
                .count += 1;
        }
    }
    let count = topics.values().map(|t| t.count).sum();
    Ok(BagInfo {
        files,
        storage_id: "mcap".into(),
        ros_distro: "jazzy".into(),
        start_ns: if count > 0 { first } else { 0 },
        duration_ns: last.saturating_sub(if count > 0 { first } else { 0 }),
        message_count: count,
        topics: topics.into_values().collect(),
        recovered: Some(if notes.is_empty() {
            "no metadata.yaml: summary rebuilt from the MCAP files".into()
        } else {
            format!("no metadata.yaml: {}", notes.join("; "))
        }),
    })
}

/// The messages of one MCAP file, in file order.
pub struct McapContents {
    pub messages: Vec<StoredMessage>,
    /// Each topic's channel as the file describes it (schema, QoS, type hash), in order of its
    /// first message: what a rewrite of the file needs.
    pub topics: Vec<TopicInfo>,
    /// False when the file ends in the middle of a record (no footer): a writer that was killed.
    pub complete: bool,
    pub size: u64,
}

/// Reads every message of an MCAP file. A file that was never finished (no footer: the writer
/// was killed) yields the messages of its closed chunks; any other damage (bad magic, a chunk
/// that does not decompress or fails its CRC, a finished file cut short) is an error naming the
/// file.
pub fn read_mcap(path: &Path) -> Result<McapContents, BagError> {
    let bytes = std::fs::read(path).map_err(|e| BagError::at(path, e))?;
    let finished = mcap::read::footer(&bytes).is_ok();
    // The mcap writer starts each chunk with a placeholder record length of all ones and patches
    // it when the chunk closes, so in an unfinished file the last such record is the open chunk:
    // what was not flushed yet. Reading stops there.
    let end = if finished {
        bytes.len()
    } else {
        open_chunk(&bytes).unwrap_or(bytes.len())
    };
    let stream = MessageStream::new_with_options(&bytes[..end], Options::ValidateChunkCrcs.into())
        .map_err(|e| BagError::at(path, format!("not an MCAP file: {e}")))?;
    let mut messages = Vec::new();
    let mut topics: Vec<TopicInfo> = Vec::new();
    for m in stream {
        match m {
            Ok(m) => {
                if !topics.iter().any(|t| t.name == m.channel.topic) {
                    topics.push(topic_info(&m.channel));
                }
                messages.push(StoredMessage {
                    topic: m.channel.topic.clone(),
                    type_name: m
                        .channel
                        .schema
                        .as_ref()
                        .map(|s| s.name.clone())
                        .unwrap_or_default(),
                    log_ns: m.log_time,
                    publish_ns: m.publish_time,
                    data: m.data.into_owned(),
                })
            }
            Err(McapError::UnexpectedEof) if !finished => break,
            Err(McapError::BadMagic) if messages.is_empty() => {
                return Err(BagError::at(path, "not an MCAP file (bad magic)"))
            }
            Err(e) => {
                return Err(BagError::at(
                    path,
                    format!("corrupt MCAP file after {} messages: {e}", messages.len()),
                ))
            }
        }
    }
    Ok(McapContents {
        messages,
        topics,
        complete: finished,
        size: bytes.len() as u64,
    })
}

/// A channel of ours read back: the `ros2` profile's schema and channel metadata.
fn topic_info(c: &mcap::Channel) -> TopicInfo {
    let (type_name, definition) = c.schema.as_ref().map_or_else(Default::default, |s| {
        (
            s.name.clone(),
            String::from_utf8_lossy(&s.data).into_owned(),
        )
    });
    // A channel without readable QoS gets what our stream endpoints offer (ros::qos::stream),
    // so a replay still matches them.
    let qos = c
        .metadata
        .get("offered_qos_profiles")
        .and_then(|y| serde_norway::from_str::<Vec<Qos>>(y).ok())
        .unwrap_or_else(|| vec![Qos::reliable(1000, false)]);
    TopicInfo {
        name: c.topic.clone(),
        type_name,
        type_hash: c
            .metadata
            .get("topic_type_hash")
            .cloned()
            .unwrap_or_default(),
        definition,
        qos,
    }
}

/// Offset of the last chunk record whose length is still the writer's placeholder.
fn open_chunk(bytes: &[u8]) -> Option<usize> {
    const PLACEHOLDER: [u8; 9] = [0x06, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff];
    bytes
        .windows(PLACEHOLDER.len())
        .rposition(|w| w == PLACEHOLDER)
}
