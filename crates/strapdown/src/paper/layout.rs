//! The paper's state vector: which component sits where (the one owner of
//! the layout; everything else names these ranges).
//!
//! | range | group | unit | 16 | 28 |
//! |---|---|---|:-:|:-:|
//! | [`POSITION`] `0..3` | position `r` | m | ✓ | ✓ |
//! | [`VELOCITY`] `3..6` | velocity `V` | m/s | ✓ | ✓ |
//! | [`QUATERNION`] `6..10` | attitude `q0 … q3` (additive) | — | ✓ | ✓ |
//! | [`SPECIFIC_FORCE`] `10..13` | specific force `a` | m/s² | ✓ | ✓ |
//! | [`RATE`] `13..16` | body rate `ω` | rad/s | ✓ | ✓ |
//! | [`ACCEL_SCALE_FACTOR`] `16..19` | accelerometer scale factors `s_a` | — | | ✓ |
//! | [`GYRO_SCALE_FACTOR`] `19..22` | gyro scale factors `s_ω` | — | | ✓ |
//! | [`ACCEL_BIAS`] `22..25` | accelerometer biases `b_a` | m/s² | | ✓ |
//! | [`GYRO_BIAS`] `25..28` | gyro biases `b_ω` | rad/s | | ✓ |
//!
//! The attitude is carried additively (four components in the tangent
//! space), so the state is a plain vector and its tangent space is itself.

use std::ops::Range;

use nalgebra::{SVector, Vector3, Vector4};
use sins_attitude::{from_scalar_first, to_scalar_first};

use crate::mechanization::NavState;

/// Position `r`, m.
pub const POSITION: Range<usize> = 0..3;
/// Velocity `V`, m/s.
pub const VELOCITY: Range<usize> = 3..6;
/// Attitude quaternion `Q_b^E`, scalar first.
pub const QUATERNION: Range<usize> = 6..10;
/// Specific force `a`, m/s².
pub const SPECIFIC_FORCE: Range<usize> = 10..13;
/// Body rate `ω`, rad/s.
pub const RATE: Range<usize> = 13..16;
/// Accelerometer scale-factor errors `s_a` (28 states).
pub const ACCEL_SCALE_FACTOR: Range<usize> = 16..19;
/// Gyro scale-factor errors `s_ω` (28 states).
pub const GYRO_SCALE_FACTOR: Range<usize> = 19..22;
/// Accelerometer biases `b_a`, m/s² (28 states).
pub const ACCEL_BIAS: Range<usize> = 22..25;
/// Gyro biases `b_ω`, rad/s (28 states).
pub const GYRO_BIAS: Range<usize> = 25..28;

/// The two filters of the paper.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum StateSize {
    /// 16 states, the "ideal" sensor model (eq. 6): `r, V, q, a, ω`.
    Ideal16,
    /// 28 states, the "real" sensor model (eq. 8): adds `s_a, s_ω, b_a, b_ω`.
    Real28,
}

impl StateSize {
    /// The state dimension.
    #[must_use]
    pub const fn dim(self) -> usize {
        match self {
            Self::Ideal16 => 16,
            Self::Real28 => 28,
        }
    }

    /// From a dimension (16 or 28).
    #[must_use]
    pub const fn from_dim(n: usize) -> Option<Self> {
        match n {
            16 => Some(Self::Ideal16),
            28 => Some(Self::Real28),
            _ => None,
        }
    }
}

/// The 16-state vector.
pub type State16 = SVector<f64, 16>;
/// The 28-state vector.
pub type State28 = SVector<f64, 28>;

/// Three components of `x` starting at `range.start`.
#[must_use]
pub fn group3<const N: usize>(x: &SVector<f64, N>, range: Range<usize>) -> Vector3<f64> {
    x.fixed_rows::<3>(range.start).into_owned()
}

