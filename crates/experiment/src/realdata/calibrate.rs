//! Calibration by innovations: one numeric setting scanned over a list of
//! values, the aided filter run over the whole log with every GNSS epoch
//! for each, and the value whose innovations are smallest.
//!
//! A timing error shows in the innovations first: an IMU clock `δt` off
//! the receiver's puts the GNSS position `v δt` away from where the
//! mechanization has the vehicle, along the track, changing with the speed,
//! which no state of the filter can absorb; so the mean normalised
//! innovation squared (NIS) of the position updates rises on either side
//! of the right offset. The same holds for the latency of a receiver's
//! velocity (`gnss.velocity_latency_s`, judged by the velocity NIS) and,
//! more weakly, for a lever arm or a mount angle (one component of an
//! array key is scanned as `KEY[INDEX]`, `gnss.lever_arm_m[1]`, the others
//! kept as the scenario has them). No outage is scheduled
//! (`gnss.outages.length_s = 0`): every epoch is an innovation.
//!
//! [`scan`] runs the values on up to `threads` workers (each run is
//! independent: the same numbers for any number of workers) and returns
//! them in ascending order; the best is the smallest
//! mean NIS, and where it has a neighbour on each side the vertex of the
//! parabola through the three ([`parabola_vertex`]) refines it between the
//! grid's values. The key must be a number of the scenario (checked once,
//! before any run); a value the scenario refuses or whose run fails (out of
//! range, the filter diverged) is kept with its error and judged last.

use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};

use crate::error::ScenarioError;
use crate::realdata::LogRunError;
use crate::realdata::aided::{AidedOptions, navigate_aided};
use crate::scenario::{Overrides, Scenario};

/// Which innovations judge a value.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Judge {
    /// The mean position NIS (3 dof): timing, lever arm.
    Position,
    /// The mean velocity NIS (3 dof): the velocity's latency.
    Velocity,
}

impl Judge {
    /// `"position"` or `"velocity"`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Judge::Position => "position",
            Judge::Velocity => "velocity",
        }
    }

    /// From its [`name`](Self::name).
    #[must_use]
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "position" => Some(Judge::Position),
            "velocity" => Some(Judge::Velocity),
            _ => None,
        }
    }
}

/// One value's run.
#[derive(Clone, Debug, PartialEq)]
pub struct ScanPoint {
    /// The value given to the key.
    pub value: f64,
    /// What the run gave, or why it failed.
    pub outcome: Result<Innovations, String>,
}

/// The innovation statistics of one run with every GNSS epoch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Innovations {
    /// Mean position NIS (3 for a consistent filter).
    pub position_nis_mean: f64,
    /// Fraction of position NIS inside the 95 % χ²(3) interval.
    pub position_inside_95: f64,
    /// Mean velocity NIS (NaN without velocity updates).
    pub velocity_nis_mean: f64,
    /// Fraction of velocity NIS inside the 95 % interval.
    pub velocity_inside_95: f64,
    /// Position updates the χ² gate rejected.
    pub position_rejected: u64,
    /// Velocity updates the gate rejected.
    pub velocity_rejected: u64,
}

impl Innovations {
    /// The mean NIS `judge` looks at.
    #[must_use]
    pub fn judged(&self, judge: Judge) -> f64 {
        match judge {
            Judge::Position => self.position_nis_mean,
            Judge::Velocity => self.velocity_nis_mean,
        }
    }
}

/// A scan's result.
#[derive(Clone, Debug, PartialEq)]
pub struct Scan {
    /// The dotted key scanned.
    pub key: String,
    /// What judged the values.
    pub judge: Judge,
    /// Every value, ascending.
    pub points: Vec<ScanPoint>,
    /// The index of the best value (`None` when no run gave a finite NIS).
    pub best: Option<usize>,
    /// The parabola's vertex through the best value and its two neighbours,
    /// where it has both and the three bend upwards.
    pub refined: Option<f64>,
    /// The key's value in the scenario as given (`None` where it is not a
    /// number, or not set and without a default in the resolved scenario).
    pub current: Option<f64>,
}

