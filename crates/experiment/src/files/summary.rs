//! `summary.json` of `sins run` (and `sins merge`), as typed structures:
//! [`RunSummary`] is what the file holds, written with [`serde_json`] and
//! read back the same way (`sins plot` reads it so).
//!
//! A number that is not finite (a NaN NEES where no filter runs, a
//! percentile over a realisation whose error overflowed) is written `null`,
//! which JSON can hold, and read back as NaN. A statistic missing from the
//! file (one written by an older `sins`, before that key existed) reads as
//! NaN too.

use serde::{Deserialize, Serialize};

use crate::monte_carlo::MonteCarlo;
use crate::scenario::Scenario;

/// The whole file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    /// The scenario's name.
    pub scenario: String,
    /// Realisations asked for.
    pub runs: u64,
    /// Realisations excluded because their filter failed.
    pub diverged: usize,
    /// The run's seed.
    pub seed: u64,
    /// Filter step, s.
    pub dt_s: f64,
    /// Length of a realisation, s.
    pub duration_s: f64,
    /// The filter.
    pub filter: FilterSummary,
    /// The Earth model.
    pub earth: EarthSummary,
    /// How the truth was made (`analytic` or `same_discretisation`).
    pub truth: String,
    /// The sensor.
    pub sensor: SensorSummary,
    /// Statistics at the last recorded time.
    #[serde(rename = "final")]
    pub last: FinalSummary,
    /// How long it took.
    pub timing: TimingSummary,
    /// The position NEES against its 99.9 % band (absent without a filter).
    pub consistency: Option<ConsistencySummary>,
    /// The realisations excluded, in index order.
    #[serde(default)]
    pub diverged_realisations: Vec<DivergedSummary>,
    /// The scenario's warnings.
    #[serde(default)]
    pub warnings: Vec<String>,
}

/// `filter`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FilterSummary {
    /// `ukf`, `srukf`, `ekf` or `none`.
    pub kind: String,
    /// State dimension.
    pub states: usize,
    /// `paper`, `heun` or `rk4`.
    pub integrator: String,
}

/// `earth`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EarthSummary {
    /// `flat` (paper mode) or `wgs84`.
    pub model: String,
}

/// `sensor`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SensorSummary {
    /// The preset's name or the sensor file's path, as the scenario gives it.
    pub preset: String,
    /// `ideal`, `real`, …
    pub errors: String,
}

/// `final`: the statistics at the last recorded time (m, m/s, deg).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FinalSummary {
    /// Time, s.
    pub t_s: f64,
    /// 3-D position RMS.
    #[serde(with = "finite", default = "nan")]
    pub rms_position_m: f64,
    /// Position RMS per axis (north, east, down).
    #[serde(with = "finite_n", default = "nan_n")]
    pub rms_position_axis_m: [f64; 3],
    /// 3-D velocity RMS.
    #[serde(with = "finite", default = "nan")]
    pub rms_velocity_mps: f64,
    /// RMS of the attitude-error angle.
    #[serde(with = "finite", default = "nan")]
    pub rms_attitude_deg: f64,
    /// Average position NEES (3 dof).
    #[serde(with = "finite", default = "nan")]
    pub nees_position: f64,
    /// Average position-and-velocity NEES (6 dof).
    #[serde(with = "finite", default = "nan")]
    pub nees_position_velocity: f64,
    /// 95 % confidence band of `rms_position_m`.
    #[serde(with = "finite_n", default = "nan_n")]
    pub rms_position_ci95_m: [f64; 2],
    /// The filter's mean 3-D position σ.
    #[serde(with = "finite", default = "nan")]
    pub sigma_position_m: f64,
    /// The filter's mean position σ per axis.
    #[serde(with = "finite_n", default = "nan_n")]
    pub sigma_position_axis_m: [f64; 3],
    /// Velocity RMS per axis.
    #[serde(with = "finite_n", default = "nan_n")]
    pub rms_velocity_axis_mps: [f64; 3],
    /// The filter's mean 3-D velocity σ.
    #[serde(with = "finite", default = "nan")]
    pub sigma_velocity_mps: f64,
    /// RMS of the roll, pitch and yaw errors.
    #[serde(with = "finite_n", default = "nan_n")]
    pub rms_roll_pitch_yaw_deg: [f64; 3],
    /// The filter's mean attitude σ (`sigma_att_deg` of `rms.csv`).
    #[serde(with = "finite", default = "nan")]
    pub sigma_attitude_deg: f64,
    /// Horizontal final error, 50 % of the realisations.
    #[serde(with = "finite", default = "nan")]
    pub cep50_m: f64,
    /// Horizontal final error, 95 %.
    #[serde(with = "finite", default = "nan")]
    pub cep95_m: f64,
    /// 3-D final error, 50 %.
    #[serde(with = "finite", default = "nan")]
    pub sep50_m: f64,
    /// 3-D final error, 95 %.
    #[serde(with = "finite", default = "nan")]
    pub sep95_m: f64,
    /// 95 % bounds of `nees_position` for the realisations kept.
    #[serde(with = "finite_n", default = "nan_n")]
    pub nees_position_bounds_95: [f64; 2],
}

