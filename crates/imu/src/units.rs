//! Datasheet units: the one place where they are converted to SI.
//!
//! Sensor figures are named `<figure>_<unit>` (for example
//! `noise_density_dps_rthz`); a figure without a unit suffix is in SI (or, for
//! ratios, a plain ratio). The tables below are the complete list of accepted
//! units; every conversion in the project goes through [`Unit::to_si`].
//! Conversions from `g` always use the standard gravity [`G0`]
//! `= 9.80665 m/s²`, whatever gravity a scenario uses.
//!
//! | dimension | SI | accepted suffixes |
//! |---|---|---|
//! | gyro signal (range, bias, LSB) | rad/s | `rad_s`, `dps` (°/s), `deg_h` (°/h) |
//! | gyro noise density | rad/s/√Hz | `rad_s_rthz`, `rad_rts` (rad/√s), `dps_rthz` (°/s/√Hz), `deg_h_rthz` (°/h/√Hz), `deg_rth` (°/√h, angle random walk) |
//! | gyro rate random walk | rad/s/√s | `rad_s_rts`, `dps_rts` (°/s/√s), `deg_h_rth` (°/h/√h) |
//! | accel signal | m/s² | `m_s2`, `g`, `mg`, `ug` (µg) |
//! | accel noise density | m/s²/√Hz | `m_s2_rthz`, `m_s_rts` (m/s/√s), `mg_rthz`, `ug_rthz` (µg/√Hz), `m_s_rth` (m/s/√h, velocity random walk) |
//! | accel random walk | m/s²/√s | `m_s2_rts`, `mg_rts`, `ug_rts` (µg/√s), `ug_rth` (µg/√h) |
//! | ratio (scale factor) | 1 | *(none)*, `pct` (%), `ppm` |
//! | time | s | `s` |
//!
//! A noise density of `N` (units/√Hz, the one-sided white-noise level) is the
//! same number as the random walk coefficient in units·√s, and as the Allan
//! deviation at τ = 1 s; `1 °/√h = (π/180)/60 rad/s/√Hz`.

use std::f64::consts::PI;

/// Standard gravity, m/s², used for every conversion from `g`, `mg`, `µg`.
pub const G0: f64 = 9.806_65;

/// One degree in radians.
const DEG: f64 = PI / 180.0;

/// Which sensor triad a figure belongs to; it decides the physical dimension
/// of signal-like figures (rad/s for the gyro, m/s² for the accelerometer).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Triad {
    /// Accelerometers (specific force, m/s²).
    Accel,
    /// Gyroscopes (angular rate, rad/s).
    Gyro,
}

impl Triad {
    /// The key prefix used in sensor files and error messages (`accel`, `gyro`).
    #[must_use]
    pub const fn key(self) -> &'static str {
        match self {
            Self::Accel => "accel",
            Self::Gyro => "gyro",
        }
    }
}

impl std::fmt::Display for Triad {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.key())
    }
}

/// The physical dimension of a figure.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dimension {
    /// The sensed signal: rad/s or m/s².
    Signal,
    /// White-noise density: signal/√Hz.
    Density,
    /// Random-walk coefficient of the bias: signal/√s.
    RandomWalk,
    /// A dimensionless ratio.
    Ratio,
    /// Seconds.
    Time,
}

/// An accepted unit: its key suffix and the factor that takes it to SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Unit {
    /// Key suffix (`""` for SI ratios, else e.g. `"dps_rthz"`).
    pub suffix: &'static str,
    /// SI value of one of these units.
    pub factor: f64,
    /// Human-readable unit symbol.
    pub symbol: &'static str,
}

impl Unit {
    /// Converts a value in this unit to SI.
    ///
    /// ```
    /// use sins_imu::units::{Dimension, Triad, units};
    /// let dps = units(Triad::Gyro, Dimension::Signal).iter().find(|u| u.suffix == "dps").unwrap();
    /// assert_eq!(dps.to_si(180.0), std::f64::consts::PI);
    /// ```
    #[must_use]
    pub fn to_si(&self, value: f64) -> f64 {
        value * self.factor
    }
}

const fn u(suffix: &'static str, factor: f64, symbol: &'static str) -> Unit {
    Unit {
        suffix,
        factor,
        symbol,
    }
}

