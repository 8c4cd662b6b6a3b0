//! Stage two: every value of the raw scenario checked and typed, section by
//! section; every problem collected with its key.

use sins_imu::{ErrorTerms, ImuModel};
use sins_strapdown::Trajectory;

use super::raw::{Choice, LimitsSpec, ScenarioSpec};
use crate::error::Problem;

mod aiding;
mod earth;
mod filter;
mod motion;

pub(super) use self::earth::earth;
pub(super) use self::filter::{filter, sensor};
pub(super) use self::motion::trajectory;

/// Problems found so far.
pub(super) struct Problems(pub Vec<Problem>);

impl Problems {
    fn push(&mut self, key: &str, message: impl AsRef<str>) {
        self.0.push(Problem::new(key, message.as_ref()));
    }

    /// `true` when every value is finite; else one problem for the first bad one.
    fn finite(&mut self, key: &str, v: &[f64]) -> bool {
        match v.iter().find(|x| !x.is_finite()) {
            Some(bad) => {
                self.push(key, format!("must be finite, got {bad}"));
                false
            }
            None => true,
        }
    }

    /// The known value of a choice, or a problem (and `fallback`).
    fn choice<T: Copy>(&mut self, key: &str, c: &Choice<T>, fallback: T) -> T {
        c.get().unwrap_or_else(|m| {
            self.push(key, m);
            fallback
        })
    }
}

/// Every number of the resolved scenario that is not finite (`nan`,
/// `inf` in TOML), wherever it is — in keys the run uses or not — as a
/// problem at its dotted key, unless that key already has one.
pub(super) fn non_finite(spec: &ScenarioSpec, p: &mut Problems) {
    fn walk(v: &toml::Value, key: &str, out: &mut Vec<(String, f64)>) {
        match v {
            toml::Value::Float(x) if !x.is_finite() => out.push((key.to_owned(), *x)),
            toml::Value::Table(t) => {
                for (k, v) in t {
                    let sub = if key.is_empty() {
                        k.clone()
                    } else {
                        format!("{key}.{k}")
                    };
                    walk(v, &sub, out);
                }
            }
            toml::Value::Array(a) => {
                for (i, v) in a.iter().enumerate() {
                    walk(v, &format!("{key}[{i}]"), out);
                }
            }
            _ => {}
        }
    }
    let Ok(v) = toml::Value::try_from(spec) else {
        return;
    };
    let mut bad = Vec::new();
    walk(&v, "", &mut bad);
    for (key, x) in bad {
        let reported =
            p.0.iter()
                .any(|q| key.starts_with(&q.key) || q.key.starts_with(&key));
        if !reported {
            p.push(&key, format!("{x} is not finite"));
        }
    }
}

/// A number as written by hand (`0.01`, `60`), or in exponent form when
/// that would be long (`1e-300`).
fn short(v: f64) -> String {
    if v == 0.0 || (1e-4..1e7).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// Whether `runs` realisations of `steps` steps fit the limits; the
/// message names the limit.
pub(super) fn job_size(steps: f64, runs: u64, l: &LimitsSpec) -> Result<(), String> {
    let r = runs as f64;
    if runs == 0 {
        return Err("must be ≥ 1".into());
    }
    if r > l.max_runs {
        return Err(format!(
            "{runs} realisations is above limits.max_runs = {:.3e} (raise it to run this)",
            l.max_runs
        ));
    }
    if steps * r > l.max_work {
        return Err(format!(
            "{runs} realisations of {steps:.3e} steps is {:.3e} realisation-steps, above \
             limits.max_work = {:.3e} (raise it to run this)",
            steps * r,
            l.max_work
        ));
    }
    Ok(())
}

/// `dt`, the number of steps and the decimation.
pub(super) fn timing(spec: &ScenarioSpec, p: &mut Problems) -> (f64, u64) {
    let dt = spec.dt_s;
    if p.finite("dt_s", &[dt]) && dt <= 0.0 {
        p.push("dt_s", format!("must be > 0, got {dt}"));
    }
    let duration = spec.duration_s;
    if p.finite("duration_s", &[duration]) && dt > 0.0 && duration < dt {
        p.push(
            "duration_s",
            format!("must be at least dt_s = {dt}, got {duration}"),
        );
    }
    if spec.runs == 0 {
        p.push("runs", "must be ≥ 1");
    }
    if spec.output.decimation == 0 {
        p.push("output.decimation", "must be ≥ 1");
    }
    let l = &spec.limits;
    let limits_ok = p.finite("limits.max_steps", &[l.max_steps])
        & p.finite("limits.max_runs", &[l.max_runs])
        & p.finite("limits.max_work", &[l.max_work])
        & p.finite("limits.max_rows", &[l.max_rows]);
    let mut steps = if dt > 0.0 && dt.is_finite() && duration.is_finite() {
        duration / dt + 1e-9
    } else {
        0.0
    };
    if limits_ok {
        if steps.floor() > l.max_steps {
            p.push(
                "duration_s",
                format!(
                    "{} s at dt_s = {} s is {:.3e} steps per realisation, above \
                     limits.max_steps = {:.3e} (raise it to run this)",
                    short(duration),
                    short(dt),
                    steps.floor(),
                    l.max_steps
                ),
            );
            steps = 0.0;
        }
        // (`runs = 0` is reported above, once.)
        if spec.runs > 0
            && let Err(msg) = job_size(steps.floor(), spec.runs, l)
        {
            p.push("runs", msg);
        }
        let decimation = spec.output.decimation.max(1) as f64;
        let rows = (steps.floor() / decimation).floor() + 1.0;
        if rows > l.max_rows {
            p.push(
                "output.decimation",
                format!(
                    "{rows:.3e} rows of rms.csv ({:.3e} steps / decimation {decimation}), above \
                     limits.max_rows = {:.3e}: raise output.decimation (or limits.max_rows)",
                    steps.floor(),
                    l.max_rows
                ),
            );
        }
    }
    (dt, steps.floor() as u64)
}

/// Warnings when the motion exceeds the sensor's range.
pub(super) fn range_warnings(
    spec: &ScenarioSpec,
    tr: &Trajectory,
    full: &ImuModel,
    terms: ErrorTerms,
    dt: f64,
) -> Vec<String> {
    let mut warnings = Vec::new();
    let (pf, pw) = tr.peak_signals_until(dt.max(spec.duration_s / 2000.0), spec.duration_s);
    for (name, peak, range, unit, scale) in [
        ("accelerometer", pf, full.accel().range(), "m/s²", 1.0),
        (
            "gyro",
            pw,
            full.gyro().range(),
            "°/s",
            180.0 / std::f64::consts::PI,
        ),
    ] {
        if let Some(r) = range
            && peak > r
        {
            let errors = toml::Value::try_from(&spec.sensor.errors)
                .ok()
                .and_then(|v| v.as_str().map(str::to_owned))
                .unwrap_or_default();
            warnings.push(format!(
                "the motion needs {:.3} {unit} on an {name} axis, beyond the {} range of ±{:.3} {unit}{}",
                peak * scale,
                spec.sensor.preset,
                r * scale,
                if terms.saturation {
                    "; the output saturates".to_owned()
                } else {
                    format!(" (saturation is not simulated with sensor.errors = \"{errors}\")")
                }
            ));
        }
    }
    warnings
}
