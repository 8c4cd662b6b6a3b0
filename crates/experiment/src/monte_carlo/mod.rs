//! The Monte Carlo runner (algorithm §7).
//!
//! Realisations are run in fixed **reduction groups** of [`GROUP`]
//! consecutive indices; each group is one [`PaperBatch`] (the batch decides
//! how to run its lanes). Worker threads take groups in index order; a
//! group's statistics are the sums of its realisations' [`Metrics`] in
//! index order, and the groups are summed in group order as they complete,
//! so the numbers are bit-identical for any thread count and memory does
//! not grow with the number of realisations: a worker does not start a
//! group more than `2 × threads` ahead of the next one to be summed, so at
//! most that many groups' sums wait at any time.
//!
//! A realisation whose filter fails is reported (index, step, reason) and
//! left out of every row: when a lane fails, its group is walked again with
//! that lane excluded from the sums (the lanes never mix, so the others
//! repeat their numbers exactly).

pub(crate) mod earth;
pub(crate) mod metrics;
pub mod shard;
mod walk;

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Condvar, Mutex, PoisonError};
use std::time::Instant;

use sins_strapdown::paper::batch::Isa;
use sins_strapdown::paper::initial::InitialError;
use sins_strapdown::paper::{PaperBatch, PaperFilter};
use sins_ukf::consistency;

pub use self::metrics::{Metrics, Observer, Silent, StepRecord, Truth};
pub use self::walk::realisation_rng;
pub(crate) use self::walk::{Simulated, Sink, Source, walk};
use crate::error::RunError;
use crate::scenario::Scenario;