const GYRO_SIGNAL: &[Unit] = &[
    u("rad_s", 1.0, "rad/s"),
    u("dps", DEG, "°/s"),
    u("deg_h", DEG / 3600.0, "°/h"),
];
const GYRO_DENSITY: &[Unit] = &[
    u("rad_s_rthz", 1.0, "rad/s/√Hz"),
    u("rad_rts", 1.0, "rad/√s"),
    u("dps_rthz", DEG, "°/s/√Hz"),
    u("deg_h_rthz", DEG / 3600.0, "°/h/√Hz"),
    u("deg_rth", DEG / 60.0, "°/√h"),
];
const GYRO_RW: &[Unit] = &[
    u("rad_s_rts", 1.0, "rad/s/√s"),
    u("dps_rts", DEG, "°/s/√s"),
    u("deg_h_rth", DEG / 3600.0 / 60.0, "°/h/√h"),
];
const ACCEL_SIGNAL: &[Unit] = &[
    u("m_s2", 1.0, "m/s²"),
    u("g", G0, "g"),
    u("mg", G0 * 1e-3, "mg"),
    u("ug", G0 * 1e-6, "µg"),
];
const ACCEL_DENSITY: &[Unit] = &[
    u("m_s2_rthz", 1.0, "m/s²/√Hz"),
    u("m_s_rts", 1.0, "m/s/√s"),
    u("mg_rthz", G0 * 1e-3, "mg/√Hz"),
    u("ug_rthz", G0 * 1e-6, "µg/√Hz"),
    u("m_s_rth", 1.0 / 60.0, "m/s/√h"),
];
const ACCEL_RW: &[Unit] = &[
    u("m_s2_rts", 1.0, "m/s²/√s"),
    u("mg_rts", G0 * 1e-3, "mg/√s"),
    u("ug_rts", G0 * 1e-6, "µg/√s"),
    u("ug_rth", G0 * 1e-6 / 60.0, "µg/√h"),
];
const RATIO: &[Unit] = &[u("", 1.0, "1"), u("pct", 1e-2, "%"), u("ppm", 1e-6, "ppm")];
const TIME: &[Unit] = &[u("s", 1.0, "s")];

/// The accepted units of a dimension for a triad (the tables of the module
/// documentation).
///
/// ```
/// use sins_imu::units::{Dimension, Triad, units};
/// let vrw = units(Triad::Accel, Dimension::Density).iter().find(|u| u.suffix == "m_s_rth").unwrap();
/// assert_eq!(vrw.to_si(60.0), 1.0); // 60 m/s/√h = 1 m/s²/√Hz
/// ```
#[must_use]
pub fn units(triad: Triad, dim: Dimension) -> &'static [Unit] {
    match (triad, dim) {
        (Triad::Gyro, Dimension::Signal) => GYRO_SIGNAL,
        (Triad::Gyro, Dimension::Density) => GYRO_DENSITY,
        (Triad::Gyro, Dimension::RandomWalk) => GYRO_RW,
        (Triad::Accel, Dimension::Signal) => ACCEL_SIGNAL,
        (Triad::Accel, Dimension::Density) => ACCEL_DENSITY,
        (Triad::Accel, Dimension::RandomWalk) => ACCEL_RW,
        (_, Dimension::Ratio) => RATIO,
        (_, Dimension::Time) => TIME,
    }
}

/// A sensor figure: what a key means, whatever unit it is given in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Quantity {
    /// Measurement range (saturation), ± this value.
    Range,
    /// White-noise density `N`; discrete σ = `N/√dt`.
    NoiseDensity,
    /// Fixed bias, per axis.
    Bias,
    /// 1σ spread of the turn-on bias, drawn once per realisation.
    BiasSigma,
    /// Fixed scale-factor error, per axis.
    ScaleFactor,
    /// 1σ spread of the scale-factor error, drawn once per realisation.
    ScaleFactorSigma,
    /// Steady-state σ of the first-order Gauss–Markov in-run bias.
    BiasInstability,
    /// Correlation time τ of the Gauss–Markov bias.
    BiasInstabilityTau,
    /// Rate (or acceleration) random walk of the bias.
    RandomWalk,
    /// Quantisation step (one LSB).
    Quantum,
}

impl Quantity {
    /// Every quantity, in the order sensor files list them.
    pub const ALL: [Self; 10] = [
        Self::Range,
        Self::NoiseDensity,
        Self::Bias,
        Self::BiasSigma,
        Self::ScaleFactor,
        Self::ScaleFactorSigma,
        Self::BiasInstability,
        Self::BiasInstabilityTau,
        Self::RandomWalk,
        Self::Quantum,
    ];

