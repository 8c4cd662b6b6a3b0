//! Reading a sweep file: the `[sweep]` table, its grid or list of
//! points, the points' names and paths.

use std::path::Path;

use super::{MAX_POINTS, Point, Sweep};
use crate::error::{Problem, ScenarioError};
use crate::scenario::{leaves, load};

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