/// Overrides of the scenario's Monte Carlo settings (command-line flags).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RunOptions {
    /// Realisations.
    pub runs: Option<u64>,
    /// Seed.
    pub seed: Option<u64>,
    /// Threads (0: all cores).
    pub threads: Option<u64>,
    /// Instruction set of the structured filter (`None`: the widest this
    /// CPU has). Results do not depend on it.
    pub isa: Option<Isa>,
}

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
    fn from_sums(t: f64, s: &Metrics, m: f64) -> Self {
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
fn ci95(sum: f64, sum_sq: f64, m: f64) -> (f64, f64) {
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
    fn of(h: &FinalHistogram) -> Self {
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

/// Realisations per reduction group: the statistics are summed in this
/// fixed grouping (in index order within and across groups), so the result
/// is bit-identical for any thread count.
pub const GROUP: u64 = 8;

/// The realisations of group `g` of a run of `runs`: `8g … min(8g + 8, runs)`
/// (the last group may be short).
pub(crate) fn group_range(g: u64, runs: u64) -> std::ops::Range<u64> {
    g * GROUP..((g + 1) * GROUP).min(runs)
}

/// Which filter code `run` uses for this scenario on this CPU:
/// `"reference"` or `"fast-<isa>-x<lanes>"` (e.g. `fast-avx512-x8`).
#[must_use]
pub fn implementation(sc: &Scenario, isa: Option<Isa>) -> String {
    match sc.earth() {
        Some(_) => "wgs84-free-inertial".into(),
        None => sc
            .paper_filter(sc.dt(), InitialError::Random, isa)
            .implementation_name(),
    }
}

/// One group's sums, its count of kept realisations and its divergences.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct GroupSums {
    pub(crate) sums: Vec<Metrics>,
    pub(crate) kept: u64,
    pub(crate) diverged: Vec<Divergence>,
    /// The kept realisations' squared final position errors (horizontal,
    /// 3-D), m², in index order (a group's own, at most one per lane).
    pub(crate) finals: Vec<[f64; 2]>,
    /// The histogram of every absorbed group's finals (a total's; fixed
    /// size, so memory does not grow with the realisations).
    pub(crate) hist: FinalHistogram,
}

/// Histograms of the final horizontal and 3-D position errors on
/// logarithmic bins of ratio [`FinalHistogram::RATIO`] from
/// [`FinalHistogram::LOW`] m (smaller errors in the first bin, larger than
/// the last edge in the last): integer counts, so that they add up the same
/// in any order and a merge of shards gives the unsplit run's.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct FinalHistogram {
    /// `2 × BINS` counts (horizontal, then 3-D), empty until the first add.
    counts: Vec<u64>,
    /// Finals that were not finite.
    non_finite: u64,
}

impl FinalHistogram {
    /// The first bin's upper edge, m.
    pub(crate) const LOW: f64 = 1e-6;
    /// The ratio of consecutive edges: a percentile is read to 0.1 %.
    pub(crate) const RATIO: f64 = 1.001;
    /// Bins per histogram: edges from 1 µm to above 10⁹ m.
    const BINS: usize = 34_570;

    fn bin(e: f64) -> usize {
        if e <= Self::LOW {
            0
        } else {
            ((e / Self::LOW).ln() / Self::RATIO.ln())
                .ceil()
                .min((Self::BINS - 1) as f64) as usize
        }
    }

    /// The upper edge of bin `b`, m.
    fn edge(b: usize) -> f64 {
        Self::LOW * Self::RATIO.powi(b as i32)
    }

    pub(crate) fn add_all(&mut self, finals: &[[f64; 2]]) {
        if self.counts.is_empty() && !finals.is_empty() {
            self.counts = vec![0; 2 * Self::BINS];
        }
        for f in finals {
            if !(f[0].is_finite() && f[1].is_finite()) {
                self.non_finite += 1;
                continue;
            }
            self.counts[Self::bin(f[0].sqrt())] += 1;
            self.counts[Self::BINS + Self::bin(f[1].sqrt())] += 1;
        }
    }

    /// The upper edge of the bin holding the order statistic of rank
    /// ⌈p·M⌉ of histogram `k` (0 horizontal, 1 3-D); NaN when empty or when
    /// a final was not finite.
    fn percentile(&self, k: usize, p: f64) -> f64 {
        let counts = match self.counts.get(k * Self::BINS..(k + 1) * Self::BINS) {
            Some(c) if self.non_finite == 0 => c,
            _ => return f64::NAN,
        };
        let m: u64 = counts.iter().sum();
        if m == 0 {
            return f64::NAN;
        }
        let rank = ((p * m as f64).ceil() as u64).clamp(1, m);
        let mut seen = 0;
        for (b, &c) in counts.iter().enumerate() {
            seen += c;
            if seen >= rank {
                return Self::edge(b);
            }
        }
        f64::NAN
    }
}

impl GroupSums {
    /// Nothing yet: `rows` zero sums.
    pub(crate) fn zero(rows: usize) -> Self {
        Self {
            sums: vec![Metrics::default(); rows],
            kept: 0,
            diverged: Vec::new(),
            finals: Vec::new(),
            hist: FinalHistogram::default(),
        }
    }

    /// Shows the observer the final errors of group `g`'s kept
    /// realisations (of a run of `runs`), in index order: those of its
    /// range that did not diverge.
    pub(crate) fn show_finals(&self, g: u64, runs: u64, observer: &dyn Observer) {
        let kept = group_range(g, runs).filter(|i| !self.diverged.iter().any(|d| d.index == *i));
        for (i, f) in kept.zip(&self.finals) {
            observer.final_error(i, f[0].sqrt(), f[1].sqrt());
        }
    }

    /// Adds the next group (the reduction's one arithmetic: the groups are
    /// added in group order, whether in one run or in a merge of shards).
    pub(crate) fn absorb(&mut self, s: GroupSums) {
        for (a, b) in self.sums.iter_mut().zip(&s.sums) {
            a.add(b);
        }
        self.kept += s.kept;
        self.diverged.extend(s.diverged);
        self.hist.add_all(&s.finals);
    }
}

/// Which groups a run does: positions `skip..count` of the sequence
/// `first, first + stride, …` (a whole run: `0, 1, 2, …`; shard K of N:
/// `K, K + N, …`, after the `skip` already done).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct GroupPlan {
    pub(crate) first: u64,
    pub(crate) stride: u64,
    pub(crate) skip: u64,
    pub(crate) count: u64,
}

impl GroupPlan {
    /// The group at position `p`.
    pub(crate) fn group(&self, p: u64) -> u64 {
        self.first + p * self.stride
    }
}

/// What receives each group's sums, in plan order.
pub(crate) type Consumer<'a> = dyn FnMut(u64, GroupSums) -> Result<(), RunError> + Send + 'a;

/// Hands the groups to the consumer in plan order as they arrive.
struct Reduction<'a> {
    next: u64,
    pending: BTreeMap<u64, GroupSums>,
    plan: GroupPlan,
    consume: &'a mut Consumer<'a>,
}

