//! Shards of a Monte Carlo: one run split into independent tasks, resumed
//! after a kill, and merged into exactly the bytes of the unsplit run
//! (`docs/cluster.md`).
//!
//! Shard `K` of `N` (`K = 0 … N − 1`) runs the runner's reduction groups
//! `K, K + N, K + 2N, …` — the same fixed groups of [`GROUP`] realisations
//! an unsplit run sums — and writes each group's **sums** (per output row:
//! the squared errors and NEES summed over the group's kept realisations,
//! the count kept, the divergences) to its directory, in its group order.
//! [`merge`] reads the groups back in the global group order and adds them
//! with the same arithmetic as [`super::run`] (one `absorb` of the group sums), so
//! the merged statistics are bit-identical to the unsplit run's for any `N`
//! and any order of the inputs.
//!
//! A shard directory holds:
//!
//! - `shard.json`: what run it is part of (format, program version,
//!   scenario name, realisations, seed, `K`, `N`, groups, rows, the
//!   scenario's warnings); written once, before any group;
//! - `scenario.toml`: the resolved scenario, as `sins run` writes it;
//! - `groups.bin`: one record per finished group, appended (little-endian:
//!   magic `SGRP`, group, kept, divergences — index, step, reason — rows,
//!   9 × rows `f64`, then an FNV-1a checksum of the record);
//! - `checkpoint.json`: how many groups and bytes of `groups.bin` are
//!   finished (and the time spent), replaced atomically after the data it
//!   counts is on disk (at most once a second, and at the end);
//! - `lock`: an advisory lock held by the process running the shard, so
//!   that two processes never run one shard at once.
//!
//! A shard killed at any moment restarts with the same command: it drops
//! whatever `groups.bin` holds beyond the checkpoint and continues from the
//! next group, ending with the same bytes.

use std::fs::{File, OpenOptions};
use std::io::Read;
use std::path::Path;

use serde::{Deserialize, Serialize};

mod append;
mod merge;
mod record;

use self::append::{Appender, open_groups};
pub use self::merge::{Merged, merge, merge_observed};

use super::{
    GROUP, GroupPlan, GroupSums, Observer, RunOptions, group_range, implementation, rows,
    run_groups, settings,
};
use crate::error::RunError;
use crate::files::output::write_atomic;
use crate::scenario::Scenario;

/// The format named in `shard.json`.
pub const FORMAT: &str = "sins-shard/4";

/// Shard `index` of `count` (`index < count`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// `K`, from 0.
    pub index: u64,
    /// `N`, at least 1.
    pub count: u64,
}

impl Shard {
    /// Parses `K/N` (`0 ≤ K < N`, `N ≤ 1e6`).
    pub fn parse(text: &str) -> Result<Self, String> {
        let bad = || format!("`{text}`: expected K/N with 0 ≤ K < N ≤ 1000000 (e.g. 0/4)");
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let k: u64 = k.trim().parse().map_err(|_| bad())?;
        let n: u64 = n.trim().parse().map_err(|_| bad())?;
        if n == 0 || k >= n || n > 1_000_000 {
            return Err(bad());
        }
        Ok(Self { index: k, count: n })
    }

    /// How many of a run's `runs` realisations this shard runs.
    #[must_use]
    pub fn realisations(&self, runs: u64) -> u64 {
        let groups = runs.div_ceil(GROUP);
        (0..self.groups_of(groups))
            .map(|p| group_range(self.index + p * self.count, runs).count() as u64)
            .sum()
    }

    /// How many of `groups` groups this shard runs.
    #[must_use]
    pub fn groups_of(&self, groups: u64) -> u64 {
        groups.saturating_sub(self.index).div_ceil(self.count)
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// `shard.json`: which run a shard belongs to.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Header {
    format: String,
    version: String,
    scenario: String,
    runs: u64,
    seed: u64,
    shard: u64,
    shards: u64,
    groups: u64,
    rows: u64,
    warnings: Vec<String>,
}

impl Header {
    /// The same run, whatever the shard.
    fn same_run(&self, o: &Self) -> bool {
        Self {
            shard: o.shard,
            ..self.clone()
        } == *o
    }

    /// The fields in which two headers differ (the shard index aside), as
    /// `field: this vs that`.
    fn differences(&self, o: &Self) -> Vec<String> {
        let mut d = Vec::new();
        let mut f = |name: &str, a: String, b: String| {
            if a != b {
                d.push(format!("{name}: {a} vs {b}"));
            }
        };
        f("format", self.format.clone(), o.format.clone());
        f("version", self.version.clone(), o.version.clone());
        f("scenario", self.scenario.clone(), o.scenario.clone());
        f("realisations", self.runs.to_string(), o.runs.to_string());
        f("seed", self.seed.to_string(), o.seed.to_string());
        f("shards", self.shards.to_string(), o.shards.to_string());
        f("groups", self.groups.to_string(), o.groups.to_string());
        f("rows", self.rows.to_string(), o.rows.to_string());
        f(
            "warnings",
            format!("{:?}", self.warnings),
            format!("{:?}", o.warnings),
        );
        d
    }

