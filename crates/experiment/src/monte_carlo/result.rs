//! What a Monte Carlo run gives: its rows of statistics, the divergences,
//! the final-error percentiles and the consistency verdict.

use sins_ukf::consistency;

use super::FinalHistogram;
use super::metrics::Metrics;

/// A realisation that was stopped.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Divergence {
    /// Realisation index.
    pub index: u64,
    /// Filter step at which it failed.
    pub step: u64,
    /// Why (the filter's error).
    pub reason: String,
}

/// One row of statistics over the realisations that did not diverge.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Row {
    /// Time, s.
    pub t: f64,
    /// 3-D position RMS, m.
    pub rms_pos: f64,
    /// Per-axis position RMS, m.
    pub rms_pos_axis: [f64; 3],
    /// Velocity RMS, m/s.
    pub rms_vel: f64,
    /// Attitude-error RMS, degrees.
    pub rms_att_deg: f64,
    /// Average position NEES (3 dof); NaN without a filter.
    pub nees_pos: f64,
    /// Average position-and-velocity NEES (6 dof); NaN without a filter.
    pub nees_pos_vel: f64,
    /// The 95 % confidence band of `rms_pos`, m: the square roots of
    /// `mean ± 1.96 s/√m` of the realisations' ‖Δr‖² (`s` their sample
    /// standard deviation; the lower end at least 0). NaN for one
    /// realisation.
    pub rms_pos_ci95: (f64, f64),
    /// The filter's mean position σ, `√(mean trace P_rr)`, m: what the
    /// filter claims beside `rms_pos`. NaN without a filter.
    pub sigma_pos: f64,
    /// Per-axis velocity RMS, m/s.
    pub rms_vel_axis: [f64; 3],
    /// RMS of the roll, pitch and yaw errors, degrees.
    pub rms_euler_deg: [f64; 3],
    /// The filter's mean position σ per axis, `√(mean P_rr,ii)`, m.
    pub sigma_pos_axis: [f64; 3],
    /// The filter's mean velocity σ, `√(mean trace P_VV)`, m/s.
    pub sigma_vel: f64,
    /// The filter's mean velocity σ per axis, m/s.
    pub sigma_vel_axis: [f64; 3],
    /// The filter's mean attitude σ, `√(mean E‖δθ‖²)` of its quaternion
    /// block, degrees: what it claims beside `rms_att_deg`. NaN without a
    /// filter.
    pub sigma_att_deg: f64,
}

impl Row {
    pub(super) fn from_sums(t: f64, s: &Metrics, m: f64) -> Self {
        let [x, y, z] = s.pos_err_sq;
        Self {
            t,
            rms_pos: ((x + y + z) / m).sqrt(),
            rms_pos_axis: [(x / m).sqrt(), (y / m).sqrt(), (z / m).sqrt()],
            rms_vel: (s.vel_err_sq / m).sqrt(),
            rms_att_deg: (s.att_err_deg_sq / m).sqrt(),
            nees_pos: s.nees_pos / m,
            nees_pos_vel: s.nees_pos_vel / m,
            rms_pos_ci95: ci95(x + y + z, s.pos_err_sq_sq, m),
            sigma_pos: (s.pos_var / m).sqrt(),
            rms_vel_axis: s.vel_err_sq_axis.map(|v| (v / m).sqrt()),
            rms_euler_deg: s.euler_err_deg_sq.map(|v| (v / m).sqrt()),
            sigma_pos_axis: s.pos_var_axis.map(|v| (v / m).sqrt()),
            sigma_vel: (s.vel_var_axis.iter().sum::<f64>() / m).sqrt(),
            sigma_vel_axis: s.vel_var_axis.map(|v| (v / m).sqrt()),
            sigma_att_deg: (s.att_var_deg_sq / m).sqrt(),
        }
    }
}