impl Reduction<'_> {
    fn push(&mut self, p: u64, sums: GroupSums) -> Result<(), RunError> {
        self.pending.insert(p, sums);
        while let Some(s) = self.pending.remove(&self.next) {
            (self.consume)(self.plan.group(self.next), s)?;
            self.next += 1;
        }
        Ok(())
    }
}

/// The statistics sink of one group: sums the estimates of the lanes not
/// excluded, in lane order, and shows them to the observer.
struct GroupSink<'a> {
    sums: Vec<Metrics>,
    /// Per lane, the squared errors at the last row ([`final_errors`]).
    finals: Vec<[f64; 2]>,
    decimation: u64,
    indices: &'a [u64],
    excluded: &'a [bool],
    observer: Option<&'a dyn Observer>,
    /// The current step's estimates of the lanes not excluded, in lane order.
    pending: Vec<(usize, sins_strapdown::paper::Estimate)>,
}

impl<S: Source<Truth = Truth>> Sink<S, dyn PaperBatch> for GroupSink<'_> {
    fn estimate(&mut self, _k: u64, _source: &S, lane: usize, batch: &dyn PaperBatch) {
        if !self.excluded[lane] {
            self.pending.push((lane, batch.estimate(lane)));
        }
    }

    /// The step's metrics, lane by lane in lane order; the NEES of up to
    /// [`NEES_LANES`] lanes at once (the same numbers, side by side).
    fn recorded(&mut self, k: u64, source: &S) {
        if self.pending.is_empty() {
            return;
        }
        let truth = source.truth().expect("a simulated source knows the truth");
        let row = (k / self.decimation) as usize;
        for chunk in self.pending.chunks(NEES_LANES) {
            let mut e = [nalgebra::SVector::<f64, 6>::zeros(); NEES_LANES];
            let mut p = [nalgebra::Matrix6::<f64>::identity(); NEES_LANES];
            for (j, (_, est)) in chunk.iter().enumerate() {
                if let Some(c) = &est.cov {
                    e[j] = metrics::pos_vel_error(est, &truth.nav);
                    p[j] = *c;
                }
            }
            let nees = consistency::nees_nested_lanes(&e, &p, 3);
            for ((lane, est), nees) in chunk.iter().zip(nees) {
                let m = Metrics::with_nees(est, truth, nees);
                self.sums[row].add(&m);
                if row + 1 == self.sums.len() {
                    self.finals[*lane] = final_errors(&m);
                }
                if let Some(o) = self.observer {
                    o.step(&StepRecord {
                        index: self.indices[*lane],
                        t: source.time(),
                        metrics: m,
                    });
                }
            }
        }
        self.pending.clear();
    }
}

/// How many lanes' NEES [`GroupSink`] computes side by side.
const NEES_LANES: usize = 8;

/// Group `g`: walks its realisations, and again without those that failed.
fn run_group(
    sc: &Scenario,
    filter: &PaperFilter,
    seed: u64,
    indices: &[u64],
    observer: &dyn Observer,
) -> Result<GroupSums, RunError> {
    let nrows = (sc.steps() / sc.decimation() + 1) as usize;
    let mut excluded = vec![false; indices.len()];
    let mut first = true;
    loop {
        let mut batch = filter
            .batch(indices.len())
            .map_err(|e| RunError::Filter(e.to_string()))?;
        let mut source = Simulated::new(sc, seed, indices);
        for j in 0..indices.len() {
            batch.start(j, source.start(j));
        }
        let mut sink = GroupSink {
            sums: vec![Metrics::default(); nrows],
            finals: vec![[f64::NAN; 2]; indices.len()],
            decimation: sc.decimation(),
            indices,
            excluded: &excluded,
            observer: (first && observer.wants_steps()).then_some(observer),
            pending: Vec::with_capacity(indices.len()),
        };
        walk(
            &mut source,
            Some(batch.as_mut()),
            &mut sink,
            sc.steps(),
            sc.decimation(),
        );
        let (sums, lane_finals) = (sink.sums, sink.finals);
        let failed: Vec<bool> = (0..indices.len())
            .map(|j| batch.failure(j).is_some())
            .collect();
        if failed.iter().zip(&excluded).all(|(f, e)| !f || *e) {
            let diverged = indices
                .iter()
                .enumerate()
                .filter_map(|(j, &index)| {
                    batch.failure(j).map(|e| Divergence {
                        index,
                        step: e.step(),
                        reason: e.to_string(),
                    })
                })
                .collect::<Vec<_>>();
            let finals = lane_finals
                .iter()
                .zip(&excluded)
                .filter(|(_, e)| !**e)
                .map(|(f, _)| *f)
                .collect();
            return Ok(GroupSums {
                sums,
                kept: (indices.len() - diverged.len()) as u64,
                diverged,
                finals,
                hist: FinalHistogram::default(),
            });
        }
        excluded = failed;
        first = false;
    }
}

