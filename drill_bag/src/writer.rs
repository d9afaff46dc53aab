//! Writes one rosbag2 bag directory: `NAME_0.mcap` (then `NAME_1.mcap`... when split by
//! duration) with the `ros2` profile, then `metadata.yaml` on [`BagWriter::finish`]. Chunks are closed by [`BagWriter::flush_if_due`] at least every
//! [`FLUSH_PERIOD`], so a recorder killed without finishing loses at most that much.

use super::metadata::{
    qos_yaml, BagMetadata, FileInfo, MetadataFile, Nanos, Qos, SinceEpoch, TopicCount,
    TopicMetadata, VERSION,
};
use super::BagError;
use mcap::records::MessageHeader;
use mcap::{Compression, WriteOptions, Writer};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Half the one second the bag promises to lose at most: a chunk closed on time still has to
/// reach the file.
pub const FLUSH_PERIOD: Duration = Duration::from_millis(500);

/// What a channel needs: the topic and its type as rosbag2 names and describes it.
#[derive(Debug, Clone)]
pub struct TopicInfo {
    pub name: String,
    /// `pkg/msg/Type`.
    pub type_name: String,
    pub type_hash: String,
    /// The full `ros2msg` definition, dependencies included.
    pub definition: String,
    pub qos: Vec<Qos>,
}

impl TopicInfo {
    pub fn of<T: drill_msgs::RosMessage>(name: &str, qos: Vec<Qos>) -> Self {
        Self {
            name: name.to_string(),
            type_name: T::TYPE_NAME.to_string(),
            type_hash: T::TYPE_HASH.to_string(),
            definition: T::DEFINITION.to_string(),
            qos,
        }
    }
}

struct Channel {
    id: u16,
    topic: TopicInfo,
    count: u64,
    sequence: u32,
}

/// What one file of the bag holds, for its `files` entry in metadata.yaml.
struct FileStats {
    name: String,
    first_ns: Option<u64>,
    last_ns: u64,
    count: u64,
}

impl FileStats {
    fn new(name: String) -> Self {
        Self {
            name,
            first_ns: None,
            last_ns: 0,
            count: 0,
        }
    }
}

pub struct BagWriter {
    dir: PathBuf,
    base: String,
    /// Every file so far; the last is the one open in `mcap`.
    files: Vec<FileStats>,
    mcap: Writer<BufWriter<File>>,
    channels: Vec<Channel>,
    /// `--max-bag-duration`: a new file once the open one spans this much log time.
    split_ns: Option<u64>,
    /// `--max-bag-size`: a new file once the open one holds this many bytes on disk.
    split_bytes: Option<u64>,
    last_flush: Instant,
    unflushed: bool,
}

fn open_mcap(path: &Path) -> Result<Writer<BufWriter<File>>, BagError> {
    let file = File::create(path).map_err(|e| BagError::at(path, e))?;
    WriteOptions::new()
        .profile("ros2")
        .library(concat!("drill_bag ", env!("CARGO_PKG_VERSION")))
        .compression(Some(Compression::Zstd))
        // One thread: the recorder shares two cores with the graph it records.
        .compression_threads(0)
        .create(BufWriter::new(file))
        .map_err(|e| BagError::at(path, e))
}

/// Ends an MCAP file and hands it to the OS (mcap's finish leaves the summary in the BufWriter).
fn close_mcap(mut w: Writer<BufWriter<File>>, path: &Path) -> Result<(), BagError> {
    w.finish().map_err(|e| BagError::chain(path, &e))?;
    w.into_inner()
        .into_inner()
        .map_err(|e| BagError::at(path, e.into_error()))?
        .sync_all()
        .map_err(|e| BagError::at(path, e))
}

