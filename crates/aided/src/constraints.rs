//! Motion constraints as filter updates: a land vehicle's non-holonomic
//! constraint (NHC), an odometer's forward speed, zero velocity (ZUPT) and
//! zero angular rate (ZARU).
//!
//! Each predicts a quantity whose true value is zero; the filter's
//! innovation is then minus the prediction. Jacobians in the error state
//! (`δv` estimate − truth, `ψ` with `C(true) = exp([ψ×]) C(est)`, biases
//! truth − estimate), `C = C_b^n`, `ω` the compensated body rate:
//!
//! ```text
//! NHC    h = [e_y, e_z]ᵀ (Cᵀ v + ω × l)       (lateral and vertical velocity of the point l)
//!        H_v = −[e_y, e_z]ᵀ Cᵀ,  H_ψ = [e_y, e_z]ᵀ Cᵀ [v×],  H_bg = [e_y, e_z]ᵀ [l×] D_g
//! ODO    h = e_xᵀ (Cᵀ v + ω × l) − s            (s the odometer's speed; the same rows with e_x)
//! ZUPT   h = v                                 H_v = −I
//! ZARU   h = ω − Cᵀ ω_ie                       H_bg = −D_g,  H_ψ = −Cᵀ [ω_ie×]
//! ```
//!
//! (`D_g = diag(1 ⊘ (1 + s_g))`; with 21 states the scale-factor columns
//! follow from `ω = (ω̃ − b_g) ⊘ (1 + s_g)` the same way.)
//!
//! The body frame is the vehicle's (the IMU's mount rotation is applied to
//! the increments on input), so "lateral" and "vertical" are the vehicle's
//! right and down axes.

use nalgebra::{Matrix2x3, Matrix3, SMatrix, SVector, Vector2, Vector3};
use sins_earth::Site;
use sins_ukf::Measurement;

use crate::state::{InsState, idx};

/// The compensated rate and `D_g` of a state for a raw body rate.
fn rate(x: &InsState, raw: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let inv = Vector3::repeat(1.0).component_div(&(Vector3::repeat(1.0) + x.sg));
    ((raw - x.bg).component_mul(&inv), inv)
}

/// The non-holonomic constraint: the vehicle point `lever` (from the IMU,
/// body axes, m; e.g. the middle of the rear axle) moves neither sideways
/// nor vertically in the vehicle frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NonHolonomic {
    /// IMU → the constrained point, body axes, m.
    pub lever: Vector3<f64>,
    /// The raw body rate at the epoch (rad/s).
    pub raw_rate: Vector3<f64>,
    /// 1σ of the lateral and vertical velocity (sideslip, suspension), m/s.
    pub sigma: Vector2<f64>,
}

/// An odometer: the vehicle point `lever` moves forward at `speed` (body
/// x axis, m/s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Odometer {
    /// IMU → the wheel's contact point (or the rear axle's middle), body
    /// axes, m.
    pub lever: Vector3<f64>,
    /// The raw body rate at the epoch (rad/s).
    pub raw_rate: Vector3<f64>,
    /// The odometer's speed, m/s.
    pub speed: f64,
    /// Its 1σ, m/s.
    pub sigma: f64,
}

const X: nalgebra::Matrix1x3<f64> = nalgebra::Matrix1x3::new(1.0, 0.0, 0.0);

/// Zero velocity over the Earth.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ZeroVelocity {
    /// 1σ per NED axis, m/s.
    pub sigma: f64,
}

/// Zero angular rate over the Earth: the mean raw body rate over a
/// standing window equals the Earth's rate seen in the body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ZeroRate {
    /// The mean raw body rate over the window (rad/s).
    pub raw_rate: Vector3<f64>,
    /// 1σ per axis of that mean (the rate noise over the window), rad/s.
    pub sigma: f64,
}

const YZ: Matrix2x3<f64> = Matrix2x3::new(0.0, 1.0, 0.0, 0.0, 0.0, 1.0);