/// The statistics sink of one Earth group (free inertial: nothing fails).
struct EarthSink<'a> {
    sums: Vec<Metrics>,
    finals: Vec<[f64; 2]>,
    decimation: u64,
    indices: &'a [u64],
    observer: Option<&'a dyn Observer>,
}

impl Sink<earth::EarthSimulated<'_>, earth::EarthBatch> for EarthSink<'_> {
    fn estimate(
        &mut self,
        k: u64,
        source: &earth::EarthSimulated<'_>,
        lane: usize,
        batch: &earth::EarthBatch,
    ) {
        let m = earth::earth_metrics(batch.nav(lane), &source.now().nav);
        let row = (k / self.decimation) as usize;
        self.sums[row].add(&m);
        if row + 1 == self.sums.len() {
            self.finals[lane] = final_errors(&m);
        }
        if let Some(o) = self.observer {
            o.step(&StepRecord {
                index: self.indices[lane],
                t: source.time(),
                metrics: m,
            });
        }
    }
}

/// An Earth-mode group: free-inertial navigators on simulated realisations.
fn run_earth_group(
    sc: &Scenario,
    settings: &crate::scenario::EarthSettings,
    seed: u64,
    indices: &[u64],
    observer: &dyn Observer,
) -> GroupSums {
    let mut source = earth::EarthSimulated::new(sc, settings, seed, indices);
    let starts = (0..indices.len()).map(|j| source.start(j)).collect();
    let mut batch = earth::EarthBatch::new(settings, sc.dt(), starts);
    let mut sink = EarthSink {
        sums: vec![Metrics::default(); (sc.steps() / sc.decimation() + 1) as usize],
        finals: vec![[f64::NAN; 2]; indices.len()],
        decimation: sc.decimation(),
        indices,
        observer: observer.wants_steps().then_some(observer),
    };
    walk(
        &mut source,
        Some(&mut batch),
        &mut sink,
        sc.steps(),
        sc.decimation(),
    );
    GroupSums {
        sums: sink.sums,
        kept: indices.len() as u64,
        diverged: Vec::new(),
        finals: sink.finals,
        hist: FinalHistogram::default(),
    }
}

/// The squared horizontal (north, east) and 3-D position errors of one
/// estimate, m².
fn final_errors(m: &Metrics) -> [f64; 2] {
    let [x, y, z] = m.pos_err_sq;
    [x + y, x + y + z]
}

/// The Monte Carlo settings of a run: realisations, seed and threads
/// after the overrides.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Settings {
    pub(crate) runs: u64,
    pub(crate) seed: u64,
    pub(crate) threads: usize,
}

/// The realisations, seed and threads `sc` runs with under `opts`.
pub(crate) fn settings(sc: &Scenario, opts: RunOptions) -> Result<Settings, RunError> {
    if let Some(f) = sc.earth().and_then(|e| e.filter.as_ref()) {
        return Err(RunError::Filter(format!(
            "the Earth-mode Monte Carlo navigates free inertial only: set filter.kind = \"none\" \
             (got \"{}\"; the aided filters run over logs with `sins navigate`)",
            f.kind.name()
        )));
    }
    let threads = match opts.threads.unwrap_or(sc.threads()) {
        0 => std::thread::available_parallelism().map_or(1, usize::from),
        t => usize::try_from(t).unwrap_or(usize::MAX),
    };
    Ok(Settings {
        runs: opts.runs.unwrap_or(sc.runs()).max(1),
        seed: opts.seed.unwrap_or(sc.seed()),
        threads,
    })
}

/// Rows of the scenario's result table.
pub(crate) fn rows(sc: &Scenario) -> usize {
    (sc.steps() / sc.decimation() + 1) as usize
}

