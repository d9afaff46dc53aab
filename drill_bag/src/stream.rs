//! A bag's messages in log-time order, read a chunk at a time: what `play` replays, in memory
//! bounded by the chunks that overlap in time rather than by the size of the bag.
//!
//! A file with a summary (every file a finished recorder leaves) is read through its chunk
//! indexes: chunks wait, ordered by their first log time, and one is decoded only when the
//! earliest message buffered is not earlier than that chunk's start, so no message can come out
//! ahead of an earlier one still on disk. A file without chunk indexes (a recorder that was
//! killed) is read whole, as `info` does for it.

use super::reader::{read_mcap, StoredMessage};
use super::BagError;
use mcap::records::{op, ChunkIndex, Record};
use mcap::McapError;
use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap};
use std::fs::File;
use std::os::unix::fs::FileExt;
use std::path::{Path, PathBuf};

/// Where a message sits in the bag, in the order `play` has always used: log time, then file,
/// then place in the file (a stable sort of the files' messages by log time).
type Key = (u64, usize, u64, u64);

struct Buffered {
    key: Key,
    message: StoredMessage,
}

impl PartialEq for Buffered {
    fn eq(&self, other: &Self) -> bool {
        self.key == other.key
    }
}
impl Eq for Buffered {}
impl PartialOrd for Buffered {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Buffered {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.key.cmp(&other.key)
    }
}

/// A chunk not read yet.
struct Pending {
    start_ns: u64,
    file: usize,
    offset: u64,
    length: u64,
}

/// One indexed file: its handle, length and what its channels are.
struct Indexed {
    path: PathBuf,
    file: File,
    len: u64,
    /// Channel id → (topic, type name), from the summary.
    channels: HashMap<u16, (String, String)>,
}

/// The messages of a bag's files in log-time order; an item that is an error ends the stream,
/// after every message that comes before the damage.
pub struct BagMessages {
    files: Vec<Option<Indexed>>,
    /// Chunks to read, latest first so the next one is at the end.
    pending: Vec<Pending>,
    heap: BinaryHeap<Reverse<Buffered>>,
    topics: Vec<String>,
    /// Messages logged before this are skipped (and chunks that end before it never read).
    from_ns: u64,
    /// A chunk that could not be read, and its start: the stream ends there.
    failed: Option<(u64, BagError)>,
    done: bool,
    peak: usize,
}

/// Streams the messages of `files` (in the bag's order, as [`super::BagInfo::files`] lists
/// them), keeping only those on `topics` (empty: all).
pub fn messages(files: &[PathBuf], topics: &[String]) -> Result<BagMessages, BagError> {
    messages_from(files, topics, 0)
}

/// Like [`messages`], from the first message logged at or after `from_ns` (since the epoch):
/// chunks of indexed files that end before it are skipped unread.
pub fn messages_from(
    files: &[PathBuf],
    topics: &[String],
    from_ns: u64,
) -> Result<BagMessages, BagError> {
    let mut s = BagMessages {
        files: Vec::with_capacity(files.len()),
        pending: Vec::new(),
        heap: BinaryHeap::new(),
        topics: topics.to_vec(),
        from_ns,
        failed: None,
        done: false,
        peak: 0,
    };
    for (index, path) in files.iter().enumerate() {
        match indexed(path)? {
            Some((f, chunks)) => {
                let wanted = chunks.into_iter().filter(|c| c.message_end_time >= from_ns);
                s.pending.extend(wanted.map(|c| Pending {
                    start_ns: c.message_start_time,
                    file: index,
                    offset: c.chunk_start_offset,
                    length: c.chunk_length,
                }));
                s.files.push(Some(f));
            }
            None => {
                let contents = read_mcap(path)?;
                for (i, m) in contents.messages.into_iter().enumerate() {
                    s.push((m.log_ns, index, 0, i as u64), m);
                }
                s.files.push(None);
            }
        }
    }
    s.pending
        .sort_by_key(|p| Reverse((p.start_ns, p.file, p.offset)));
    Ok(s)
}

