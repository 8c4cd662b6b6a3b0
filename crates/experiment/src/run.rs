//! The Monte Carlo runner (spec §7).

use std::time::Instant;

use nalgebra::{SMatrix, SVector, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha12Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use sins_attitude::error_angle;
use sins_imu::{DiscreteImu, ImuState};
use sins_strapdown::fast::{FastUkf, Isa};
use sins_strapdown::{
    A, BA, BW, ImuMeasurement, Integrator, NavState, Q, SA, SW, StrapdownProcess, W, nav_state,
    normalise_quaternion, set_nav_state,
};
use sins_ukf::{
    Cov, Ekf, FilterError, Innovation, Measurement, Options, Process, SigmaScheme, SigmaSet,
    SquareRootUkf, Ukf, consistency,
};

use crate::error::RunError;
use crate::scenario::{FilterKind, Scenario, SigmaChoice, TruthMode};

/// Overrides of the scenario's Monte Carlo settings (command-line flags).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RunOptions {
    /// Realisations.
    pub runs: Option<u64>,
    /// Seed.
    pub seed: Option<u64>,
    /// Threads (0: all cores).
    pub threads: Option<u64>,
}

/// One recorded step of one realisation, as it enters the statistics.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepRecord {
    /// Realisation index.
    pub index: u64,
    /// Time, s.
    pub t: f64,
    /// Squared position error per axis, m².
    pub pos_err_sq: [f64; 3],
    /// Squared velocity error, (m/s)².
    pub vel_err_sq: f64,
    /// Squared attitude-error angle, deg².
    pub att_err_deg_sq: f64,
    /// Position NEES (NaN without a filter).
    pub nees_pos: f64,
    /// Position-and-velocity NEES (NaN without a filter).
    pub nees_pos_vel: f64,
}

/// Hooks called while a Monte Carlo runs (progress bars, per-step records,
/// metrics). They may be called from several threads at once, in any order
/// of realisations; within one realisation, steps come in order.
pub trait Observer: Sync {
    /// A realisation finished (`done` of `total` so far, in any order).
    fn realisation_done(&self, _index: u64, _done: u64, _total: u64) {}
    /// Whether [`Observer::step`] should be called (default `false`, which
    /// keeps the per-step loop free of calls).
    fn wants_steps(&self) -> bool {
        false
    }
    /// One recorded step of one realisation.
    fn step(&self, _record: &StepRecord) {}
}

fn observe(observer: &dyn Observer, index: u64, t: f64, v: &[f64]) {
    if observer.wants_steps() {
        observer.step(&StepRecord {
            index,
            t,
            pos_err_sq: [v[0], v[1], v[2]],
            vel_err_sq: v[3],
            att_err_deg_sq: v[4],
            nees_pos: v[5],
            nees_pos_vel: v[6],
        });
    }
}

/// An observer that does nothing.
#[derive(Clone, Copy, Debug, Default)]
pub struct Silent;
impl Observer for Silent {}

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
    /// Which filter code ran: `"reference"` or `"fast-<isa>-x<lanes>"`
    /// (see [`implementation`]).
    pub implementation: String,
}

impl MonteCarlo {
    /// `filter_wall_s · 1e9 / (runs · steps)`.
    #[must_use]
    pub fn ns_per_step(&self) -> f64 {
        self.filter_wall_s * 1e9 / (self.runs as f64 * self.steps as f64)
    }
}

/// Values summed over realisations per row.
pub(crate) const K: usize = 7; // ex², ey², ez², |ev|², att°², NEES pos, NEES pos+vel

/// A deterministic per-realisation generator: ChaCha12 keyed by the
/// scenario seed, on the stream numbered by the realisation index.
#[must_use]
pub fn realisation_rng(seed: u64, index: u64) -> ChaCha12Rng {
    let mut r = ChaCha12Rng::seed_from_u64(seed);
    r.set_stream(index);
    r
}

/// Realisations per reduction group: the statistics are summed in this
/// fixed grouping (in index order within and across groups), so the result
/// is bit-identical for any thread count.
const GROUP: u64 = 8;

