//! An odometer's scale factor, estimated beside the navigation filter.
//!
//! A wheel odometer reads `s = (1 + k) u + n`, with `u` the true forward
//! speed of its point, `k` the scale error of the tyre's assumed radius
//! (1–3 % is common: pressure, wear, load) and `n` white noise. At 15 m/s a
//! 2 % error is 0.3 m/s, far outside a σ of a few cm/s: without `k` the
//! odometer update's gate refuses every reading, or, ungated, it drags the
//! filter's speed by 2 %.
//!
//! [`OdometerScale`] is a one-state Kalman filter for `k`. While the
//! navigation filter has GNSS fixes, its forward speed `û` of the point
//! (variance `σ_u²`, from its covariance) is the reference:
//!
//! ```text
//! z = s − (1 + k̂) û,   H = û,   S = û² P_k + σ_s² + (1 + k̂)² σ_u²
//! K = P_k û / S,   k̂ += K z,   P_k −= K û P_k
//! ```
//!
//! with `P_k` growing by `q Δt` between observations (a random walk of `k`:
//! temperature, pressure). While the filter coasts, the corrected speed
//! `s / (1 + k̂)` is its measurement, with the variance
//! `σ_s² / (1 + k̂)² + u² P_k / (1 + k̂)²` (first order in the scale's
//! error).
//!
//! Estimating `k` beside the filter rather than in its state ignores the
//! correlation between `k̂` and the filter's velocity error. The runner
//! (`sins-experiment`) keeps that correlation from mattering by using each
//! reading once: to calibrate `k` while fixes come in, as a speed update
//! only while the filter coasts.

/// The odometer's scale factor `k` (`s = (1 + k) u`) and its variance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OdometerScale {
    k: f64,
    var: f64,
    /// Growth of the variance per second (a random walk of `k`).
    q: f64,
    /// The time of the last observation (or the start), s.
    t: f64,
    /// Observations made and refused.
    used: u64,
    refused: u64,
}

/// The least forward speed at which a reading calibrates the scale, m/s:
/// slower, `û` says little about `k` and a wheel's quantisation dominates.
pub const MIN_CALIBRATION_SPEED: f64 = 1.0;

impl OdometerScale {
    /// `k = 0` with 1σ `sigma` (a fraction: 0.02 is 2 %) at time `t`, its
    /// variance growing by `q` per second.
    #[must_use]
    pub fn new(sigma: f64, q: f64, t: f64) -> Self {
        Self {
            k: 0.0,
            var: sigma * sigma,
            q,
            t,
            used: 0,
            refused: 0,
        }
    }

    /// The scale factor `k̂`.
    #[must_use]
    pub fn scale(&self) -> f64 {
        self.k
    }

    /// Its 1σ.
    #[must_use]
    pub fn sigma(&self) -> f64 {
        self.var.sqrt()
    }

    /// Readings that calibrated the scale, and readings refused by the gate.
    #[must_use]
    pub fn counts(&self) -> (u64, u64) {
        (self.used, self.refused)
    }

    /// One reading `s` (σ `sigma_s`) at `t` against the navigation
    /// filter's forward speed `u` of the odometer's point (variance
    /// `var_u`), refused when its normalised innovation squared exceeds
    /// `max_nis` or `|u|` is below [`MIN_CALIBRATION_SPEED`]. Returns
    /// whether it was used.
    pub fn observe(
        &mut self,
        t: f64,
        s: f64,
        sigma_s: f64,
        u: f64,
        var_u: f64,
        max_nis: f64,
    ) -> bool {
        if t > self.t {
            self.var += self.q * (t - self.t);
            self.t = t;
        }
        if u.abs() < MIN_CALIBRATION_SPEED || !(s.is_finite() && u.is_finite() && var_u >= 0.0) {
            return false;
        }
        let g = 1.0 + self.k;
        let z = s - g * u;
        let big_s = u * u * self.var + sigma_s * sigma_s + g * g * var_u;
        if z * z / big_s > max_nis {
            self.refused += 1;
            return false;
        }
        let gain = self.var * u / big_s;
        self.k += gain * z;
        self.var -= gain * u * self.var;
        self.used += 1;
        true
    }