    fn shard(&self) -> Shard {
        Shard {
            index: self.shard,
            count: self.shards,
        }
    }
}

/// `checkpoint.json`: what of `groups.bin` is finished.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
struct Checkpoint {
    groups_done: u64,
    bytes: u64,
    filter_wall_s: f64,
    threads: usize,
    implementation: String,
}

/// What one call of [`run_shard`] did.
#[derive(Clone, Debug, PartialEq)]
pub struct ShardOutcome {
    /// The shard's groups finished (all of them when it is complete).
    pub groups_done: u64,
    /// The shard's groups.
    pub groups: u64,
    /// Groups found finished when this call started (a resumed shard).
    pub resumed_from: u64,
    /// Realisations of the shard.
    pub realisations: u64,
    /// Time spent on the shard's Monte Carlo over every call, s.
    pub filter_wall_s: f64,
}

impl ShardOutcome {
    /// Whether every group of the shard is finished.
    #[must_use]
    pub fn complete(&self) -> bool {
        self.groups_done == self.groups
    }
}

fn shard_err(path: &Path, message: impl Into<String>) -> RunError {
    RunError::Shard {
        path: path.to_owned(),
        message: message.into(),
    }
}

fn io_err(path: &Path) -> impl Fn(std::io::Error) -> RunError + '_ {
    move |e| RunError::Write {
        path: path.to_owned(),
        message: e.to_string(),
    }
}

/// The files a shard directory may hold (and the temporaries of their
/// atomic writes).
const FILES: [&str; 4] = [
    "shard.json",
    "scenario.toml",
    "groups.bin",
    "checkpoint.json",
];

/// Reads a small JSON file of a shard directory.
fn read_json<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<T, RunError> {
    let mut text = String::new();
    File::open(path)
        .and_then(|f| f.take(1 << 20).read_to_string(&mut text))
        .map_err(|e| shard_err(path, format!("cannot read: {e}")))?;
    serde_json::from_str(&text).map_err(|e| shard_err(path, format!("not a shard file: {e}")))
}

/// The scenario text without its leading comment lines (which name the
/// file it was read from): what must agree between shards.
pub(crate) fn body(scenario_toml: &str) -> &str {
    let mut rest = scenario_toml;
    while rest.starts_with('#') {
        rest = rest.split_once('\n').map_or("", |(_, r)| r);
    }
    rest
}

fn json_pretty<T: Serialize>(v: &T) -> String {
    serde_json::to_string_pretty(v).expect("shard files serialise") + "\n"
}

/// A fresh or resumable shard directory: refuses one that holds anything
/// else, or a shard of another run.
fn prepare(
    dir: &Path,
    header: &Header,
    scenario_toml: &str,
) -> Result<(Checkpoint, File), RunError> {
    let head = dir.join("shard.json");
    if head.exists() {
        let lock = lock(dir)?;
        let found: Header = read_json(&head)?;
        if found != *header {
            let what = if found.format != header.format || found.version != header.version {
                format!(
                    "it was written by {} (format {}), this is sins {}",
                    found.version, found.format, header.version
                )
            } else if found.shard != header.shard || found.shards != header.shards {
                format!("it holds shard {}, not {}", found.shard(), header.shard())
            } else {
                format!(
                    "it holds a shard of another run ({})",
                    found.differences(header).join("; ")
                )
            };
            return Err(shard_err(
                dir,
                format!("{what}: give another --out, or delete it to start again"),
            ));
        }
        let old = std::fs::read_to_string(dir.join("scenario.toml")).unwrap_or_default();
        if body(&old) != body(scenario_toml) {
            return Err(shard_err(
                dir,
                "it holds a shard of another scenario (its scenario.toml differs): give another \
                 --out, or delete it to start again",
            ));
        }
        let cp = dir.join("checkpoint.json");
        let cp = if cp.exists() {
            read_json(&cp)?
        } else {
            Checkpoint::default()
        };
        return Ok((cp, lock));
    }
    if dir.exists() {
        let entries = std::fs::read_dir(dir).map_err(io_err(dir))?;
        for e in entries {
            let name = e.map_err(io_err(dir))?.file_name();
            let name = name.to_string_lossy();
            let ours =
                FILES.contains(&name.as_ref()) || (name.starts_with('.') && name.ends_with(".tmp"));
            if !ours {
                return Err(shard_err(
                    dir,
                    format!(
                        "not a shard directory (it holds `{name}`): a shard writes into an empty \
                         or new directory"
                    ),
                ));
            }
        }
    }
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let lock = lock(dir)?;
    if head.exists() {
        return Err(shard_err(
            dir,
            "another process started this shard meanwhile: run it once at a time",
        ));
    }
    // A kill before shard.json leaves a directory that starts afresh.
    let _ = std::fs::remove_file(dir.join("checkpoint.json"));
    let _ = std::fs::remove_file(dir.join("groups.bin"));
    write_atomic(&dir.join("scenario.toml"), scenario_toml.as_bytes())?;
    write_atomic(&head, json_pretty(header).as_bytes())?;
    Ok((Checkpoint::default(), lock))
}

