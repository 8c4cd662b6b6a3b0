//! The IMU as the control input: the process model of the error-state
//! filters, with its linearisation and its noise.
//!
//! Continuous error dynamics (KF-GINS's F; `R_Mh = R_N + h`, `R_Nh = R_E +
//! h` in KF-GINS's letters, `L` the latitude, `C = C_b^n`, `f` and `ω` the
//! compensated specific force and rate of the interval):
//!
//! ```text
//! δṙ = F_rr δr + δv
//! δv̇ = F_vr δr + F_vv δv + [(C f)×] ψ + C D_a δb_a + C D_a diag(f) δs_a + C w_v
//! ψ̇  = F_ψr δr + F_ψv δv − [(ω_ie + ω_en)×] ψ − C D_g δb_g − C D_g diag(ω) δs_g + C w_ψ
//! δḃ = w_b                  (E[w_b²] = 2σ²/T + K²: the Gauss–Markov's driving noise and the random walk)
//! ```
//!
//! The bias error is a random constant (the turn-on bias, `bias_sigma` at
//! the start) driven by the white noise of the in-run Gauss–Markov process
//! (steady-state σ, correlation time `T`) and of the random walk `K`. It is
//! not let decay at `−δb / T` as a Gauss–Markov *error* would: the
//! propagation holds the bias estimate constant, so the turn-on error does
//! not shrink between updates, and `Φ` is the derivative of that
//! propagation — what the sigma-point filters propagate through `f` — so
//! the EKF, the UKF and the square-root UKF run one model. (With the decay,
//! an EKF forgot a turn-on accelerometer bias it had not yet separated from
//! the tilt within `T`, and became overconfident: on the simulated drive of
//! `sins-experiment`'s tests its outages ended at twice the UKF's error,
//! and at the UKF's with this model.) For `t ≪ T` the two models agree;
//! beyond, this one over-bounds the in-run part's variance.
//!
//! Optionally ([`InsProcess::gyro_mean`]) the gyro bias is instead a
//! Gauss–Markov process around a known mean `b̄` — the turn-on bias a
//! standing alignment measured — with the in-run part's `T` (one for the
//! triad): the estimate relaxes towards the mean,
//! `b̂ ← b̄ + (b̂ − b̄) e^{−Δt/T}`, and `δḃ_g = −δb_g / T + w_b`, with
//! `Φ_bb = e^{−Δt/T}` exactly (the derivative of that propagation, also
//! for steps as long as `T`). The mean's own error is not a state: it is
//! folded into the process as extra steady variance, the driving noise
//! `2 (σ² + σ_b̄²) / T` with `σ_b̄²` the filter's bias variance when the
//! mean was taken, so the bias error's steady σ is `√(σ² + σ_b̄²)`. Without
//! a measured turn-on bias (a start in motion or from the truth) it is not
//! offered.
//!
//! with `D = diag(1 ⊘ (1 + s))` the derivative of the compensation
//! (KF-GINS takes it as `I`), `w_v`, `w_ψ` the velocity and angle random walks (the noise
//! densities of the accelerometers and gyros). Discretised per IMU step as
//! KF-GINS does: `Φ = I + F Δt`, `Q_d = G Q_c Gᵀ Δt`,
//! `Q_k = ½ (Φ Q_d Φᵀ + Q_d)`.

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
use sins_earth::Site;
use sins_earth::wgs84::OMEGA_IE;
use sins_imu::{ImuModel, TriadModel};
use sins_strapdown::mechanization::wgs84::{Increment, Mechanization};
use sins_ukf::{Cov, Process};

use crate::state::{InsState, idx};

/// What the filter assumes of one triad's errors (SI).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriadNoise {
    /// White-noise density per axis (rad/s/√Hz or m/s²/√Hz): the angle or
    /// velocity random walk.
    pub density: Vector3<f64>,
    /// The bias's Gauss–Markov steady-state σ and correlation time, if any.
    pub bias_markov: Option<(Vector3<f64>, f64)>,
    /// The bias's random-walk coefficient per axis (per √s).
    pub bias_walk: Vector3<f64>,
    /// 1σ of the turn-on bias (the initial covariance).
    pub bias_sigma: Vector3<f64>,
    /// 1σ of the scale-factor error (21 states).
    pub scale_sigma: Vector3<f64>,
}