/// Runs the scenario's Monte Carlo.
pub fn run(
    sc: &Scenario,
    opts: RunOptions,
    observer: &dyn Observer,
) -> Result<MonteCarlo, RunError> {
    let runs = opts.runs.unwrap_or(sc.spec.runs).max(1);
    let seed = opts.seed.unwrap_or(sc.spec.seed);
    let threads = opts.threads.unwrap_or(sc.spec.threads) as usize;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| RunError::Threads(e.to_string()))?;
    let nrows = (sc.steps / sc.decimation + 1) as usize;
    let done = std::sync::atomic::AtomicU64::new(0);
    let path = fast_path(sc);
    let start = Instant::now();
    let groups: Vec<(Vec<f64>, u64, Vec<Divergence>)> = pool.install(|| {
        (0..runs.div_ceil(GROUP))
            .into_par_iter()
            .map(|g| {
                let mut sums = vec![0.0; nrows * K];
                let mut ok = 0;
                let mut div = Vec::new();
                let mut add = |index: u64, r: Result<Vec<f64>, Divergence>| {
                    match r {
                        Ok(rows) => {
                            for (s, v) in sums.iter_mut().zip(&rows) {
                                *s += v;
                            }
                            ok += 1;
                        }
                        Err(d) => div.push(d),
                    }
                    let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                    observer.realisation_done(index, n, runs);
                };
                let indices: Vec<u64> = (g * GROUP..((g + 1) * GROUP).min(runs)).collect();
                match path {
                    Some(isa) => {
                        // A group is one batch (`fast_batch` picks the lane
                        // count). Summed in index order as below.
                        for (&i, r) in indices
                            .iter()
                            .zip(fast_batch(sc, seed, &indices, isa, observer))
                        {
                            add(i, r);
                        }
                    }
                    None => {
                        for &index in &indices {
                            add(index, realisation_observed(sc, seed, index, observer));
                        }
                    }
                }
                (sums, ok, div)
            })
            .collect()
    });
    let filter_wall_s = start.elapsed().as_secs_f64();
    let mut sums = vec![0.0; nrows * K];
    let mut ok = 0;
    let mut diverged = Vec::new();
    for (s, o, d) in groups {
        for (a, b) in sums.iter_mut().zip(&s) {
            *a += b;
        }
        ok += o;
        diverged.extend(d);
    }
    if ok == 0 {
        let first = &diverged[0];
        return Err(RunError::AllDiverged {
            runs,
            step: first.step,
            reason: first.reason.clone(),
        });
    }
    let m = ok as f64;
    let rows = (0..nrows)
        .map(|i| {
            let s = &sums[i * K..(i + 1) * K];
            Row {
                t: (i as u64 * sc.decimation) as f64 * sc.dt,
                rms_pos: ((s[0] + s[1] + s[2]) / m).sqrt(),
                rms_pos_axis: [(s[0] / m).sqrt(), (s[1] / m).sqrt(), (s[2] / m).sqrt()],
                rms_vel: (s[3] / m).sqrt(),
                rms_att_deg: (s[4] / m).sqrt(),
                nees_pos: s[5] / m,
                nees_pos_vel: s[6] / m,
            }
        })
        .collect();
    Ok(MonteCarlo {
        runs,
        seed,
        threads: pool.current_num_threads(),
        steps: sc.steps,
        rows,
        diverged,
        filter_wall_s,
        nees_pos_bounds: consistency::nees_bounds(3, ok as usize, 0.95),
        implementation: implementation_name(path),
    })
}

/// The instruction set of the fast path for this scenario, or `None` when
/// the reference filter runs: the fast path covers `kind = "ukf"` with the
/// paper integrator and a symmetric sigma set (merwe, julier, cubature),
/// unless `filter.implementation = "reference"`.
fn fast_path(sc: &Scenario) -> Option<Isa> {
    let symmetric = match sc.states {
        28 => sigma_set::<28>(sc.sigma).symmetric_weights().is_some(),
        _ => sigma_set::<16>(sc.sigma).symmetric_weights().is_some(),
    };
    (sc.fast && sc.kind == FilterKind::Ukf && sc.integrator == Integrator::Paper && symmetric)
        .then(Isa::detect)
}

/// Which filter code `run` uses for this scenario on this CPU:
/// `"reference"` (spec §5 as written, `sins_ukf::Ukf`) or
/// `"fast-<isa>-x<lanes>"` (`sins_strapdown::fast`, e.g. `fast-avx512-x8`).
#[must_use]
pub fn implementation(sc: &Scenario) -> String {
    implementation_name(fast_path(sc))
}

