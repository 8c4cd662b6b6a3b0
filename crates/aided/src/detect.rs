//! A stationarity detector on the IMU: is the vehicle standing?
//!
//! Over a sliding window of the last `n` samples of specific force `f`
//! (m/s²) and rate `ω` (rad/s), raw (biases in, mount applied):
//!
//! ```text
//! σ_f = √ tr cov(f)          (the spread of the specific force: 0 at rest but for noise and vibration)
//! ρ_ω = √ mean |ω|²          (the rate's rms magnitude: the Earth's rate, the gyro biases and noise at rest)
//! still ⇔ the window is full, σ_f ≤ accel_sigma and ρ_ω ≤ gyro_rms
//! ```
//!
//! Both statistics are invariant to the IMU's orientation. The spread
//! rejects driving (road vibration, acceleration changes); the rate's rms
//! rejects turning on the spot and the rocking of a car being entered. A
//! slow, smooth creep (< 1 m/s on `data/drive_0708`) passes both: where
//! another sensor says the vehicle moves (GNSS speed), its caller must veto
//! the detection — the aided run does.
//!
//! The window is causal (the samples up to now), so a stop is found
//! `window` after it begins and a start the sample the motion shows.

use nalgebra::Vector3;

/// The detector (see the module docs). It keeps the window in a ring
/// allocated once, and running sums over it (recomputed from the ring once
/// per turn, so rounding does not accumulate).
#[derive(Clone, Debug)]
pub struct StillDetector {
    accel_sigma: f64,
    gyro_rms: f64,
    ring: Vec<(Vector3<f64>, Vector3<f64>)>,
    head: usize,
    filled: usize,
    sums: Sums,
}

/// Σf, Σ|f|², Σω, Σ|ω|² over the window.
#[derive(Clone, Copy, Debug, Default)]
struct Sums {
    f: Vector3<f64>,
    f2: f64,
    w: Vector3<f64>,
    w2: f64,
}

impl Sums {
    fn add(&mut self, f: &Vector3<f64>, w: &Vector3<f64>, sign: f64) {
        self.f += f * sign;
        self.f2 += f.norm_squared() * sign;
        self.w += w * sign;
        self.w2 += w.norm_squared() * sign;
    }
}

/// What the detector saw over its window.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stillness {
    /// Whether the vehicle stands (the window full and both below their
    /// thresholds).
    pub still: bool,
    /// The specific force's spread `σ_f`, m/s².
    pub accel_sigma: f64,
    /// The rate's rms magnitude `ρ_ω`, rad/s.
    pub gyro_rms: f64,
    /// The mean rate over the window, rad/s (what a zero-rate update uses).
    pub mean_rate: Vector3<f64>,
}

impl StillDetector {
    /// A detector over `window` samples (at least 2) with thresholds on the
    /// specific force's spread (m/s²) and on the rate's rms (rad/s).
    #[must_use]
    pub fn new(window: usize, accel_sigma: f64, gyro_rms: f64) -> Self {
        let n = window.max(2);
        Self {
            accel_sigma,
            gyro_rms,
            ring: vec![(Vector3::zeros(), Vector3::zeros()); n],
            head: 0,
            filled: 0,
            sums: Sums::default(),
        }
    }

    /// The window's length, samples.
    #[must_use]
    pub fn window(&self) -> usize {
        self.ring.len()
    }

    /// Empties the window (after a gap in the log, say).
    pub fn clear(&mut self) {
        self.filled = 0;
        self.head = 0;
        self.sums = Sums::default();
    }

    /// Adds a sample and judges the window ending with it.
    pub fn push(&mut self, f: &Vector3<f64>, w: &Vector3<f64>) -> Stillness {
        let n = self.ring.len();
        if self.filled == n {
            let (of, ow) = self.ring[self.head];
            self.sums.add(&of, &ow, -1.0);
        }
        self.ring[self.head] = (*f, *w);
        self.sums.add(f, w, 1.0);
        self.head = (self.head + 1) % n;
        self.filled = (self.filled + 1).min(n);
        if self.head == 0 {
            let mut s = Sums::default();
            for (f, w) in &self.ring[..self.filled] {
                s.add(f, w, 1.0);
            }
            self.sums = s;
        }
        let m = self.filled as f64;
        let s = &self.sums;
        // Σ|f − f̄|² = Σ|f|² − |Σf|²/m (f64 keeps ~1e-12 of |f|² ≈ 100).
        let var_f = ((s.f2 - s.f.norm_squared() / m) / (m - 1.0).max(1.0)).max(0.0);
        let (accel_sigma, gyro_rms) = (var_f.sqrt(), (s.w2 / m).max(0.0).sqrt());
        Stillness {
            still: self.filled == n && accel_sigma <= self.accel_sigma && gyro_rms <= self.gyro_rms,
            accel_sigma,
            gyro_rms,
            mean_rate: s.w / m,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_quiet_window_is_still_and_a_shaken_one_is_not() {
        let g = Vector3::new(0.0, 0.0, -9.8);
        let w0 = Vector3::new(1e-5, 0.0, 4e-5);
        let mut d = StillDetector::new(10, 0.05, 0.01);
        for k in 0..9 {
            let s = d.push(&(g + Vector3::repeat(0.01 * f64::from(k % 2))), &w0);
            assert!(!s.still, "not full yet at {k}");
        }
        let s = d.push(&g, &w0);
        assert!(s.still);
        assert!((s.mean_rate - w0).norm() < 1e-18);
        // The running sums agree with the statistics computed directly.
        let f: Vec<Vector3<f64>> = (0..10)
            .map(|k| g + Vector3::repeat(0.01 * f64::from(u8::from(k < 9) * (k % 2))))
            .collect();
        let mean = f.iter().sum::<Vector3<f64>>() / 10.0;
        let direct = (f.iter().map(|x| (x - mean).norm_squared()).sum::<f64>() / 9.0).sqrt();
        assert!(
            (s.accel_sigma - direct).abs() < 1e-9,
            "{} {direct}",
            s.accel_sigma
        );
        // Nine samples alternating by 0.01 on three axes: a small spread.
        assert!(s.accel_sigma < 0.05 && s.accel_sigma > 0.0);
        // One jolt makes the window move, until it leaves the window.
        let s = d.push(&(g + Vector3::new(0.5, 0.0, 0.0)), &w0);
        assert!(!s.still && s.accel_sigma > 0.1);
        for _ in 0..9 {
            assert!(!d.push(&g, &w0).still);
        }
        assert!(d.push(&g, &w0).still);
        // Turning on the spot: the rate's rms is over its threshold.
        let turn = Vector3::new(0.0, 0.0, 0.2);
        for _ in 0..10 {
            d.push(&g, &turn);
        }
        let s = d.push(&g, &turn);
        assert!(!s.still && (s.gyro_rms - 0.2).abs() < 1e-12);
        d.clear();
        assert!(!d.push(&g, &w0).still);
    }
}
