//! Overlapping Allan deviation of rate data and the noise figures read off it.
//!
//! For `N` samples `y_i` at interval `dt` and a cluster size `m` (τ = m·dt),
//! with `ȳ_j` the mean of samples `j … j+m−1`:
//!
//! ```text
//! σ²(m) = Σ_{j=0}^{N−2m} (ȳ_{j+m} − ȳ_j)² / (2 (N − 2m + 1))
//! ```
//!
//! evaluated at the octave cluster sizes `m = 1, 2, 4, 8, …` while the number
//! of differences `N − 2m + 1` is at least 2 — the points of allantools'
//! `oadev` with octave taus. The column mean is removed before the cumulative
//! sums that give the cluster means.
//!
//! Read-offs ([`read_off`], IEEE Std 952 conventions):
//!
//! | figure | slope | read-off |
//! |---|---|---|
//! | white noise `N` (ARW/VRW, units/√Hz) | −½ | the curve at τ = 1 s, log-log interpolated |
//! | bias instability `B` | 0 | `min σ / √(2 ln 2 / π)` (`= min σ / 0.664`) |
//! | random walk `K` (units/√s) | +½ | the +½-slope line through the point of the curve whose local slope is nearest +½, evaluated at τ = 3 s (`K = σ(τ)·√(3/τ)`) |

/// One point of an Allan deviation curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AllanPoint {
    /// Cluster size `m` (samples).
    pub m: usize,
    /// Cluster time `τ = m·dt`, s.
    pub tau: f64,
    /// Overlapping Allan deviation.
    pub adev: f64,
    /// Number of differences averaged, `N − 2m + 1`.
    pub differences: usize,
}

/// Why an Allan deviation could not be computed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum AllanError {
    /// Fewer than 3 samples: not a single point has 2 differences.
    #[error("need at least 3 samples for an Allan deviation, got {0}")]
    TooShort(usize),
    /// A sample is NaN or infinite.
    #[error("sample {index} is not finite ({value})")]
    NotFinite {
        /// Index of the first bad sample.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// The sample interval is not a positive finite number.
    #[error("the sample interval must be finite and > 0, got {0}")]
    BadInterval(f64),
}

/// The overlapping Allan deviation at octave cluster sizes.
///
/// ```
/// // Alternating ±1: clusters of one sample differ by ±2, clusters of two
/// // average to zero.
/// let y: Vec<f64> = (0..9).map(|i| if i % 2 == 0 { 1.0 } else { -1.0 }).collect();
/// let pts = sins_imu::allan::overlapping_adev(&y, 0.5).unwrap();
/// assert_eq!(pts.len(), 3); // m = 1, 2, 4
/// assert!((pts[0].adev - 2f64.sqrt()).abs() < 1e-15 && pts[0].tau == 0.5);
/// assert!(pts[1].adev < 1e-15);
/// ```
pub fn overlapping_adev(samples: &[f64], dt: f64) -> Result<Vec<AllanPoint>, AllanError> {
    let n = samples.len();
    if !(dt.is_finite() && dt > 0.0) {
        return Err(AllanError::BadInterval(dt));
    }
    if n < 3 {
        return Err(AllanError::TooShort(n));
    }
    if let Some((index, &value)) = samples.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(AllanError::NotFinite { index, value });
    }
    let mean = samples.iter().sum::<f64>() / n as f64;
    // c[k] = Σ_{i<k} (y_i − ȳ)
    let mut c = Vec::with_capacity(n + 1);
    c.push(0.0);
    let mut acc = 0.0;
    for &y in samples {
        acc += y - mean;
        c.push(acc);
    }
    let mut out = Vec::new();
    let mut m = 1usize;
    while n + 1 >= 2 * m + 2 {
        let differences = n - 2 * m + 1;
        // ȳ_{j+m} − ȳ_j = (c[j+2m] − 2 c[j+m] + c[j]) / m
        let sum: f64 = (0..differences)
            .map(|j| {
                let d = c[j + 2 * m] - 2.0 * c[j + m] + c[j];
                d * d
            })
            .sum();
        let var = sum / (m as f64 * m as f64) / (2.0 * differences as f64);
        out.push(AllanPoint {
            m,
            tau: m as f64 * dt,
            adev: var.sqrt(),
            differences,
        });
        m *= 2;
    }
    Ok(out)
}

