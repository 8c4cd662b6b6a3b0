//! Rotation vectors, Euler–Krylov angles and the attitude error angle.

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

/// The unit quaternion of a rotation vector `φ` (axis × angle, rad):
/// `exp(φ) = [cos(‖φ‖/2), sin(‖φ‖/2) φ/‖φ‖]`.
///
/// Below `‖φ‖ = 0.01` rad (every step of a strapdown integrator) the
/// series `cos(θ/2) = 1 − θ²/8 + θ⁴/384`, `sin(θ/2)/θ = ½ − θ²/48 + θ⁴/3840`
/// is used: its truncation error is below 2e-17, with no trigonometric call
/// and no division by `θ`; above, nalgebra's
/// [`UnitQuaternion::from_scaled_axis`].
///
/// ```
/// use nalgebra::{UnitQuaternion, Vector3};
/// let q = sins_attitude::exp_rotation_vector(&Vector3::new(0.0, 0.0, std::f64::consts::PI));
/// assert!(q.w.abs() < 1e-16 && (q.k - 1.0).abs() < 1e-16);
/// let small = Vector3::new(1e-3, -2e-3, 5e-4);
/// let r = sins_attitude::exp_rotation_vector(&small);
/// assert!((r.coords - UnitQuaternion::from_scaled_axis(small).coords).norm() < 1e-18);
/// ```
#[must_use]
pub fn exp_rotation_vector(phi: &Vector3<f64>) -> UnitQuaternion<f64> {
    let t2 = phi.norm_squared();
    if t2 < 1e-4 {
        let c = 1.0 - t2 / 8.0 + t2 * t2 / 384.0;
        let k = 0.5 - t2 / 48.0 + t2 * t2 / 3840.0;
        UnitQuaternion::new_unchecked(Quaternion::new(c, phi.x * k, phi.y * k, phi.z * k))
    } else {
        UnitQuaternion::from_scaled_axis(*phi)
    }
}

/// The rotation vector of a unit quaternion, the inverse of
/// [`exp_rotation_vector`] on the ball `‖φ‖ ≤ π`.
///
/// `q` and `−q` give the same vector (the shorter of the two rotations), so
/// the angle returned lies in `[0, π]`; the angle is computed with `atan2`,
/// so it keeps full relative precision near zero.
///
/// ```
/// use nalgebra::Vector3;
/// use sins_attitude::{exp_rotation_vector, log_rotation_vector};
/// let phi = Vector3::new(1e-9, -2e-9, 3e-9);
/// let back = log_rotation_vector(&exp_rotation_vector(&phi));
/// assert!((back - phi).norm() < 1e-24);
/// ```
#[must_use]
pub fn log_rotation_vector(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    q.scaled_axis()
}

/// The attitude error angle between an estimate `q̂` and the truth `q`
/// (algorithm §1): `δ = q̂ ⊗ q⁻¹`, angle `= 2·atan2(‖vec δ‖, |δ₀|)`, in radians,
/// in `[0, π]`.
///
/// Neither argument needs to be unit: the formula depends only on the
/// direction of `δ`, so normalising `q̂` (as algorithm §1 does) changes
/// nothing.
/// The sign of either quaternion does not matter (double cover). Returns
/// `NaN` if either quaternion is zero or not finite.
///
/// ```
/// use nalgebra::{Quaternion, Vector3};
/// use sins_attitude::{error_angle, exp_rotation_vector};
/// let truth = *exp_rotation_vector(&Vector3::new(0.3, 0.2, -0.1)).quaternion();
/// let est = *(exp_rotation_vector(&Vector3::new(1e-9, 0.0, 0.0)).quaternion()) * truth;
/// assert!((error_angle(&est, &truth) - 1e-9).abs() < 1e-15);
/// assert!((error_angle(&(-est * 2.0), &truth) - 1e-9).abs() < 1e-15);
/// ```
#[must_use]
pub fn error_angle(q_est: &Quaternion<f64>, q_true: &Quaternion<f64>) -> f64 {
    q_true
        .try_inverse()
        .map_or(f64::NAN, |inv| error_angle_to_inverse(q_est, &inv))
}

/// [`error_angle`] with the truth's inverse `q⁻¹` already computed (the
/// same number, bit for bit): for many estimates against one truth.
#[must_use]
pub fn error_angle_to_inverse(q_est: &Quaternion<f64>, q_true_inv: &Quaternion<f64>) -> f64 {
    let d = q_est * q_true_inv;
    if d.norm_squared() == 0.0 {
        return f64::NAN;
    }
    2.0 * d.imag().norm().atan2(d.w.abs())
}

/// An angle in degrees wrapped to `(−180°, 180°]`, exactly: the result is
/// `d − 360 k` for the integer `k` that puts it in range, with no rounding
/// (`d ∓ 360` is exact for `180 ≤ |d| < 540` by Sterbenz's lemma, and
/// `d % 360` is exact). A wrap through `rem_euclid` rounds `d + 360` to
/// the spacing of numbers near 360 (5.7e-14) and so loses the low digits
/// of a small negative `d` (`−1e-5 → −9.999999974752427e-6`). `NaN` and
/// infinities give `NaN`.
///
/// ```
/// use sins_attitude::wrap_deg;
/// assert_eq!(wrap_deg(350.0), -10.0);
/// assert_eq!(wrap_deg(-180.0), 180.0);
/// assert_eq!(wrap_deg(-1e-5), -1e-5);
/// assert_eq!(wrap_deg(1085.0), 5.0);
/// ```
#[must_use]
pub fn wrap_deg(d: f64) -> f64 {
    let d = if d.abs() < 540.0 { d } else { d % 360.0 };
    if d > 180.0 {
        d - 360.0
    } else if d <= -180.0 {
        d + 360.0
    } else {
        d
    }
}