impl Scan {
    /// The scan as JSON: `key`, `by`, `best` (its value), `refined`,
    /// `scenario_value` and `points`, each `value` with the statistics of
    /// [`Innovations`] (non-finite ones `null`) or its `error` — what
    /// `calibration.json` holds beside the scenario's path.
    #[must_use]
    pub fn to_json(&self) -> serde_json::Value {
        let num =
            |x: f64| serde_json::Number::from_f64(x).map_or(serde_json::Value::Null, Into::into);
        let points: Vec<serde_json::Value> = self
            .points
            .iter()
            .map(|p| match &p.outcome {
                Ok(i) => serde_json::json!({
                    "value": p.value,
                    "position_nis_mean": num(i.position_nis_mean),
                    "position_inside_95": num(i.position_inside_95),
                    "velocity_nis_mean": num(i.velocity_nis_mean),
                    "velocity_inside_95": num(i.velocity_inside_95),
                    "position_rejected": i.position_rejected,
                    "velocity_rejected": i.velocity_rejected,
                }),
                Err(e) => serde_json::json!({ "value": p.value, "error": e }),
            })
            .collect();
        serde_json::json!({
            "key": self.key,
            "by": self.judge.name(),
            "best": self.best.map(|i| self.points[i].value),
            "refined": self.refined,
            "scenario_value": self.current,
            "points": points,
        })
    }
}

/// Why a scan could not run.
#[derive(Debug, thiserror::Error)]
pub enum ScanError {
    /// Fewer than one value, or a value that is not finite.
    #[error("{0}")]
    Values(String),
    /// The scenario (with the user's overrides) is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The key is not a number of the scenario (unknown, a table, a flag,
    /// an array without an index).
    #[error("{key}: {message}")]
    Key {
        /// The key scanned.
        key: String,
        /// What is wrong with it.
        message: String,
    },
    /// The scenario is valid but cannot be calibrated this way.
    #[error("{0}")]
    NotAided(String),
    /// A stop was asked for ([`crate::stop`]) during a run.
    #[error("interrupted at {key} = {value}: nothing was written")]
    Interrupted {
        /// The key scanned.
        key: String,
        /// The value whose run was stopped.
        value: f64,
    },
}

/// Runs the aided scenario at `path` (with `overrides`) once per value of
/// `key`, with every GNSS epoch (see the module docs).
///
/// # Errors
/// No or non-finite values; the scenario invalid as given; a key that is
/// not a number of it; a scenario that is not an aided Earth-mode one over
/// logs (or, judged by velocity, without velocity updates). A value that
/// makes the scenario invalid or the run fail is recorded in its
/// [`ScanPoint`] instead; a stop request ends the scan (the error names
/// the lowest value that was stopped).
///
/// The runs share `threads` workers (0: every core); each run is the same
/// whatever the number of workers.
pub fn scan(
    path: &Path,
    overrides: &Overrides,
    key: &str,
    values: &[f64],
    judge: Judge,
    threads: usize,
) -> Result<Scan, ScanError> {
    let mut values = values.to_vec();
    if values.is_empty() {
        return Err(ScanError::Values("no value to scan".into()));
    }
    if let Some(v) = values.iter().find(|v| !v.is_finite()) {
        return Err(ScanError::Values(format!("the value {v} is not finite")));
    }
    values.sort_by(f64::total_cmp);
    values.dedup();
    // Every epoch: neither periodic nor listed outages.
    let every_epoch = overrides
        .clone()
        .set("gnss.outages.length_s", 0.0)
        .set("gnss.outages.list", toml::Value::Array(Vec::new()));
    // The scenario as given first, so that its own problems are not put on
    // the key.
    let base = Scenario::from_file_with(path, &every_epoch)?;
    aided_over_logs(&base, judge)
        .map_err(|m| ScanError::NotAided(format!("{}: {m}", path.display())))?;
    let spec = toml::Value::try_from(base.spec()).ok();
    let target = Target::of(key, spec.as_ref()).map_err(|message| ScanError::Key {
        key: key.to_owned(),
        message,
    })?;
    let current = target.current();
    let scenario = |v: f64| -> Result<Scenario, String> {
        let value = target.value(v)?;
        let o = every_epoch.clone();
        let o = match &target {
            Target::Scalar { .. } => o.set(key, value),
            Target::Component { key, array, index } => {
                let mut a = array.clone();
                a[*index] = value;
                o.set(key, toml::Value::Array(a))
            }
        };
        Scenario::from_file_with(path, &o).map_err(|e| e.to_string())
    };
    let interrupted = |value: f64| ScanError::Interrupted {
        key: key.to_owned(),
        value,
    };
    let run = |value: f64| -> Result<Result<Innovations, String>, ScanError> {
        // After a stop request no further value starts (a run reads its
        // logs before its own first check).
        if crate::stop::requested() {
            return Err(interrupted(value));
        }
        let sc = scenario(value);
        Ok(
            match sc.map(|sc| navigate_aided(&sc, AidedOptions::default())) {
                Ok(Ok(run)) => {
                    let (n, c) = (&run.summary.nis, &run.summary.counts);
                    Ok(Innovations {
                        position_nis_mean: n.position_mean,
                        position_inside_95: n.position_inside_95,
                        velocity_nis_mean: n.velocity_mean,
                        velocity_inside_95: n.velocity_inside_95,
                        position_rejected: c.position_rejected,
                        velocity_rejected: c.velocity_rejected,
                    })
                }
                Ok(Err(LogRunError::Interrupted { .. })) => return Err(interrupted(value)),
                Ok(Err(e)) => Err(e.to_string()),
                Err(e) => Err(e),
            },
        )
    };
    let mut points = Vec::with_capacity(values.len());
    for (value, outcome) in values.iter().zip(run_all(&values, threads, run)) {
        points.push(ScanPoint {
            value: *value,
            outcome: outcome?,
        });
    }
    let judged = |p: &ScanPoint| p.outcome.as_ref().map_or(f64::NAN, |i| i.judged(judge));
    let best = points
        .iter()
        .enumerate()
        .filter(|(_, p)| judged(p).is_finite())
        .min_by(|a, b| judged(a.1).total_cmp(&judged(b.1)))
        .map(|(i, _)| i);
    let refined = best.and_then(|i| {
        let (a, c) = (points.get(i.checked_sub(1)?)?, points.get(i + 1)?);
        let b = &points[i];
        parabola_vertex(
            (a.value, judged(a)),
            (b.value, judged(b)),
            (c.value, judged(c)),
        )
    });
    Ok(Scan {
        key: key.to_owned(),
        judge,
        points,
        best,
        refined,
        current,
    })
}