impl TriadNoise {
    /// From a datasheet model.
    #[must_use]
    pub fn from_model(t: &TriadModel) -> Self {
        Self {
            density: t.noise_density(),
            bias_markov: t.bias_instability().map(|g| (g.sigma, g.tau)),
            bias_walk: t.random_walk(),
            bias_sigma: t.bias_sigma(),
            scale_sigma: t.scale_factor_sigma(),
        }
    }

    /// The bias's driving density² per axis: `2σ²/T + K²`.
    fn bias_drive(&self) -> Vector3<f64> {
        let gm = self
            .bias_markov
            .map_or_else(Vector3::zeros, |(s, tau)| s.component_mul(&s) * (2.0 / tau));
        gm + self.bias_walk.component_mul(&self.bias_walk)
    }
}

/// What the filter assumes of the IMU.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuNoise {
    /// Gyros.
    pub gyro: TriadNoise,
    /// Accelerometers.
    pub accel: TriadNoise,
}

impl ImuNoise {
    /// From a datasheet model (the scenario's sensor).
    #[must_use]
    pub fn from_model(m: &ImuModel) -> Self {
        Self {
            gyro: TriadNoise::from_model(m.gyro()),
            accel: TriadNoise::from_model(m.accel()),
        }
    }
}

/// One step of the IMU-driven process: the raw increments of the
/// interval, the previous interval's compensated increments (for the
/// coning and sculling terms), the mechanization and the noise model.
#[derive(Clone, Copy, Debug)]
pub struct InsProcess<'a> {
    /// The mechanization.
    pub mech: &'a Mechanization,
    /// The noise model.
    pub noise: &'a ImuNoise,
    /// The raw increments of this interval (body axes).
    pub raw: Increment,
    /// The previous interval's compensated increments.
    pub prev: Increment,
    /// The gyro bias's mean when it is a Gauss–Markov process around it
    /// with `noise.gyro.bias_markov`'s correlation time (see the module
    /// docs); `None`: the turn-on constant with its driving noise.
    pub gyro_mean: Option<GyroMean>,
}

/// The mean a Gauss–Markov gyro bias relaxes to ([`InsProcess::gyro_mean`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GyroMean {
    /// The mean `b̄`, rad/s.
    pub bias: Vector3<f64>,
    /// Its error variance per axis `σ_b̄²`, (rad/s)² (the filter's when it
    /// was taken): added to the process's steady variance.
    pub variance: Vector3<f64>,
}

fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    v.cross_matrix()
}

/// The blocks of `F` that the navigation frame's kinematics make (position
/// `r`, velocity `v`, attitude error `ψ`): `F_rr, F_vr, F_vv, F_ψr, F_ψv`,
/// from the position (through `site`, at height `h`) and the NED velocity
/// (`F_rv = I` the caller puts in).
struct NavBlocks {
    rr: Matrix3<f64>,
    vr: Matrix3<f64>,
    vv: Matrix3<f64>,
    pr: Matrix3<f64>,
    pv: Matrix3<f64>,
}

impl NavBlocks {
    fn new(site: &Site, h: f64, vel: &Vector3<f64>) -> Self {
        let (rm, rn) = (site.r_meridian + h, site.r_prime_vertical + h);
        let (s, c) = (site.sin_lat, site.cos_lat);
        let t = s / c;
        let (vn, ve, vd) = (vel.x, vel.y, vel.z);
        let g = site.gravity;
        let we = OMEGA_IE;
        let frr = Matrix3::new(
            -vd / rm,
            0.0,
            vn / rm, //
            ve * t / rn,
            -(vd + vn * t) / rn,
            ve / rn, //
            0.0,
            0.0,
            0.0,
        );
        let fvr = Matrix3::new(
            -2.0 * ve * we * c / rm - ve * ve / (rm * rn * c * c),
            0.0,
            vn * vd / (rm * rm) - ve * ve * t / (rn * rn),
            2.0 * we * (vn * c - vd * s) / rm + vn * ve / (rm * rn * c * c),
            0.0,
            (ve * vd + vn * ve * t) / (rn * rn),
            2.0 * we * ve * s / rm,
            0.0,
            -ve * ve / (rn * rn) - vn * vn / (rm * rm)
                + 2.0 * g / ((site.r_meridian * site.r_prime_vertical).sqrt() + h),
        );
        let fvv = Matrix3::new(
            vd / rm,
            -2.0 * (we * s + ve * t / rn),
            vn / rm,
            2.0 * we * s + ve * t / rn,
            (vd + vn * t) / rn,
            2.0 * we * c + ve / rn,
            -2.0 * vn / rm,
            -2.0 * (we * c + ve / rn),
            0.0,
        );
        let fpr = Matrix3::new(
            -we * s / rm,
            0.0,
            ve / (rn * rn),
            0.0,
            0.0,
            -vn / (rm * rm),
            -we * c / rm - ve / (rm * rn * c * c),
            0.0,
            -ve * t / (rn * rn),
        );
        let fpv = Matrix3::new(0.0, 1.0 / rn, 0.0, -1.0 / rm, 0.0, 0.0, 0.0, -t / rn, 0.0);
        Self {
            rr: frr,
            vr: fvr,
            vv: fvv,
            pr: fpr,
            pv: fpv,
        }
    }
}

