//! The truth and the sensors of the schema: how the truth is made, the
//! paper-mode trajectory, and the sensor preset with its figures.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::{Choice, Figure};

/// How the truth is made.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TruthName {
    /// The exact motion.
    Analytic,
    /// `(r, V, q)` propagated with the filter's integrator from the exact
    /// IMU samples.
    SameDiscretisation,
}

/// The motion.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectorySpec {
    /// `analytic` or `same_discretisation`.
    pub truth: Choice<TruthName>,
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

/// Which error terms of the sensor are simulated.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ErrorsName {
    /// White noise only.
    Ideal,
    /// Noise, bias, scale factor (eq. 7).
    Real,
    /// Everything the sensor file gives.
    All,
}

/// How the sensor's samples are drawn for the filter's steps.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NoisePathName {
    /// One sample per filter step, white noise of variance `N²/dt` (the
    /// paper's model).
    PerStep,
    /// The sensor simulated at `common_rate_hz` and averaged over each
    /// filter step: one physical noise for every `dt`.
    Common,
}

/// The simulated sensor.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorChoice {
    /// Preset name.
    pub preset: String,
    /// `ideal`, `real` or `all`.
    pub errors: Choice<ErrorsName>,
    /// `per_step` or `common`.
    pub noise_path: Choice<NoisePathName>,
    /// The rate of the common noise path, Hz (absent: the sensor file's
    /// `sample_rate_hz`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub common_rate_hz: Option<f64>,
    /// Accelerometer figures over the preset's.
    pub accel: BTreeMap<String, Figure>,
    /// Gyro figures over the preset's.
    pub gyro: BTreeMap<String, Figure>,
}