/// `run` of every value on up to `threads` workers (0: every core), the
/// results in the values' order whatever the number of workers.
fn run_all<T: Send>(values: &[f64], threads: usize, run: impl Fn(f64) -> T + Sync) -> Vec<T> {
    let threads = crate::worker_threads(threads as u64).clamp(1, values.len().max(1));
    let next = AtomicUsize::new(0);
    let mut done: Vec<(usize, T)> = std::thread::scope(|s| {
        let workers: Vec<_> = (0..threads)
            .map(|_| {
                s.spawn(|| {
                    let mut mine = Vec::new();
                    loop {
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        let Some(&v) = values.get(i) else { break };
                        mine.push((i, run(v)));
                    }
                    mine
                })
            })
            .collect();
        workers
            .into_iter()
            .flat_map(|w| w.join().unwrap_or_else(|p| std::panic::resume_unwind(p)))
            .collect()
    });
    done.sort_unstable_by_key(|&(i, _)| i);
    done.into_iter().map(|(_, r)| r).collect()
}

/// The value at a dotted key of a TOML table.
fn lookup<'a>(table: &'a toml::Value, key: &str) -> Option<&'a toml::Value> {
    key.split('.').try_fold(table, |v, part| v.get(part))
}

/// Why a scenario cannot be calibrated: not aided, no GNSS log, or judged by
/// velocity without velocity updates.
fn aided_over_logs(sc: &Scenario, judge: Judge) -> Result<(), String> {
    let needs = "calibrating needs an aided scenario over logs (earth.model = \"wgs84\", \
                 filter.kind = \"ekf\", \"ukf\" or \"srukf\", log.imu and log.gnss)";
    let Some(e) = sc.earth().filter(|e| e.filter.is_some()) else {
        return Err(needs.into());
    };
    if e.log.imu.is_none() || e.log.gnss.is_none() {
        return Err(format!("{needs}: log.imu or log.gnss is not set"));
    }
    if judge == Judge::Velocity && !e.aiding.use_velocity {
        return Err("judged by the velocity NIS, but gnss.use_velocity = false".into());
    }
    Ok(())
}

/// What a scanned key sets: the value itself, or one component of an array
/// (`gnss.lever_arm_m[2]`), the others kept as the scenario has them; a
/// number of the scenario either way, a whole one where the scenario has
/// an integer there.
enum Target {
    Scalar {
        current: toml::Value,
    },
    Component {
        key: String,
        array: Vec<toml::Value>,
        index: usize,
    },
}