impl InsProcess<'_> {
    /// The continuous `F` (`D × D`, 15 or 21) at `x`.
    fn f_matrix<const D: usize>(&self, x: &InsState) -> SMatrix<f64, D, D> {
        let inc = x.compensate(&self.raw);
        let (f, w) = (inc.dv / inc.dt, inc.dtheta / inc.dt);
        let n = &x.nav;
        let site = Site::new(n.pos.lat, n.pos.h);
        let cbn = n.att.to_rotation_matrix().into_inner();
        let mut m = SMatrix::<f64, D, D>::zeros();
        let mut put = |r: usize, col: usize, b: &Matrix3<f64>| {
            m.fixed_view_mut::<3, 3>(r, col).copy_from(b);
        };
        let nb = NavBlocks::new(&site, n.pos.h, &n.vel);
        let w_in = site.earth_rate() + site.transport_rate(&n.vel);
        // The compensation's derivatives: 1/(1 + s) (KF-GINS takes them as 1).
        let one = Vector3::repeat(1.0);
        let dg = Matrix3::from_diagonal(&one.component_div(&(one + x.sg)));
        let da = Matrix3::from_diagonal(&one.component_div(&(one + x.sa)));
        put(idx::R, idx::R, &nb.rr);
        put(idx::R, idx::V, &Matrix3::identity());
        put(idx::V, idx::R, &nb.vr);
        put(idx::V, idx::V, &nb.vv);
        put(idx::V, idx::PSI, &skew(&(cbn * f)));
        put(idx::V, idx::BA, &(cbn * da));
        put(idx::PSI, idx::R, &nb.pr);
        put(idx::PSI, idx::V, &nb.pv);
        put(idx::PSI, idx::PSI, &-skew(&w_in));
        put(idx::PSI, idx::BG, &-(cbn * dg));
        // δḃ = w_b: no deterministic part (see the module docs); a
        // Gauss–Markov gyro bias's −δb/T enters Φ exactly ([`Self::phi`]).
        if D > idx::SA {
            put(idx::V, idx::SA, &(cbn * da * Matrix3::from_diagonal(&f)));
            put(idx::PSI, idx::SG, &-(cbn * dg * Matrix3::from_diagonal(&w)));
        }
        m
    }

    /// `Q_d = G Q_c Gᵀ Δt` (its blocks are diagonal or `C diag(q) Cᵀ`).
    fn q_d<const D: usize>(&self, x: &InsState, dt: f64) -> SMatrix<f64, D, D> {
        let cbn = x.nav.att.to_rotation_matrix().into_inner();
        let sq = |v: &Vector3<f64>| v.component_mul(v);
        let (ng, na) = (&self.noise.gyro, &self.noise.accel);
        let mut q = SMatrix::<f64, D, D>::zeros();
        let vel = cbn * Matrix3::from_diagonal(&sq(&na.density)) * cbn.transpose();
        let att = cbn * Matrix3::from_diagonal(&sq(&ng.density)) * cbn.transpose();
        q.fixed_view_mut::<3, 3>(idx::V, idx::V)
            .copy_from(&(vel * dt));
        q.fixed_view_mut::<3, 3>(idx::PSI, idx::PSI)
            .copy_from(&(att * dt));
        let gyro_drive = match self.gyro_markov() {
            // The mean's error variance on top of the in-run part's.
            Some((mean, tau)) => ng.bias_drive() + mean.variance * (2.0 / tau),
            None => ng.bias_drive(),
        };
        for (i, d) in [(idx::BG, gyro_drive), (idx::BA, na.bias_drive())] {
            for k in 0..3 {
                q[(i + k, i + k)] = d[k] * dt;
            }
        }
        q
    }

    fn phi<const D: usize>(&self, x: &InsState, dt: f64) -> SMatrix<f64, D, D> {
        let mut phi = SMatrix::<f64, D, D>::identity() + self.f_matrix::<D>(x) * dt;
        if let Some((_, tau)) = self.gyro_markov() {
            // F_bb = −I/T, taken exactly as the propagation does: 1 − Δt/T
            // would turn negative for a step (an IMU gap) longer than T.
            for k in 0..3 {
                phi[(idx::BG + k, idx::BG + k)] = (-dt / tau).exp();
            }
        }
        phi
    }

    /// The compensated increments of the interval at `x` (what the
    /// mechanization integrates; the next step's `prev`).
    #[must_use]
    pub fn compensated(&self, x: &InsState) -> Increment {
        x.compensate(&self.raw)
    }

    /// The gyro bias's mean and correlation time when it is a Gauss–Markov
    /// process (a mean given and the gyros' model has one).
    fn gyro_markov(&self) -> Option<(GyroMean, f64)> {
        let mean = self.gyro_mean?;
        let (_, tau) = self.noise.gyro.bias_markov?;
        (tau > 0.0).then_some((mean, tau))
    }

    /// The gyro bias after `dt`: held, or relaxed towards its mean.
    fn gyro_bias_after(&self, bg: &Vector3<f64>, dt: f64) -> Vector3<f64> {
        match self.gyro_markov() {
            Some((mean, tau)) => mean.bias + (bg - mean.bias) * (-dt / tau).exp(),
            None => *bg,
        }
    }
}

