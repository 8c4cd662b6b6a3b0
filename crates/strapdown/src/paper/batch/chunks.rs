//! The structured filter as a [`PaperBatch`] of any number of lanes: full
//! 8-lane [`FastUkf`]s and one narrower remainder.

use nalgebra::{SMatrix, SVector};
use sins_ukf::{FilterError, SigmaSet};

use super::fast::FastUkf;
use super::isa::Isa;
use super::{Estimate, FAST_LANES, PaperBatch, PaperFilter};
use crate::paper::initial::{LaneStart, initial_estimate};
use crate::paper::layout::QUATERNION;

/// `FastUkf`s of 8, 4 or 1 lanes.
enum Chunk<const N: usize> {
    One(FastUkf<N, 1>),
    Four(FastUkf<N, 4>),
    Eight(FastUkf<N, 8>),
}

/// Lanes of the structured filter: as many 8-lane [`FastUkf`]s as fill up,
/// the rest in one of 4 lanes (or 1 for a single realisation). Padding
/// lanes hold a benign estimate and are never read.
pub(super) struct FastBatch<const N: usize> {
    cfg: PaperFilter,
    chunks: Vec<(usize, Chunk<N>)>,
    failures: Vec<Option<FilterError>>,
}

impl<const N: usize> FastBatch<N> {
    pub(super) fn new(cfg: &PaperFilter, set: &SigmaSet<N>, lanes: usize) -> Self {
        let weights = set.symmetric_weights();
        let mut x = SVector::<f64, N>::zeros();
        x[QUATERNION.start] = 1.0;
        let p = SMatrix::<f64, N, N>::identity();
        let isa = Isa::or_best(cfg.isa);
        let mk = |n: usize| -> Chunk<N> {
            let (pr, m, dt) = (&cfg.process, &cfg.measurement, cfg.dt);
            let fail = "checked by PaperFilter::structured";
            match n {
                1 => Chunk::One(
                    FastUkf::new(pr, m, weights, dt, &x, &p)
                        .expect(fail)
                        .with_isa(isa),
                ),
                2..=4 => Chunk::Four(
                    FastUkf::new(pr, m, weights, dt, &x, &p)
                        .expect(fail)
                        .with_isa(isa),
                ),
                _ => Chunk::Eight(
                    FastUkf::new(pr, m, weights, dt, &x, &p)
                        .expect(fail)
                        .with_isa(isa),
                ),
            }
        };
        let mut chunks = Vec::new();
        let mut first = 0;
        while first < lanes {
            let n = (lanes - first).min(FAST_LANES);
            chunks.push((first, mk(n)));
            first += n;
        }
        Self {
            cfg: *cfg,
            chunks,
            failures: vec![None; lanes],
        }
    }

    fn locate(&self, lane: usize) -> (&Chunk<N>, usize) {
        let i = lane / FAST_LANES;
        let (first, c) = &self.chunks[i];
        (c, lane - first)
    }
}

fn step_chunk<const N: usize, const L: usize>(
    f: &mut FastUkf<N, L>,
    z: &[[f64; 6]],
    failures: &mut [Option<FilterError>],
) -> bool {
    let mut zl = [z[0]; L];
    zl[..z.len()].copy_from_slice(z);
    let status = f.step(&zl);
    let step = f.steps();
    let mut failed = false;
    for (j, fail) in failures.iter_mut().enumerate() {
        if fail.is_none()
            && let Some(e) = status.error(j, step)
        {
            *fail = Some(e);
            failed = true;
        }
    }
    failed
}

fn estimate_of<const N: usize, const L: usize>(f: &FastUkf<N, L>, j: usize) -> Estimate {
    Estimate {
        nav: f.nav_state(j),
        cov: Some(f.leading_covariance::<6>(j)),
        att_var: f.attitude_variance(j),
    }
}

impl<const N: usize> PaperBatch for FastBatch<N> {
    fn lanes(&self) -> usize {
        self.failures.len()
    }

    fn start(&mut self, lane: usize, start: &LaneStart) {
        let (x0, p0) = initial_estimate::<N>(start, &self.cfg.initial);
        let i = lane / FAST_LANES;
        let (first, c) = &mut self.chunks[i];
        let j = lane - *first;
        match c {
            Chunk::One(f) => f.set_lane(j, &x0, &p0),
            Chunk::Four(f) => f.set_lane(j, &x0, &p0),
            Chunk::Eight(f) => f.set_lane(j, &x0, &p0),
        }
        self.failures[lane] = None;
    }

    fn step(&mut self, z: &[[f64; 6]]) -> bool {
        let mut failed = false;
        for (first, c) in &mut self.chunks {
            let n = match c {
                Chunk::One(_) => 1,
                Chunk::Four(_) => 4,
                Chunk::Eight(_) => 8,
            }
            .min(z.len() - *first);
            let (zs, fs) = (
                &z[*first..*first + n],
                &mut self.failures[*first..*first + n],
            );
            failed |= match c {
                Chunk::One(f) => step_chunk(f, zs, fs),
                Chunk::Four(f) => step_chunk(f, zs, fs),
                Chunk::Eight(f) => step_chunk(f, zs, fs),
            };
        }
        failed
    }

    fn estimate(&self, lane: usize) -> Estimate {
        match self.locate(lane) {
            (Chunk::One(f), j) => estimate_of(f, j),
            (Chunk::Four(f), j) => estimate_of(f, j),
            (Chunk::Eight(f), j) => estimate_of(f, j),
        }
    }

    fn sensor_estimate(&self, lane: usize) -> Option<[f64; 12]> {
        let tail = |x: &[f64]| (x.len() == 28).then(|| std::array::from_fn(|i| x[16 + i]));
        match self.locate(lane) {
            (Chunk::One(f), j) => tail(f.state(j).as_slice()),
            (Chunk::Four(f), j) => tail(f.state(j).as_slice()),
            (Chunk::Eight(f), j) => tail(f.state(j).as_slice()),
        }
    }

    fn failure(&self, lane: usize) -> Option<&FilterError> {
        self.failures[lane].as_ref()
    }
}