/// `timing`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TimingSummary {
    /// Wall time of the Monte Carlo loop, s.
    pub filter_wall_s: f64,
    /// Filter steps per realisation.
    pub steps: u64,
    /// Wall time per realisation-step, ns.
    #[serde(with = "finite", default = "nan")]
    pub ns_per_step: f64,
    /// Threads used.
    pub threads: usize,
    /// Which filter code ran (`reference`, `fast-avx2-x4`, …).
    pub implementation: String,
}

/// `consistency`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ConsistencySummary {
    /// The 99.9 % two-sided band of the average position NEES.
    #[serde(with = "finite_n", default = "nan_n")]
    pub nees_position_band_999: [f64; 2],
    /// Fraction of the rows after `t_0` outside it.
    pub fraction_outside: f64,
    /// Fraction above it (or not finite).
    pub fraction_above: f64,
    /// Fraction below it.
    pub fraction_below: f64,
    /// `consistent` or `inconsistent`.
    pub verdict: String,
}

/// One excluded realisation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DivergedSummary {
    /// Its index.
    pub index: u64,
    /// The step at which its filter failed.
    pub step: u64,
    /// Why.
    pub reason: String,
}

/// A choice's name as the scenario file writes it.
fn name_of<T: Serialize>(v: &T) -> String {
    match serde_json::to_value(v) {
        Ok(serde_json::Value::String(s)) => s,
        other => format!("{other:?}"),
    }
}

fn nan() -> f64 {
    f64::NAN
}

fn nan_n<const N: usize>() -> [f64; N] {
    [f64::NAN; N]
}

/// An `f64` as a JSON number, `null` when not finite (read back as NaN).
mod finite {
    use serde::{Deserialize, Deserializer, Serializer};

    pub(super) fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        if v.is_finite() {
            s.serialize_f64(*v)
        } else {
            s.serialize_none()
        }
    }

    pub(super) fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    }
}

/// `[f64; N]` the same way, element by element.
mod finite_n {
    use serde::ser::SerializeTuple;
    use serde::{Deserialize, Deserializer, Serializer};

    pub(super) fn serialize<S: Serializer, const N: usize>(
        v: &[f64; N],
        s: S,
    ) -> Result<S::Ok, S::Error> {
        let mut t = s.serialize_tuple(N)?;
        for x in v {
            t.serialize_element(&x.is_finite().then_some(*x))?;
        }
        t.end()
    }

    pub(super) fn deserialize<'de, D: Deserializer<'de>, const N: usize>(
        d: D,
    ) -> Result<[f64; N], D::Error> {
        let v = Vec::<Option<f64>>::deserialize(d)?;
        let n = v.len();
        <[Option<f64>; N]>::try_from(v)
            .map(|a| a.map(|x| x.unwrap_or(f64::NAN)))
            .map_err(|_| serde::de::Error::invalid_length(n, &format!("{N} numbers").as_str()))
    }
}

