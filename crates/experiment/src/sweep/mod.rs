//! Sweeps: many scenarios from one file, split into tasks for a batch
//! scheduler (`docs/cluster.md`).
//!
//! A sweep file is a scenario file (with `base`, if it likes) plus a
//! `[sweep]` table:
//!
//! ```toml
//! base = "../paper/table.toml"
//! [sweep]
//! shards = 2                  # tasks per point (default 1)
//! [sweep.grid]                # every combination of the values
//! dt_s = [0.001, 0.01, 0.1]
//! filter.states = [16, 28]
//! ```
//!
//! or, instead of `grid`, an explicit list `[[sweep.points]]`, each a table
//! of values (dotted keys or sub-tables) with an optional `name`. A grid's
//! keys are taken in alphabetical order, the first varying slowest; its
//! points are named `p000`, `p001`, …. Each point is the file's scenario
//! with its values laid over it, as `--set` would. Task `I` is shard
//! `I mod shards` of point `I div shards`.

use std::path::{Path, PathBuf};

use crate::error::{Problem, ScenarioError};
use crate::monte_carlo::shard::Shard;
use crate::scenario::{Overrides, Scenario, load};

mod collect;
mod read;

pub use self::collect::value_text;

/// The most points a sweep may have.
pub const MAX_POINTS: usize = 100_000;

/// One point of a sweep: its name and the values it sets.
#[derive(Clone, Debug, PartialEq)]
pub struct Point {
    /// Directory name of its results (`p000`, or the name given).
    pub name: String,
    /// `(dotted key, value)` in the order of [`Sweep::keys`] (an explicit
    /// point sets only some of them).
    pub values: Vec<(String, toml::Value)>,
}

/// One task: a shard of a point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Task {
    /// `I`.
    pub index: u64,
    /// Which point ([`Sweep::points`]).
    pub point: usize,
    /// Which shard of it.
    pub shard: Shard,
}

/// A sweep file, expanded and checked.
#[derive(Clone, Debug)]
pub struct Sweep {
    path: PathBuf,
    top: toml::Table,
    shards: u64,
    keys: Vec<String>,
    points: Vec<Point>,
}

impl Sweep {
    /// Reads a sweep file and expands its points; every point's scenario is
    /// loaded and validated here, so that a bad point is found before any
    /// task is submitted (what `plan` and `collect` do).
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let sweep = Self::read(path)?;
        for p in 0..sweep.points.len() {
            sweep.scenario(p)?;
        }
        Ok(sweep)
    }
    /// The file.
    #[must_use]
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Tasks per point.
    #[must_use]
    pub fn shards(&self) -> u64 {
        self.shards
    }

    /// The swept keys (the columns of the collected table).
    #[must_use]
    pub fn keys(&self) -> &[String] {
        &self.keys
    }

    /// The points.
    #[must_use]
    pub fn points(&self) -> &[Point] {
        &self.points
    }

    /// Every task, in order.
    pub fn tasks(&self) -> impl Iterator<Item = Task> + '_ {
        (0..self.points.len() as u64 * self.shards).map(|i| self.task_unchecked(i))
    }

    fn task_unchecked(&self, i: u64) -> Task {
        Task {
            index: i,
            point: (i / self.shards) as usize,
            shard: Shard {
                index: i % self.shards,
                count: self.shards,
            },
        }
    }

    /// Task `i`, or why there is none.
    pub fn task(&self, i: u64) -> Result<Task, String> {
        let n = self.points.len() as u64 * self.shards;
        if i < n {
            Ok(self.task_unchecked(i))
        } else {
            Err(format!("task {i}: this sweep has tasks 0 … {}", n - 1))
        }
    }

    /// The overrides of point `p`: its `sensor.preset` first (so that a new
    /// preset drops only the overlays inherited from the file, not those
    /// the point sets itself), then its other values.
    #[must_use]
    pub fn overrides(&self, p: usize) -> Overrides {
        let values = &self.points[p].values;
        let preset = values.iter().filter(|(k, _)| k == "sensor.preset");
        let rest = values.iter().filter(|(k, _)| k != "sensor.preset");
        preset
            .chain(rest)
            .fold(Overrides::none(), |o, (k, v)| o.set(k, v.clone()))
    }

    /// Point `p`'s scenario: the file without its `[sweep]`, the point's
    /// values laid over it.
    pub fn scenario(&self, p: usize) -> Result<Scenario, ScenarioError> {
        let point = &self.points[p];
        let spec = load::load_chain(&self.path, Some(self.top.clone()), &self.overrides(p))
            .map(|(s, _)| s)
            .map_err(|e| Self::at_point(e, &point.name))?;
        Scenario::from_spec(spec, &self.path).map_err(|e| Self::at_point(e, &point.name))
    }

    fn at_point(e: ScenarioError, name: &str) -> ScenarioError {
        match e {
            ScenarioError::Invalid { path, problems } => ScenarioError::Invalid {
                path,
                problems: problems
                    .into_iter()
                    .map(|p| Problem::new(&p.key, &format!("(point {name}) {}", p.message)))
                    .collect(),
            },
            e => e,
        }
    }

    /// Where task `t` writes its shard under `out`.
    #[must_use]
    pub fn shard_dir(&self, out: &Path, t: &Task) -> PathBuf {
        out.join(&self.points[t.point].name)
            .join(format!("shard-{}", t.shard.index))
    }

    /// Where the merged result of point `p` goes under `out`.
    #[must_use]
    pub fn result_dir(&self, out: &Path, p: usize) -> PathBuf {
        out.join(&self.points[p].name).join("result")
    }
}
