//! `C(q)` (eq. 4), vector rotation (eqs. 2, 3), `Ω(ω)` and the kinematics
//! right-hand side (eq. 5).

use nalgebra::{Matrix3, Matrix4, Quaternion, RealField, SimdRealField, Vector3, Vector4};

/// Builds a quaternion from scalar-first components `[q0, q1, q2, q3]`, the
/// order a filter's state vector uses.
///
/// ```
/// use nalgebra::Vector4;
/// let q = sins_attitude::from_scalar_first(&Vector4::new(0.5, 0.5, -0.5, 0.5));
/// assert_eq!((q.w, q.i, q.j, q.k), (0.5, 0.5, -0.5, 0.5));
/// ```
#[must_use]
#[inline]
pub fn from_scalar_first<T: SimdRealField + Copy>(v: &Vector4<T>) -> Quaternion<T>
where
    T::Element: RealField,
{
    Quaternion::new(v[0], v[1], v[2], v[3])
}

/// The scalar-first components `[q0, q1, q2, q3]` of a quaternion (nalgebra's
/// own `coords` field is scalar-last).
///
/// ```
/// use nalgebra::{Quaternion, Vector4};
/// let q = Quaternion::new(1.0, 2.0, 3.0, 4.0);
/// assert_eq!(sins_attitude::to_scalar_first(&q), Vector4::new(1.0, 2.0, 3.0, 4.0));
/// ```
#[must_use]
#[inline]
pub fn to_scalar_first<T: SimdRealField + Copy>(q: &Quaternion<T>) -> Vector4<T>
where
    T::Element: RealField,
{
    Vector4::new(q.w, q.i, q.j, q.k)
}

/// The direction cosine matrix `C(q)` of eq. (4), evaluated on the components
/// of `q` as they are (no normalisation).
///
/// For a unit `q` this is the rotation matrix body → navigation,
/// `x^E = C(q) x^b`. For `‖q‖ ≠ 1` it is `‖q‖²` times the rotation matrix of
/// `q/‖q‖`.
///
/// ```
/// use nalgebra::{Quaternion, Vector3};
/// use sins_attitude::dcm;
/// // 90° about the down axis: body forward points east.
/// let h = std::f64::consts::FRAC_1_SQRT_2;
/// let c = dcm(&Quaternion::new(h, 0.0, 0.0, h));
/// assert!((c * Vector3::x() - Vector3::y()).norm() < 1e-15);
/// // A non-unit quaternion scales by its squared norm.
/// let c2 = dcm(&Quaternion::new(2.0, 0.0, 0.0, 0.0));
/// assert_eq!(c2 * Vector3::x(), Vector3::new(4.0, 0.0, 0.0));
/// ```
#[must_use]
#[inline]
pub fn dcm<T: SimdRealField + Copy>(q: &Quaternion<T>) -> Matrix3<T>
where
    T::Element: RealField,
{
    let (q0, q1, q2, q3) = (q.w, q.i, q.j, q.k);
    let two = T::one() + T::one();
    let (q00, q11, q22, q33) = (q0 * q0, q1 * q1, q2 * q2, q3 * q3);
    let (q01, q02, q03) = (q0 * q1, q0 * q2, q0 * q3);
    let (q12, q13, q23) = (q1 * q2, q1 * q3, q2 * q3);
    Matrix3::new(
        q00 + q11 - q22 - q33,
        two * (q12 - q03),
        two * (q13 + q02),
        two * (q12 + q03),
        q00 - q11 + q22 - q33,
        two * (q23 - q01),
        two * (q13 - q02),
        two * (q23 + q01),
        q00 - q11 - q22 + q33,
    )
}

/// `C(q) x` (eq. 3) without forming the matrix; identical to `dcm(q) * x` up
/// to the order of the floating-point operations.
///
/// ```
/// use nalgebra::{Quaternion, Vector3};
/// let h = std::f64::consts::FRAC_1_SQRT_2;
/// let q = Quaternion::new(h, h, 0.0, 0.0); // 90° roll
/// let y = sins_attitude::rotate_dcm(&q, &Vector3::new(0.0, 1.0, 0.0));
/// assert!((y - Vector3::new(0.0, 0.0, 1.0)).norm() < 1e-15);
/// ```
#[must_use]
#[inline]
pub fn rotate_dcm<T: SimdRealField + Copy>(q: &Quaternion<T>, x: &Vector3<T>) -> Vector3<T>
where
    T::Element: RealField,
{
    // C(q) x = (q0² − |v|²) x + 2 (v·x) v + 2 q0 (v × x), v = vec(q):
    // the expanded form of eq. (4), valid for any q.
    let two = T::one() + T::one();
    let v = q.vector().into_owned();
    let s = q.w * q.w - v.dot(&v);
    x * s + v * (two * v.dot(x)) + v.cross(x) * (two * q.w)
}