/// An exclusive lock on `dir/lock` (an advisory `flock`, which the system
/// releases when the process ends, however it ends): one process at a time
/// runs a shard — a scheduler may start a task's replacement while the old
/// one is still stopping.
fn lock(dir: &Path) -> Result<File, RunError> {
    let path = dir.join("lock");
    let f = OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .map_err(io_err(&path))?;
    match f.try_lock() {
        Ok(()) => Ok(f),
        Err(std::fs::TryLockError::WouldBlock) => Err(shard_err(
            dir,
            "another process is running this shard (it holds the directory's lock): wait for it \
             to end or stop it, then run the command again",
        )),
        Err(std::fs::TryLockError::Error(e)) => Err(shard_err(
            &path,
            format!("cannot lock the shard directory: {e}"),
        )),
    }
}

/// Options of [`run_shard`].
#[derive(Clone, Copy, Debug, Default)]
pub struct ShardOptions {
    /// At most this many more groups in this call (a time-boxed batch
    /// slot; the rest on the next call). `None`: to the end.
    pub max_groups: Option<u64>,
}

/// Runs shard `shard` of the scenario's Monte Carlo into `dir` (created if
/// needed), continuing from its checkpoint when `dir` already holds this
/// shard. `scenario_toml` is written as its `scenario.toml` (what `sins run`
/// writes; shards of one run must agree on it).
///
/// A stop request ends it at the next group with
/// [`RunError::Interrupted`]; what was finished stays, checkpointed.
pub fn run_shard(
    sc: &Scenario,
    opts: RunOptions,
    shard: Shard,
    scenario_toml: &str,
    dir: &Path,
    observer: &dyn Observer,
    shard_opts: ShardOptions,
) -> Result<ShardOutcome, RunError> {
    let set = settings(sc, opts)?;
    let groups = set.runs.div_ceil(GROUP);
    let count = shard.groups_of(groups);
    let header = Header {
        format: FORMAT.into(),
        version: env!("CARGO_PKG_VERSION").into(),
        scenario: sc.name().into(),
        runs: set.runs,
        seed: set.seed,
        shard: shard.index,
        shards: shard.count,
        groups,
        rows: rows(sc) as u64,
        warnings: sc.warnings().to_vec(),
    };
    let (cp, _lock) = prepare(dir, &header, scenario_toml)?;
    let realisations = shard.realisations(set.runs);
    if cp.groups_done == count {
        // Finished: nothing to do, and nothing is touched.
        return Ok(ShardOutcome {
            groups_done: count,
            groups: count,
            resumed_from: count,
            realisations,
            filter_wall_s: cp.filter_wall_s,
        });
    }
    if cp.groups_done > count {
        return Err(shard_err(
            &dir.join("checkpoint.json"),
            format!(
                "counts {} groups of a shard that has {count}",
                cp.groups_done
            ),
        ));
    }
    let (file, data) = open_groups(dir, &cp)?;
    let resumed_from = cp.groups_done;
    let end = shard_opts
        .max_groups
        .map_or(count, |m| cp.groups_done.saturating_add(m).min(count));
    let plan = GroupPlan {
        first: shard.index,
        stride: shard.count,
        skip: cp.groups_done,
        count: end,
    };
    let mut out = Appender::new(file, data, dir, implementation(sc, opts.isa), cp);
    let result = {
        let threads = set.threads;
        let mut consume = |g: u64, s: GroupSums| out.append(g, &s, threads);
        run_groups(sc, set, opts.isa, plan, observer, &mut consume)
    };
    out.save(result.as_ref().map_or(set.threads, |&(_, t)| t))?;
    result?;
    Ok(ShardOutcome {
        groups_done: out.cp.groups_done,
        groups: count,
        resumed_from,
        realisations,
        filter_wall_s: out.cp.filter_wall_s,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shard_arguments_parse_or_say_what_is_expected() {
        assert_eq!(Shard::parse("2/5").unwrap(), Shard { index: 2, count: 5 });
        for bad in ["5/5", "0/0", "1", "a/2", "-1/2", "1/2000000"] {
            assert!(
                Shard::parse(bad).unwrap_err().contains("expected K/N"),
                "{bad}"
            );
        }
        let s = Shard { index: 2, count: 3 };
        assert_eq!(
            (
                s.groups_of(0),
                s.groups_of(2),
                s.groups_of(3),
                s.groups_of(6)
            ),
            (0, 0, 1, 2)
        );
    }
}
