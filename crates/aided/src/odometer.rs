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
//! temperature, pressure). A reading the gate refuses changes nothing; after
//! [`RELEARN_AFTER`] refusals in a row the prior was wrong (too small a σ
//! for the tyre), and `P_k` is widened so that the last discrepancy is 1σ
//! before the reading is taken.
//!
//! While the filter coasts, the corrected speed `s / (1 + k̂)` is its
//! measurement, with the variance `σ_s² / (1 + k̂)² + u² P_k / (1 + k̂)²`
//! (first order in the scale's error) — but only once `u² P_k ≤ σ_s²`
//! ([`OdometerScale::corrected`]): the scale's error is the same in every
//! reading, and a filter that takes the readings as independent averages
//! it away as if it were noise. Until then the odometer waits.
//!
//! Estimating `k` beside the filter rather than in its state leaves out
//! the correlation between `k̂` and the filter's velocity error. The runner
//! (`sins-experiment`) uses each reading once — to calibrate `k` (the first
//! reading after each GNSS update, so that consecutive calibrations do not
//! share the reference's error between two fixes) or as a speed update,
//! never both — but the reference's error that lasts longer than an epoch
//! interval is still counted as if fresh each time, so `P_k` is somewhat
//! optimistic.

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
    /// Refusals since the last observation used.
    in_a_row: u32,
    /// Readings that could not be updates: the scale not yet known well
    /// enough ([`OdometerScale::corrected`]).
    waited: u64,
}

/// The least forward speed at which a reading calibrates the scale, m/s:
/// slower, `û` says little about `k` and a wheel's quantisation dominates.
pub const MIN_CALIBRATION_SPEED: f64 = 1.0;

