//! What a run produces: the summary (`summary.json`), the per-epoch
//! errors, and the scores of the outages.

use nalgebra::{Matrix2, Vector2};
use serde::Serialize;
use sins_earth::Geodetic;
use sins_logs::csv::CsvText;

use super::inputs::Clock;
use super::output::OUTAGE_COLUMNS;

/// What a run over logs produced.
#[derive(Clone, Debug)]
pub struct AidedRun {
    /// `nav.csv` (smoothed, with the smoother).
    pub nav: String,
    /// `forward.csv`: the forward filter's `nav.csv`, with the smoother.
    pub forward: Option<String>,
    /// `outages.csv`.
    pub outages: String,
    /// `updates.csv`.
    pub updates: String,
    /// `states.csv`.
    pub states: String,
    /// What `summary.json` holds.
    pub summary: AidedSummary,
    /// Each epoch's error against the truth, for plots.
    pub epochs: Vec<EpochError>,
    /// Every GNSS epoch's relative time and horizontal speed (m/s),
    /// withheld or not, for plots.
    pub gnss_speed: Vec<(f64, f64)>,
    /// Things worth saying.
    pub warnings: Vec<String>,
}

impl AidedRun {
    /// `summary.json`: the summary, pretty-printed.
    #[must_use]
    pub fn summary_json(&self) -> String {
        let mut s = serde_json::to_string_pretty(&self.summary).expect("the summary serialises");
        s.push('\n');
        s
    }
}

/// `summary.json` of a run over logs.
#[derive(Clone, Debug, Serialize)]
pub struct AidedSummary {
    /// The scenario's name.
    pub scenario: String,
    /// The filter: `ekf`, `ukf`, `srukf`.
    pub filter: String,
    /// Its error states.
    pub states: usize,
    /// IMU samples navigated.
    pub imu_samples: u64,
    /// GNSS epochs in the log.
    pub gnss_epochs: usize,
    /// How the filter started.
    pub start: StartSummary,
    /// Update counts.
    pub counts: CountSummary,
    /// The stationarity detector, with ZUPT or ZARU on.
    pub still: Option<StillSummary>,
    /// The odometer's scale factor, when estimated
    /// (`constraints.odometer_scale_sigma_pct` > 0).
    pub odometer_scale: Option<OdometerScaleSummary>,
    /// Innovation statistics.
    pub nis: NisSummary,
    /// Whether `nav.csv`, `states.csv` and the scores are those of the
    /// Rauch–Tung–Striebel smoother (`--smooth`).
    pub smoothed: bool,
    /// With the smoother: the wall time of its backward pass alone, s.
    pub backward_s: Option<f64>,
    /// With the smoother: the instants it kept (updates and output rows).
    pub smoother_nodes: Option<usize>,
    /// The scores of `nav.csv`, when there is a truth.
    pub scores: Option<Scores>,
    /// With the smoother: the forward filter's scores (`forward.csv`).
    pub forward_scores: Option<Scores>,
    /// Wall time of the run (reading the logs, filtering, scoring), s.
    pub wall_s: f64,
}

/// The odometer's scale factor `k` (`reading = (1 + k) × speed`) at the
/// end of the run.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct OdometerScaleSummary {
    /// `k`, %.
    pub scale_pct: f64,
    /// Its 1σ, %.
    pub sigma_pct: f64,
    /// Readings that calibrated it (GNSS fixes coming in).
    pub calibrations: u64,
    /// Readings its gate (1 dof) refused.
    pub refused: u64,
    /// Coasting readings that were not updates: the scale not yet known
    /// well enough (its share of the error above the reading's own σ).
    pub waited: u64,
}

/// How the filter started.
#[derive(Clone, Debug, Serialize)]
pub struct StartSummary {
    /// `align` (at rest), `motion` or `truth`.
    pub method: String,
    /// GPS time of the filter's first epoch, s.
    pub t_gps_s: f64,
    /// Relative time of it, s.
    pub t_s: f64,
    /// Length of the standing period used, s.
    pub static_s: f64,
    /// Roll and pitch at the start, degrees.
    pub roll_deg: f64,
    /// Pitch, degrees.
    pub pitch_deg: f64,
    /// Gyro biases found at rest, °/s.
    pub gyro_bias_dps: [f64; 3],
    /// Accelerometer bias found at rest, mg.
    pub accel_bias_mg: [f64; 3],
    /// How the heading was found: `gyrocompass` (over the standing
    /// period), `course` (the GNSS course once moving) or `truth`.
    pub heading: String,
    /// The gyrocompass's predicted heading 1σ over the standing period
    /// (degrees, at most 180), whether used or not (`aided.start = "align"`).
    pub gyrocompass_sigma_deg: Option<f64>,
    /// Relative time of the heading's alignment from the course, s.
    pub yaw_t_s: Option<f64>,
    /// The heading then, degrees, and its σ.
    pub yaw_deg: Option<f64>,
    /// Its σ, degrees.
    pub yaw_sigma_deg: Option<f64>,
    /// The speed then, m/s.
    pub yaw_speed_mps: Option<f64>,
    /// With `aided.gyro_bias = "markov"`: the mean the gyro bias relaxes
    /// to, and when it was taken (absent otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gyro_bias_mean: Option<GyroMeanSummary>,
}