/// Runs the groups of `plan` on up to `set.threads` workers and hands each
/// group's sums to `consume` in plan order; returns the wall time and the
/// threads used. A stop request ends it at the next group with
/// [`RunError::Interrupted`], after every group finished so far was
/// consumed in order.
pub(crate) fn run_groups<'a>(
    sc: &Scenario,
    set: Settings,
    isa: Option<Isa>,
    plan: GroupPlan,
    observer: &dyn Observer,
    consume: &'a mut Consumer<'a>,
) -> Result<(f64, usize), RunError> {
    let Settings {
        runs,
        seed,
        threads,
    } = set;
    let filter = sc.paper_filter(sc.dt(), InitialError::Random, isa);
    let todo = plan.count.saturating_sub(plan.skip);
    let total_runs: u64 = (plan.skip..plan.count)
        .map(|p| group_range(plan.group(p), runs).count() as u64)
        .sum();
    let threads = threads.clamp(1, usize::try_from(todo).unwrap_or(usize::MAX).max(1));
    let next = AtomicU64::new(plan.skip);
    let done = AtomicU64::new(0);
    let reduction = Mutex::new(Reduction {
        next: plan.skip,
        pending: BTreeMap::new(),
        plan,
        consume,
    });
    let first_error: Mutex<Option<RunError>> = Mutex::new(None);
    let start = Instant::now();
    // A worker takes position p only while p < (next position to reduce) +
    // WINDOW: at most WINDOW groups' sums wait at any time, whatever the
    // number of realisations and however uneven the groups' run times.
    let window = 2 * threads as u64;
    let ready = Condvar::new();
    let fail = |e: RunError| {
        first_error
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .get_or_insert(e);
        next.store(plan.count, Ordering::Relaxed);
        ready.notify_all();
    };
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| {
                loop {
                    if crate::stop::requested() {
                        fail(RunError::Interrupted {
                            done: done.load(Ordering::Relaxed),
                            runs: total_runs,
                        });
                        break;
                    }
                    let p = {
                        let mut red = reduction.lock().unwrap_or_else(PoisonError::into_inner);
                        loop {
                            let p = next.load(Ordering::Relaxed);
                            if p >= plan.count || p < red.next + window {
                                next.store((p + 1).min(plan.count), Ordering::Relaxed);
                                break p;
                            }
                            red = ready.wait(red).unwrap_or_else(PoisonError::into_inner);
                        }
                    };
                    if p >= plan.count {
                        break;
                    }
                    let g = plan.group(p);
                    let indices: Vec<u64> = group_range(g, runs).collect();
                    let result = match sc.earth() {
                        Some(e) => Ok(run_earth_group(sc, e, seed, &indices, observer)),
                        None => run_group(sc, &filter, seed, &indices, observer),
                    };
                    let pushed = result.and_then(|sums| {
                        reduction
                            .lock()
                            .unwrap_or_else(PoisonError::into_inner)
                            .push(p, sums)
                    });
                    match pushed {
                        Ok(()) => {
                            ready.notify_all();
                            for &i in &indices {
                                let n = done.fetch_add(1, Ordering::Relaxed) + 1;
                                observer.realisation_done(i, n, total_runs);
                            }
                        }
                        Err(e) => {
                            fail(e);
                            break;
                        }
                    }
                }
            });
        }
    });
    let wall = start.elapsed().as_secs_f64();
    match first_error
        .into_inner()
        .unwrap_or_else(PoisonError::into_inner)
    {
        Some(e) => Err(e),
        None => Ok((wall, threads)),
    }
}

/// The timing of a finished Monte Carlo (what [`finish`] copies into it).
#[derive(Clone, Debug)]
pub(crate) struct Timing {
    pub(crate) wall_s: f64,
    pub(crate) threads: usize,
    pub(crate) implementation: String,
}

/// The statistics of the summed groups.
pub(crate) fn finish(
    sc: &Scenario,
    set: Settings,
    total: GroupSums,
    timing: Timing,
) -> Result<MonteCarlo, RunError> {
    if total.kept == 0 {
        let (step, reason) = total
            .diverged
            .first()
            .map_or((0, "no realisation was kept".to_owned()), |d| {
                (d.step, d.reason.clone())
            });
        return Err(RunError::AllDiverged {
            runs: set.runs,
            step,
            reason,
        });
    }
    let m = total.kept as f64;
    let rows = total
        .sums
        .iter()
        .enumerate()
        .map(|(i, s)| Row::from_sums((i as u64 * sc.decimation()) as f64 * sc.dt(), s, m))
        .collect();
    Ok(MonteCarlo {
        runs: set.runs,
        seed: set.seed,
        threads: timing.threads,
        steps: sc.steps(),
        rows,
        diverged: total.diverged,
        filter_wall_s: timing.wall_s,
        nees_pos_bounds: consistency::nees_bounds(3, total.kept as usize, 0.95),
        implementation: timing.implementation,
        final_percentiles: FinalPercentiles::of(&total.hist),
    })
}