/// The 95 % band of `√mean(v)` from the sums of `v` and `v²` over `m`
/// realisations (normal approximation of the mean of `v`).
pub(super) fn ci95(sum: f64, sum_sq: f64, m: f64) -> (f64, f64) {
    if m < 2.0 {
        return (f64::NAN, f64::NAN);
    }
    let mean = sum / m;
    let var = ((sum_sq - m * mean * mean) / (m - 1.0)).max(0.0);
    let half = 1.96 * (var / m).sqrt();
    ((mean - half).max(0.0).sqrt(), (mean + half).sqrt())
}

/// The result of a Monte Carlo.
#[derive(Clone, Debug, PartialEq)]
pub struct MonteCarlo {
    /// Realisations asked for.
    pub runs: u64,
    /// Seed used.
    pub seed: u64,
    /// Threads used.
    pub threads: usize,
    /// Filter steps per realisation.
    pub steps: u64,
    /// Statistics per recorded step (row 0 is `t_0`).
    pub rows: Vec<Row>,
    /// Realisations excluded from the statistics.
    pub diverged: Vec<Divergence>,
    /// Wall time of the whole Monte Carlo loop (truth, sensor, filter), s.
    pub filter_wall_s: f64,
    /// 95 % bounds of the average position NEES for the realisations kept.
    pub nees_pos_bounds: (f64, f64),
    /// Which filter code ran: `"reference"` or `"fast-<isa>-x<lanes>"`.
    pub implementation: String,
    /// Percentiles of the kept realisations' final position errors.
    pub final_percentiles: FinalPercentiles,
}

/// Percentiles over the realisations of the final position error, m: the
/// horizontal (north, east) radius — CEP50 and CEP95 — and the 3-D one
/// (SEP50, SEP95). Each is the order statistic at rank ⌈p·M⌉ of the M kept
/// realisations, read from a histogram with bins 0.1 % wide (the upper edge
/// of its bin: at most 0.1 % above the exact value); NaN where a
/// realisation's final error is not finite.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FinalPercentiles {
    /// Horizontal, 50 %.
    pub cep50: f64,
    /// Horizontal, 95 %.
    pub cep95: f64,
    /// 3-D, 50 %.
    pub sep50: f64,
    /// 3-D, 95 %.
    pub sep95: f64,
}

impl FinalPercentiles {
    pub(super) fn of(h: &FinalHistogram) -> Self {
        Self {
            cep50: h.percentile(0, 0.5),
            cep95: h.percentile(0, 0.95),
            sep50: h.percentile(1, 0.5),
            sep95: h.percentile(1, 0.95),
        }
    }
}

impl MonteCarlo {
    /// The first row where a statistic stops being finite: its time, the
    /// column and the value. The NEES columns count only when the run has
    /// them (a filter); every RMS always counts.
    #[must_use]
    pub fn first_non_finite(&self) -> Option<(f64, &'static str, f64)> {
        let nees = self
            .rows
            .iter()
            .any(|r| r.nees_pos.is_finite() || r.nees_pos_vel.is_finite());
        self.rows.iter().find_map(|r| {
            let mut cols = vec![
                ("rms_pos", r.rms_pos),
                ("rms_pos_x", r.rms_pos_axis[0]),
                ("rms_pos_y", r.rms_pos_axis[1]),
                ("rms_pos_z", r.rms_pos_axis[2]),
                ("rms_vel", r.rms_vel),
                ("rms_att_deg", r.rms_att_deg),
            ];
            if nees {
                cols.extend([("nees_pos", r.nees_pos), ("nees_pos_vel", r.nees_pos_vel)]);
            }
            cols.into_iter()
                .find(|(_, v)| !v.is_finite())
                .map(|(c, v)| (r.t, c, v))
        })
    }

    /// How the average position NEES sits against its 99.9 % χ² band over
    /// the rows after `t_0` (`None` without a filter).
    #[must_use]
    pub fn consistency(&self) -> Option<Consistency> {
        let kept = (self.runs as usize)
            .saturating_sub(self.diverged.len())
            .max(1);
        let band = consistency::nees_bounds(3, kept, 0.999);
        let rows: Vec<f64> = self.rows.iter().skip(1).map(|r| r.nees_pos).collect();
        if rows.is_empty() || !rows.iter().any(|v| v.is_finite()) {
            return None;
        }
        let n = rows.len() as f64;
        let above = rows.iter().filter(|v| v.is_nan() || **v > band.1).count() as f64 / n;
        let below = rows.iter().filter(|v| **v < band.0).count() as f64 / n;
        Some(Consistency { band, above, below })
    }