/// The Gauss–Markov gyro bias's mean (`aided.gyro_bias = "markov"`).
#[derive(Clone, Copy, Debug, Serialize)]
pub struct GyroMeanSummary {
    /// Relative time it was taken (the heading known, the fine alignment
    /// over), s.
    pub t_s: f64,
    /// The mean, °/s.
    pub dps: [f64; 3],
}

/// Update counts.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct CountSummary {
    /// Position updates applied.
    pub position_used: u64,
    /// Position updates rejected by the gate.
    pub position_rejected: u64,
    /// Velocity updates applied.
    pub velocity_used: u64,
    /// Velocity updates rejected.
    pub velocity_rejected: u64,
    /// Epochs withheld (inside outages).
    pub withheld: u64,
    /// Epochs before the filter started.
    pub before_start: u64,
    /// The χ² gate (NIS), 3 dof.
    pub gate_nis: f64,
    /// Epochs applied without the gate after [`super::GATE_RECOVERY_S`] of
    /// rejections.
    pub gate_recoveries: u64,
    /// NHC updates applied.
    pub nhc_used: u64,
    /// NHC updates rejected by the gate (2 dof).
    pub nhc_rejected: u64,
    /// NHC updates left out while turning.
    pub nhc_skipped: u64,
    /// Of the NHC updates applied, those applied without the gate after
    /// [`super::GATE_RECOVERY_S`] of rejections with no GNSS update applied.
    pub nhc_recoveries: u64,
    /// Zero-velocity updates applied.
    pub zupt_used: u64,
    /// Zero-velocity updates rejected by the gate (3 dof).
    pub zupt_rejected: u64,
    /// Zero-rate updates applied.
    pub zaru_used: u64,
    /// Zero-rate updates rejected by the gate (3 dof).
    pub zaru_rejected: u64,
    /// Fine alignment's zero-velocity updates applied (while standing at
    /// the start, `aided.fine_align_s`).
    pub fine_zupt_used: u64,
    /// … rejected.
    pub fine_zupt_rejected: u64,
    /// Odometer updates applied (`constraints.odometer` and an `odo_mps`
    /// column in the IMU log).
    pub odometer_used: u64,
    /// … rejected by the gate (1 dof).
    pub odometer_rejected: u64,
}

/// What the stationarity detector found (with ZUPT or ZARU on).
#[derive(Clone, Debug, Serialize)]
pub struct StillSummary {
    /// Time it said the vehicle stands (and no GNSS epoch vetoed it), s.
    pub still_s: f64,
    /// Time it said so but a visible GNSS epoch reported a speed above
    /// `constraints.still_gnss_speed_mps`, s.
    pub vetoed_s: f64,
    /// The zero-rate update's σ per axis, °/s.
    pub zaru_sigma_dps: f64,
    /// The standing periods found, relative time `[from, to]`, s.
    pub periods_s: Vec<[f64; 2]>,
}

/// Innovation statistics over the applied and rejected updates.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct NisSummary {
    /// Mean position NIS (3 for a consistent filter).
    pub position_mean: f64,
    /// Fraction of position NIS inside the two-sided 95 % χ²(3) interval.
    pub position_inside_95: f64,
    /// Mean velocity NIS.
    pub velocity_mean: f64,
    /// Fraction of velocity NIS inside the 95 % interval.
    pub velocity_inside_95: f64,
    /// The interval.
    pub bounds_95: [f64; 2],
}

/// Scores against the truth, at the antenna, over the withheld epochs.
#[derive(Clone, Debug, Serialize)]
pub struct Scores {
    /// `rtk_fixed` (the log's RTK-fixed epochs) or `trajectory` (log.truth).
    pub truth: String,
    /// Outages scored (those with a withheld truth epoch while the filter ran).
    pub outages: usize,
    /// Outages not scored (no truth epoch inside, or before the filter started).
    pub outages_unscored: usize,
    /// Outage-end horizontal error: median, m.
    pub end_h_median_m: f64,
    /// Mean, m.
    pub end_h_mean_m: f64,
    /// Maximum, m.
    pub end_h_max_m: f64,
    /// Largest outage-end vertical error, m.
    pub end_v_max_m: f64,
    /// Largest horizontal error inside any outage, m.
    pub max_h_m: f64,
    /// Horizontal RMS over all withheld truth epochs, m.
    pub rms_h_m: f64,
    /// Withheld truth epochs.
    pub epochs: usize,
    /// Fraction of them whose horizontal error lies inside the filter's 3σ
    /// ellipse (Mahalanobis distance ≤ 3; 98.9 % of a Gaussian).
    pub inside_3sigma: f64,
}

