//! The one realisation loop: a [`Source`] of samples (simulated, or a
//! recorded log), an optional [`PaperBatch`] of filters stepped on them,
//! and a [`Sink`] that records what it needs. `run`, `simulate` and
//! `navigate` all walk through [`walk`], so that they advance the truth,
//! draw the sensor noise and step the filter in the same way.

use rand::SeedableRng;
use rand_chacha::ChaCha12Rng;
use rand_distr::{Distribution, StandardNormal};
use sins_imu::{DiscreteImu, ImuState, Readout, ResampledImu};
use sins_strapdown::NavState;
use sins_strapdown::paper::PaperBatch;
use sins_strapdown::paper::initial::{LaneStart, SensorErrors};

use super::metrics::Truth;
use crate::scenario::{NoisePath, Scenario, TruthMode};

/// Where the samples come from: `lanes()` realisations side by side.
pub(crate) trait Source {
    /// What the truth of a sample is.
    type Truth;
    /// Moves to sample `k` (called for k = 1, 2, … in order); afterwards
    /// [`time`](Self::time), [`truth`](Self::truth) and [`z`](Self::z)
    /// describe it.
    fn advance(&mut self, k: u64);
    /// The time of the current sample, s.
    fn time(&self) -> f64;
    /// The truth at the current sample, if known.
    fn truth(&self) -> Option<&Self::Truth>;
    /// Every lane's IMU sample (six numbers, accelerometers first) at the
    /// current sample.
    fn z(&self) -> &[[f64; 6]];
}

/// Independent navigators stepped together on the lanes' samples.
pub(crate) trait Stepper {
    /// The number of lanes.
    fn lanes(&self) -> usize;
    /// One step on every lane's sample; `true` when a lane failed in it.
    fn step(&mut self, z: &[[f64; 6]]) -> bool;
    /// Whether lane `lane` has failed.
    fn failed(&self, lane: usize) -> bool;
}

impl Stepper for dyn PaperBatch {
    fn lanes(&self) -> usize {
        PaperBatch::lanes(self)
    }
    fn step(&mut self, z: &[[f64; 6]]) -> bool {
        PaperBatch::step(self, z)
    }
    fn failed(&self, lane: usize) -> bool {
        self.failure(lane).is_some()
    }
}

/// What is recorded along the walk.
pub(crate) trait Sink<S, B: ?Sized> {
    /// Sample `k` (0: the start) has been drawn.
    fn sample(&mut self, _k: u64, _source: &S) {}
    /// Lane `lane` of `batch` at a recorded step `k` (it has not failed).
    fn estimate(&mut self, _k: u64, _source: &S, _lane: usize, _batch: &B) {}
    /// Every lane of recorded step `k` has been shown to [`Self::estimate`].
    fn recorded(&mut self, _k: u64, _source: &S) {}
}

/// Walks `steps` samples of `source`: the start (k = 0), then per sample
/// the source, the navigators (if any) and, every `decimation` steps, the
/// lanes that have not failed. Stops early once every lane has failed.
pub(crate) fn walk<S: Source, B: Stepper + ?Sized, K: Sink<S, B>>(
    source: &mut S,
    mut batch: Option<&mut B>,
    sink: &mut K,
    steps: u64,
    decimation: u64,
) {
    sink.sample(0, source);
    let record = |b: &B, k: u64, source: &S, sink: &mut K| {
        for j in 0..b.lanes() {
            if !b.failed(j) {
                sink.estimate(k, source, j, b);
            }
        }
        sink.recorded(k, source);
    };
    if let Some(b) = batch.as_deref() {
        record(b, 0, source, sink);
        if (0..b.lanes()).all(|j| b.failed(j)) {
            return;
        }
    }
    for k in 1..=steps {
        source.advance(k);
        sink.sample(k, source);
        if let Some(b) = batch.as_deref_mut() {
            let failed = b.step(source.z());
            if k % decimation == 0 {
                record(b, k, source, sink);
            }
            if failed && (0..b.lanes()).all(|j| b.failed(j)) {
                return;
            }
        }
    }
}