    /// `filter_wall_s · 1e9 / (runs · steps)`.
    #[must_use]
    pub fn ns_per_step(&self) -> f64 {
        self.filter_wall_s * 1e9 / (self.runs as f64 * self.steps as f64)
    }
}

/// The position NEES against its band ([`MonteCarlo::consistency`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Consistency {
    /// The 99.9 % two-sided band of the average NEES (3 dof, the kept
    /// realisations).
    pub band: (f64, f64),
    /// Fraction of the rows after `t_0` above the band (the filter claims
    /// more than it delivers) or not finite.
    pub above: f64,
    /// Fraction below it (the filter is pessimistic).
    pub below: f64,
}

impl Consistency {
    /// Fraction of the rows outside the band.
    #[must_use]
    pub fn outside(&self) -> f64 {
        self.above + self.below
    }

    /// Whether the NEES is outside its band for most of the run (more
    /// than half the rows): the verdict of `sins run`.
    #[must_use]
    pub fn inconsistent(&self) -> bool {
        self.outside() > 0.5
    }

    /// One sentence for people.
    #[must_use]
    pub fn verdict(&self) -> String {
        let (lo, hi) = self.band;
        let what = if self.above >= self.below {
            "above it: the filter is overconfident (its covariance is smaller than its errors)"
        } else {
            "below it: the filter is pessimistic (its covariance is larger than its errors)"
        };
        format!(
            "the average position NEES is outside its 99.9 % band [{lo:.3}, {hi:.3}] for {:.0} % \
             of the run ({:.0} % {what})",
            100.0 * self.outside(),
            100.0 * self.above.max(self.below)
        )
    }
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, StandardNormal};

    use super::ci95;

    #[test]
    fn the_rms_band_is_the_square_root_of_the_mean_band() {
        // v = 1, 2, 3, 4, 10: mean 4, s² = (9 + 4 + 1 + 0 + 36)/4 = 12.5.
        let v = [1.0, 2.0, 3.0, 4.0, 10.0];
        let (sum, sq) = (v.iter().sum::<f64>(), v.iter().map(|x| x * x).sum::<f64>());
        let half = 1.96 * (12.5_f64 / 5.0).sqrt();
        let (lo, hi) = ci95(sum, sq, 5.0);
        assert!((lo - (4.0 - half).sqrt()).abs() < 1e-12);
        assert!((hi - (4.0 + half).sqrt()).abs() < 1e-12);
        assert!(ci95(1.0, 1.0, 1.0).0.is_nan());
        // The lower end never goes below 0.
        assert_eq!(ci95(10.0, 100.0, 2.0).0, 0.0);
    }

    #[test]
    fn the_band_covers_the_true_rms_95_percent_of_the_time() {
        // 3-D errors N(0, I): true RMS √3. 2000 experiments of 50
        // realisations; the band is a normal approximation for the mean of
        // a χ²(3) variable, so its coverage is a little under 95 %: accept
        // 92–97 % (the binomial σ of the count is 0.5 %).
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let truth = 3f64.sqrt();
        let (trials, m) = (2000, 50);
        let mut inside = 0;
        for _ in 0..trials {
            let (mut sum, mut sq) = (0.0, 0.0);
            for _ in 0..m {
                let v: f64 = (0..3)
                    .map(|_| {
                        let e: f64 = StandardNormal.sample(&mut rng);
                        e * e
                    })
                    .sum();
                sum += v;
                sq += v * v;
            }
            let (lo, hi) = ci95(sum, sq, f64::from(m));
            inside += u32::from(lo <= truth && truth <= hi);
        }
        let coverage = f64::from(inside) / f64::from(trials);
        assert!((0.92..=0.97).contains(&coverage), "coverage {coverage}");
    }
}
