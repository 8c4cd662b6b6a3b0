//! The paper's filter states and models (spec §4), as `sins-ukf` models.
//!
//! State layout (additive quaternion, so the tangent space is the state
//! itself):
//!
//! | indices | 16-state | 28-state adds |
//! |---|---|---|
//! | 0–2 | position `r` (m) | |
//! | 3–5 | velocity `V` (m/s) | |
//! | 6–9 | quaternion `q0 … q3` | |
//! | 10–12 | specific force `a` (m/s²) | |
//! | 13–15 | body rate `ω` (rad/s) | |
//! | 16–18 | | accelerometer scale factors `s_a` |
//! | 19–21 | | gyro scale factors `s_ω` |
//! | 22–24 | | accelerometer biases `b_a` (m/s²) |
//! | 25–27 | | gyro biases `b_ω` (rad/s) |

use nalgebra::{Matrix3, Matrix4, Quaternion, SMatrix, SVector, Vector3, Vector4};
use sins_attitude::{dcm, from_scalar_first, omega, to_scalar_first};
use sins_ukf::{Cov, Measurement, Process};

use crate::integrate::{Integrator, NavState};

/// First index of the position.
pub const R: usize = 0;
/// First index of the velocity.
pub const V: usize = 3;
/// First index of the quaternion.
pub const Q: usize = 6;
/// First index of the specific force.
pub const A: usize = 10;
/// First index of the body rate.
pub const W: usize = 13;
/// First index of the accelerometer scale factors (28 states).
pub const SA: usize = 16;
/// First index of the gyro scale factors (28 states).
pub const SW: usize = 19;
/// First index of the accelerometer biases (28 states).
pub const BA: usize = 22;
/// First index of the gyro biases (28 states).
pub const BW: usize = 25;

/// The 16-state vector.
pub type State16 = SVector<f64, 16>;
/// The 28-state vector.
pub type State28 = SVector<f64, 28>;

fn v3<const N: usize>(x: &SVector<f64, N>, i: usize) -> Vector3<f64> {
    Vector3::new(x[i], x[i + 1], x[i + 2])
}

/// The navigation part `(r, V, q)` of a state vector.
#[must_use]
pub fn nav_state<const N: usize>(x: &SVector<f64, N>) -> NavState {
    NavState {
        r: v3(x, R),
        v: v3(x, V),
        q: from_scalar_first(&Vector4::new(x[Q], x[Q + 1], x[Q + 2], x[Q + 3])),
    }
}

/// The specific force and rate `(a, ω)` of a state vector.
#[must_use]
pub fn imu_part<const N: usize>(x: &SVector<f64, N>) -> (Vector3<f64>, Vector3<f64>) {
    (v3(x, A), v3(x, W))
}

/// Writes `(r, V, q)` into a state vector.
pub fn set_nav_state<const N: usize>(x: &mut SVector<f64, N>, s: &NavState) {
    x.fixed_rows_mut::<3>(R).copy_from(&s.r);
    x.fixed_rows_mut::<3>(V).copy_from(&s.v);
    x.fixed_rows_mut::<4>(Q).copy_from(&to_scalar_first(&s.q));
}

/// The post-update hook of paper mode: divide the quaternion part by its
/// norm ("additive quaternion"; the covariance is not changed).
///
/// ```
/// let mut x = sins_strapdown::State16::zeros();
/// x[6] = 2.0;
/// sins_strapdown::normalise_quaternion(&mut x);
/// assert_eq!(x[6], 1.0);
/// ```
pub fn normalise_quaternion<const N: usize>(x: &mut SVector<f64, N>) {
    let n = x.fixed_rows::<4>(Q).norm();
    if n > 0.0 {
        x.fixed_rows_mut::<4>(Q).unscale_mut(n);
    }
}

/// Process-noise spectral densities (units²/s, per component): `Q = diag(q_*) dt`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProcessNoise {
    /// Position, m²/s.
    pub r: f64,
    /// Velocity, (m/s)²/s.
    pub v: f64,
    /// Each quaternion component, 1/s (a small positive number keeps `P`
    /// positive definite).
    pub q: f64,
    /// Specific force, (m/s²)²/s.
    pub a: f64,
    /// Body rate, (rad/s)²/s.
    pub w: f64,
    /// Accelerometer scale factors, 1/s.
    pub sa: f64,
    /// Gyro scale factors, 1/s.
    pub sw: f64,
    /// Accelerometer biases, (m/s²)²/s.
    pub ba: f64,
    /// Gyro biases, (rad/s)²/s.
    pub bw: f64,
}

