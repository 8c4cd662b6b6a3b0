//! Earth mode (`earth.model = "wgs84"`): simulated realisations of a motion
//! on the rotating Earth, and free-inertial navigators stepped on them.

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha12Rng;
use rand_distr::{Distribution, StandardNormal};
use sins_attitude::{error_angle, exp_rotation_vector};
use sins_earth::{earth_rate_ned, transport_rate};
use sins_imu::{DiscreteImu, ImuState};
use sins_logs::imu::ImuKind;
use sins_strapdown::mechanization::wgs84::{EarthNav, Increment, Mechanization};
use sins_strapdown::trajectory::earth::Profile;
use sins_strapdown::trajectory::earth::{EarthSample, EarthTruth};

use super::metrics::{Metrics, euler_err_deg_sq};
use super::walk::{Source, Stepper, realisation_rng};
use crate::scenario::{EarthSettings, Scenario};

/// The metrics of an Earth estimate: position error in the truth's NED
/// frame (exact, through ECEF), velocity error, attitude-error angle; no
/// NEES (free inertial).
#[must_use]
pub fn earth_metrics(est: &EarthNav, truth: &EarthNav) -> Metrics {
    let er = truth.pos.ned_to(&est.pos);
    let ev = est.vel - truth.vel;
    Metrics {
        pos_err_sq: [er.x * er.x, er.y * er.y, er.z * er.z],
        vel_err_sq: ev.norm_squared(),
        att_err_deg_sq: error_angle(&est.att.into_inner(), &truth.att.into_inner())
            .to_degrees()
            .powi(2),
        nees_pos: f64::NAN,
        nees_pos_vel: f64::NAN,
        pos_err_sq_sq: er.norm_squared().powi(2),
        pos_var: f64::NAN,
        vel_err_sq_axis: [ev.x * ev.x, ev.y * ev.y, ev.z * ev.z],
        euler_err_deg_sq: euler_err_deg_sq(&est.euler(), &truth.euler()),
        pos_var_axis: [f64::NAN; 3],
        vel_var_axis: [f64::NAN; 3],
        att_var_deg_sq: f64::NAN,
    }
}

/// One simulated realisation in Earth mode.
struct EarthLane {
    rng: ChaCha12Rng,
    imu: ImuState,
    /// The sensor errors behind the current sample (`s_a, s_ω, b_a, b_ω`).
    errors: [f64; 12],
    /// Standard normals for the initial errors (position, velocity,
    /// attitude, 3 each).
    initial: [f64; 9],
}

/// Simulated samples of the realisations `indices` of an Earth scenario:
/// one truth, each realisation's own sensor. The draws are those of the
/// paper mode (turn-on values, 28 + 12 normals, then the samples), so that
/// realisation `m` sees the same sensor in either mode; the first nine of
/// the 28 give the initial errors.
pub(crate) struct EarthSimulated<'a> {
    sc: &'a Scenario,
    earth: &'a EarthSettings,
    imu: DiscreteImu,
    truth: EarthTruth<'a, Profile>,
    now: EarthSample,
    lanes: Vec<EarthLane>,
    z: Vec<[f64; 6]>,
    c_bs: Matrix3<f64>,
    track_errors: bool,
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

impl<'a> EarthSimulated<'a> {
    pub fn new(sc: &'a Scenario, earth: &'a EarthSettings, seed: u64, indices: &[u64]) -> Self {
        let truth = EarthTruth::new(&earth.profile, &earth.start);
        let now = truth.sample();
        let lanes = indices
            .iter()
            .map(|&index| {
                let mut rng = realisation_rng(seed, index);
                let imu = sc.sensor().realise(&mut rng);
                let mut normals = [0.0; 40];
                for v in &mut normals {
                    *v = StandardNormal.sample(&mut rng);
                }
                let mut initial = [0.0; 9];
                initial.copy_from_slice(&normals[..9]);
                EarthLane {
                    rng,
                    errors: errors_of(&imu),
                    imu,
                    initial,
                }
            })
            .collect();
        Self {
            sc,
            earth,
            imu: DiscreteImu::new(sc.sensor(), sc.dt()).expect("dt validated"),
            truth,
            now,
            lanes,
            z: vec![[0.0; 6]; indices.len()],
            c_bs: earth.mount.transpose(),
            track_errors: false,
        }
    }

    /// Keeps each lane's sensor errors behind every sample.
    #[must_use]
    pub fn tracking_errors(mut self) -> Self {
        self.track_errors = true;
        self
    }

    /// Lane `j`'s sensor errors behind the current sample.
    pub fn errors(&self, j: usize) -> &[f64; 12] {
        &self.lanes[j].errors
    }

