//! Stage one: the raw scenario as written (after inheritance and defaults).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
pub use sins_imu::Figure;

use crate::error::ScenarioError;

/// The defaults of every scenario (`defaults.toml` of this crate).
pub const DEFAULTS: &str = include_str!("defaults.toml");

/// A scenario as written, every default filled in.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioSpec {
    /// Name, used in `summary.json`.
    pub name: String,
    /// Free text.
    pub description: String,
    /// Sample interval, s.
    pub dt_s: f64,
    /// Duration, s.
    pub duration_s: f64,
    /// Realisations.
    pub runs: u64,
    /// Scenario seed.
    pub seed: u64,
    /// Worker threads (0: all cores).
    pub threads: u64,
    /// Motion.
    pub trajectory: TrajectorySpec,
    /// Sensor.
    pub sensor: SensorChoice,
    /// Filter.
    pub filter: FilterSpec,
    /// Output.
    pub output: OutputSpec,
}

/// The motion.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectorySpec {
    /// `analytic` or `same_discretisation`.
    pub truth: String,
    /// m.
    pub initial_position_m: [f64; 3],
    /// m/s.
    pub initial_velocity_mps: [f64; 3],
    /// Yaw, pitch, roll in degrees.
    pub initial_attitude_deg: [f64; 3],
    /// Scalar-first `Q_b^E`; replaces the angles when given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial_quaternion: Option<[f64; 4]>,
    /// `g^E`, m/s².
    pub gravity_mps2: [f64; 3],
    /// The segments.
    pub segments: Vec<SegmentSpec>,
}

/// One segment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum SegmentSpec {
    /// Constant acceleration and body rate.
    Constant {
        /// s.
        duration_s: f64,
        /// m/s², navigation frame.
        accel_mps2: [f64; 3],
        /// °/s, body frame.
        #[serde(default)]
        rate_dps: [f64; 3],
    },
    /// Coning motion.
    Coning {
        /// s.
        duration_s: f64,
        /// m/s², navigation frame.
        #[serde(default)]
        accel_mps2: [f64; 3],
        /// Cone half-angle, degrees.
        half_angle_deg: f64,
        /// Coning frequency, Hz.
        frequency_hz: f64,
    },
}

/// The simulated sensor.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorChoice {
    /// Preset name.
    pub preset: String,
    /// `ideal`, `real` or `all`.
    pub errors: String,
    /// Accelerometer figures over the preset's.
    pub accel: BTreeMap<String, Figure>,
    /// Gyro figures over the preset's.
    pub gyro: BTreeMap<String, Figure>,
}

/// The filter.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FilterSpec {
    /// `ukf`, `srukf`, `ekf`, `none`.
    pub kind: String,
    /// 16 or 28.
    pub states: u64,
    /// `paper`, `heun`, `rk4`.
    pub integrator: String,
    /// Closed-form update for a linear measurement.
    pub linear_shortcut: bool,
    /// `auto` (the fast path where it applies) or `reference`.
    pub implementation: String,
    /// `random` or `zero`.
    pub initial_error: String,
    /// `prior_mean` or `calibrated`.
    pub initial_sensor_errors: String,
    /// Sigma points.
    pub sigma_points: SigmaSpec,
    /// Process-noise densities.
    pub process_noise: ProcessNoiseSpec,
    /// Initial standard deviations.
    pub initial_sigma: InitialSigmaSpec,
    /// Assumed noise densities.
    pub assumed_noise: AssumedNoiseSpec,
}

/// Sigma-point scheme.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SigmaSpec {
    /// `merwe`, `julier`, `cubature`, `simplex`.
    pub scheme: String,
    /// α (merwe).
    pub alpha: f64,
    /// β (merwe).
    pub beta: f64,
    /// κ (merwe, julier).
    pub kappa: f64,
    /// W₀ (simplex).
    pub w0: f64,
}

/// Spectral densities, units²/s.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct ProcessNoiseSpec {
    pub position: f64,
    pub velocity: f64,
    pub quaternion: f64,
    pub specific_force: f64,
    pub rate: f64,
    pub accel_scale_factor: f64,
    pub gyro_scale_factor: f64,
    pub accel_bias: f64,
    pub gyro_bias: f64,
}