fn implementation_name(path: Option<Isa>) -> String {
    match path {
        Some(isa) => format!("fast-{}-x{}", isa.name(), isa.lanes()),
        None => "reference".into(),
    }
}

/// The realisations `indices` (at most [`GROUP`] = 8, [`Isa::lanes`]) on
/// the fast path: 8 lanes, or 4 for a short remainder of ≤ 4.
fn fast_batch(
    sc: &Scenario,
    seed: u64,
    indices: &[u64],
    isa: Isa,
    observer: &dyn Observer,
) -> Vec<Result<Vec<f64>, Divergence>> {
    debug_assert!(indices.len() as u64 <= GROUP);
    match (sc.states, indices.len() > 4) {
        (28, true) => fast_lanes::<28, 8>(sc, seed, indices, isa, observer),
        (28, false) => fast_lanes::<28, 4>(sc, seed, indices, isa, observer),
        (_, true) => fast_lanes::<16, 8>(sc, seed, indices, isa, observer),
        (_, false) => fast_lanes::<16, 4>(sc, seed, indices, isa, observer),
    }
}

/// One lane of a fast batch.
struct Lane {
    index: u64,
    start: Start,
    out: Vec<f64>,
    diverged: Option<Divergence>,
}

/// Up to `L` realisations in the lanes of one [`FastUkf`]: the same draws,
/// truth and statistics as [`realisation_observed`]; lanes past
/// `indices.len()` repeat lane 0 and are discarded. A lane that fails is
/// reported and left out alone.
fn fast_lanes<const N: usize, const L: usize>(
    sc: &Scenario,
    seed: u64,
    indices: &[u64],
    isa: Isa,
    observer: &dyn Observer,
) -> Vec<Result<Vec<f64>, Divergence>>
where
    StrapdownProcess: Process<SVector<f64, N>, N>,
{
    let dt = sc.dt;
    let imu = DiscreteImu::new(&sc.sensor, dt).expect("dt validated");
    let t0 = sc.trajectory.sample(0.0);
    let random = sc.random_initial_error.unwrap_or(true);
    let (process, meas) = models(sc, dt);
    let nrows = (sc.steps / sc.decimation + 1) as usize;
    let weights = sigma_set::<N>(sc.sigma).symmetric_weights();
    let mut filter: Option<FastUkf<N, L>> = None;
    let mut lanes: Vec<Lane> = Vec::with_capacity(indices.len());
    for (j, &index) in indices.iter().enumerate() {
        let st = start(sc, seed, index);
        let e0 = SVector::<f64, N>::from_column_slice(&st.e0[..N]);
        let (x0, p0) = initial::<N>(sc, &t0, &st.imu, &e0, &st.cal, random);
        match &mut filter {
            None => {
                let mut f = FastUkf::<N, L>::new(&process, &meas, weights, dt, &x0, &p0)
                    .expect("fast path checked")
                    .with_isa(isa);
                f.set_lane(j, &x0, &p0);
                filter = Some(f);
            }
            Some(f) => f.set_lane(j, &x0, &p0),
        }
        lanes.push(Lane {
            index,
            start: st,
            out: vec![0.0; nrows * K],
            diverged: None,
        });
    }
    let mut filter = filter.expect("at least one realisation");
    let mut truth = TruthWalk::new(sc);
    let rec =
        |f: &FastUkf<N, L>, j: usize, lane: &mut Lane, row: usize, t: f64, truth: &NavState| {
            let o = &mut lane.out[row * K..(row + 1) * K];
            record(o, &f.state(j), Some(&f.leading_covariance::<6>(j)), truth);
            observe(observer, lane.index, t, o);
        };
    for (j, lane) in lanes.iter_mut().enumerate() {
        rec(&filter, j, lane, 0, 0.0, truth.nav());
    }
    let mut z = [[0.0; 6]; L];
    for k in 1..=sc.steps {
        let s = truth.advance(k);
        for (zj, lane) in z.iter_mut().zip(&mut lanes) {
            if lane.diverged.is_none() {
                let y = imu.measure(&mut lane.start.imu, &s.f, &s.w, &mut lane.start.rng);
                *zj = [y.f.x, y.f.y, y.f.z, y.w.x, y.w.y, y.w.z];
            }
        }
        for j in lanes.len()..L {
            z[j] = z[0];
        }
        let status = filter.step(&z);
        let recorded = k % sc.decimation == 0;
        for (j, lane) in lanes.iter_mut().enumerate() {
            if lane.diverged.is_some() {
                continue;
            }
            if let Some(e) = status.error(j, k) {
                lane.diverged = Some(Divergence {
                    index: lane.index,
                    step: k,
                    reason: e.to_string(),
                });
            } else if recorded {
                let row = (k / sc.decimation) as usize;
                rec(&filter, j, lane, row, k as f64 * dt, truth.nav());
            }
        }
    }
    lanes
        .into_iter()
        .map(|l| match l.diverged {
            Some(d) => Err(d),
            None => Ok(l.out),
        })
        .collect()
}