impl Target {
    /// From the key and the resolved scenario as TOML (every default filled
    /// in, so every valid key is there).
    fn of(key: &str, spec: Option<&toml::Value>) -> Result<Self, String> {
        let spec = spec.ok_or("the resolved scenario does not serialise as TOML")?;
        let kind = |v: &toml::Value| match v {
            toml::Value::Table(_) => "a table".to_owned(),
            toml::Value::Array(a) => format!("an array of {}: scan one as KEY[INDEX]", a.len()),
            v => format!("{} `{v}`", v.type_str()),
        };
        let number = |name: &str, v: &toml::Value| match v {
            toml::Value::Float(_) | toml::Value::Integer(_) => Ok(()),
            v => Err(format!("`{name}` is not a number (it is {})", kind(v))),
        };
        let Some((name, rest)) = key.split_once('[') else {
            let current =
                lookup(spec, key).ok_or_else(|| format!("`{key}` is not a key of the scenario"))?;
            number(key, current)?;
            return Ok(Target::Scalar {
                current: current.clone(),
            });
        };
        let index: usize = rest
            .strip_suffix(']')
            .and_then(|i| i.trim().parse().ok())
            .ok_or_else(|| format!("`{key}`: expected KEY[INDEX], the index a whole number"))?;
        let found =
            lookup(spec, name).ok_or_else(|| format!("`{name}` is not a key of the scenario"))?;
        let toml::Value::Array(array) = found else {
            return Err(format!("`{name}` is not an array (it is {})", kind(found)));
        };
        if index >= array.len() {
            return Err(format!(
                "`{name}` has {} component(s): index {index} is past its end",
                array.len()
            ));
        }
        number(key, &array[index])?;
        Ok(Target::Component {
            key: name.to_owned(),
            array: array.clone(),
            index,
        })
    }

    /// The value the scenario has.
    fn current(&self) -> Option<f64> {
        let v = match self {
            Target::Scalar { current } => current,
            Target::Component { array, index, .. } => &array[*index],
        };
        v.as_float().or_else(|| v.as_integer().map(|i| i as f64))
    }

    /// `v` as the TOML the key takes: an integer where the scenario has one.
    fn value(&self, v: f64) -> Result<toml::Value, String> {
        let integer = match self {
            Target::Scalar { current } => current.is_integer(),
            Target::Component { array, index, .. } => array[*index].is_integer(),
        };
        if !integer {
            return Ok(toml::Value::Float(v));
        }
        if v.fract() != 0.0 || v.abs() > 9.0e15 {
            return Err(format!("the key takes whole numbers, not {v}"));
        }
        Ok(toml::Value::Integer(v as i64))
    }
}

/// The abscissa of the vertex of the parabola through three points, when
/// they are finite, the abscissas distinct and the parabola opens upwards
/// (a minimum); `None` otherwise.
///
/// ```
/// use sins_experiment::realdata::calibrate::parabola_vertex;
/// let f = |x: f64| 2.0 * (x + 0.19) * (x + 0.19) + 1.0;
/// let v = parabola_vertex((-0.25, f(-0.25)), (-0.2, f(-0.2)), (-0.1, f(-0.1))).unwrap();
/// assert!((v + 0.19).abs() < 1e-12);
/// assert!(parabola_vertex((0.0, 0.0), (1.0, 1.0), (2.0, 0.0)).is_none());
/// ```
#[must_use]
pub fn parabola_vertex(a: (f64, f64), b: (f64, f64), c: (f64, f64)) -> Option<f64> {
    let ((x0, y0), (x1, y1), (x2, y2)) = (a, b, c);
    if ![x0, y0, x1, y1, x2, y2].iter().all(|v| v.is_finite()) {
        return None;
    }
    // The divided differences: y = y0 + f01 (x − x0) + f012 (x − x0)(x − x1).
    let (d01, d12, d02) = (x1 - x0, x2 - x1, x2 - x0);
    if d01 == 0.0 || d12 == 0.0 || d02 == 0.0 {
        return None;
    }
    let f01 = (y1 - y0) / d01;
    let f12 = (y2 - y1) / d12;
    let f012 = (f12 - f01) / d02;
    if f012.is_nan() || f012 <= 0.0 {
        return None;
    }
    Some(0.5 * (x0 + x1) - f01 / (2.0 * f012))
}