/// One GNSS epoch's estimate against the truth, at the antenna.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct EpochError {
    /// Relative time, s.
    pub t: f64,
    /// The outage that withheld it, if any.
    pub outage: Option<usize>,
    /// North, east, down error (estimate − truth), m; `None` without a
    /// truth at this epoch.
    pub error_ned: Option<[f64; 3]>,
    /// The filter's horizontal 1σ along its worst direction (the square
    /// root of the largest eigenvalue of the NE covariance), m.
    pub sigma_h: f64,
    /// The truth's north and east from the first epoch's, m (for maps).
    pub truth_ne: Option<[f64; 2]>,
}

/// One epoch's result, for the scores.
#[derive(Clone, Copy, Debug)]
pub(super) struct EpochResult {
    pub(super) t: f64,
    pub(super) outage: Option<usize>,
    pub(super) ant: Geodetic,
    pub(super) p_h: Matrix2<f64>,
    pub(super) truth: Option<(Geodetic, Matrix2<f64>)>,
}

/// One outage's withheld epochs with a truth: the last one's time,
/// horizontal and vertical error, and over all of them the largest
/// horizontal error, the sum of its squares, the count and how many lie
/// inside the 3σ ellipse of the filter's and the truth's covariance.
struct OutageStats {
    last: Option<(f64, f64, f64)>,
    max_h: f64,
    sum_sq: f64,
    n: usize,
    inside: usize,
}

/// [`OutageStats`] of outage `k`.
fn outage_stats(results: &[EpochResult], k: usize) -> OutageStats {
    let mut o = OutageStats {
        last: None,
        max_h: 0.0,
        sum_sq: 0.0,
        n: 0,
        inside: 0,
    };
    for r in results.iter().filter(|r| r.outage == Some(k)) {
        let Some((tp, tc)) = &r.truth else { continue };
        let d = tp.ned_to(&r.ant);
        let h = d.x.hypot(d.y);
        let e2 = Vector2::new(d.x, d.y);
        let s = r.p_h + tc;
        let md = s
            .try_inverse()
            .map_or(f64::INFINITY, |si| e2.dot(&(si * e2)));
        o.max_h = o.max_h.max(h);
        o.sum_sq += h * h;
        o.n += 1;
        if md <= 9.0 {
            o.inside += 1;
        }
        o.last = Some((r.t, h, d.z.abs()));
    }
    o
}

/// The scores of §8 over the withheld truth epochs, and `outages.csv`.
pub(super) fn score(
    results: &[EpochResult],
    windows: &[(f64, f64)],
    clock: &Clock,
    trajectory: bool,
) -> (String, Option<Scores>) {
    let mut csv = CsvText::new(&OUTAGE_COLUMNS);
    let mut ends_h = Vec::new();
    let (mut end_v_max, mut max_h, mut sum_sq, mut n, mut inside) =
        (0.0_f64, 0.0_f64, 0.0, 0usize, 0usize);
    let mut unscored = 0;
    let any_truth = results.iter().any(|r| r.truth.is_some());
    for (k, (a, b)) in windows.iter().enumerate() {
        let o = outage_stats(results, k);
        let (mh, ss, m, ins) = (o.max_h, o.sum_sq, o.n, o.inside);
        match o.last {
            Some((t, h, v)) => {
                csv.row(&[
                    k as f64,
                    *a,
                    *b,
                    clock.gps(t),
                    h,
                    v,
                    mh,
                    (ss / m as f64).sqrt(),
                    m as f64,
                    ins as f64 / m as f64,
                ]);
                ends_h.push(h);
                end_v_max = end_v_max.max(v);
                max_h = max_h.max(mh);
                sum_sq += ss;
                n += m;
                inside += ins;
            }
            None => {
                unscored += 1;
                let nan = f64::NAN;
                csv.row(&[k as f64, *a, *b, nan, nan, nan, nan, nan, 0.0, nan]);
            }
        }
    }
    if !any_truth || ends_h.is_empty() {
        return (csv.into_string(), None);
    }
    let mut sorted = ends_h.clone();
    sorted.sort_by(f64::total_cmp);
    let median = if sorted.len() % 2 == 1 {
        sorted[sorted.len() / 2]
    } else {
        0.5 * (sorted[sorted.len() / 2 - 1] + sorted[sorted.len() / 2])
    };
    let scores = Scores {
        truth: if trajectory {
            "trajectory"
        } else {
            "rtk_fixed"
        }
        .into(),
        outages: ends_h.len(),
        outages_unscored: unscored,
        end_h_median_m: median,
        end_h_mean_m: ends_h.iter().sum::<f64>() / ends_h.len() as f64,
        end_h_max_m: sorted[sorted.len() - 1],
        end_v_max_m: end_v_max,
        max_h_m: max_h,
        rms_h_m: (sum_sq / n as f64).sqrt(),
        epochs: n,
        inside_3sigma: inside as f64 / n as f64,
    };
    (csv.into_string(), Some(scores))
}