/// What the per-realisation loop needs from a filter.
pub(crate) trait NavFilter<const N: usize> {
    fn predict(&mut self, p: &StrapdownProcess, dt: f64) -> Result<(), FilterError>;
    fn update(
        &mut self,
        m: &ImuMeasurement,
        z: &SVector<f64, 6>,
    ) -> Result<Innovation<6>, FilterError>;
    fn state(&self) -> SVector<f64, N>;
    fn covariance(&self) -> Cov<N>;
}

macro_rules! nav_filter {
    ($t:ident) => {
        impl<const N: usize> NavFilter<N> for $t<SVector<f64, N>, N>
        where
            StrapdownProcess: Process<SVector<f64, N>, N>,
            ImuMeasurement: Measurement<SVector<f64, N>, N, 6>,
        {
            fn predict(&mut self, p: &StrapdownProcess, dt: f64) -> Result<(), FilterError> {
                $t::predict(self, p, dt)
            }
            fn update(
                &mut self,
                m: &ImuMeasurement,
                z: &SVector<f64, 6>,
            ) -> Result<Innovation<6>, FilterError> {
                $t::update(self, m, z)
            }
            fn state(&self) -> SVector<f64, N> {
                *$t::state(self)
            }
            fn covariance(&self) -> Cov<N> {
                $t::covariance(self).clone()
            }
        }
    };
}
nav_filter!(Ukf);
nav_filter!(SquareRootUkf);
nav_filter!(Ekf);

/// The truth sample by sample (spec §2): the exact motion, or — for
/// `truth = "same_discretisation"` — `(r, V, q)` propagated with the filter's
/// integrator from the exact IMU samples. The exact specific force and rate
/// (what the IMU senses) are the analytic ones either way.
pub(crate) struct TruthWalk<'a> {
    sc: &'a Scenario,
    nav: NavState,
    prev: (Vector3<f64>, Vector3<f64>),
}

impl<'a> TruthWalk<'a> {
    /// At `t_0`.
    pub fn new(sc: &'a Scenario) -> Self {
        let s0 = sc.trajectory.sample(0.0);
        Self {
            sc,
            nav: NavState {
                r: s0.r,
                v: s0.v,
                q: s0.q.into_inner(),
            },
            prev: (s0.f, s0.w),
        }
    }

    /// The navigation truth at the current sample.
    pub fn nav(&self) -> &NavState {
        &self.nav
    }

    /// Moves to sample `k` (`t_k = k·dt`, called for k = 1, 2, … in order) and
    /// returns the analytic sample there (its `f`, `w` are the true IMU signals).
    pub fn advance(&mut self, k: u64) -> sins_strapdown::TruthSample {
        let sc = self.sc;
        let s = sc.trajectory.sample(k as f64 * sc.dt);
        self.nav = match sc.truth {
            TruthMode::Analytic => NavState {
                r: s.r,
                v: s.v,
                q: s.q.into_inner(),
            },
            TruthMode::SameDiscretisation => sc.integrator.step(
                &self.nav,
                &self.prev.0,
                &self.prev.1,
                &sc.trajectory.gravity(),
                sc.dt,
            ),
        };
        self.prev = (s.f, s.w);
        s
    }
}