/// The navigation part `(r, V, q)` of a state vector.
///
/// ```
/// use sins_strapdown::paper::layout::{QUATERNION, nav_state};
/// let mut x = sins_strapdown::paper::State16::zeros();
/// x[QUATERNION.start] = 1.0;
/// assert_eq!(nav_state(&x).q, nalgebra::Quaternion::identity());
/// ```
#[must_use]
pub fn nav_state<const N: usize>(x: &SVector<f64, N>) -> NavState {
    let q = x.fixed_rows::<4>(QUATERNION.start);
    NavState {
        r: group3(x, POSITION),
        v: group3(x, VELOCITY),
        q: from_scalar_first(&Vector4::new(q[0], q[1], q[2], q[3])),
    }
}

/// The specific force and rate `(a, ω)` of a state vector.
#[must_use]
pub fn imu_part<const N: usize>(x: &SVector<f64, N>) -> (Vector3<f64>, Vector3<f64>) {
    (group3(x, SPECIFIC_FORCE), group3(x, RATE))
}

/// Writes `(r, V, q)` into a state vector.
pub fn set_nav_state<const N: usize>(x: &mut SVector<f64, N>, s: &NavState) {
    x.fixed_rows_mut::<3>(POSITION.start).copy_from(&s.r);
    x.fixed_rows_mut::<3>(VELOCITY.start).copy_from(&s.v);
    x.fixed_rows_mut::<4>(QUATERNION.start)
        .copy_from(&to_scalar_first(&s.q));
}

/// Writes `(a, ω)` into a state vector.
pub fn set_imu_part<const N: usize>(x: &mut SVector<f64, N>, f: &Vector3<f64>, w: &Vector3<f64>) {
    x.fixed_rows_mut::<3>(SPECIFIC_FORCE.start).copy_from(f);
    x.fixed_rows_mut::<3>(RATE.start).copy_from(w);
}

/// The variance of the attitude-error angle, rad², that the covariance
/// `p_qq` of the additive quaternion `q` (scalar first, the
/// [`QUATERNION`] block) implies: a small error `δq` rotates by
/// `δθ = 2 M δq / |q|`, where `M δq = vec(u* ⊗ δq)` with `u = q/|q|`; the
/// rows of `M` are orthonormal and orthogonal to `u`, so that
///
/// `E‖δθ‖² = 4 (tr P_qq − uᵀ P_qq u) / |q|²`,
///
/// whatever the quaternion convention (the part of `δq` along `q` changes
/// the norm, not the attitude). The quantity the filter claims beside the
/// RMS of the attitude-error angle.
///
/// ```
/// use nalgebra::{Matrix4, Vector4};
/// use sins_strapdown::paper::layout::attitude_variance;
/// // σ² = 1e-6 on every component of the identity quaternion: the three
/// // vector components rotate by 2 δq each, the scalar one not at all.
/// let v = attitude_variance(&Vector4::new(1.0, 0.0, 0.0, 0.0), &(Matrix4::identity() * 1e-6));
/// assert!((v - 12e-6).abs() < 1e-18);
/// ```
#[must_use]
pub fn attitude_variance(q: &Vector4<f64>, p_qq: &nalgebra::Matrix4<f64>) -> f64 {
    let n2 = q.norm_squared();
    let along = (p_qq * q).dot(q) / n2;
    4.0 * (p_qq.trace() - along) / n2
}

/// The post-update hook of paper mode (step 3 of the UKF, algorithm §5 in
/// `docs/algorithm.md`): divide the
/// quaternion part by its norm ("additive quaternion"; the covariance is not
/// changed). The same kernel as the batch filter's
/// ([`sins_attitude::real::normalised`]); a zero quaternion becomes NaN,
/// which the filter reports as a non-finite state.
///
/// ```
/// use sins_strapdown::paper::{State16, layout::{QUATERNION, normalise_quaternion}};
/// let mut x = State16::zeros();
/// x[QUATERNION.start] = 2.0;
/// normalise_quaternion(&mut x);
/// assert_eq!(x[QUATERNION.start], 1.0);
/// ```
pub fn normalise_quaternion<const N: usize>(x: &mut SVector<f64, N>) {
    let i = QUATERNION.start;
    let q = sins_attitude::real::normalised(&[x[i], x[i + 1], x[i + 2], x[i + 3]]);
    x.fixed_rows_mut::<4>(i).copy_from_slice(&q);
}