/// Euler–Krylov angles in radians: yaw `ψ` about the down axis, then pitch
/// `θ` about the new right axis, then roll `φ` about the new forward axis;
/// `C = R_z(ψ) R_y(θ) R_x(φ)` maps body → navigation.
///
/// Converting back gives yaw and roll in `(−π, π]` and pitch in
/// `[−π/2, π/2]`. At pitch `±π/2` (gimbal lock) only `ψ ∓ φ` is defined;
/// the conversion then reports roll `0` and puts the whole angle in yaw.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EulerAngles {
    /// Heading ψ, rad, positive turning from north towards east.
    pub yaw: f64,
    /// Pitch θ, rad, positive nose up.
    pub pitch: f64,
    /// Roll φ, rad, positive right wing down.
    pub roll: f64,
}

impl EulerAngles {
    /// Angles from yaw, pitch, roll (in that order), radians.
    #[must_use]
    pub const fn new(yaw: f64, pitch: f64, roll: f64) -> Self {
        Self { yaw, pitch, roll }
    }

    /// Angles given in degrees (yaw, pitch, roll).
    ///
    /// ```
    /// let e = sins_attitude::EulerAngles::from_degrees(90.0, 0.0, 0.0);
    /// assert_eq!(e.yaw, std::f64::consts::FRAC_PI_2);
    /// ```
    #[must_use]
    pub fn from_degrees(yaw: f64, pitch: f64, roll: f64) -> Self {
        Self::new(yaw.to_radians(), pitch.to_radians(), roll.to_radians())
    }

    /// The quaternion `Q_b^E` of these angles (nalgebra's
    /// [`UnitQuaternion::from_euler_angles`], whose roll–pitch–yaw order is
    /// this one).
    ///
    /// ```
    /// use nalgebra::Vector3;
    /// use sins_attitude::EulerAngles;
    /// // Heading east: body forward points east.
    /// let q = EulerAngles::from_degrees(90.0, 0.0, 0.0).to_quaternion();
    /// assert!((q * Vector3::x() - Vector3::y()).norm() < 1e-15);
    /// ```
    #[must_use]
    pub fn to_quaternion(&self) -> UnitQuaternion<f64> {
        UnitQuaternion::from_euler_angles(self.roll, self.pitch, self.yaw)
    }

    /// The matrix `R_z(ψ) R_y(θ) R_x(φ)` written out.
    ///
    /// ```
    /// use sins_attitude::EulerAngles;
    /// let c = EulerAngles::new(0.0, 0.5, 0.0).to_matrix();
    /// assert_eq!(c[(0, 2)], 0.5f64.sin());
    /// ```
    #[must_use]
    pub fn to_matrix(&self) -> Matrix3<f64> {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        let (sr, cr) = self.roll.sin_cos();
        Matrix3::new(
            cy * cp,
            cy * sp * sr - sy * cr,
            cy * sp * cr + sy * sr,
            sy * cp,
            sy * sp * sr + cy * cr,
            sy * sp * cr - cy * sr,
            -sp,
            cp * sr,
            cp * cr,
        )
    }

    /// The angles of a body → navigation rotation matrix.
    ///
    /// Pitch is `atan2(−C₃₁, √(C₁₁² + C₂₁²))` rather than `asin(−C₃₁)`, so it
    /// keeps its precision near `±π/2`.
    ///
    /// ```
    /// use sins_attitude::EulerAngles;
    /// let e = EulerAngles::new(-2.0, 0.3, 1.0);
    /// let back = EulerAngles::from_matrix(&e.to_matrix());
    /// assert!((back.yaw + 2.0).abs() < 1e-15 && (back.pitch - 0.3).abs() < 1e-15);
    /// ```
    #[must_use]
    pub fn from_matrix(c: &Matrix3<f64>) -> Self {
        let horizontal = c[(0, 0)].hypot(c[(1, 0)]);
        let pitch = (-c[(2, 0)]).atan2(horizontal);
        // Below this the first column is (numerically) vertical: gimbal lock.
        if horizontal > 1e-12 {
            Self {
                yaw: c[(1, 0)].atan2(c[(0, 0)]),
                pitch,
                roll: c[(2, 1)].atan2(c[(2, 2)]),
            }
        } else {
            // With roll = 0, C₁₂ = −sin ψ and C₂₂ = cos ψ.
            Self {
                yaw: (-c[(0, 1)]).atan2(c[(1, 1)]),
                pitch,
                roll: 0.0,
            }
        }
    }

    /// The angles of a unit quaternion `Q_b^E`.
    ///
    /// ```
    /// use sins_attitude::EulerAngles;
    /// let e = EulerAngles::from_degrees(30.0, -20.0, 10.0);
    /// let back = EulerAngles::from_quaternion(&e.to_quaternion());
    /// assert!((back.roll - 10f64.to_radians()).abs() < 1e-15);
    /// ```
    #[must_use]
    pub fn from_quaternion(q: &UnitQuaternion<f64>) -> Self {
        Self::from_matrix(&crate::dcm(q.quaternion()))
    }
}