/// A deterministic per-realisation generator: ChaCha12 keyed by the
/// scenario seed, on the stream numbered by the realisation index.
#[must_use]
pub fn realisation_rng(seed: u64, index: u64) -> ChaCha12Rng {
    let mut r = ChaCha12Rng::seed_from_u64(seed);
    r.set_stream(index);
    r
}

/// The truth sample by sample (algorithm §2): the exact motion, or — for
/// `truth = "same_discretisation"` — `(r, V, q)` propagated with the
/// filter's integrator from the exact IMU samples. The exact specific force
/// and rate (what the IMU senses) are the analytic ones either way.
pub(crate) struct TruthWalk<'a> {
    sc: &'a Scenario,
    now: Truth,
}

impl<'a> TruthWalk<'a> {
    /// At `t_0`.
    pub fn new(sc: &'a Scenario) -> Self {
        let s0 = sc.trajectory().sample(0.0);
        Self {
            sc,
            now: Truth::new(
                NavState {
                    r: s0.r,
                    v: s0.v,
                    q: s0.q.into_inner(),
                },
                s0.f,
                s0.w,
            ),
        }
    }

    /// The truth at the current sample.
    pub fn now(&self) -> &Truth {
        &self.now
    }

    /// Moves to sample `k` (`t_k = k·dt`, called for k = 1, 2, … in order).
    pub fn advance(&mut self, k: u64) {
        let sc = self.sc;
        let s = sc.trajectory().sample(k as f64 * sc.dt());
        let nav = match sc.truth() {
            TruthMode::Analytic => NavState {
                r: s.r,
                v: s.v,
                q: s.q.into_inner(),
            },
            TruthMode::SameDiscretisation => sc.integrator().step(
                &self.now.nav,
                &self.now.f,
                &self.now.w,
                &sc.trajectory().gravity(),
                sc.dt(),
            ),
        };
        self.now = Truth::new(nav, s.f, s.w);
    }
}

/// One simulated realisation's generator and sensor state.
struct Lane {
    rng: ChaCha12Rng,
    imu: ImuState,
    /// The sensor errors that produced the current sample (before the
    /// in-run processes moved on).
    errors: [f64; 12],
    start: LaneStart,
    /// Where the common noise path's readout is (unused per step).
    readout: Readout,
}

/// How a lane's samples are drawn (`sensor.noise_path`).
enum Sampler {
    /// One sample per step.
    PerStep(DiscreteImu),
    /// The native stream averaged over each step.
    Common(ResampledImu),
}

fn errors_of(s: &ImuState) -> [f64; 12] {
    let mut e = [0.0; 12];
    for (k, v) in [
        s.accel.scale_factor,
        s.gyro.scale_factor,
        s.accel.bias(),
        s.gyro.bias(),
    ]
    .iter()
    .enumerate()
    {
        e[3 * k..3 * k + 3].copy_from_slice(v.as_slice());
    }
    e
}

/// Simulated samples of the realisations `indices`: one truth, each
/// realisation's own sensor draws.
///
/// Draw order of a realisation's generator ([`realisation_rng`]): the
/// IMU's turn-on values (18 normals, `sins_imu::ImuModel::realise`), 28
/// initial-error normals (a filter uses the first 16), 12 calibration
/// normals — all drawn whatever the settings, so that the sample noise that
/// follows is the same stream for `run`, `simulate` and every filter
/// configuration — then per sample the IMU noise
/// (`sins_imu::DiscreteImu::measure`), or with `sensor.noise_path =
/// "common"` per native sample (`sins_imu::ResampledImu::measure`, the
/// truth at the native intervals' midpoints), whatever `dt` is.
pub(crate) struct Simulated<'a> {
    sc: &'a Scenario,
    imu: Sampler,
    truth: TruthWalk<'a>,
    lanes: Vec<Lane>,
    z: Vec<[f64; 6]>,
    t: f64,
    track_errors: bool,
}