macro_rules! impl_process {
    ($d:literal) => {
        impl Process<InsState, $d> for InsProcess<'_> {
            fn propagate(&self, x: &InsState, dt: f64) -> InsState {
                let inc = x.compensate(&self.raw);
                InsState {
                    nav: self.mech.step(&x.nav, &self.prev, &inc),
                    bg: self.gyro_bias_after(&x.bg, dt),
                    ..*x
                }
            }

            fn noise(&self, x: &InsState, dt: f64) -> Cov<$d> {
                let qd = self.q_d::<$d>(x, dt);
                let phi = self.phi::<$d>(x, dt);
                (phi * qd * phi.transpose() + qd) * 0.5
            }

            fn jacobian(&self, x: &InsState, dt: f64) -> Option<SMatrix<f64, $d, $d>> {
                Some(self.phi::<$d>(x, dt))
            }
        }
    };
}
impl_process!(15);
impl_process!(21);

/// The initial covariance of the error state: position, velocity and
/// attitude σ per axis, and the IMU's turn-on spreads for the biases and
/// scale factors (at least `floor` of each, so `P₀` is positive definite).
#[must_use]
pub fn initial_covariance<const D: usize>(
    pos: &Vector3<f64>,
    vel: &Vector3<f64>,
    att: &Vector3<f64>,
    noise: &ImuNoise,
) -> Cov<D> {
    let mut d = SVector::<f64, D>::zeros();
    let floor = |v: f64, f: f64| v.max(f);
    let gm = |t: &TriadNoise| t.bias_markov.map_or_else(Vector3::zeros, |(s, _)| s);
    for k in 0..3 {
        d[idx::R + k] = pos[k];
        d[idx::V + k] = vel[k];
        d[idx::PSI + k] = att[k];
        d[idx::BG + k] = floor(noise.gyro.bias_sigma[k].max(gm(&noise.gyro)[k]), 1e-7);
        d[idx::BA + k] = floor(noise.accel.bias_sigma[k].max(gm(&noise.accel)[k]), 1e-6);
        if D > idx::SA {
            d[idx::SG + k] = floor(noise.gyro.scale_sigma[k], 1e-6);
            d[idx::SA + k] = floor(noise.accel.scale_sigma[k], 1e-6);
        }
    }
    Cov::from_diagonal(&d.map(|s| s * s))
}