/// The start of realisation `index`: its generator after the draws made
/// before the first sample, the IMU's turn-on state, the initial-error
/// normals (28, of which a 16-state filter uses the first 16) and the
/// calibration-residual normals (12).
///
/// Draw order: the IMU's turn-on values (18 normals, see
/// `sins_imu::ImuModel::realise`), 28 initial-error normals, 12
/// calibration normals — all drawn whatever the settings, so that the
/// sample noise that follows is the same stream for `run`, `simulate` and
/// every filter configuration.
pub(crate) struct Start {
    pub rng: ChaCha12Rng,
    pub imu: ImuState,
    pub e0: [f64; 28],
    pub cal: [f64; 12],
}

pub(crate) fn start(sc: &Scenario, seed: u64, index: u64) -> Start {
    let mut rng = realisation_rng(seed, index);
    let imu = sc.sensor.realise(&mut rng);
    let mut e0 = [0.0; 28];
    let mut cal = [0.0; 12];
    for v in e0.iter_mut().chain(cal.iter_mut()) {
        *v = StandardNormal.sample(&mut rng);
    }
    Start { rng, imu, e0, cal }
}

fn sigma_set<const N: usize>(s: SigmaChoice) -> SigmaSet<N> {
    let set = match s {
        SigmaChoice::Merwe(m) => m.sigma_set::<N>(),
        SigmaChoice::Julier(j) => j.sigma_set::<N>(),
        SigmaChoice::Cubature => sins_ukf::Cubature.sigma_set::<N>(),
        SigmaChoice::Simplex(x) => x.sigma_set::<N>(),
    };
    set.expect("validated with the scenario")
}

/// One realisation: the per-row sums of squared errors and NEES (K values
/// per row), or how it diverged.
///
/// Draws from the realisation's generator ([`realisation_rng`]): the IMU's
/// turn-on values (18 normals, `sins_imu::ImuModel::realise`), 28
/// initial-error normals and 12 calibration normals — all drawn whatever the
/// settings, so that `run`, `simulate` and every filter configuration see the
/// same sample noise — then per sample the IMU noise
/// (`sins_imu::DiscreteImu::measure`).
pub fn realisation(sc: &Scenario, seed: u64, index: u64) -> Result<Vec<f64>, Divergence> {
    realisation_observed(sc, seed, index, &Silent)
}

/// [`realisation`] with an observer for its per-step records.
pub fn realisation_observed(
    sc: &Scenario,
    seed: u64,
    index: u64,
    observer: &dyn Observer,
) -> Result<Vec<f64>, Divergence> {
    match sc.states {
        28 => realisation_n::<28>(sc, seed, index, observer),
        _ => realisation_n::<16>(sc, seed, index, observer),
    }
}

fn realisation_n<const N: usize>(
    sc: &Scenario,
    seed: u64,
    index: u64,
    observer: &dyn Observer,
) -> Result<Vec<f64>, Divergence>
where
    StrapdownProcess: Process<SVector<f64, N>, N>,
    ImuMeasurement: Measurement<SVector<f64, N>, N, 6>,
{
    let Start {
        mut rng,
        imu: mut imu_state,
        e0,
        cal,
    } = start(sc, seed, index);
    let dt = sc.dt;
    let imu = DiscreteImu::new(&sc.sensor, dt).expect("dt validated");
    let t0 = sc.trajectory.sample(0.0);
    let e0 = SVector::<f64, N>::from_column_slice(&e0[..N]);
    let random = sc.random_initial_error.unwrap_or(true);
    let (x0, p0) = initial::<N>(sc, &t0, &imu_state, &e0, &cal, random);
    let (process, meas) = models(sc, dt);
    let nrows = (sc.steps / sc.decimation + 1) as usize;
    let mut out = vec![0.0; nrows * K];
    let mut truth = TruthWalk::new(sc);
    let diverge = |step: u64, e: FilterError| Divergence {
        index,
        step,
        reason: e.to_string(),
    };
    let mut filter = match build_filter::<N>(sc, x0, p0) {
        Some(f) => f.map_err(|e| diverge(0, e))?,
        None => {
            return Ok(strapdown_only(
                sc,
                &imu,
                &mut imu_state,
                &x0,
                &mut rng,
                index,
                observer,
            ));
        }
    };
    record(
        &mut out[..K],
        &filter.state(),
        Some(&filter.covariance().fixed_view::<6, 6>(0, 0).into_owned()),
        truth.nav(),
    );
    observe(observer, index, 0.0, &out[..K]);
    for k in 1..=sc.steps {
        let t = k as f64 * dt;
        let s = truth.advance(k);
        let y = imu.measure(&mut imu_state, &s.f, &s.w, &mut rng);
        let mut z = SVector::<f64, 6>::zeros();
        z.fixed_rows_mut::<3>(0).copy_from(&y.f);
        z.fixed_rows_mut::<3>(3).copy_from(&y.w);
        filter.predict(&process, dt).map_err(|e| diverge(k, e))?;
        filter.update(&meas, &z).map_err(|e| diverge(k, e))?;
        if k % sc.decimation == 0 {
            let row = (k / sc.decimation) as usize;
            record(
                &mut out[row * K..(row + 1) * K],
                &filter.state(),
                Some(&filter.covariance().fixed_view::<6, 6>(0, 0).into_owned()),
                truth.nav(),
            );
            observe(observer, index, t, &out[row * K..(row + 1) * K]);
        }
    }
    Ok(out)
}

