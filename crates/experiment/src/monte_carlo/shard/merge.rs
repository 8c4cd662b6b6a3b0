//! Merging the shards of one run into the unsplit run's statistics.

use std::fs::File;
use std::io::{BufReader, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

use super::record::Records;
use super::{Checkpoint, FORMAT, Header, body, read_json, shard_err};
use crate::error::RunError;
use crate::monte_carlo::{
    GROUP, GroupSums, MonteCarlo, Settings, Timing, finish, group_range, rows,
};
use crate::scenario::Scenario;

/// The merged run of a set of shards.
#[derive(Debug)]
pub struct Merged {
    /// The scenario (re-read from the shards' `scenario.toml`).
    pub scenario: Scenario,
    /// Shard 0's `scenario.toml`, as the unsplit run writes it.
    pub scenario_toml: String,
    /// The statistics, bit-identical to the unsplit run's; the timing is
    /// the shards' (wall times summed, the most threads any used, their
    /// implementations joined by `+` where they differ).
    pub mc: MonteCarlo,
    /// `N`.
    pub shards: u64,
}

/// One shard directory, read for a merge (its `scenario.toml` is compared
/// with the first shard's as it is read, and only the first's is kept).
struct Input {
    dir: PathBuf,
    header: Header,
    checkpoint: Checkpoint,
}

fn read_text(path: &Path) -> Result<String, RunError> {
    let mut text = String::new();
    File::open(path)
        .and_then(|f| f.take(4 << 20).read_to_string(&mut text))
        .map_err(|e| shard_err(path, format!("cannot read: {e}")))?;
    Ok(text)
}

fn read_input(dir: &Path) -> Result<Input, RunError> {
    let head = dir.join("shard.json");
    if !head.exists() {
        return Err(shard_err(
            dir,
            "not a shard directory (no shard.json): give the --out of `sins run --shard K/N`",
        ));
    }
    let header: Header = read_json(&head)?;
    if header.format != FORMAT {
        return Err(shard_err(
            &head,
            format!("format `{}`; this sins reads {FORMAT}", header.format),
        ));
    }
    let damaged = |what: String| shard_err(&head, format!("{what}: damaged"));
    if header.shards == 0 || header.shard >= header.shards || header.shards > 1_000_000 {
        return Err(damaged(format!(
            "names shard {}/{}",
            header.shard, header.shards
        )));
    }
    if header.runs == 0 || header.groups != header.runs.div_ceil(GROUP) {
        return Err(damaged(format!(
            "{} groups for {} realisations",
            header.groups, header.runs
        )));
    }
    let cp = dir.join("checkpoint.json");
    let checkpoint = if cp.exists() {
        read_json(&cp)?
    } else {
        Checkpoint::default()
    };
    Ok(Input {
        dir: dir.to_owned(),
        header,
        checkpoint,
    })
}

/// Where the next record of one shard's `groups.bin` starts; the file is
/// opened for each record, so a merge of many shards holds one file open.
struct Cursor {
    path: PathBuf,
    offset: u64,
    end: u64,
}

impl Cursor {
    fn next(&mut self, g: u64, rows: usize, size: u64) -> Result<GroupSums, RunError> {
        let mut f = File::open(&self.path)
            .map_err(|e| shard_err(&self.path, format!("cannot read: {e}")))?;
        f.seek(SeekFrom::Start(self.offset))
            .map_err(|e| shard_err(&self.path, format!("cannot read: {e}")))?;
        let mut r = Records {
            r: BufReader::new(f).take(self.end.saturating_sub(self.offset)),
            path: self.path.clone(),
            buf: Vec::new(),
        };
        let sums = r.next(g, rows, size)?;
        self.offset += r.buf.len() as u64;
        Ok(sums)
    }
}

/// Merges the shards in `dirs` (any order): refuses shards of different
/// runs (scenario, realisations, seed, version), a missing or repeated
/// shard, and an unfinished or damaged one, each with a message naming the
/// directory.
pub fn merge(dirs: &[PathBuf]) -> Result<Merged, RunError> {
    merge_observed(dirs, &crate::monte_carlo::Silent)
}

/// [`merge`], showing `observer` each kept realisation's final errors
/// ([`crate::monte_carlo::Observer::final_error`]) in index order.
pub fn merge_observed(
    dirs: &[PathBuf],
    observer: &dyn crate::monte_carlo::Observer,
) -> Result<Merged, RunError> {
    let Some(first) = dirs.first() else {
        return Err(shard_err(Path::new("."), "no shard directories given"));
    };
    let (inputs, first_toml, by_index) = read_shards(dirs)?;
    let h0 = inputs[0].header.clone();
    let n = h0.shards;
    let missing: Vec<String> = by_index
        .iter()
        .enumerate()
        .filter(|(_, s)| s.is_none())
        .map(|(k, _)| format!("{k}/{n}"))
        .collect();
    if !missing.is_empty() {
        return Err(shard_err(
            first,
            format!(
                "shard(s) {} of this run are missing (give all {n} directories)",
                missing.join(", ")
            ),
        ));
    }
    let order: Vec<&Input> = by_index
        .iter()
        .map(|s| &inputs[s.expect("every shard present")])
        .collect();
    let mut cursors: Vec<Cursor> = order
        .iter()
        .map(|inp| Cursor {
            path: inp.dir.join("groups.bin"),
            offset: 0,
            end: inp.checkpoint.bytes,
        })
        .collect();
    let nrows = usize::try_from(h0.rows).unwrap_or(usize::MAX);
    let origin = order[0].dir.join("scenario.toml");
    let scenario_toml = if std::ptr::eq(order[0], &inputs[0]) {
        first_toml
    } else {
        read_text(&origin)?
    };
    let mut sc = Scenario::from_text(&scenario_toml, &origin).map_err(|e| {
        shard_err(
            &origin,
            format!("the shards' scenario no longer loads: {e}"),
        )
    })?;
    if rows(&sc) != nrows || sc.name() != h0.scenario {
        return Err(shard_err(
            &origin,
            "its scenario.toml does not give the rows its shard.json says",
        ));
    }
    sc.set_warnings(h0.warnings.clone());
    let total = sum_groups(&mut cursors, &h0, nrows, observer)?;
    let timing = merged_timing(&order);
    let set = Settings {
        runs: h0.runs,
        seed: h0.seed,
        threads: timing.threads,
    };
    let mc = finish(&sc, set, total, timing)?;
    Ok(Merged {
        scenario: sc,
        scenario_toml,
        mc,
        shards: n,
    })
}

/// The shards read: the inputs in the order given, the first one's
/// `scenario.toml`, and for each shard index the input that holds it.
type Shards = (Vec<Input>, String, Vec<Option<usize>>);

/// Reads every shard directory (`dirs` not empty) and checks that they are
/// the finished shards of one run, each once.
fn read_shards(dirs: &[PathBuf]) -> Result<Shards, RunError> {
    let first = &dirs[0];
    let mut inputs: Vec<Input> = Vec::with_capacity(dirs.len());
    let mut first_toml = String::new();
    let mut by_index: Vec<Option<usize>> = Vec::new();
    for (i, dir) in dirs.iter().enumerate() {
        let inp = read_input(dir)?;
        let text = read_text(&dir.join("scenario.toml"))?;
        if i == 0 {
            first_toml = text;
            by_index = vec![None; inp.header.shards as usize];
        } else {
            let h0 = &inputs[0].header;
            let h = &inp.header;
            if !h0.same_run(h) {
                return Err(shard_err(
                    &inp.dir,
                    format!(
                        "a shard of another run than {}'s ({})",
                        first.display(),
                        h.differences(h0).join("; ")
                    ),
                ));
            }
            if body(&text) != body(&first_toml) {
                return Err(shard_err(
                    &inp.dir,
                    format!(
                        "a shard of another scenario: its scenario.toml differs from {}'s",
                        first.display()
                    ),
                ));
            }
        }
        let h = &inp.header;
        let slot = &mut by_index[h.shard as usize];
        if let Some(j) = *slot {
            return Err(shard_err(
                &inp.dir,
                format!(
                    "shard {} is given twice (also {})",
                    h.shard(),
                    inputs[j].dir.display()
                ),
            ));
        }
        *slot = Some(i);
        let count = h.shard().groups_of(h.groups);
        if inp.checkpoint.groups_done != count {
            return Err(shard_err(
                &inp.dir,
                format!(
                    "shard {} is not finished: {} of its {count} groups; rerun its command to \
                     continue",
                    h.shard(),
                    inp.checkpoint.groups_done
                ),
            ));
        }
        inputs.push(inp);
    }
    Ok((inputs, first_toml, by_index))
}

/// The run's sums: group `g` from shard `g mod n`'s `groups.bin`, in group
/// order, each shown to `observer`; every file must end at its last group.
fn sum_groups(
    cursors: &mut [Cursor],
    h0: &Header,
    nrows: usize,
    observer: &dyn crate::monte_carlo::Observer,
) -> Result<GroupSums, RunError> {
    let n = h0.shards;
    let mut total = GroupSums::zero(nrows);
    for g in 0..h0.groups {
        let size = group_range(g, h0.runs).count() as u64;
        let sums = cursors[(g % n) as usize].next(g, nrows, size)?;
        sums.show_finals(g, h0.runs, observer);
        total.absorb(sums);
    }
    for c in cursors.iter() {
        if c.offset != c.end {
            return Err(shard_err(
                &c.path,
                format!(
                    "holds {} bytes after its last group: damaged",
                    c.end - c.offset
                ),
            ));
        }
    }
    Ok(total)
}

/// The merged run's timing: the shards' filter time summed, the most
/// threads any used, their implementations in order of first use.
fn merged_timing(order: &[&Input]) -> Timing {
    let mut implementations: Vec<&str> = Vec::new();
    for inp in order {
        if !implementations.contains(&inp.checkpoint.implementation.as_str()) {
            implementations.push(&inp.checkpoint.implementation);
        }
    }
    Timing {
        wall_s: order.iter().map(|i| i.checkpoint.filter_wall_s).sum(),
        threads: order
            .iter()
            .map(|i| i.checkpoint.threads)
            .max()
            .unwrap_or(1),
        implementation: implementations.join("+"),
    }
}
