//! The filter part of the schema: which filter, its integrator, sigma
//! points, process noise, initial uncertainty and assumed sensor noise.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::{Choice, Figure};

/// Which filter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KindName {
    /// Unscented Kalman filter.
    Ukf,
    /// Square-root UKF.
    Srukf,
    /// Extended Kalman filter.
    Ekf,
    /// Plain strapdown.
    None,
}

/// The integrator of the filter's process model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum IntegratorName {
    /// The paper's.
    Paper,
    /// Trapezoidal.
    Heun,
    /// Four-stage Runge–Kutta.
    Rk4,
}

/// Which code may run the UKF.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ImplementationName {
    /// The structured SIMD filter where it applies.
    Auto,
    /// Always the reference filter.
    Reference,
}

/// Whether `x̂₀` is perturbed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InitialErrorName {
    /// Random in `run`, zero in `navigate`.
    Auto,
    /// `x̂₀ = truth + N(0, P₀)`.
    Random,
    /// `x̂₀ = truth`.
    Zero,
}

/// Where the 28-state filter's sensor errors start.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SensorStartName {
    /// `s = b = 0`.
    PriorMean,
    /// The true `s, b` plus the calibration residual.
    Calibrated,
    /// The true `s, b` exactly (`"true"`), `P₀` from `initial_sigma`.
    #[serde(rename = "true")]
    Exact,
}

/// The filter.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FilterSpec {
    /// `ukf`, `srukf`, `ekf`, `none`.
    pub kind: Choice<KindName>,
    /// 16 or 28.
    pub states: u64,
    /// `paper`, `heun`, `rk4`.
    pub integrator: Choice<IntegratorName>,
    /// Closed-form update for a linear measurement.
    pub linear_shortcut: bool,
    /// `auto` or `reference`.
    pub implementation: Choice<ImplementationName>,
    /// `auto`, `random` or `zero`.
    pub initial_error: Choice<InitialErrorName>,
    /// `prior_mean` or `calibrated`.
    pub initial_sensor_errors: Choice<SensorStartName>,
    /// Sigma points.
    pub sigma_points: SigmaSpec,
    /// Process-noise densities.
    pub process_noise: ProcessNoiseSpec,
    /// Initial standard deviations.
    pub initial_sigma: InitialSigmaSpec,
    /// Assumed noise densities.
    pub assumed_noise: AssumedNoiseSpec,
}

fn one() -> f64 {
    1.0
}
fn two() -> f64 {
    2.0
}

/// The sigma-point scheme and its own parameters (the table is replaced
/// whole by a file that gives it, never merged key by key).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "scheme", rename_all = "snake_case", deny_unknown_fields)]
pub enum SigmaSpec {
    /// Scaled (Van der Merwe): `α`, `β`, `κ`.
    Merwe {
        /// α (default 1).
        #[serde(default = "one")]
        alpha: f64,
        /// β (default 2).
        #[serde(default = "two")]
        beta: f64,
        /// κ (default 0).
        #[serde(default)]
        kappa: f64,
    },
    /// Julier's symmetric set: `κ`.
    Julier {
        /// κ (default 0).
        #[serde(default)]
        kappa: f64,
    },
    /// Spherical cubature (no parameters).
    Cubature,
    /// Spherical simplex: `W₀`.
    Simplex {
        /// W₀ (default 0).
        #[serde(default)]
        w0: f64,
    },
}

/// Process-noise spectral densities per component, `Q = diag(q) dt`; each
/// key names its unit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct ProcessNoiseSpec {
    pub position_m2_per_s: f64,
    pub velocity_m2_per_s3: f64,
    pub quaternion_per_s: f64,
    pub specific_force_m2_per_s5: f64,
    pub rate_rad2_per_s3: f64,
    pub accel_scale_factor_per_s: f64,
    pub gyro_scale_factor_per_s: f64,
    pub accel_bias_m2_per_s5: f64,
    pub gyro_bias_rad2_per_s3: f64,
}

/// The process-noise keys before they named their units: `(old, new)`.
pub const RENAMED_PROCESS_NOISE: [(&str, &str); 9] = [
    ("position", "position_m2_per_s"),
    ("velocity", "velocity_m2_per_s3"),
    ("quaternion", "quaternion_per_s"),
    ("specific_force", "specific_force_m2_per_s5"),
    ("rate", "rate_rad2_per_s3"),
    ("accel_scale_factor", "accel_scale_factor_per_s"),
    ("gyro_scale_factor", "gyro_scale_factor_per_s"),
    ("accel_bias", "accel_bias_m2_per_s5"),
    ("gyro_bias", "gyro_bias_rad2_per_s3"),
];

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