/// The scenario's process and measurement models for the sample interval
/// `dt` (`R = N²/dt` from the assumed noise densities).
pub(crate) fn models(sc: &Scenario, dt: f64) -> (StrapdownProcess, ImuMeasurement) {
    (
        StrapdownProcess {
            integrator: sc.integrator,
            gravity: sc.trajectory.gravity(),
            noise: sc.process_noise,
        },
        ImuMeasurement::from_densities(&sc.assumed_accel_density, &sc.assumed_gyro_density, dt),
    )
}

/// The scenario's filter at `(x0, P0)`, or `None` for `filter = "none"`.
#[allow(clippy::type_complexity)]
pub(crate) fn build_filter<const N: usize>(
    sc: &Scenario,
    x0: SVector<f64, N>,
    p0: Cov<N>,
) -> Option<Result<Box<dyn NavFilter<N>>, FilterError>>
where
    StrapdownProcess: Process<SVector<f64, N>, N>,
    ImuMeasurement: Measurement<SVector<f64, N>, N, 6>,
{
    let opts = Options {
        linear_shortcut: sc.linear_shortcut,
        ..Options::default()
    };
    let f: Result<Box<dyn NavFilter<N>>, FilterError> = match sc.kind {
        FilterKind::Ukf => Ukf::new(x0, p0, sigma_set::<N>(sc.sigma)).map(|f| {
            Box::new(f.with_options(opts).with_post_update(normalise_quaternion))
                as Box<dyn NavFilter<N>>
        }),
        FilterKind::SquareRootUkf => {
            SquareRootUkf::new(x0, p0, sigma_set::<N>(sc.sigma)).map(|f| {
                Box::new(f.with_options(opts).with_post_update(normalise_quaternion))
                    as Box<dyn NavFilter<N>>
            })
        }
        FilterKind::Ekf => Ekf::new(x0, p0)
            .map(|f| Box::new(f.with_post_update(normalise_quaternion)) as Box<dyn NavFilter<N>>),
        FilterKind::None => return None,
    };
    Some(f)
}

/// `filter = "none"` inside the Monte Carlo: plain strapdown from `x0`.
fn strapdown_only<const N: usize>(
    sc: &Scenario,
    imu: &DiscreteImu,
    imu_state: &mut ImuState,
    x0: &SVector<f64, N>,
    rng: &mut ChaCha12Rng,
    index: u64,
    observer: &dyn Observer,
) -> Vec<f64> {
    let nrows = (sc.steps / sc.decimation + 1) as usize;
    let mut out = vec![0.0; nrows * K];
    let g = sc.trajectory.gravity();
    let mut nav = nav_state(x0);
    let mut x = *x0;
    let mut truth = TruthWalk::new(sc);
    record(&mut out[..K], &x, None, truth.nav());
    observe(observer, index, 0.0, &out[..K]);
    let mut used = (
        Vector3::new(x0[A], x0[A + 1], x0[A + 2]),
        Vector3::new(x0[W], x0[W + 1], x0[W + 2]),
    );
    for k in 1..=sc.steps {
        nav = sc.integrator.step(&nav, &used.0, &used.1, &g, sc.dt);
        let s = truth.advance(k);
        let y = imu.measure(imu_state, &s.f, &s.w, rng);
        used = (y.f, y.w);
        if k % sc.decimation == 0 {
            set_nav_state(&mut x, &nav);
            let row = (k / sc.decimation) as usize;
            record(&mut out[row * K..(row + 1) * K], &x, None, truth.nav());
            observe(
                observer,
                index,
                k as f64 * sc.dt,
                &out[row * K..(row + 1) * K],
            );
        }
    }
    out
}

