//! One reduction group run and summed: paper mode through the batch
//! filter, Earth mode through the free-inertial walk.

use sins_strapdown::paper::{PaperBatch, PaperFilter};
use sins_ukf::consistency;

use super::metrics::{Metrics, Observer, StepRecord, Truth};
use super::walk::{Simulated, Sink, Source, walk};
use super::{Divergence, FinalHistogram, GroupSums, earth, metrics};
use crate::error::RunError;
use crate::scenario::Scenario;

/// The statistics sink of one group: sums the estimates of the lanes not
/// excluded, in lane order, and shows them to the observer.
pub(super) struct GroupSink<'a> {
    sums: Vec<Metrics>,
    /// Per lane, the squared errors at the last row ([`final_errors`]).
    finals: Vec<[f64; 2]>,
    decimation: u64,
    indices: &'a [u64],
    excluded: &'a [bool],
    observer: Option<&'a dyn Observer>,
    /// The current step's estimates of the lanes not excluded, in lane order.
    pending: Vec<(usize, sins_strapdown::paper::Estimate)>,
    /// The NEES inputs of up to [`NEES_LANES`] lanes, reused step by step.
    nees_in: NeesInputs,
}

type NeesInputs = (
    [nalgebra::SVector<f64, 6>; NEES_LANES],
    [nalgebra::Matrix6<f64>; NEES_LANES],
);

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
        let (e, p) = &mut self.nees_in;
        for chunk in self.pending.chunks(NEES_LANES) {
            // A lane without a covariance, or past the chunk's end: a zero
            // error and an identity block (a NEES that is not used).
            for j in 0..NEES_LANES {
                match chunk
                    .get(j)
                    .and_then(|(_, est)| est.cov.as_ref().map(|c| (est, c)))
                {
                    Some((est, c)) => {
                        e[j] = metrics::pos_vel_error(est, &truth.nav);
                        p[j] = *c;
                    }
                    None => {
                        e[j] = nalgebra::SVector::<f64, 6>::zeros();
                        p[j] = nalgebra::Matrix6::<f64>::identity();
                    }
                }
            }
            let nees = consistency::nees_nested_lanes(e, p, 3);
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
pub(super) fn run_group(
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
            nees_in: (
                [nalgebra::SVector::<f64, 6>::zeros(); NEES_LANES],
                [nalgebra::Matrix6::<f64>::identity(); NEES_LANES],
            ),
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
pub(super) struct EarthSink<'a> {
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
pub(super) fn run_earth_group(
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
pub(super) fn final_errors(m: &Metrics) -> [f64; 2] {
    let [x, y, z] = m.pos_err_sq;
    [x + y, x + y + z]
}