    /// Lane `j`'s initial estimate: the truth at `t₀` plus its initial
    /// errors (`earth.initial_*_sigma`).
    pub fn start(&self, j: usize) -> EarthNav {
        let [sr, sv, sa] = self.earth.initial_sigma;
        let n = &self.lanes[j].initial;
        let t0 = &self.now.nav;
        let dr = Vector3::new(n[0], n[1], n[2]) * sr;
        let dv = Vector3::new(n[3], n[4], n[5]) * sv;
        let psi = Vector3::new(n[6], n[7], n[8]) * sa;
        EarthNav {
            pos: if sr > 0.0 {
                t0.pos.offset_ned(&dr)
            } else {
                t0.pos
            },
            vel: t0.vel + dv,
            att: UnitQuaternion::new_normalize((exp_rotation_vector(&-psi) * t0.att).into_inner()),
        }
    }

    /// The truth now.
    pub fn now(&self) -> &EarthSample {
        &self.now
    }
}

/// The antenna's position and velocity for the truth `s` and the lever arm
/// `l^b` (IMU → antenna, body axes): `r_ant = r ⊞ C_b^n l`,
/// `v_ant = v + C_b^n (ω_nb^b × l)` with `ω_nb^b = ω_ib^b − C_n^b ω_in^n`.
#[must_use]
pub fn antenna(s: &EarthSample, l: &Vector3<f64>) -> (sins_earth::Geodetic, Vector3<f64>) {
    let n = &s.nav;
    let w_in = earth_rate_ned(n.pos.lat) + transport_rate(n.pos.lat, n.pos.h, &n.vel);
    let w_nb = s.w_ib - n.att.inverse() * w_in;
    (
        n.pos.offset_ned(&(n.att * l)),
        n.vel + n.att * w_nb.cross(l),
    )
}

impl Source for EarthSimulated<'_> {
    type Truth = EarthSample;

    fn advance(&mut self, k: u64) {
        let dt = self.sc.dt();
        let inc = self.truth.advance_to(k as f64 * dt);
        self.now = self.truth.sample();
        let c = self.c_bs;
        for (lane, z) in self.lanes.iter_mut().zip(&mut self.z) {
            if self.track_errors {
                lane.errors = errors_of(&lane.imu);
            }
            let (a, w) = match self.earth.output {
                ImuKind::Increments => {
                    let y = self.imu.measure_increments(
                        &mut lane.imu,
                        &(c * inc.dtheta),
                        &(c * inc.dv),
                        &mut lane.rng,
                    );
                    (y.dv, y.dtheta)
                }
                ImuKind::Rates => {
                    let y = self.imu.measure(
                        &mut lane.imu,
                        &(c * self.now.f_b),
                        &(c * self.now.w_ib),
                        &mut lane.rng,
                    );
                    (y.f, y.w)
                }
            };
            *z = [a.x, a.y, a.z, w.x, w.y, w.z];
        }
    }

    fn time(&self) -> f64 {
        self.now.t
    }

    fn truth(&self) -> Option<&EarthSample> {
        Some(&self.now)
    }

    fn z(&self) -> &[[f64; 6]] {
        &self.z
    }
}

/// Free-inertial navigators, one per lane, on IMU samples in sensor axes
/// (increments, or rates turned into increments by the rectangular rule).
pub(crate) struct EarthBatch {
    mech: Mechanization,
    kind: ImuKind,
    dt: f64,
    mount: Matrix3<f64>,
    lanes: Vec<(EarthNav, Increment)>,
}

impl EarthBatch {
    pub fn new(earth: &EarthSettings, dt: f64, starts: Vec<EarthNav>) -> Self {
        Self {
            mech: earth.mechanization,
            kind: earth.output,
            dt,
            mount: earth.mount,
            lanes: starts
                .into_iter()
                .map(|s| (s, Increment::zero(dt)))
                .collect(),
        }
    }

    /// Lane `j`'s state.
    pub fn nav(&self, j: usize) -> &EarthNav {
        &self.lanes[j].0
    }
}

/// The increment of a sample `z` (accelerometers first) in sensor axes.
#[must_use]
pub(crate) fn increment_of(z: &[f64; 6], kind: ImuKind, dt: f64) -> Increment {
    let a = Vector3::new(z[0], z[1], z[2]);
    let w = Vector3::new(z[3], z[4], z[5]);
    match kind {
        ImuKind::Increments => Increment {
            dtheta: w,
            dv: a,
            dt,
        },
        ImuKind::Rates => Increment::from_rates(&a, &w, dt),
    }
}

impl Stepper for EarthBatch {
    fn lanes(&self) -> usize {
        self.lanes.len()
    }

    fn step(&mut self, z: &[[f64; 6]]) -> bool {
        for ((nav, prev), zj) in self.lanes.iter_mut().zip(z) {
            let inc = increment_of(zj, self.kind, self.dt).mounted(&self.mount);
            *nav = self.mech.step(nav, prev, &inc);
            *prev = inc;
        }
        false
    }

    fn failed(&self, _lane: usize) -> bool {
        false
    }
}

/// The generator of realisation `index`'s GNSS noise: the scenario seed on
/// a stream of its own, apart from every realisation's IMU stream.
#[must_use]
pub(crate) fn gnss_rng(seed: u64, index: u64) -> ChaCha12Rng {
    let mut r = ChaCha12Rng::seed_from_u64(seed);
    r.set_stream(index | (1 << 63));
    r
}