/// Rotates `x` by eq. (2): `Vect[q ∘ [0, x] ∘ q⁻¹]`.
///
/// With the true inverse this is a pure rotation for any non-zero `q`
/// (the norm cancels), unlike [`dcm`] which scales by `‖q‖²`. For a unit `q`
/// both give the same vector. Returns `None` when `q` is zero.
///
/// ```
/// use nalgebra::{Quaternion, Vector3};
/// let h = std::f64::consts::FRAC_1_SQRT_2;
/// // Same rotation as 90° yaw, deliberately not unit (norm 3).
/// let q = Quaternion::new(3.0 * h, 0.0, 0.0, 3.0 * h);
/// let y = sins_attitude::rotate(&q, &Vector3::new(2.0, 0.0, 0.0)).unwrap();
/// assert!((y - Vector3::new(0.0, 2.0, 0.0)).norm() < 1e-14);
/// ```
#[must_use]
pub fn rotate(q: &Quaternion<f64>, x: &Vector3<f64>) -> Option<Vector3<f64>> {
    let inv = q.try_inverse()?;
    let p = Quaternion::from_imag(*x);
    Some((q * p * inv).imag())
}

/// The 4×4 angular-rate matrix `Ω(ω)` acting on scalar-first 4-vectors, so
/// that `Ω(ω) q = q ∘ [0, ω]`.
///
/// ```
/// use nalgebra::{Quaternion, Vector3};
/// use sins_attitude::{from_scalar_first, omega, to_scalar_first};
/// let w = Vector3::new(0.1, -0.2, 0.3);
/// let q = Quaternion::new(0.9, 0.1, 0.2, 0.3);
/// let lhs = omega(&w) * to_scalar_first(&q);
/// let rhs = to_scalar_first(&(q * Quaternion::from_imag(w)));
/// assert!((lhs - rhs).norm() < 1e-16);
/// assert_eq!(omega(&w)[(1, 2)], 0.3);
/// ```
#[must_use]
#[inline]
pub fn omega<T: SimdRealField + Copy>(w: &Vector3<T>) -> Matrix4<T>
where
    T::Element: RealField,
{
    let z = T::zero();
    let (x, y, zz) = (w.x, w.y, w.z);
    Matrix4::new(
        z, -x, -y, -zz, //
        x, z, zz, -y, //
        y, -zz, z, x, //
        zz, y, -x, z,
    )
}

/// The kinematics right-hand side of eq. (5), `dq/dt = ½ q ∘ [0, ω] = ½ Ω(ω) q`.
///
/// ```
/// use nalgebra::{Quaternion, Vector3};
/// // At the identity, dq/dt = [0, ω/2].
/// let d = sins_attitude::kinematics(&Quaternion::identity(), &Vector3::new(0.2, 0.4, -0.6));
/// assert_eq!(d, Quaternion::new(0.0, 0.1, 0.2, -0.3));
/// ```
#[must_use]
#[inline]
pub fn kinematics<T: SimdRealField + Copy>(q: &Quaternion<T>, w: &Vector3<T>) -> Quaternion<T>
where
    T::Element: RealField,
{
    let half = T::one() / (T::one() + T::one());
    // ½ Ω(ω) q, row by row (the quaternion product q ∘ [0, ω] written out).
    let (q0, q1, q2, q3) = (q.w, q.i, q.j, q.k);
    Quaternion::new(
        (-w.x * q1 - w.y * q2 - w.z * q3) * half,
        (w.x * q0 + w.z * q2 - w.y * q3) * half,
        (w.y * q0 - w.z * q1 + w.x * q3) * half,
        (w.z * q0 + w.y * q1 - w.x * q2) * half,
    )
}