/// Standard deviations of `P₀`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct InitialSigmaSpec {
    pub position_m: f64,
    pub velocity_mps: f64,
    pub quaternion: f64,
    pub specific_force_mps2: f64,
    pub rate_rad_s: f64,
    pub accel_scale_factor: f64,
    pub gyro_scale_factor: f64,
    pub accel_bias_mps2: f64,
    pub gyro_bias_rad_s: f64,
}

/// Noise densities the filter assumes (empty: the sensor's).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AssumedNoiseSpec {
    /// `noise_density_<unit>` for the accelerometers.
    pub accel: BTreeMap<String, Figure>,
    /// `noise_density_<unit>` for the gyros.
    pub gyro: BTreeMap<String, Figure>,
}

/// Output.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// Every k-th step is written.
    pub decimation: u64,
}

/// Lays `top` over `base`: tables merge key by key, anything else is
/// replaced.
fn merge(base: &mut toml::Table, top: toml::Table) {
    for (k, v) in top {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(t)) => merge(b, t),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}

fn read_table(path: &Path) -> Result<toml::Table, ScenarioError> {
    let text = std::fs::read_to_string(path).map_err(|e| ScenarioError::Io {
        path: path.to_owned(),
        message: e.to_string(),
    })?;
    text.parse::<toml::Table>()
        .map_err(|e| ScenarioError::Parse {
            path: path.to_owned(),
            message: e.to_string(),
        })
}

/// Reads a scenario file with its `base` chain (relative to each file's
/// directory), laid over [`DEFAULTS`]. Fails on a missing file, a TOML
/// error, a `base` cycle, or a key or type the schema does not know.
pub fn load(path: &Path) -> Result<ScenarioSpec, ScenarioError> {
    let mut chain: Vec<(PathBuf, toml::Table)> = Vec::new();
    let mut next = Some(path.to_owned());
    let mut referrer: Option<PathBuf> = None;
    while let Some(p) = next.take() {
        let canonical = p.canonicalize().map_err(|e| match &referrer {
            None => ScenarioError::Io {
                path: p.clone(),
                message: e.to_string(),
            },
            Some(r) => ScenarioError::Invalid {
                path: r.clone(),
                problems: vec![format!("base: cannot read `{}`: {e}", p.display())],
            },
        })?;
        if chain.iter().any(|(c, _)| *c == canonical) {
            return Err(ScenarioError::Invalid {
                path: path.to_owned(),
                problems: vec![format!(
                    "base: `{}` inherits from itself (through the base chain)",
                    p.display()
                )],
            });
        }
        let mut table = read_table(&p)?;
        if let Some(b) = table.remove("base") {
            let toml::Value::String(b) = b else {
                return Err(ScenarioError::Invalid {
                    path: p,
                    problems: vec!["base: must be a file name (a string)".into()],
                });
            };
            let dir = p.parent().unwrap_or(Path::new("."));
            next = Some(dir.join(b));
            referrer = Some(p.clone());
        }
        chain.push((canonical, table));
    }
    let defaults: toml::Table = DEFAULTS.parse().expect("the built-in defaults parse");
    // Check each file on its own first, so that an unknown key or a wrong
    // type is reported against the file that holds it.
    for (p, t) in &chain {
        let mut alone = defaults.clone();
        merge(&mut alone, t.clone());
        from_table(alone, p)?;
    }
    let mut merged = defaults;
    for (_, t) in chain.into_iter().rev() {
        merge(&mut merged, t);
    }
    from_table(merged, path)
}

/// Parses a scenario given as text (no `base`), laid over [`DEFAULTS`].
pub fn parse(text: &str, origin: &Path) -> Result<ScenarioSpec, ScenarioError> {
    let mut top: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| ScenarioError::Parse {
            path: origin.to_owned(),
            message: e.to_string(),
        })?;
    if top.remove("base").is_some() {
        return Err(ScenarioError::Invalid {
            path: origin.to_owned(),
            problems: vec!["base: only scenario files read from disk may inherit".into()],
        });
    }
    let mut merged: toml::Table = DEFAULTS.parse().expect("the built-in defaults parse");
    merge(&mut merged, top);
    from_table(merged, origin)
}

fn from_table(t: toml::Table, path: &Path) -> Result<ScenarioSpec, ScenarioError> {
    ScenarioSpec::deserialize(toml::Value::Table(t)).map_err(|e| ScenarioError::Parse {
        path: path.to_owned(),
        message: e.to_string(),
    })
}

impl ScenarioSpec {
    /// The scenario as TOML that `load`/`parse` accept back.
    #[must_use]
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a scenario serialises")
    }
}
