//! Appending a shard's finished groups to `groups.bin` and checkpointing
//! them (`checkpoint.json`), and reopening `groups.bin` to continue.

use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::Path;
use std::time::Instant;

use super::record::encode;
use super::{Checkpoint, io_err, json_pretty, shard_err};
use crate::error::RunError;
use crate::files::output::write_atomic;
use crate::monte_carlo::GroupSums;

/// Appends a shard's finished groups to `groups.bin` and checkpoints them:
/// after the data is on disk, at most once a second and at the end.
pub(super) struct Appender {
    writer: BufWriter<File>,
    /// `groups.bin`'s path (for errors).
    data: std::path::PathBuf,
    cp_path: std::path::PathBuf,
    pub(super) cp: Checkpoint,
    implementation: String,
    /// The time spent by earlier runs of the shard, s.
    wall_before: f64,
    started: Instant,
    /// Groups and bytes of `groups.bin` written so far (counting earlier
    /// runs').
    done: u64,
    bytes: u64,
    last_save: Instant,
    /// The record being encoded.
    buf: Vec<u8>,
}

impl Appender {
    /// An appender to `groups.bin` (open as `file`, at path `data`) of the
    /// shard in `dir`, continuing from its checkpoint `cp`.
    pub(super) fn new(
        file: File,
        data: std::path::PathBuf,
        dir: &Path,
        implementation: String,
        cp: Checkpoint,
    ) -> Self {
        Self {
            writer: BufWriter::new(file),
            data,
            cp_path: dir.join("checkpoint.json"),
            implementation,
            wall_before: cp.filter_wall_s,
            started: Instant::now(),
            done: cp.groups_done,
            bytes: cp.bytes,
            last_save: Instant::now(),
            buf: Vec::new(),
            cp,
        }
    }

    /// Writes group `g`'s record, checkpointing when a second has passed.
    pub(super) fn append(&mut self, g: u64, s: &GroupSums, threads: usize) -> Result<(), RunError> {
        encode(g, s, &mut self.buf);
        self.writer
            .write_all(&self.buf)
            .map_err(io_err(&self.data))?;
        self.done += 1;
        self.bytes += self.buf.len() as u64;
        if self.last_save.elapsed().as_secs_f64() >= 1.0 {
            self.save(threads)?;
            self.last_save = Instant::now();
        }
        Ok(())
    }

    /// Puts what was written on disk, then replaces the checkpoint that
    /// counts it.
    pub(super) fn save(&mut self, threads: usize) -> Result<(), RunError> {
        self.writer.flush().map_err(io_err(&self.data))?;
        self.writer
            .get_ref()
            .sync_data()
            .map_err(io_err(&self.data))?;
        let cp = &mut self.cp;
        cp.groups_done = self.done;
        cp.bytes = self.bytes;
        cp.filter_wall_s = self.wall_before + self.started.elapsed().as_secs_f64();
        cp.threads = cp.threads.max(threads);
        cp.implementation.clone_from(&self.implementation);
        write_atomic(&self.cp_path, json_pretty(cp).as_bytes())
    }
}

/// `dir/groups.bin` opened for appending after the last checkpointed group:
/// shorter than the checkpoint says is damage; whatever a kill left after
/// the checkpoint is cut off.
pub(super) fn open_groups(
    dir: &Path,
    cp: &Checkpoint,
) -> Result<(File, std::path::PathBuf), RunError> {
    let data = dir.join("groups.bin");
    let mut file = OpenOptions::new()
        .create(true)
        .truncate(false)
        .read(true)
        .write(true)
        .open(&data)
        .map_err(io_err(&data))?;
    let len = file.metadata().map_err(io_err(&data))?.len();
    if len < cp.bytes {
        return Err(shard_err(
            &data,
            format!(
                "holds {len} bytes, its checkpoint counts {}: damaged; delete the directory \
                 and rerun",
                cp.bytes
            ),
        ));
    }
    // Whatever a kill left after the last checkpoint goes.
    file.set_len(cp.bytes).map_err(io_err(&data))?;
    file.seek(SeekFrom::End(0)).map_err(io_err(&data))?;
    Ok((file, data))
}