/// `√(2 ln 2 / π)`: the Allan deviation floor of flicker (bias-instability)
/// noise of coefficient `B` is this times `B`.
pub const FLICKER_FLOOR: f64 = 0.664_282_089_490_842_6;

/// Noise figures read off an Allan deviation curve (units of the data).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NoiseFigures {
    /// White-noise density `N` (units/√Hz): the curve at τ = 1 s; `None` when
    /// τ = 1 s is outside the curve.
    pub white: Option<f64>,
    /// Bias instability `B = min σ / 0.664`.
    pub bias_instability: f64,
    /// The τ of the minimum, s.
    pub bias_instability_tau: f64,
    /// Random walk `K` (units/√s) from the +½-slope line at τ = 3 s; `None`
    /// when no part of the curve has a slope within ±¼ of +½.
    pub random_walk: Option<f64>,
    /// The τ of the point the +½-slope line goes through, s.
    pub random_walk_tau: Option<f64>,
}

/// Reads `N`, `B` and `K` off an Allan deviation curve (see the module
/// documentation). Returns `None` for an empty curve.
///
/// ```
/// use sins_imu::allan::{AllanPoint, read_off};
/// // An exact white-noise curve σ = N/√τ with N = 0.01.
/// let pts: Vec<AllanPoint> = (0..12)
///     .map(|k| {
///         let tau = 0.01 * f64::from(1 << k);
///         AllanPoint { m: 1 << k, tau, adev: 0.01 / tau.sqrt(), differences: 100 }
///     })
///     .collect();
/// let fig = read_off(&pts).unwrap();
/// assert!((fig.white.unwrap() - 0.01).abs() < 1e-15);
/// assert!(fig.random_walk.is_none());
/// ```
#[must_use]
pub fn read_off(points: &[AllanPoint]) -> Option<NoiseFigures> {
    let min = points.iter().min_by(|a, b| a.adev.total_cmp(&b.adev))?;
    let white = interpolate_loglog(points, 1.0);
    // Local log-log slopes by central differences at interior points.
    let mut best: Option<(f64, &AllanPoint)> = None;
    for w in points.windows(3) {
        let (a, p, b) = (&w[0], &w[1], &w[2]);
        if a.adev <= 0.0 || b.adev <= 0.0 {
            continue;
        }
        let slope = (b.adev.ln() - a.adev.ln()) / (b.tau.ln() - a.tau.ln());
        let off = (slope - 0.5).abs();
        if off <= 0.25 && best.is_none_or(|(o, _)| off < o) {
            best = Some((off, p));
        }
    }
    Some(NoiseFigures {
        white,
        bias_instability: min.adev / FLICKER_FLOOR,
        bias_instability_tau: min.tau,
        random_walk: best.map(|(_, p)| p.adev * (3.0 / p.tau).sqrt()),
        random_walk_tau: best.map(|(_, p)| p.tau),
    })
}

/// The curve's value at `tau`, interpolated linearly in log-log between the
/// two points around it (exact at a point); `None` outside the curve.
fn interpolate_loglog(points: &[AllanPoint], tau: f64) -> Option<f64> {
    if let Some(p) = points.iter().find(|p| p.tau == tau) {
        return Some(p.adev);
    }
    let w = points
        .windows(2)
        .find(|w| w[0].tau < tau && tau < w[1].tau)?;
    let (a, b) = (&w[0], &w[1]);
    if a.adev <= 0.0 || b.adev <= 0.0 {
        return None;
    }
    let f = (tau.ln() - a.tau.ln()) / (b.tau.ln() - a.tau.ln());
    Some((a.adev.ln() + f * (b.adev.ln() - a.adev.ln())).exp())
}