/// The paper's process model for `N = 16` or `N = 28` states: `(r, V, q)`
/// by the chosen [`Integrator`] with `a` and `ω` (state components) held
/// constant over the step; every other component unchanged. Process noise
/// `Q = diag(q_r, q_V, q_q, q_a, q_ω[, q_sa, q_sω, q_ba, q_bω]) · dt`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StrapdownProcess {
    /// The integrator (paper mode: [`Integrator::Paper`]).
    pub integrator: Integrator,
    /// Gravity `g^E`.
    pub gravity: Vector3<f64>,
    /// Spectral densities.
    pub noise: ProcessNoise,
}

impl<const N: usize> Process<SVector<f64, N>, N> for StrapdownProcess {
    fn propagate(&self, x: &SVector<f64, N>, dt: f64) -> SVector<f64, N> {
        let (a, w) = imu_part(x);
        let next = self
            .integrator
            .step(&nav_state(x), &a, &w, &self.gravity, dt);
        let mut y = *x;
        set_nav_state(&mut y, &next);
        y
    }

    fn noise(&self, _x: &SVector<f64, N>, dt: f64) -> Cov<N> {
        let n = &self.noise;
        let groups = [n.r, n.v, n.q, n.a, n.w, n.sa, n.sw, n.ba, n.bw];
        let sizes = [3, 3, 4, 3, 3, 3, 3, 3, 3];
        let mut d = SVector::<f64, N>::zeros();
        let mut i = 0;
        for (q, k) in groups.iter().zip(sizes) {
            for _ in 0..k {
                if i < N {
                    d[i] = q * dt;
                }
                i += 1;
            }
        }
        Cov::from_diagonal(&d)
    }

    /// The Jacobian of the paper integrator (the others have none here).
    fn jacobian(&self, x: &SVector<f64, N>, dt: f64) -> Option<SMatrix<f64, N, N>> {
        (self.integrator == Integrator::Paper).then(|| paper_jacobian(x, dt))
    }
}

/// `∂(C(q) a)/∂q` (3 × 4) and `∂(C(q) a)/∂a = C(q)`.
fn dcm_times_vector_jacobian(q: &Quaternion<f64>, a: &Vector3<f64>) -> SMatrix<f64, 3, 4> {
    // C(q) a = (q0² − |v|²) a + 2 (v·a) v + 2 q0 (v × a)
    let q0 = q.w;
    let v = q.imag();
    let d0 = a * (2.0 * q0) + v.cross(a) * 2.0;
    let dv: Matrix3<f64> =
        -a * v.transpose() * 2.0 + Matrix3::identity() * (2.0 * v.dot(a)) + v * a.transpose() * 2.0
            - a.cross_matrix() * (2.0 * q0);
    let mut j = SMatrix::<f64, 3, 4>::zeros();
    j.set_column(0, &d0);
    j.fixed_columns_mut::<3>(1).copy_from(&dv);
    j
}