pub(crate) fn record<const N: usize>(
    out: &mut [f64],
    x: &SVector<f64, N>,
    p: Option<&SMatrix<f64, 6, 6>>,
    truth: &NavState,
) {
    let est = nav_state(x);
    let er = est.r - truth.r;
    let ev = est.v - truth.v;
    out[0] = er.x * er.x;
    out[1] = er.y * er.y;
    out[2] = er.z * er.z;
    out[3] = ev.norm_squared();
    out[4] = error_angle(&est.q, &truth.q).to_degrees().powi(2);
    match p {
        Some(p) => {
            let prr = p.fixed_view::<3, 3>(0, 0).into_owned();
            out[5] = consistency::nees(&er, &prr).unwrap_or(f64::NAN);
            let mut e6 = SVector::<f64, 6>::zeros();
            e6.fixed_rows_mut::<3>(0).copy_from(&er);
            e6.fixed_rows_mut::<3>(3).copy_from(&ev);
            out[6] = consistency::nees(&e6, p).unwrap_or(f64::NAN);
        }
        None => {
            out[5] = f64::NAN;
            out[6] = f64::NAN;
        }
    }
}

/// The initial estimate and covariance (spec §6).
pub(crate) fn initial<const N: usize>(
    sc: &Scenario,
    t0: &sins_strapdown::TruthSample,
    imu: &ImuState,
    e: &SVector<f64, N>,
    cal_normals: &[f64; 12],
    random: bool,
) -> (SVector<f64, N>, Cov<N>) {
    let is = &sc.initial_sigma;
    let mut x = SVector::<f64, N>::zeros();
    set_nav_state(
        &mut x,
        &NavState {
            r: t0.r,
            v: t0.v,
            q: t0.q.into_inner(),
        },
    );
    x.fixed_rows_mut::<3>(A).copy_from(&t0.f);
    x.fixed_rows_mut::<3>(W).copy_from(&t0.w);
    let mut sd = SVector::<f64, N>::zeros();
    let groups = [
        (0, 3, is.position_m),
        (3, 3, is.velocity_mps),
        (Q, 4, is.quaternion),
        (A, 3, is.specific_force_mps2),
        (W, 3, is.rate_rad_s),
    ];
    for (start, len, v) in groups {
        for i in start..start + len {
            sd[i] = v;
        }
    }
    if random {
        for i in 0..16 {
            x[i] += sd[i] * e[i];
        }
    }
    if N >= 28 {
        let acc = sc.sensor.accel();
        let gyr = sc.sensor.gyro();
        let spreads = [
            (
                SA,
                acc.scale_factor_sigma(),
                is.accel_scale_factor,
                imu.accel.scale_factor,
            ),
            (
                SW,
                gyr.scale_factor_sigma(),
                is.gyro_scale_factor,
                imu.gyro.scale_factor,
            ),
            (
                BA,
                acc.bias_sigma(),
                is.accel_bias_mps2,
                imu.accel.turn_on_bias,
            ),
            (
                BW,
                gyr.bias_sigma(),
                is.gyro_bias_rad_s,
                imu.gyro.turn_on_bias,
            ),
        ];
        for (g, (start, spread, cal, truth)) in spreads.into_iter().enumerate() {
            for i in 0..3 {
                if sc.calibrated {
                    sd[start + i] = cal;
                    x[start + i] = truth[i] + cal * cal_normals[3 * g + i];
                } else {
                    sd[start + i] = if spread[i] > 0.0 { spread[i] } else { cal };
                    x[start + i] = 0.0;
                }
            }
        }
    }
    normalise_quaternion(&mut x);
    (x, Cov::from_diagonal(&sd.map(|s| s * s)))
}