/// Refusals in a row after which the prior is taken to have been wrong.
pub const RELEARN_AFTER: u32 = 10;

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
            in_a_row: 0,
            waited: 0,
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

    /// Readings that waited: the scale not yet known well enough for them to
    /// be updates.
    #[must_use]
    pub fn waited(&self) -> u64 {
        self.waited
    }

    /// The variance grown by the random walk up to `t`.
    fn grow_to(&mut self, t: f64) {
        if t > self.t {
            self.var += self.q * (t - self.t);
            self.t = t;
        }
    }

    /// One reading `s` (σ `sigma_s`) at `t` against the navigation
    /// filter's forward speed `u` of the odometer's point (variance
    /// `var_u`), refused when its normalised innovation squared exceeds
    /// `max_nis` (but see [`RELEARN_AFTER`]) or `|u|` is below
    /// [`MIN_CALIBRATION_SPEED`]. Returns whether it was used.
    pub fn observe(
        &mut self,
        t: f64,
        s: f64,
        sigma_s: f64,
        u: f64,
        var_u: f64,
        max_nis: f64,
    ) -> bool {
        self.grow_to(t);
        if u.abs() < MIN_CALIBRATION_SPEED || !(s.is_finite() && u.is_finite() && var_u >= 0.0) {
            return false;
        }
        let g = 1.0 + self.k;
        let z = s - g * u;
        let mut big_s = u * u * self.var + sigma_s * sigma_s + g * g * var_u;
        if z * z / big_s > max_nis {
            self.refused += 1;
            self.in_a_row += 1;
            if self.in_a_row < RELEARN_AFTER {
                return false;
            }
            // The prior was too confident: widen it to the discrepancy.
            self.var = self.var.max((z / u) * (z / u));
            big_s = u * u * self.var + sigma_s * sigma_s + g * g * var_u;
        }
        self.in_a_row = 0;
        let gain = self.var * u / big_s;
        self.k += gain * z;
        self.var -= gain * u * self.var;
        self.used += 1;
        true
    }

    /// The reading `s` (σ `sigma_s`) at `t` as a forward speed with its 1σ,
    /// the scale taken out: `(s / (1 + k̂), σ)`; `None` (counted as waited)
    /// while the scale's share of the error, `|u| σ_k`, exceeds `sigma_s`.
    pub fn corrected(&mut self, t: f64, s: f64, sigma_s: f64) -> Option<(f64, f64)> {
        self.grow_to(t);
        let g = 1.0 + self.k;
        let u = s / g;
        if u * u * self.var > sigma_s * sigma_s {
            self.waited += 1;
            return None;
        }
        Some((u, (sigma_s * sigma_s + u * u * self.var).sqrt() / g))
    }
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;
    use rand_chacha::ChaCha12Rng;
    use rand_distr::{Distribution, StandardNormal};

    use super::*;

    /// A reproducible N(0, 1) sequence.
    fn normals(seed: u64) -> impl FnMut() -> f64 {
        let mut rng = ChaCha12Rng::seed_from_u64(seed);
        move || StandardNormal.sample(&mut rng)
    }

    /// `errors` (200 of them) look standard normal: their mean within
    /// 3/√200 of 0, their variance within 3·√(2/199) of 1.
    fn assert_standard(errors: &[f64]) {
        assert_eq!(errors.len(), 200);
        let m = errors.iter().sum::<f64>() / 200.0;
        let v = errors.iter().map(|e| (e - m) * (e - m)).sum::<f64>() / 199.0;
        assert!(m.abs() < 3.0 / 200f64.sqrt(), "mean {m}");
        assert!(
            (v - 1.0).abs() < 3.0 * (2.0 / 199.0f64).sqrt(),
            "variance {v}"
        );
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
                (est.sigma() / ls - 1.0).abs() < 1e-3,
                "{} vs {ls}",
                est.sigma()
            );
            errors.push((est.scale() - k_true) / est.sigma());
        }
        assert_standard(&errors);
    }

    #[test]
    fn a_noisy_reference_speed_and_a_random_walk_keep_the_sigma_honest() {
        // The reference speed with 3 cm/s of independent error per reading
        // (var_u), k drifting as the random walk the filter assumes, and the
        // 99.99 % gate on: the normalised error of 200 trials still has
        // mean 0 and variance 1 (bands as above), and nothing is refused
        // by chance more than the gate's rate allows.
        let q = 1e-7;
        let mut n = normals(11);
        let mut errors = Vec::new();
        let mut refused = 0;
        for trial in 0..200 {
            let mut est = OdometerScale::new(0.05, q, 0.0);
            let mut k = 0.02;
            for i in 0..400 {
                let t = f64::from(i) * 0.25;
                k += (q * 0.25).sqrt() * n();
                let u = 10.0 + 5.0 * (0.1 * t + f64::from(trial)).sin();
                let s = (1.0 + k) * u + 0.05 * n();
                let u_est = u + 0.03 * n();
                est.observe(t, s, 0.05, u_est, 0.03 * 0.03, 15.137);
            }
            refused += est.counts().1;
            errors.push((est.scale() - k) / est.sigma());
        }
        assert_standard(&errors);
        // 80 000 readings at a 1e-4 refusal rate: 8 expected.
        assert!(refused < 30, "{refused}");
    }

    #[test]
    fn a_prior_too_confident_for_the_tyre_is_relearnt() {
        // σ 0.1 % for a tyre 3 % off: the gate refuses the first readings,
        // then the prior widens and the scale is learnt.
        let mut est = OdometerScale::new(0.001, 0.0, 0.0);
        let mut t = 0.0;
        for _ in 0..100 {
            t += 0.25;
            est.observe(t, 10.3, 0.05, 10.0, 0.0, 15.137);
        }
        assert_eq!(est.counts().1, u64::from(RELEARN_AFTER));
        assert!((est.scale() - 0.03).abs() < 1e-3, "{}", est.scale());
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
        assert_eq!(est.corrected(0.0, 10.0, 0.05), Some((10.0, 0.05)));
        est.k = 0.02;
        est.var = 2e-5;
        let (u, s) = est.corrected(0.0, 10.2, 0.05).unwrap();
        assert!((u - 10.0).abs() < 1e-12);
        let want = (0.05f64.powi(2) + 100.0 * 2e-5).sqrt() / 1.02;
        assert!((s - want).abs() < 1e-15, "{s} vs {want}");
        // The scale's share over the reading's own σ: it waits.
        est.var = 3e-5;
        assert_eq!(est.corrected(0.0, 10.2, 0.05), None);
        assert_eq!(est.waited(), 1);
        // And the variance grows with time before the test.
        let mut est = OdometerScale::new(0.001, 1e-5, 0.0);
        assert!(est.corrected(0.0, 10.0, 0.05).is_some());
        assert!(est.corrected(10.0, 10.0, 0.05).is_none());
    }
}