/// The Jacobian of `S (Cᵀ v + ω × l)` — rows `S` of the body-frame velocity
/// of the point `l` (NHC: lateral and vertical; odometer: forward):
/// `H_v = −S Cᵀ`, `H_ψ = S Cᵀ [v×]`, `H_bg = S [l×] D_g`, and with 21 states
/// `H_sg = S [l×] diag(ω ⊘ (1 + s_g))`.
fn body_velocity_rows<const K: usize, const D: usize>(
    sel: &SMatrix<f64, K, 3>,
    x: &InsState,
    raw_rate: &Vector3<f64>,
    lever: &Vector3<f64>,
) -> SMatrix<f64, K, D> {
    let ct = x.nav.att.inverse().to_rotation_matrix().into_inner();
    let (w, inv) = rate(x, raw_rate);
    let lx = lever.cross_matrix();
    let mut h = SMatrix::<f64, K, D>::zeros();
    h.fixed_view_mut::<K, 3>(0, idx::V).copy_from(&(-sel * ct));
    h.fixed_view_mut::<K, 3>(0, idx::PSI)
        .copy_from(&(sel * ct * x.nav.vel.cross_matrix()));
    h.fixed_view_mut::<K, 3>(0, idx::BG)
        .copy_from(&(sel * lx * Matrix3::from_diagonal(&inv)));
    if D > idx::SA {
        h.fixed_view_mut::<K, 3>(0, idx::SG)
            .copy_from(&(sel * lx * Matrix3::from_diagonal(&w.component_mul(&inv))));
    }
    h
}

macro_rules! impl_constraints {
    ($d:literal) => {
        impl Measurement<InsState, $d, 2> for NonHolonomic {
            fn predict(&self, x: &InsState) -> SVector<f64, 2> {
                let (w, _) = rate(x, &self.raw_rate);
                YZ * (x.nav.att.inverse() * x.nav.vel + w.cross(&self.lever))
            }
            fn noise(&self, _x: &InsState) -> nalgebra::Matrix2<f64> {
                nalgebra::Matrix2::from_diagonal(&self.sigma.component_mul(&self.sigma))
            }
            fn jacobian(&self, x: &InsState) -> Option<SMatrix<f64, 2, $d>> {
                Some(body_velocity_rows(&YZ, x, &self.raw_rate, &self.lever))
            }
        }

        impl Measurement<InsState, $d, 1> for Odometer {
            fn predict(&self, x: &InsState) -> SVector<f64, 1> {
                let (w, _) = rate(x, &self.raw_rate);
                X * (x.nav.att.inverse() * x.nav.vel + w.cross(&self.lever))
                    - SVector::<f64, 1>::new(self.speed)
            }
            fn noise(&self, _x: &InsState) -> nalgebra::Matrix1<f64> {
                nalgebra::Matrix1::new(self.sigma * self.sigma)
            }
            fn jacobian(&self, x: &InsState) -> Option<SMatrix<f64, 1, $d>> {
                Some(body_velocity_rows(&X, x, &self.raw_rate, &self.lever))
            }
        }

        impl Measurement<InsState, $d, 3> for ZeroVelocity {
            fn predict(&self, x: &InsState) -> SVector<f64, 3> {
                x.nav.vel
            }
            fn noise(&self, _x: &InsState) -> Matrix3<f64> {
                Matrix3::identity() * (self.sigma * self.sigma)
            }
            fn jacobian(&self, _x: &InsState) -> Option<SMatrix<f64, 3, $d>> {
                let mut h = SMatrix::<f64, 3, $d>::zeros();
                h.fixed_view_mut::<3, 3>(0, idx::V)
                    .copy_from(&(-Matrix3::identity()));
                Some(h)
            }
        }

        impl Measurement<InsState, $d, 3> for ZeroRate {
            fn predict(&self, x: &InsState) -> SVector<f64, 3> {
                let (w, _) = rate(x, &self.raw_rate);
                let w_ie = Site::new(x.nav.pos.lat, x.nav.pos.h).earth_rate();
                w - x.nav.att.inverse() * w_ie
            }
            fn noise(&self, _x: &InsState) -> Matrix3<f64> {
                Matrix3::identity() * (self.sigma * self.sigma)
            }
            fn jacobian(&self, x: &InsState) -> Option<SMatrix<f64, 3, $d>> {
                let ct = x.nav.att.inverse().to_rotation_matrix().into_inner();
                let (w, inv) = rate(x, &self.raw_rate);
                let w_ie = Site::new(x.nav.pos.lat, x.nav.pos.h).earth_rate();
                let mut h = SMatrix::<f64, 3, $d>::zeros();
                h.fixed_view_mut::<3, 3>(0, idx::BG)
                    .copy_from(&(-Matrix3::from_diagonal(&inv)));
                h.fixed_view_mut::<3, 3>(0, idx::PSI)
                    .copy_from(&(-ct * w_ie.cross_matrix()));
                if $d > idx::SA {
                    h.fixed_view_mut::<3, 3>(0, idx::SG)
                        .copy_from(&(-Matrix3::from_diagonal(&w.component_mul(&inv))));
                }
                Some(h)
            }
        }
    };
}
impl_constraints!(15);
impl_constraints!(21);