impl<'a> Simulated<'a> {
    pub fn new(sc: &'a Scenario, seed: u64, indices: &[u64]) -> Self {
        let truth = TruthWalk::new(sc);
        let t0 = *truth.now();
        let lanes = indices
            .iter()
            .map(|&index| {
                let mut rng = realisation_rng(seed, index);
                let imu = sc.sensor().realise(&mut rng);
                let mut e0 = [0.0; 28];
                let mut cal = [0.0; 12];
                for v in e0.iter_mut().chain(cal.iter_mut()) {
                    *v = StandardNormal.sample(&mut rng);
                }
                let mut normals = [0.0; 16];
                normals.copy_from_slice(&e0[..16]);
                let start = LaneStart {
                    nav: t0.nav,
                    f: t0.f,
                    w: t0.w,
                    sensor: SensorErrors {
                        accel_scale_factor: imu.accel.scale_factor,
                        gyro_scale_factor: imu.gyro.scale_factor,
                        accel_bias: imu.accel.turn_on_bias,
                        gyro_bias: imu.gyro.turn_on_bias,
                    },
                    normals,
                    calibration_normals: cal,
                    imu0: None,
                };
                Lane {
                    rng,
                    errors: errors_of(&imu),
                    imu,
                    start,
                    readout: Readout::default(),
                }
            })
            .collect();
        let imu = match sc.noise_path() {
            NoisePath::PerStep => {
                Sampler::PerStep(DiscreteImu::new(sc.sensor(), sc.dt()).expect("dt validated"))
            }
            NoisePath::Common { rate_hz } => Sampler::Common(
                ResampledImu::new(sc.sensor(), rate_hz, sc.dt()).expect("rate and dt validated"),
            ),
        };
        Self {
            sc,
            imu,
            truth,
            lanes,
            z: vec![[0.0; 6]; indices.len()],
            t: 0.0,
            track_errors: false,
        }
    }

    /// Keeps each lane's sensor errors behind every sample ([`Self::errors`]).
    #[must_use]
    pub fn tracking_errors(mut self) -> Self {
        self.track_errors = true;
        self
    }

    /// Lane `j`'s start (for [`PaperBatch::start`]).
    pub fn start(&self, j: usize) -> &LaneStart {
        &self.lanes[j].start
    }

    /// Lane `j`'s sensor errors behind the current sample
    /// (`s_a, s_ω, b_a, b_ω`; the biases include the in-run processes), when
    /// [tracked](Self::tracking_errors); else those at `t₀`.
    pub fn errors(&self, j: usize) -> &[f64; 12] {
        &self.lanes[j].errors
    }
}

impl Source for Simulated<'_> {
    type Truth = Truth;

    fn advance(&mut self, k: u64) {
        self.truth.advance(k);
        self.t = k as f64 * self.sc.dt();
        let tr = self.truth.now();
        for (lane, z) in self.lanes.iter_mut().zip(&mut self.z) {
            if self.track_errors {
                lane.errors = errors_of(&lane.imu);
            }
            let y = match &self.imu {
                Sampler::PerStep(imu) => imu.measure(&mut lane.imu, &tr.f, &tr.w, &mut lane.rng),
                Sampler::Common(imu) => {
                    let trajectory = self.sc.trajectory();
                    imu.measure(
                        &mut lane.readout,
                        &mut lane.imu,
                        |t| {
                            let s = trajectory.sample(t);
                            (s.f, s.w)
                        },
                        &mut lane.rng,
                    )
                }
            };
            *z = [y.f.x, y.f.y, y.f.z, y.w.x, y.w.y, y.w.z];
        }
    }

    fn time(&self) -> f64 {
        self.t
    }

    fn truth(&self) -> Option<&Truth> {
        Some(self.truth.now())
    }

    fn z(&self) -> &[[f64; 6]] {
        &self.z
    }
}