fn add_channel(
    w: &mut Writer<BufWriter<File>>,
    path: &Path,
    topic: &TopicInfo,
) -> Result<u16, BagError> {
    let schema = w
        .add_schema(&topic.type_name, "ros2msg", topic.definition.as_bytes())
        .map_err(|e| BagError::at(path, e))?;
    let metadata = BTreeMap::from([
        ("offered_qos_profiles".to_string(), qos_yaml(&topic.qos)),
        ("topic_type_hash".to_string(), topic.type_hash.clone()),
    ]);
    w.add_channel(schema, &topic.name, "cdr", &metadata)
        .map_err(|e| BagError::at(path, e))
}

impl BagWriter {
    /// Creates `dir` (which must not exist, as with `ros2 bag record -o`) and its first file,
    /// named like rosbag2's: `<dir name>_0.mcap`.
    pub fn create(dir: &Path) -> Result<Self, BagError> {
        if dir.exists() {
            return Err(BagError::at(dir, "output folder already exists"));
        }
        std::fs::create_dir_all(dir).map_err(|e| BagError::at(dir, e))?;
        let base = dir
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "bag".into());
        let name = format!("{base}_0.mcap");
        let mcap = open_mcap(&dir.join(&name))?;
        Ok(Self {
            dir: dir.to_path_buf(),
            base,
            files: vec![FileStats::new(name)],
            mcap,
            channels: Vec::new(),
            split_ns: None,
            split_bytes: None,
            last_flush: Instant::now(),
            unflushed: false,
        })
    }

    /// Starts a new file whenever the open one spans `max` of log time (`--max-bag-duration`).
    pub fn split_every(mut self, max: Duration) -> Self {
        self.split_ns = Some(max.as_nanos() as u64).filter(|&n| n > 0);
        self
    }

    /// Starts a new file once the open one holds `max` bytes (`--max-bag-size`). The size is
    /// checked when a chunk is flushed (every [`FLUSH_PERIOD`]), so a file ends at most one
    /// chunk past `max`; rosbag2's MCAP storage is chunk-granular the same way.
    pub fn split_at_size(mut self, max: u64) -> Self {
        self.split_bytes = Some(max).filter(|&n| n > 0);
        self
    }

    pub fn file_path(&self) -> PathBuf {
        self.dir.join(&self.files[self.files.len() - 1].name)
    }

    /// Adds a topic; the returned index goes to [`Self::write`].
    pub fn add_topic(&mut self, topic: TopicInfo) -> Result<usize, BagError> {
        let path = self.file_path();
        let id = add_channel(&mut self.mcap, &path, &topic)?;
        self.channels.push(Channel {
            id,
            topic,
            count: 0,
            sequence: 0,
        });
        Ok(self.channels.len() - 1)
    }

    /// Closes the open file and continues in `<base>_<n>.mcap`, with every channel again.
    pub fn next_file(&mut self) -> Result<(), BagError> {
        let name = format!("{}_{}.mcap", self.base, self.files.len());
        let path = self.dir.join(&name);
        let mut next = open_mcap(&path)?;
        for ch in &mut self.channels {
            ch.id = add_channel(&mut next, &path, &ch.topic)?;
        }
        let old = std::mem::replace(&mut self.mcap, next);
        close_mcap(old, &self.file_path())?;
        self.files.push(FileStats::new(name));
        Ok(())
    }

    /// Writes one CDR message. `log_ns` is the receive time since the epoch.
    pub fn write(
        &mut self,
        topic: usize,
        log_ns: u64,
        publish_ns: u64,
        cdr: &[u8],
    ) -> Result<(), BagError> {
        let open = &self.files[self.files.len() - 1];
        if let (Some(max), Some(first)) = (self.split_ns, open.first_ns) {
            if log_ns.saturating_sub(first) >= max {
                self.next_file()?;
            }
        }
        let path = self.file_path();
        let ch = &mut self.channels[topic];
        ch.sequence = ch.sequence.wrapping_add(1);
        let header = MessageHeader {
            channel_id: ch.id,
            sequence: ch.sequence,
            log_time: log_ns,
            publish_time: publish_ns,
        };
        self.mcap
            .write_to_known_channel(&header, cdr)
            .map_err(|e| BagError::chain(&path, &e))?;
        ch.count += 1;
        let file = self.files.last_mut().expect("a bag has an open file");
        file.first_ns = Some(file.first_ns.map_or(log_ns, |f| f.min(log_ns)));
        file.last_ns = file.last_ns.max(log_ns);
        file.count += 1;
        self.unflushed = true;
        Ok(())
    }

    /// Closes the open chunk and hands it to the OS when [`FLUSH_PERIOD`] has passed since the
    /// last time; a closed chunk is what a reader of an unfinished file can still decode.
    pub fn flush_if_due(&mut self) -> Result<(), BagError> {
        if self.unflushed && self.last_flush.elapsed() >= FLUSH_PERIOD {
            let path = self.file_path();
            self.mcap.flush().map_err(|e| BagError::chain(&path, &e))?;
            self.unflushed = false;
            self.last_flush = Instant::now();
            if let Some(max) = self.split_bytes {
                let size = std::fs::metadata(&path)
                    .map_err(|e| BagError::chain(&path, &e))?
                    .len();
                if size >= max {
                    self.next_file()?;
                }
            }
        }
        Ok(())
    }

    pub fn message_count(&self) -> u64 {
        self.channels.iter().map(|c| c.count).sum()
    }

    /// The metadata of what has been written so far.
    pub fn metadata(&self) -> MetadataFile {
        let span = |first: Option<u64>, last: u64| {
            let start = first.unwrap_or(0);
            (
                SinceEpoch {
                    nanoseconds_since_epoch: start,
                },
                Nanos {
                    nanoseconds: last.saturating_sub(start),
                },
            )
        };
        let first = self.files.iter().filter_map(|f| f.first_ns).min();
        let last = self.files.iter().map(|f| f.last_ns).max().unwrap_or(0);
        let (starting_time, duration) = span(first, last);
        let count = self.message_count();
        MetadataFile {
            rosbag2_bagfile_information: BagMetadata {
                version: VERSION,
                storage_identifier: "mcap".into(),
                duration,
                starting_time,
                message_count: count,
                topics_with_message_count: self
                    .channels
                    .iter()
                    .map(|c| TopicCount {
                        topic_metadata: TopicMetadata {
                            name: c.topic.name.clone(),
                            type_name: c.topic.type_name.clone(),
                            serialization_format: "cdr".into(),
                            offered_qos_profiles: c.topic.qos.clone(),
                            type_description_hash: c.topic.type_hash.clone(),
                        },
                        message_count: c.count,
                    })
                    .collect(),
                compression_format: String::new(),
                compression_mode: String::new(),
                relative_file_paths: self.files.iter().map(|f| f.name.clone()).collect(),
                files: self
                    .files
                    .iter()
                    .map(|f| {
                        let (starting_time, duration) = span(f.first_ns, f.last_ns);
                        FileInfo {
                            path: f.name.clone(),
                            starting_time,
                            duration,
                            message_count: f.count,
                        }
                    })
                    .collect(),
                custom_data: None,
                ros_distro: "jazzy".into(),
            },
        }
    }

    /// Ends the open MCAP file, storing the metadata in it as rosbag2 does (so `ros2 bag
    /// reindex` can rebuild it), and writes `metadata.yaml`.
    pub fn finish(mut self) -> Result<MetadataFile, BagError> {
        let path = self.file_path();
        let meta = self.metadata();
        let yaml = meta.to_yaml();
        self.mcap
            .write_metadata(&mcap::records::Metadata {
                name: "rosbag2".into(),
                metadata: BTreeMap::from([("serialized_metadata".to_string(), yaml.clone())]),
            })
            .map_err(|e| BagError::chain(&path, &e))?;
        close_mcap(self.mcap, &path)?;
        let yaml_path = self.dir.join("metadata.yaml");
        std::fs::write(&yaml_path, yaml).map_err(|e| BagError::at(&yaml_path, e))?;
        Ok(meta)
    }
}