/// The values of a `--values` text: a comma-separated list (`-0.2,-0.1,0`)
/// or a range `FROM:TO:STEP` (both ends included when the step lands on
/// `TO`; at most 1 000 values).
///
/// # Errors
/// A field that is not a number, a step that is not positive, `TO` below
/// `FROM`, more than 1 000 values; each message names the field.
pub fn parse_values(text: &str) -> Result<Vec<f64>, String> {
    let num = |s: &str, what: &str| -> Result<f64, String> {
        s.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("{what} `{}` is not a finite number", s.trim()))
    };
    let parts: Vec<&str> = text.split(':').collect();
    match parts.as_slice() {
        [from, to, step] => {
            let (from, to, step) = (num(from, "FROM")?, num(to, "TO")?, num(step, "STEP")?);
            if step <= 0.0 {
                return Err(format!("STEP must be > 0, got {step}"));
            }
            if to < from {
                return Err(format!("TO ({to}) is below FROM ({from})"));
            }
            // A hair of slack so that 0.0:1.0:0.1 includes 1.0.
            let n = ((to - from) / step * (1.0 + 1e-12) + 1e-9).floor();
            if n.is_nan() || n >= 1000.0 {
                return Err(format!("`{}` is more than 1000 values", text.trim()));
            }
            // Written as decimals, the values are those decimals (−0.275,
            // not −0.27499999999999997).
            let places = decimals(parts[0])
                .zip(decimals(parts[2]))
                .map(|(a, b)| a.max(b));
            Ok((0..=n as u32)
                .map(|k| {
                    let v = from + f64::from(k) * step;
                    places
                        .filter(|&d| d <= 15)
                        .and_then(|d| format!("{v:.*}", d as usize).parse().ok())
                        .unwrap_or(v)
                        // −0.9 + 3 × 0.3 rounds to −0, which would be written "-0".
                        + 0.0
                })
                .collect())
        }
        [list] => list
            .split(',')
            .enumerate()
            .map(|(i, s)| num(s, &format!("value {}", i + 1)))
            .collect(),
        _ => Err(format!(
            "`{text}`: expected a list `a,b,c` or a range `FROM:TO:STEP`"
        )),
    }
}

/// The digits after the decimal point of a number written without an
/// exponent (`None` with one).
fn decimals(text: &str) -> Option<u32> {
    let t = text.trim();
    if t.contains(['e', 'E']) {
        return None;
    }
    Some(t.split_once('.').map_or(0, |(_, f)| f.len() as u32))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_parse_as_lists_and_ranges_with_clear_errors() {
        assert_eq!(parse_values("-0.2, -0.1,0").unwrap(), vec![-0.2, -0.1, 0.0]);
        assert_eq!(
            parse_values("-0.3:-0.2:0.025").unwrap(),
            vec![-0.3, -0.275, -0.25, -0.225, -0.2]
        );
        assert_eq!(parse_values("0:1:0.1").unwrap().len(), 11);
        assert_eq!(parse_values("0:1:0.1").unwrap()[10], 1.0);
        assert_eq!(parse_values("1e-3:3e-3:1e-3").unwrap().len(), 3);
        assert_eq!(parse_values("5:5:1").unwrap(), vec![5.0]);
        let v = parse_values("-0.9:0:0.3").unwrap();
        assert_eq!(v, vec![-0.9, -0.6, -0.3, 0.0]);
        assert!(v[3].is_sign_positive(), "no −0");
        for (bad, says) in [
            ("", "value 1"),
            ("0.1,x", "value 2 `x`"),
            ("0:1:0", "STEP must be > 0"),
            ("0:1:-0.1", "STEP must be > 0"),
            ("1:0:0.1", "below FROM"),
            ("0:1:1e-4", "more than 1000"),
            ("-1e308:1e308:1", "more than 1000"),
            ("0:1", "expected a list"),
            ("0:nan:0.1", "TO `nan`"),
            ("inf", "value 1 `inf`"),
        ] {
            let e = parse_values(bad).unwrap_err();
            assert!(e.contains(says), "{bad}: {e}");
        }
    }

    #[test]
    fn the_vertex_is_that_of_the_parabola_and_only_of_a_minimum() {
        // Uneven spacing, an exact parabola: its vertex to rounding.
        let f = |x: f64| 3.0 * (x - 0.7) * (x - 0.7) - 2.0;
        let v = parabola_vertex((0.1, f(0.1)), (0.5, f(0.5)), (1.6, f(1.6))).unwrap();
        assert!((v - 0.7).abs() < 1e-12, "{v}");
        // A straight line, a maximum, repeated abscissas, a NaN: none.
        assert!(parabola_vertex((0.0, 0.0), (1.0, 1.0), (2.0, 2.0)).is_none());
        assert!(parabola_vertex((0.0, 0.0), (1.0, 1.0), (2.0, 0.0)).is_none());
        assert!(parabola_vertex((0.0, 1.0), (0.0, 0.0), (2.0, 1.0)).is_none());
        assert!(parabola_vertex((0.0, 1.0), (1.0, f64::NAN), (2.0, 1.0)).is_none());
    }
}