impl RunSummary {
    /// The summary of a finished Monte Carlo of `sc`.
    #[must_use]
    pub fn of(sc: &Scenario, mc: &MonteCarlo) -> Self {
        let last = mc.rows.last().expect("at least the t0 row");
        let p = &mc.final_percentiles;
        Self {
            scenario: sc.name().to_owned(),
            runs: mc.runs,
            diverged: mc.diverged.len(),
            seed: mc.seed,
            dt_s: sc.dt(),
            duration_s: sc.steps() as f64 * sc.dt(),
            filter: FilterSummary {
                kind: sc.kind().name().to_owned(),
                states: sc.states().dim(),
                integrator: sc.integrator().name().to_owned(),
            },
            earth: EarthSummary {
                model: if sc.earth().is_some() {
                    "wgs84"
                } else {
                    "flat"
                }
                .to_owned(),
            },
            truth: name_of(&sc.spec().trajectory.truth),
            sensor: SensorSummary {
                preset: sc.spec().sensor.preset.clone(),
                errors: name_of(&sc.spec().sensor.errors),
            },
            last: FinalSummary {
                t_s: last.t,
                rms_position_m: last.rms_pos,
                rms_position_axis_m: last.rms_pos_axis,
                rms_velocity_mps: last.rms_vel,
                rms_attitude_deg: last.rms_att_deg,
                nees_position: last.nees_pos,
                nees_position_velocity: last.nees_pos_vel,
                rms_position_ci95_m: [last.rms_pos_ci95.0, last.rms_pos_ci95.1],
                sigma_position_m: last.sigma_pos,
                sigma_position_axis_m: last.sigma_pos_axis,
                rms_velocity_axis_mps: last.rms_vel_axis,
                sigma_velocity_mps: last.sigma_vel,
                rms_roll_pitch_yaw_deg: last.rms_euler_deg,
                sigma_attitude_deg: last.sigma_att_deg,
                cep50_m: p.cep50,
                cep95_m: p.cep95,
                sep50_m: p.sep50,
                sep95_m: p.sep95,
                nees_position_bounds_95: [mc.nees_pos_bounds.0, mc.nees_pos_bounds.1],
            },
            timing: TimingSummary {
                filter_wall_s: mc.filter_wall_s,
                steps: mc.steps,
                ns_per_step: mc.ns_per_step(),
                threads: mc.threads,
                implementation: mc.implementation.clone(),
            },
            consistency: mc.consistency().map(|c| ConsistencySummary {
                nees_position_band_999: [c.band.0, c.band.1],
                fraction_outside: c.outside(),
                fraction_above: c.above,
                fraction_below: c.below,
                verdict: if c.inconsistent() {
                    "inconsistent"
                } else {
                    "consistent"
                }
                .to_owned(),
            }),
            diverged_realisations: mc
                .diverged
                .iter()
                .map(|d| DivergedSummary {
                    index: d.index,
                    step: d.step,
                    reason: d.reason.clone(),
                })
                .collect(),
            warnings: sc.warnings().to_vec(),
        }
    }

    /// The file's text: pretty-printed, with a final end of line.
    #[must_use]
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a summary serialises") + "\n"
    }

    /// Reads a file's text.
    pub fn from_json(text: &str) -> Result<Self, serde_json::Error> {
        serde_json::from_str(text)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn non_finite_numbers_are_null_and_read_back_as_nan() {
        #[derive(Serialize, Deserialize)]
        struct T {
            #[serde(with = "finite", default = "nan")]
            a: f64,
            #[serde(with = "finite_n", default = "nan_n")]
            b: [f64; 3],
        }
        let text = serde_json::to_string(&T {
            a: f64::NAN,
            b: [1.5, f64::INFINITY, -2.0],
        })
        .unwrap();
        assert_eq!(text, r#"{"a":null,"b":[1.5,null,-2.0]}"#);
        let back: T = serde_json::from_str(&text).unwrap();
        assert!(back.a.is_nan() && back.b[1].is_nan());
        assert_eq!((back.b[0], back.b[2]), (1.5, -2.0));
        let short = serde_json::from_str::<T>(r#"{"a":1,"b":[1,2]}"#)
            .err()
            .unwrap();
        assert!(short.to_string().contains("3 numbers"), "{short}");
    }

    /// A summary of an older `sins`, without the keys added since (the σ's,
    /// the percentiles, the per-axis values), still reads: those are NaN.
    #[test]
    fn an_older_summary_reads_with_nan_for_the_newer_keys() {
        let old = r#"{
            "scenario": "fig1", "runs": 50, "diverged": 0, "seed": 2012,
            "dt_s": 0.01, "duration_s": 60.0,
            "filter": { "kind": "ukf", "states": 16, "integrator": "paper" },
            "earth": { "model": "flat" }, "truth": "analytic",
            "sensor": { "preset": "adis16354", "errors": "ideal" },
            "final": { "t_s": 60.0, "rms_position_m": 163.1, "rms_velocity_mps": 5.0,
                       "rms_attitude_deg": 0.3, "nees_position": 270000.0,
                       "nees_position_velocity": null,
                       "nees_position_bounds_95": [2.36, 3.72] },
            "timing": { "filter_wall_s": 1.0, "steps": 6000, "ns_per_step": 3.3,
                        "threads": 2, "implementation": "fast-avx2-x8" },
            "consistency": null
        }"#;
        let s = RunSummary::from_json(old).unwrap();
        assert_eq!((s.runs, s.last.rms_position_m), (50, 163.1));
        assert_eq!(s.last.nees_position_bounds_95, [2.36, 3.72]);
        assert!(s.last.cep50_m.is_nan() && s.last.sigma_position_axis_m[2].is_nan());
        assert!(s.last.nees_position_velocity.is_nan());
        assert!(s.warnings.is_empty() && s.diverged_realisations.is_empty());
    }
}