/// The file's chunk indexes and channels, or None when it has no summary or no chunk index.
fn indexed(path: &Path) -> Result<Option<(Indexed, Vec<ChunkIndex>)>, BagError> {
    let file = File::open(path).map_err(|e| BagError::at(path, e))?;
    let len = file.metadata().map_err(|e| BagError::at(path, e))?.len();
    if len == 0 {
        return Err(BagError::at(path, "empty file (0 bytes): not an MCAP file"));
    }
    // SAFETY: mapped only to read the summary at the end of the file (and dropped before a
    // chunk is read); a finished bag file is not written again.
    let map = unsafe { memmap2::Mmap::map(&file) }.map_err(|e| BagError::at(path, e))?;
    if mcap::read::footer(&map).is_err() {
        return Ok(None);
    }
    let summary = match mcap::Summary::read(&map) {
        Ok(Some(s)) if !s.chunk_indexes.is_empty() => s,
        Ok(_) => return Ok(None),
        Err(e) => {
            return Err(BagError::at(
                path,
                format!("corrupt or truncated MCAP file: {e}"),
            ))
        }
    };
    let channels = summary
        .channels
        .iter()
        .map(|(id, c)| {
            let type_name = c
                .schema
                .as_ref()
                .map(|s| s.name.clone())
                .unwrap_or_default();
            (*id, (c.topic.clone(), type_name))
        })
        .collect();
    let f = Indexed {
        path: path.to_path_buf(),
        file,
        len,
        channels,
    };
    Ok(Some((f, summary.chunk_indexes)))
}

impl BagMessages {
    /// The most messages held in memory at once so far.
    pub fn peak_buffered(&self) -> usize {
        self.peak
    }

    fn push(&mut self, key: Key, message: StoredMessage) {
        if message.log_ns >= self.from_ns
            && (self.topics.is_empty() || self.topics.contains(&message.topic))
        {
            self.heap.push(Reverse(Buffered { key, message }));
            self.peak = self.peak.max(self.heap.len());
        }
    }

    /// Decodes every chunk that starts no later than the earliest buffered message (or the
    /// next chunk, when nothing is buffered).
    fn load_due(&mut self) {
        while self.failed.is_none() {
            let Some(next) = self.pending.last() else {
                return;
            };
            let due = match self.heap.peek() {
                None => true,
                Some(Reverse(b)) => next.start_ns <= b.key.0,
            };
            if !due {
                return;
            }
            let p = self.pending.pop().expect("peeked above");
            if let Err(e) = self.load(&p) {
                self.failed = Some((p.start_ns, e));
            }
        }
    }

    fn load(&mut self, p: &Pending) -> Result<(), BagError> {
        let f = self.files[p.file]
            .as_ref()
            .expect("only indexed files have chunks");
        let path = f.path.clone();
        let at = |what: String| BagError::at(&path, format!("chunk at byte {}: {what}", p.offset));
        // The index is checked against the file before anything is allocated for it.
        if p.length < 9 || p.offset.checked_add(p.length).is_none_or(|end| end > f.len) {
            return Err(at(format!(
                "its index says {} bytes, past the end of the {}-byte file (truncated?)",
                p.length, f.len
            )));
        }
        let mut buf = vec![0u8; p.length as usize];
        f.file
            .read_exact_at(&mut buf, p.offset)
            .map_err(|e| at(e.to_string()))?;
        if buf[0] != op::CHUNK {
            return Err(at(format!("not a chunk record (opcode {:#04x})", buf[0])));
        }
        let (header, data) = match mcap::parse_record(op::CHUNK, &buf[9..]) {
            Ok(Record::Chunk { header, data }) => (header, data),
            Ok(_) => return Err(at("not a chunk record".into())),
            Err(e) => return Err(at(format!("corrupt: {e}"))),
        };
        let reader = mcap::read::ChunkReader::new(header, &data).map_err(|e| at(e.to_string()))?;
        let mut decoded = Vec::new();
        for (i, record) in reader.enumerate() {
            match record {
                Ok(Record::Message { header, data }) => {
                    let Some((topic, type_name)) = f.channels.get(&header.channel_id) else {
                        return Err(at(format!(
                            "message {i} is on channel {}, which the summary does not list",
                            header.channel_id
                        )));
                    };
                    decoded.push((
                        (header.log_time, p.file, p.offset, i as u64),
                        StoredMessage {
                            topic: topic.clone(),
                            type_name: type_name.clone(),
                            log_ns: header.log_time,
                            publish_ns: header.publish_time,
                            data: data.into_owned(),
                        },
                    ));
                }
                Ok(_) => {}
                Err(McapError::BadChunkCrc { .. }) => {
                    return Err(at("corrupt: its CRC does not match".into()))
                }
                Err(e) => return Err(at(format!("corrupt: {e}"))),
            }
        }
        // Only a chunk that decoded whole is delivered: a bad CRC is found at its end.
        for (key, m) in decoded {
            self.push(key, m);
        }
        Ok(())
    }
}

impl Iterator for BagMessages {
    type Item = Result<StoredMessage, BagError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        self.load_due();
        let earliest = self.heap.peek().map(|Reverse(b)| b.key.0);
        if let Some((start, _)) = &self.failed {
            if earliest.is_none_or(|t| t >= *start) {
                self.done = true;
                return self.failed.take().map(|(_, e)| Err(e));
            }
        }
        match self.heap.pop() {
            Some(Reverse(b)) => Some(Ok(b.message)),
            None => {
                self.done = true;
                None
            }
        }
    }
}