fn paper_jacobian<const N: usize>(x: &SVector<f64, N>, dt: f64) -> SMatrix<f64, N, N> {
    let mut f = SMatrix::<f64, N, N>::identity();
    let s = nav_state(x);
    let (a, w) = imu_part(x);
    for i in 0..3 {
        f[(R + i, V + i)] = dt;
    }
    f.fixed_view_mut::<3, 4>(V, Q)
        .copy_from(&(dcm_times_vector_jacobian(&s.q, &a) * dt));
    f.fixed_view_mut::<3, 3>(V, A).copy_from(&(dcm(&s.q) * dt));
    // q⁺ = c0(θ²) q + c1(θ²) (dt/2) Ω(ω) q, θ² = |ω|² dt²/4.
    let th2 = w.norm_squared() * dt * dt / 4.0;
    let c0 = 1.0 - th2 / 2.0 + th2 * th2 / 24.0;
    let c1 = 1.0 - th2 / 6.0;
    let (dc0, dc1) = (-0.5 + th2 / 12.0, -1.0 / 6.0);
    let qv = to_scalar_first(&s.q);
    let om = omega(&w);
    let m: Matrix4<f64> = Matrix4::identity() * c0 + om * (c1 * dt / 2.0);
    f.fixed_view_mut::<4, 4>(Q, Q).copy_from(&m);
    let oq = om * qv;
    for j in 0..3 {
        let dth2 = w[j] * dt * dt / 2.0;
        let mut e = Vector3::zeros();
        e[j] = 1.0;
        let col =
            qv * (dc0 * dth2) + oq * (dc1 * dth2 * dt / 2.0) + omega(&e) * qv * (c1 * dt / 2.0);
        f.fixed_view_mut::<4, 1>(Q, W + j).copy_from(&col);
    }
    f
}

/// The IMU outputs as measurements: eq. (6) for 16 states (`h = [a; ω]`,
/// linear) and eq. (8) for 28 (`h = [a + s_a ⊙ a + b_a; ω + s_ω ⊙ ω + b_ω]`),
/// with `R = diag(σ_a², σ_ω²)`, `σ = N/√dt` from the assumed noise densities.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuMeasurement {
    /// Variance of each accelerometer sample, (m/s²)².
    pub accel_variance: Vector3<f64>,
    /// Variance of each gyro sample, (rad/s)².
    pub gyro_variance: Vector3<f64>,
}

impl ImuMeasurement {
    /// From assumed noise densities and the sample interval: `σ² = N²/dt`.
    ///
    /// ```
    /// use nalgebra::Vector3;
    /// let m = sins_strapdown::ImuMeasurement::from_densities(&Vector3::repeat(0.01), &Vector3::repeat(1e-3), 0.01);
    /// assert!((m.accel_variance.x - 0.01).abs() < 1e-18);
    /// ```
    #[must_use]
    pub fn from_densities(accel: &Vector3<f64>, gyro: &Vector3<f64>, dt: f64) -> Self {
        Self {
            accel_variance: accel.map(|n| n * n / dt),
            gyro_variance: gyro.map(|n| n * n / dt),
        }
    }
}

impl<const N: usize> Measurement<SVector<f64, N>, N, 6> for ImuMeasurement {
    fn predict(&self, x: &SVector<f64, N>) -> SVector<f64, 6> {
        let mut z = SVector::<f64, 6>::zeros();
        for i in 0..3 {
            z[i] = x[A + i];
            z[3 + i] = x[W + i];
        }
        if N >= 28 {
            for i in 0..3 {
                z[i] += x[SA + i] * x[A + i] + x[BA + i];
                z[3 + i] += x[SW + i] * x[W + i] + x[BW + i];
            }
        }
        z
    }

    fn noise(&self, _x: &SVector<f64, N>) -> SMatrix<f64, 6, 6> {
        let mut d = SVector::<f64, 6>::zeros();
        d.fixed_rows_mut::<3>(0).copy_from(&self.accel_variance);
        d.fixed_rows_mut::<3>(3).copy_from(&self.gyro_variance);
        SMatrix::from_diagonal(&d)
    }

    fn linear(&self) -> Option<SMatrix<f64, 6, N>> {
        (N == 16).then(|| {
            let mut h = SMatrix::<f64, 6, N>::zeros();
            for i in 0..6 {
                h[(i, A + i)] = 1.0;
            }
            h
        })
    }

    fn jacobian(&self, x: &SVector<f64, N>) -> Option<SMatrix<f64, 6, N>> {
        let mut h = SMatrix::<f64, 6, N>::zeros();
        for i in 0..6 {
            h[(i, A + i)] = 1.0;
        }
        if N >= 28 {
            for i in 0..3 {
                h[(i, A + i)] += x[SA + i];
                h[(i, SA + i)] = x[A + i];
                h[(i, BA + i)] = 1.0;
                h[(3 + i, W + i)] += x[SW + i];
                h[(3 + i, SW + i)] = x[W + i];
                h[(3 + i, BW + i)] = 1.0;
            }
        }
        Some(h)
    }
}