/// Runs the scenario's Monte Carlo.
pub fn run(
    sc: &Scenario,
    opts: RunOptions,
    observer: &dyn Observer,
) -> Result<MonteCarlo, RunError> {
    let set = settings(sc, opts)?;
    let plan = GroupPlan {
        first: 0,
        stride: 1,
        skip: 0,
        count: set.runs.div_ceil(GROUP),
    };
    let mut total = GroupSums::zero(rows(sc));
    let mut fold = |g: u64, s: GroupSums| {
        s.show_finals(g, set.runs, observer);
        total.absorb(s);
        Ok(())
    };
    let (wall_s, threads) = run_groups(sc, set, opts.isa, plan, observer, &mut fold)?;
    let timing = Timing {
        wall_s,
        threads,
        implementation: implementation(sc, opts.isa),
    };
    finish(sc, set, total, timing)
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

#[cfg(test)]
mod percentile_tests {
    use super::{Divergence, FinalHistogram, FinalPercentiles, GroupSums, Observer};

    /// A group's kept realisations are its range without the diverged
    /// ones, shown in index order with the square roots of their finals.
    #[test]
    fn finals_are_shown_with_the_indices_of_the_kept_realisations() {
        struct Seen(std::sync::Mutex<Vec<(u64, f64, f64)>>);
        impl Observer for Seen {
            fn final_error(&self, i: u64, h: f64, p: f64) {
                self.0.lock().unwrap().push((i, h, p));
            }
        }
        let mut g = GroupSums::zero(1);
        g.diverged = [9, 14]
            .map(|index| Divergence {
                index,
                step: 3,
                reason: "x".into(),
            })
            .to_vec();
        // Group 1 of a run of 15: realisations 8 … 14, of which 9 and 14
        // diverged.
        g.finals = (0..5)
            .map(|k| [f64::from(k * k), f64::from(4 * k * k)])
            .collect();
        let seen = Seen(std::sync::Mutex::new(Vec::new()));
        g.show_finals(1, 15, &seen);
        assert_eq!(
            seen.0.into_inner().unwrap(),
            [
                (8, 0.0, 0.0),
                (10, 1.0, 2.0),
                (11, 2.0, 4.0),
                (12, 3.0, 6.0),
                (13, 4.0, 8.0)
            ]
        );
    }

    fn of(finals: &[[f64; 2]]) -> FinalPercentiles {
        let mut h = FinalHistogram::default();
        h.add_all(finals);
        FinalPercentiles::of(&h)
    }

    /// Ranks ⌈p·M⌉ of the errors (1 … 20 m: the 10th and 19th), each read
    /// at most 0.1 % high; the order of adding does not matter.
    #[test]
    fn percentiles_are_the_order_statistics_to_a_tenth_of_a_percent() {
        let finals: Vec<[f64; 2]> = (1..=20)
            .rev()
            .map(|i| {
                let e = f64::from(i);
                [e * e, 4.0 * e * e]
            })
            .collect();
        let p = of(&finals);
        let close = |got: f64, want: f64| got >= want * (1.0 - 1e-12) && got <= want * 1.001;
        assert!(close(p.cep50, 10.0) && close(p.cep95, 19.0), "{p:?}");
        assert!(close(p.sep50, 20.0) && close(p.sep95, 38.0), "{p:?}");
        let mut reversed = finals.clone();
        reversed.reverse();
        assert_eq!(of(&reversed), p);
        let mut split = FinalHistogram::default();
        split.add_all(&finals[..7]);
        split.add_all(&finals[7..]);
        assert_eq!(FinalPercentiles::of(&split), p);
        let one = of(&[[9.0, 16.0]]);
        assert!(close(one.cep50, 3.0) && close(one.cep95, 3.0) && close(one.sep95, 4.0));
        // Tiny and huge errors land in the end bins.
        let ends = of(&[[0.0, 1e-30], [1e30, 1e30]]);
        assert!(ends.cep50 <= 1e-6 && ends.cep95 > 1e9, "{ends:?}");
        assert!(of(&[[f64::NAN, 1.0]]).cep50.is_nan());
        assert!(of(&[]).sep50.is_nan());
    }
}
