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

use crate::error::{Problem, RunError, ScenarioError};
use crate::monte_carlo::shard::{Merged, Shard, body, merge_observed};
use crate::scenario::{Overrides, Scenario, leaves, load};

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

fn invalid(path: &Path, key: &str, message: &str) -> ScenarioError {
    ScenarioError::Invalid {
        path: path.to_owned(),
        problems: vec![Problem::new(key, message)],
    }
}

fn valid_name(n: &str) -> bool {
    !n.is_empty()
        && n.len() <= 64
        && n != "."
        && n != ".."
        && n.chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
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

    /// [`Sweep::load`] without validating every point (a task validates
    /// its own with [`Sweep::scenario`]).
    pub fn read(path: &Path) -> Result<Self, ScenarioError> {
        let mut top = load::top_table(path)?;
        let Some(sweep) = top.remove("sweep") else {
            return Err(invalid(
                path,
                "sweep",
                "missing: a sweep file is a scenario with a [sweep] table (`grid` or `points`)",
            ));
        };
        let toml::Value::Table(mut sweep) = sweep else {
            return Err(invalid(path, "sweep", "must be a table"));
        };
        let shards = match sweep.remove("shards") {
            None => 1,
            Some(toml::Value::Integer(n)) if (1..=1_000_000).contains(&n) => n as u64,
            Some(v) => {
                return Err(invalid(
                    path,
                    "sweep.shards",
                    &format!("must be an integer in 1 … 1000000, got {v}"),
                ));
            }
        };
        let grid = sweep.remove("grid");
        let list = sweep.remove("points");
        if let Some(k) = sweep.keys().next() {
            return Err(invalid(
                path,
                &format!("sweep.{k}"),
                "unknown key (a sweep has `shards`, and `grid` or `points`)",
            ));
        }
        let (keys, points) = match (grid, list) {
            (Some(toml::Value::Table(g)), None) => Self::grid(path, &g)?,
            (None, Some(toml::Value::Array(l))) => Self::list(path, &l)?,
            (Some(_), Some(_)) => {
                return Err(invalid(path, "sweep", "give `grid` or `points`, not both"));
            }
            (None, None) => {
                return Err(invalid(
                    path,
                    "sweep",
                    "needs a `grid` ([sweep.grid]) or `points` ([[sweep.points]])",
                ));
            }
            (Some(_), None) => return Err(invalid(path, "sweep.grid", "must be a table")),
            (None, Some(_)) => {
                return Err(invalid(path, "sweep.points", "must be an array of tables"));
            }
        };
        let mut points = points;
        let dir = path.parent().unwrap_or(Path::new("."));
        for p in &mut points {
            for (k, v) in &mut p.values {
                resolve_path(dir, k, v);
            }
        }
        let sweep = Self {
            path: path.to_owned(),
            top,
            shards,
            keys,
            points,
        };
        let tasks = sweep.points.len() as u64 * shards;
        if tasks > 1_000_000 {
            return Err(invalid(
                path,
                "sweep",
                &format!("{tasks} tasks: at most 1000000 (fewer points or shards)"),
            ));
        }
        Ok(sweep)
    }

    fn grid(path: &Path, g: &toml::Table) -> Result<(Vec<String>, Vec<Point>), ScenarioError> {
        let mut axes = leaves(g);
        axes.sort_by(|a, b| a.0.cmp(&b.0));
        let mut n: usize = 1;
        let mut values = Vec::new();
        for (key, v) in &axes {
            let k = format!("sweep.grid.{key}");
            let toml::Value::Array(vs) = v else {
                return Err(invalid(path, &k, "must be an array of the values to sweep"));
            };
            if vs.is_empty() {
                return Err(invalid(path, &k, "is empty"));
            }
            n = n.saturating_mul(vs.len());
            values.push(vs.clone());
        }
        if axes.is_empty() {
            return Err(invalid(path, "sweep.grid", "is empty"));
        }
        if n > MAX_POINTS {
            return Err(invalid(
                path,
                "sweep.grid",
                &format!("{n} points: at most {MAX_POINTS}"),
            ));
        }
        let width = (n.saturating_sub(1)).to_string().len().max(3);
        let keys: Vec<String> = axes.into_iter().map(|(k, _)| k).collect();
        let points = (0..n)
            .map(|i| {
                // The last key varies fastest.
                let mut rest = i;
                let mut vals = vec![toml::Value::Boolean(false); keys.len()];
                for (j, vs) in values.iter().enumerate().rev() {
                    vals[j] = vs[rest % vs.len()].clone();
                    rest /= vs.len();
                }
                Point {
                    name: format!("p{i:0width$}"),
                    values: keys.iter().cloned().zip(vals).collect(),
                }
            })
            .collect();
        Ok((keys, points))
    }

    fn list(path: &Path, l: &[toml::Value]) -> Result<(Vec<String>, Vec<Point>), ScenarioError> {
        if l.is_empty() {
            return Err(invalid(path, "sweep.points", "is empty"));
        }
        if l.len() > MAX_POINTS {
            return Err(invalid(
                path,
                "sweep.points",
                &format!("{} points: at most {MAX_POINTS}", l.len()),
            ));
        }
        let width = (l.len() - 1).to_string().len().max(3);
        let mut keys: Vec<String> = Vec::new();
        let mut points: Vec<Point> = Vec::new();
        for (i, p) in l.iter().enumerate() {
            let k = format!("sweep.points[{i}]");
            let toml::Value::Table(t) = p else {
                return Err(invalid(path, &k, "must be a table of values"));
            };
            let mut t = t.clone();
            let name = match t.remove("name") {
                None => format!("p{i:0width$}"),
                Some(toml::Value::String(s)) if valid_name(&s) => s,
                Some(v) => {
                    return Err(invalid(
                        path,
                        &format!("{k}.name"),
                        &format!(
                            "must be a name of letters, digits, `-`, `_`, `.` (at most 64), got {v}"
                        ),
                    ));
                }
            };
            if points.iter().any(|q| q.name == name) {
                return Err(invalid(
                    path,
                    &format!("{k}.name"),
                    &format!("`{name}` names two points"),
                ));
            }
            let values = leaves(&t);
            for (key, v) in &values {
                if matches!(v, toml::Value::Table(_)) {
                    return Err(invalid(
                        path,
                        &format!("{k}.{key}"),
                        "is an empty table: give the values it should set",
                    ));
                }
                if !keys.contains(key) {
                    keys.push(key.clone());
                }
            }
            points.push(Point { name, values });
        }
        Ok((keys, points))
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

    /// Merges every point's shards under `out`, in point order. A shard
    /// that does not make its point's run — missing, unfinished, damaged,
    /// or of another scenario than the sweep file now gives that point
    /// (the file was edited after the tasks ran) — is an error; a point
    /// whose every realisation diverged is its own `Err` in the list.
    pub fn merge_all(&self, out: &Path) -> Result<Vec<Result<Merged, RunError>>, RunError> {
        let silent = vec![
            &crate::monte_carlo::Silent as &dyn crate::monte_carlo::Observer;
            self.points.len()
        ];
        self.merge_all_observed(out, &silent)
    }

    /// [`Sweep::merge_all`], showing `observers[p]` point `p`'s final
    /// errors ([`crate::merge_observed`]).
    pub fn merge_all_observed(
        &self,
        out: &Path,
        observers: &[&dyn crate::monte_carlo::Observer],
    ) -> Result<Vec<Result<Merged, RunError>>, RunError> {
        let mut all = Vec::with_capacity(self.points.len());
        for p in 0..self.points.len() {
            let dirs: Vec<PathBuf> = (0..self.shards)
                .map(|k| out.join(&self.points[p].name).join(format!("shard-{k}")))
                .collect();
            let want = self.scenario(p).map_err(|e| RunError::Shard {
                path: self.path.clone(),
                message: e.to_string(),
            })?;
            let observer = observers
                .get(p)
                .copied()
                .unwrap_or(&crate::monte_carlo::Silent);
            match merge_observed(&dirs, observer) {
                Ok(m) => {
                    if body(&m.scenario_toml) != want.resolved_toml() {
                        return Err(RunError::Shard {
                            path: dirs[0].clone(),
                            message: format!(
                                "its scenario is not point {}'s as {} now gives it (the sweep \
                                 file or a file it names changed after the tasks ran): rerun \
                                 the point's tasks into an empty directory",
                                self.points[p].name,
                                self.path.display()
                            ),
                        });
                    }
                    all.push(Ok(m));
                }
                Err(e @ RunError::AllDiverged { .. }) => all.push(Err(e)),
                Err(e) => return Err(e),
            }
        }
        Ok(all)
    }

    /// The collected table (`sweep.csv`): a row per point — its name, the
    /// swept values (as TOML; empty where an explicit point leaves a key
    /// alone), then the realisations, divergences and the final row's
    /// statistics.
    #[must_use]
    pub fn table_csv(&self, merged: &[Result<Merged, RunError>]) -> String {
        let mut s = String::from("point");
        for k in &self.keys {
            s.push(',');
            s.push_str(&csv_field(k));
        }
        s.push_str(
            ",runs,diverged,t_s,rms_pos_m,rms_vel_mps,rms_att_deg,nees_pos,nees_pos_vel,\
             rms_pos_lo95_m,rms_pos_hi95_m,sigma_pos_m\n",
        );
        let num = |v: f64| {
            if v.is_finite() {
                format!("{v:e}")
            } else {
                String::new()
            }
        };
        for (p, m) in self.points.iter().zip(merged) {
            s.push_str(&csv_field(&p.name));
            for k in &self.keys {
                s.push(',');
                if let Some((_, v)) = p.values.iter().find(|(pk, _)| pk == k) {
                    s.push_str(&csv_field(&value_text(v)));
                }
            }
            match m {
                Ok(m) => {
                    let last = m.mc.rows.last().expect("a result has rows");
                    s.push_str(&format!(
                        ",{},{},{},{},{},{},{},{},{},{},{}\n",
                        m.mc.runs,
                        m.mc.diverged.len(),
                        num(last.t),
                        num(last.rms_pos),
                        num(last.rms_vel),
                        num(last.rms_att_deg),
                        num(last.nees_pos),
                        num(last.nees_pos_vel),
                        num(last.rms_pos_ci95.0),
                        num(last.rms_pos_ci95.1),
                        num(last.sigma_pos)
                    ));
                }
                Err(RunError::AllDiverged { runs, .. }) => {
                    s.push_str(&format!(",{runs},{runs},,,,,,,,,\n"));
                }
                Err(_) => s.push_str(",,,,,,,,,,,\n"),
            }
        }
        s
    }
}

/// Makes a point's file names (`log.*`, a sensor file as `sensor.preset`)
/// relative to the sweep file's directory, as the file's own are.
fn resolve_path(dir: &Path, key: &str, v: &mut toml::Value) {
    let is_path = matches!(
        key,
        "log.imu" | "log.imu_timetag" | "log.gnss" | "log.truth"
    ) || (key == "sensor.preset" && v.as_str().is_some_and(|p| p.ends_with(".toml")));
    if let toml::Value::String(p) = v
        && is_path
        && !p.is_empty()
        && Path::new(p.as_str()).is_relative()
    {
        *p = dir.join(p.as_str()).to_string_lossy().into_owned();
    }
}

/// A value as text: a string bare, anything else as TOML.
#[must_use]
pub fn value_text(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        v => v.to_string(),
    }
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_owned()
    }
}