    /// The key stem (`noise_density`, `bias_sigma`, …).
    #[must_use]
    pub const fn stem(self) -> &'static str {
        match self {
            Self::Range => "range",
            Self::NoiseDensity => "noise_density",
            Self::Bias => "bias",
            Self::BiasSigma => "bias_sigma",
            Self::ScaleFactor => "scale_factor",
            Self::ScaleFactorSigma => "scale_factor_sigma",
            Self::BiasInstability => "bias_instability",
            Self::BiasInstabilityTau => "bias_instability_tau",
            Self::RandomWalk => "random_walk",
            Self::Quantum => "quantum",
        }
    }

    /// The physical dimension.
    #[must_use]
    pub const fn dimension(self) -> Dimension {
        match self {
            Self::Range | Self::Bias | Self::BiasSigma | Self::BiasInstability | Self::Quantum => {
                Dimension::Signal
            }
            Self::NoiseDensity => Dimension::Density,
            Self::RandomWalk => Dimension::RandomWalk,
            Self::ScaleFactor | Self::ScaleFactorSigma => Dimension::Ratio,
            Self::BiasInstabilityTau => Dimension::Time,
        }
    }

    /// Whether the figure may differ per axis (`[x, y, z]`) or is one number.
    #[must_use]
    pub const fn per_axis(self) -> bool {
        !matches!(self, Self::Range | Self::BiasInstabilityTau | Self::Quantum)
    }

    /// Every key accepted for this quantity in a triad.
    ///
    /// ```
    /// use sins_imu::units::{Quantity, Triad};
    /// assert_eq!(Quantity::Range.keys(Triad::Accel), ["range_m_s2", "range_g", "range_mg", "range_ug"]);
    /// assert_eq!(Quantity::ScaleFactor.keys(Triad::Gyro)[0], "scale_factor");
    /// ```
    #[must_use]
    pub fn keys(self, triad: Triad) -> Vec<String> {
        units(triad, self.dimension())
            .iter()
            .map(|u| key_of(self.stem(), u.suffix))
            .collect()
    }
}

fn key_of(stem: &str, suffix: &str) -> String {
    if suffix.is_empty() {
        stem.to_owned()
    } else {
        format!("{stem}_{suffix}")
    }
}

/// Why a figure key was not understood.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum KeyError {
    /// No figure has this name.
    #[error("unknown figure `{triad}.{key}`; the figures are {known}")]
    UnknownFigure {
        /// The triad.
        triad: Triad,
        /// The key as given.
        key: String,
        /// The accepted stems.
        known: String,
    },
    /// The figure is known but not in this unit.
    #[error("unknown unit in `{triad}.{key}`; {stem} is accepted as {accepted}")]
    UnknownUnit {
        /// The triad.
        triad: Triad,
        /// The key as given.
        key: String,
        /// The figure's stem.
        stem: &'static str,
        /// The accepted keys for this figure.
        accepted: String,
    },
}

impl KeyError {
    /// What is wrong, without repeating the key (for messages that already
    /// start with it).
    #[must_use]
    pub fn reason(&self) -> String {
        match self {
            Self::UnknownFigure { known, .. } => format!("unknown figure; the figures are {known}"),
            Self::UnknownUnit { stem, accepted, .. } => {
                format!("unknown unit; {stem} is accepted as {accepted}")
            }
        }
    }
}

/// Parses a figure key such as `noise_density_dps_rthz` into its quantity and
/// unit. `arw_…` (gyro) and `vrw_…` (accel) are accepted as aliases of
/// `noise_density_…`.
///
/// ```
/// use sins_imu::units::{parse_key, Quantity, Triad};
/// let (q, unit) = parse_key(Triad::Gyro, "arw_deg_rth").unwrap();
/// assert_eq!(q, Quantity::NoiseDensity);
/// assert!((unit.to_si(4.2) - 1.2217e-3).abs() < 1e-7);
/// assert!(parse_key(Triad::Gyro, "bias_instabilty_dps").is_err());
/// ```
pub fn parse_key(triad: Triad, key: &str) -> Result<(Quantity, Unit), KeyError> {
    let alias = match triad {
        Triad::Gyro => "arw",
        Triad::Accel => "vrw",
    };
    let normalised = match key.strip_prefix(alias) {
        Some(rest) if rest.is_empty() || rest.starts_with('_') => format!("noise_density{rest}"),
        _ => key.to_owned(),
    };
    // Longest stem first, so that `bias_sigma_dps` is not read as `bias` + `sigma_dps`.
    let mut stems = Quantity::ALL;
    stems.sort_by_key(|q| std::cmp::Reverse(q.stem().len()));
    let mut candidate = None;
    for q in stems {
        let stem = q.stem();
        let suffix = if normalised == stem {
            Some("")
        } else {
            normalised
                .strip_prefix(stem)
                .and_then(|rest| rest.strip_prefix('_'))
        };
        let Some(suffix) = suffix else { continue };
        if let Some(unit) = units(triad, q.dimension())
            .iter()
            .find(|u| u.suffix == suffix)
        {
            return Ok((q, *unit));
        }
        candidate.get_or_insert(q);
    }
    match candidate {
        Some(q) => Err(KeyError::UnknownUnit {
            triad,
            key: key.to_owned(),
            stem: q.stem(),
            accepted: q.keys(triad).join(", "),
        }),
        None => Err(KeyError::UnknownFigure {
            triad,
            key: key.to_owned(),
            known: Quantity::ALL
                .iter()
                .map(|q| q.stem())
                .collect::<Vec<_>>()
                .join(", "),
        }),
    }
}
