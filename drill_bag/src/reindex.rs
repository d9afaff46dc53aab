//! `drill_bag reindex DIR`: makes a bag whose recorder was killed readable by every rosbag2
//! reader, as `ros2 bag reindex` does for rosbag2's own. A killed recorder leaves MCAP files
//! without summary or footer and no `metadata.yaml`; `drill_bag info` and `play` read such files
//! directly, but third-party readers (rosbags, `ros2 bag`) need a finished file and the
//! metadata.
//!
//! Each unfinished file's closed chunks (everything up to the last flush) are rewritten into a
//! finished file of the same name, one output file per input file, then `metadata.yaml` is
//! written. The original files are kept beside them as `NAME.mcap.unfinished`, so nothing
//! recorded is lost even if the rewrite were wrong; rosbag2 readers open only the files that
//! `metadata.yaml` lists.

use super::reader::{mcap_files, read_mcap};
use super::{BagError, BagWriter};
use std::path::{Path, PathBuf};

/// What [`reindex`] did.
#[derive(Debug, Clone, PartialEq)]
pub struct Reindexed {
    /// Files rewritten, with the messages each holds.
    pub files: Vec<(String, usize)>,
    /// The originals, kept.
    pub kept: Vec<PathBuf>,
    pub messages: u64,
}

/// Reindexes the bag in `dir`. A bag that already has its `metadata.yaml` is left as it is
/// (an error says so), as is a bag whose files cannot be read at all.
pub fn reindex(dir: &Path) -> Result<Reindexed, BagError> {
    if dir.join("metadata.yaml").exists() {
        return Err(BagError::at(
            dir,
            "has a metadata.yaml already: the recorder finished it, nothing to reindex",
        ));
    }
    let inputs = mcap_files(dir)?;
    // Read everything first: a damaged file stops the reindex before anything is moved.
    let contents = inputs
        .iter()
        .map(|p| read_mcap(p))
        .collect::<Result<Vec<_>, _>>()?;
    let name = dir
        .file_name()
        .ok_or_else(|| BagError::at(dir, "not a bag directory name"))?;
    // BagWriter names its files after its directory, so it writes into a scratch directory of
    // the same name and the files move over when all are finished.
    let scratch_parent = dir.join(".reindex");
    if scratch_parent.exists() {
        std::fs::remove_dir_all(&scratch_parent).map_err(|e| BagError::at(&scratch_parent, e))?;
    }
    let scratch = scratch_parent.join(name);
    let mut w = BagWriter::create(&scratch)?;
    let mut channels: Vec<(String, usize)> = Vec::new();
    let mut counts = Vec::new();
    for (i, (_, c)) in inputs.iter().zip(&contents).enumerate() {
        if i > 0 {
            w.next_file()?;
        }
        for t in &c.topics {
            if !channels.iter().any(|(n, _)| n == &t.name) {
                channels.push((t.name.clone(), w.add_topic(t.clone())?));
            }
        }
        for m in &c.messages {
            let ch = channels
                .iter()
                .find(|(n, _)| n == &m.topic)
                .map(|(_, id)| *id)
                .expect("every message's topic was added from the same file");
            w.write(ch, m.log_ns, m.publish_ns, &m.data)?;
        }
        counts.push(c.messages.len());
    }
    let meta = w.finish()?;
    let written = &meta.rosbag2_bagfile_information.relative_file_paths;
    let mut kept = Vec::new();
    for path in &inputs {
        let keep = PathBuf::from(format!("{}.unfinished", path.display()));
        std::fs::rename(path, &keep).map_err(|e| BagError::at(path, e))?;
        kept.push(keep);
    }
    // Our writer names files NAME_0.mcap, NAME_1.mcap... as the recorder did, so each lands
    // where its original was.
    for rel in written.iter().map(String::as_str).chain(["metadata.yaml"]) {
        let from = scratch.join(rel);
        std::fs::rename(&from, dir.join(rel)).map_err(|e| BagError::at(&from, e))?;
    }
    std::fs::remove_dir_all(&scratch_parent).map_err(|e| BagError::at(&scratch_parent, e))?;
    Ok(Reindexed {
        files: written.iter().cloned().zip(counts).collect(),
        kept,
        messages: meta.rosbag2_bagfile_information.message_count,
    })
}