    /// The reading `s` (σ `sigma_s`) as a forward speed with its 1σ, the
    /// scale taken out: `(s / (1 + k̂), σ)`.
    #[must_use]
    pub fn corrected(&self, s: f64, sigma_s: f64) -> (f64, f64) {
        let g = 1.0 + self.k;
        let u = s / g;
        (u, (sigma_s * sigma_s + u * u * self.var).sqrt() / g)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A reproducible N(0, 1) (Box–Muller on a small LCG).
    fn normals(seed: u64) -> impl FnMut() -> f64 {
        let mut r = seed;
        let mut unif = move || {
            r = r
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            ((r >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        };
        move || (-2.0 * unif().ln()).sqrt() * (std::f64::consts::TAU * unif()).cos()
    }

    #[test]
    fn the_scale_converges_to_the_tyres_with_the_sigma_it_claims() {
        // k = 2.5 %, 10 readings a second for 60 s at 5–20 m/s, σ_s = 5 cm/s,
        // the reference speed exact: the estimate's error should be inside
        // its own σ's band, and that σ close to the least-squares one,
        // σ_s / √(Σ u²).
        let k_true = 0.025;
        let mut n = normals(7);
        let mut errors = Vec::new();
        for trial in 0..200 {
            let mut est = OdometerScale::new(0.05, 0.0, 0.0);
            let mut sum_u2 = 0.0;
            for i in 0..600 {
                let t = f64::from(i) * 0.1;
                let u = 12.5 + 7.5 * (0.05 * t + f64::from(trial)).sin();
                let s = (1.0 + k_true) * u + 0.05 * n();
                assert!(est.observe(t, s, 0.05, u, 0.0, f64::INFINITY));
                sum_u2 += u * u;
            }
            let ls = 0.05 / sum_u2.sqrt();
            assert!(
                (est.sigma() / ls - 1.0).abs() < 0.05,
                "{} vs {ls}",
                est.sigma()
            );
            errors.push((est.scale() - k_true) / est.sigma());
        }
        // 200 normalised errors: mean 0 ± 3/√200, variance 1 ± 3·√(2/199).
        let m = errors.iter().sum::<f64>() / 200.0;
        let v = errors.iter().map(|e| (e - m) * (e - m)).sum::<f64>() / 199.0;
        assert!(m.abs() < 3.0 / 200f64.sqrt(), "mean {m}");
        assert!(
            (v - 1.0).abs() < 3.0 * (2.0 / 199.0f64).sqrt(),
            "variance {v}"
        );
    }

    #[test]
    fn slow_or_wild_readings_do_not_calibrate_and_the_variance_grows_between() {
        let mut est = OdometerScale::new(0.02, 1e-6, 0.0);
        // Standing: nothing learnt, but time passes.
        assert!(!est.observe(10.0, 0.0, 0.05, 0.2, 0.0, 16.0));
        assert!((est.sigma() - (0.02f64.powi(2) + 1e-5).sqrt()).abs() < 1e-15);
        // A skid: 10 m/s read at 15 m/s is refused and counted.
        assert!(!est.observe(10.1, 15.0, 0.05, 10.0, 0.0, 16.0));
        assert_eq!(est.counts(), (0, 1));
        assert_eq!(est.scale(), 0.0);
        assert!(est.observe(10.2, 10.2, 0.05, 10.0, 0.0, 16.0));
        assert_eq!(est.counts(), (1, 1));
        assert!(est.scale() > 0.0);
    }

    #[test]
    fn the_corrected_speed_takes_the_scale_out_and_widens_by_its_sigma() {
        let mut est = OdometerScale::new(0.0, 0.0, 0.0);
        assert_eq!(est.corrected(10.0, 0.05), (10.0, 0.05));
        est.k = 0.02;
        est.var = 1e-4;
        let (u, s) = est.corrected(10.2, 0.05);
        assert!((u - 10.0).abs() < 1e-12);
        let want = (0.05f64.powi(2) + 100.0 * 1e-4).sqrt() / 1.02;
        assert!((s - want).abs() < 1e-15, "{s} vs {want}");
    }
}
