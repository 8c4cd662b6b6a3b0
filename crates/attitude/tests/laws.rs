//! Algebraic laws and closed forms of the attitude crate.

use std::f64::consts::{FRAC_PI_2, PI};

use approx::assert_relative_eq;
use nalgebra::{Matrix3, Matrix4, Quaternion, UnitQuaternion, Vector3, Vector4};
use proptest::prelude::*;
use sins_attitude::{
    EulerAngles, dcm, error_angle, error_angle_to_inverse, exact_step, exp_rotation_vector,
    from_scalar_first, kinematics, log_rotation_vector, omega, rk4_step, rk4_step_staged, rotate,
    rotate_dcm, to_scalar_first, wrap_deg,
};

fn unit_quat() -> impl Strategy<Value = Quaternion<f64>> {
    prop::array::uniform4(-1.0f64..1.0)
        .prop_filter("not too small", |c| {
            c.iter().map(|x| x * x).sum::<f64>() > 0.01
        })
        .prop_map(|c| Quaternion::new(c[0], c[1], c[2], c[3]).normalize())
}

fn any_quat() -> impl Strategy<Value = Quaternion<f64>> {
    (unit_quat(), 0.1f64..3.0).prop_map(|(q, s)| q * s)
}

fn vec3(r: f64) -> impl Strategy<Value = Vector3<f64>> {
    prop::array::uniform3(-r..r).prop_map(Vector3::from)
}

fn max_abs(m: &Matrix3<f64>) -> f64 {
    m.iter().fold(0.0, |a, x| a.max(x.abs()))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, .. ProptestConfig::default() })]

    #[test]
    fn dcm_of_unit_quaternion_is_a_rotation(q in unit_quat()) {
        let c = dcm(&q);
        prop_assert!(max_abs(&(c.transpose() * c - Matrix3::identity())) < 1e-14);
        prop_assert!((c.determinant() - 1.0).abs() < 1e-14);
    }

    #[test]
    fn dcm_of_product_is_product_of_dcms(a in unit_quat(), b in unit_quat()) {
        prop_assert!(max_abs(&(dcm(&(a * b)) - dcm(&a) * dcm(&b))) < 1e-14);
    }

    #[test]
    fn dcm_of_product_holds_for_non_unit_quaternions_too(a in any_quat(), b in any_quat()) {
        // Eq. (4) is homogeneous of degree 2 and the norm is multiplicative.
        let lhs = dcm(&(a * b));
        let rhs = dcm(&a) * dcm(&b);
        prop_assert!(max_abs(&(lhs - rhs)) < 1e-13 * (1.0 + max_abs(&rhs)));
    }

    #[test]
    fn double_cover(q in unit_quat()) {
        prop_assert_eq!(dcm(&q), dcm(&-q));
        let x = Vector3::new(0.3, -1.2, 2.0);
        prop_assert!((rotate(&q, &x).unwrap() - rotate(&-q, &x).unwrap()).norm() < 1e-14);
    }

    #[test]
    fn dcm_agrees_with_nalgebra_rotation(q in unit_quat()) {
        let r = UnitQuaternion::new_unchecked(q).to_rotation_matrix().into_inner();
        prop_assert!(max_abs(&(dcm(&q) - r)) < 1e-15);
    }

    #[test]
    fn dcm_of_non_unit_scales_by_squared_norm(q in any_quat()) {
        let n2 = q.norm_squared();
        let unit = dcm(&q.normalize());
        prop_assert!(max_abs(&(dcm(&q) - unit * n2)) < 1e-14 * n2);
    }

    #[test]
    fn rotations_by_eq2_and_eq3_agree_for_unit_quaternions(q in unit_quat(), x in vec3(10.0)) {
        let a = rotate(&q, &x).unwrap();
        let b = dcm(&q) * x;
        let c = rotate_dcm(&q, &x);
        prop_assert!((a - b).norm() < 1e-13);
        prop_assert!((c - b).norm() < 1e-13);
    }

    #[test]
    fn eq2_is_scale_invariant_eq3_is_not(q in unit_quat(), s in 0.5f64..2.0, x in vec3(10.0)) {
        let a = rotate(&q, &x).unwrap();
        prop_assert!((rotate(&(q * s), &x).unwrap() - a).norm() < 1e-13);
        prop_assert!((rotate_dcm(&(q * s), &x) - a * (s * s)).norm() < 1e-13);
    }

    #[test]
    fn omega_is_the_right_product_with_a_pure_quaternion(q in any_quat(), w in vec3(5.0)) {
        let lhs = omega(&w) * to_scalar_first(&q);
        let rhs = to_scalar_first(&(q * Quaternion::from_imag(w)));
        prop_assert!((lhs - rhs).norm() < 1e-14);
        // kinematics = ½ Ω(ω) q
        let k = to_scalar_first(&kinematics(&q, &w));
        prop_assert!((k - lhs * 0.5).norm() < 1e-14);
    }

    #[test]
    fn omega_is_antisymmetric_and_squares_to_minus_norm_squared(w in vec3(5.0)) {
        let o = omega(&w);
        prop_assert_eq!(o.transpose(), -o);
        let sq = o * o + Matrix4::identity() * w.norm_squared();
        prop_assert!(sq.iter().all(|x| x.abs() < 1e-13));
    }

    #[test]
    fn closed_form_rk4_equals_the_four_stages(q in any_quat(), w in vec3(10.0), dt in 1e-4f64..0.2) {
        let a = rk4_step(&q, &w, dt);
        let b = rk4_step_staged(&q, &w, dt);
        prop_assert!((a - b).norm() < 1e-15 * q.norm() * 4.0);
    }

    #[test]
    fn closed_form_rk4_equals_the_matrix_polynomial(q in any_quat(), w in vec3(10.0), dt in 1e-4f64..0.2) {
        let a = omega(&w) * (0.5 * dt);
        let a2 = a * a;
        let a3 = a2 * a;
        let a4 = a3 * a;
        let poly = Matrix4::identity() + a + a2 / 2.0 + a3 / 6.0 + a4 / 24.0;
        let expect = poly * to_scalar_first(&q);
        prop_assert!((to_scalar_first(&rk4_step(&q, &w, dt)) - expect).norm() < 1e-15 * q.norm() * 4.0);
    }

    #[test]
    fn exact_step_preserves_the_norm_and_composes(q in any_quat(), w in vec3(10.0), dt in 1e-4f64..0.2) {
        let one = exact_step(&q, &w, dt);
        prop_assert!((one.norm() - q.norm()).abs() < 1e-15 * q.norm() * 4.0);
        let two = exact_step(&one, &w, dt);
        let once = exact_step(&q, &w, 2.0 * dt);
        prop_assert!((two - once).norm() < 1e-14 * q.norm());
    }

    #[test]
    fn exact_step_is_right_multiplication_by_exp(q in unit_quat(), w in vec3(10.0), dt in 1e-4f64..0.2) {
        let expect = q * exp_rotation_vector(&(w * dt)).into_inner();
        prop_assert!((exact_step(&q, &w, dt) - expect).norm() < 1e-15 * 4.0);
    }

    #[test]
    fn rk4_norm_drift_is_the_closed_form(q in unit_quat(), w in vec3(10.0), dt in 1e-4f64..0.2) {
        // ‖q⁺‖² = c0² + c1² θ² = 1 − θ⁶/72 + θ⁸/576 for unit q.
        let th = w.norm() * dt / 2.0;
        let expect = 1.0 - th.powi(6) / 72.0 + th.powi(8) / 576.0;
        prop_assert!((rk4_step(&q, &w, dt).norm_squared() - expect).abs() < 1e-15 * 4.0);
    }

    #[test]
    fn exp_log_round_trip(phi in vec3(1.8)) {
        prop_assume!(phi.norm() < PI - 1e-6);
        let back = log_rotation_vector(&exp_rotation_vector(&phi));
        prop_assert!((back - phi).norm() < 1e-14 * (1.0 + phi.norm()));
    }

    #[test]
    fn log_exp_round_trip(q in unit_quat()) {
        let u = UnitQuaternion::new_unchecked(q);
        let back = exp_rotation_vector(&log_rotation_vector(&u));
        // Equal up to the double cover.
        let d = (back.into_inner() - q).norm().min((back.into_inner() + q).norm());
        prop_assert!(d < 1e-14);
    }

    #[test]
    fn rotation_vector_rotates_by_rodrigues(phi in vec3(3.0)) {
        let th = phi.norm();
        prop_assume!(th > 1e-6);
        let k = phi / th;
        let kx = k.cross_matrix();
        let rodrigues = Matrix3::identity() + kx * th.sin() + kx * kx * (1.0 - th.cos());
        prop_assert!(max_abs(&(dcm(exp_rotation_vector(&phi).quaternion()) - rodrigues)) < 1e-14);
    }

    #[test]
    fn euler_matrix_matches_the_quaternion(y in -PI..PI, p in -1.5f64..1.5, r in -PI..PI) {
        let e = EulerAngles::new(y, p, r);
        prop_assert!(max_abs(&(e.to_matrix() - dcm(e.to_quaternion().quaternion()))) < 1e-15);
    }

    #[test]
    fn euler_round_trips(y in -3.0f64..3.0, p in -1.5f64..1.5, r in -3.0f64..3.0) {
        // Away from ±π, where yaw and roll wrap.
        let e = EulerAngles::new(y, p, r);
        let from_q = EulerAngles::from_quaternion(&e.to_quaternion());
        let from_m = EulerAngles::from_matrix(&e.to_matrix());
        for back in [from_q, from_m] {
            prop_assert!((back.yaw - y).abs() < 1e-13, "{back:?} vs {e:?}");
            prop_assert!((back.pitch - p).abs() < 1e-13);
            prop_assert!((back.roll - r).abs() < 1e-13);
        }
    }

    #[test]
    fn quaternion_euler_quaternion_round_trip(q in unit_quat()) {
        let u = UnitQuaternion::new_unchecked(q);
        let back = EulerAngles::from_quaternion(&u).to_quaternion();
        prop_assert!(error_angle(back.quaternion(), &q) < 1e-7);
        // Away from gimbal lock the round trip is at round-off.
        if EulerAngles::from_quaternion(&u).pitch.abs() < 1.5 {
            prop_assert!(error_angle(back.quaternion(), &q) < 1e-14);
        }
    }

    #[test]
    fn error_angle_is_the_angle_of_the_relative_rotation(q in unit_quat(), phi in vec3(1.8), s in 0.2f64..5.0) {
        prop_assume!(phi.norm() < PI);
        let est = exp_rotation_vector(&phi).into_inner() * q;
        let a = error_angle(&est, &q);
        prop_assert!((a - phi.norm()).abs() < 1e-14 * (1.0 + phi.norm()) * 4.0);
        // Scale and sign of either argument do not matter; it is symmetric.
        prop_assert!((error_angle(&(-est * s), &(q * 2.0)) - a).abs() < 1e-13);
        prop_assert!((error_angle(&q, &est) - a).abs() < 1e-13);
        // With the truth's inverse given: the same number, bit for bit.
        let inv = (q * s).try_inverse().unwrap();
        prop_assert_eq!(
            error_angle_to_inverse(&est, &inv).to_bits(),
            error_angle(&est, &(q * s)).to_bits()
        );
    }

    #[test]
    fn scalar_first_round_trip(c in prop::array::uniform4(-10.0f64..10.0)) {
        let v = Vector4::from(c);
        prop_assert_eq!(to_scalar_first(&from_scalar_first(&v)), v);
        prop_assert_eq!(from_scalar_first(&v).w, c[0]);
    }
}

#[test]
fn rotation_about_a_fixed_axis_has_the_closed_form() {
    // ω constant about a fixed unit axis k: q(t) = [cos(|ω|t/2), sin(|ω|t/2) k].
    let k = Vector3::new(1.0, -2.0, 2.0) / 3.0;
    let rate = 0.7;
    let w = k * rate;
    let dt = 0.01;
    let n = 6000; // 60 s
    let (mut qr, mut qe) = (Quaternion::identity(), Quaternion::identity());
    for _ in 0..n {
        qr = rk4_step(&qr, &w, dt);
        qe = exact_step(&qe, &w, dt);
    }
    let t = n as f64 * dt;
    let h = rate * t / 2.0;
    let truth = Quaternion::from_parts(h.cos(), k * h.sin());
    // Exact integrator: round-off only (6000 steps).
    assert!(
        (qe - truth).norm() < 1e-12,
        "exact step error {:e}",
        (qe - truth).norm()
    );
    // RK4 with constant ω also stays on the rotation's axis: each step
    // multiplies by c0 + c1·A, a rotation by 2·atan2(θ c1, c0) about k (a
    // phase error of about θ⁵/60 per step) with the norm factor
    // √(c0² + c1² θ²).
    let th = rate * dt / 2.0;
    let (c0, c1) = (1.0 - th * th / 2.0 + th.powi(4) / 24.0, 1.0 - th * th / 6.0);
    let angle = 2.0 * n as f64 * (th * c1).atan2(c0);
    let norm = (c0 * c0 + c1 * c1 * th * th).powf(n as f64 / 2.0);
    let expect = Quaternion::from_parts((angle / 2.0).cos(), k * (angle / 2.0).sin()) * norm;
    assert!((qr - expect).norm() < 1e-12, "{:e}", (qr - expect).norm());
    // The phase error is real and of the predicted size (~5e-11 rad here).
    let phase = error_angle(&qr, &truth);
    assert_relative_eq!(phase, n as f64 * th.powi(5) / 60.0, max_relative = 0.02);
}

#[test]
fn rk4_local_error_is_of_fifth_order() {
    // Against the exact step, the local error is A⁵q/120 + O(θ⁶): |err|/θ⁵ → 1/120.
    let q = Quaternion::new(0.8, 0.2, -0.4, 0.4).normalize();
    let w: Vector3<f64> = Vector3::new(0.3, -0.5, 0.9);
    let mut ratios = Vec::new();
    for dt in [0.08, 0.04, 0.02, 0.01] {
        let th = w.norm() * dt / 2.0;
        let err = (rk4_step(&q, &w, dt) - exact_step(&q, &w, dt)).norm();
        ratios.push(err / th.powi(5));
    }
    for r in &ratios {
        assert_relative_eq!(*r, 1.0 / 120.0, max_relative = 0.05);
    }
    // Halving the step divides the error by 2⁵ = 32.
    let e = |dt: f64| (rk4_step(&q, &w, dt) - exact_step(&q, &w, dt)).norm();
    assert_relative_eq!(e(0.02) / e(0.01), 32.0, max_relative = 0.02);
}

#[test]
fn euler_angles_have_their_physical_meaning() {
    let fwd = Vector3::x();
    let right = Vector3::y();
    // Heading east.
    let c = EulerAngles::from_degrees(90.0, 0.0, 0.0).to_matrix();
    assert!((c * fwd - Vector3::new(0.0, 1.0, 0.0)).norm() < 1e-15);
    // Nose 30° up: forward has a negative down component.
    let c = EulerAngles::from_degrees(0.0, 30.0, 0.0).to_matrix();
    let s = 30f64.to_radians();
    assert!((c * fwd - Vector3::new(s.cos(), 0.0, -s.sin())).norm() < 1e-15);
    // Right wing down 90°: the body right axis points down.
    let c = EulerAngles::from_degrees(0.0, 0.0, 90.0).to_matrix();
    assert!((c * right - Vector3::new(0.0, 0.0, 1.0)).norm() < 1e-15);
}

#[test]
fn euler_gimbal_lock_keeps_the_rotation() {
    for p in [FRAC_PI_2, -FRAC_PI_2] {
        let e = EulerAngles::new(0.7, p, 0.2);
        let back = EulerAngles::from_matrix(&e.to_matrix());
        assert_eq!(back.roll, 0.0);
        assert!((back.pitch - p).abs() < 1e-8);
        assert!(max_abs(&(back.to_matrix() - e.to_matrix())) < 1e-8);
    }
}

#[test]
fn exp_log_near_zero_and_near_pi() {
    // Near zero: relative precision is kept.
    for a in [1e-300, 1e-15, 1e-8, 1e-4] {
        let phi = Vector3::new(a, -2.0 * a, 0.5 * a);
        let back = log_rotation_vector(&exp_rotation_vector(&phi));
        assert!((back - phi).norm() <= 1e-15 * phi.norm(), "a = {a}");
    }
    // Near π: the axis survives, within the conditioning of the problem.
    let k = Vector3::new(2.0, 3.0, 6.0) / 7.0;
    for d in [1e-3, 1e-6, 1e-9] {
        let phi = k * (PI - d);
        let back = log_rotation_vector(&exp_rotation_vector(&phi));
        assert!(
            (back - phi).norm() < 1e-14,
            "d = {d}: {:e}",
            (back - phi).norm()
        );
    }
    // Exactly π: either ±kπ, both the same rotation.
    let back = log_rotation_vector(&exp_rotation_vector(&(k * PI)));
    assert!((back.norm() - PI).abs() < 1e-14);
    assert!(back.normalize().dot(&k).abs() > 1.0 - 1e-14);
    // Just past π the shorter rotation comes back.
    let back = log_rotation_vector(&exp_rotation_vector(&(k * (PI + 0.1))));
    assert!((back + k * (PI - 0.1)).norm() < 1e-13);
}

#[test]
fn error_angle_keeps_precision_near_zero() {
    let q = EulerAngles::from_degrees(10.0, 20.0, 30.0).to_quaternion();
    for a in [1e-12, 1e-9, 1e-6] {
        let est = exp_rotation_vector(&Vector3::new(0.0, a, 0.0)) * q;
        let got = error_angle(est.quaternion(), q.quaternion());
        assert_relative_eq!(got, a, max_relative = 1e-6);
        // 2·acos(δ₀) would give 0 (or ~2e-8) here.
    }
    assert!(error_angle(&Quaternion::new(0.0, 0.0, 0.0, 0.0), q.quaternion()).is_nan());
    assert!(error_angle(q.quaternion(), &Quaternion::new(0.0, 0.0, 0.0, 0.0)).is_nan());
}

#[test]
fn rotate_of_zero_quaternion_is_none() {
    assert!(rotate(&Quaternion::new(0.0, 0.0, 0.0, 0.0), &Vector3::x()).is_none());
}

/// Two `f64`s operated on element-wise: a stand-in for the SIMD lanes of
/// the batch filter.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Pair([f64; 2]);

macro_rules! pair_op {
    ($tr:ident, $f:ident, $op:tt) => {
        impl std::ops::$tr for Pair {
            type Output = Pair;
            fn $f(self, o: Pair) -> Pair {
                Pair([self.0[0] $op o.0[0], self.0[1] $op o.0[1]])
            }
        }
        impl std::ops::$tr<f64> for Pair {
            type Output = Pair;
            fn $f(self, o: f64) -> Pair {
                Pair([self.0[0] $op o, self.0[1] $op o])
            }
        }
    };
}
pair_op!(Add, add, +);
pair_op!(Sub, sub, -);
pair_op!(Mul, mul, *);
pair_op!(Div, div, /);
impl std::ops::Neg for Pair {
    type Output = Pair;
    fn neg(self) -> Pair {
        Pair([-self.0[0], -self.0[1]])
    }
}
impl sins_attitude::Real for Pair {
    fn splat(v: f64) -> Self {
        Pair([v, v])
    }
    fn sqrt(self) -> Self {
        Pair([self.0[0].sqrt(), self.0[1].sqrt()])
    }
}

proptest! {
    #[test]
    fn kernels_on_lanes_equal_the_scalar_kernels_bit_for_bit(
        a in any_quat(), b in any_quat(), wa in vec3(3.0), wb in vec3(3.0), dt in 1e-4f64..0.1,
    ) {
        use sins_attitude::real::{dcm_rows, normalised, omega_product, rk4_increment};
        let s = |q: &Quaternion<f64>| [q.w, q.i, q.j, q.k];
        let lane = |x: [f64; 4], y: [f64; 4]| [0, 1, 2, 3].map(|k| Pair([x[k], y[k]]));
        let (qa, qb) = (s(&a), s(&b));
        let q2 = lane(qa, qb);
        let w2 = [0, 1, 2].map(|k| Pair([wa[k], wb[k]]));
        let (wa3, wb3) = ([wa.x, wa.y, wa.z], [wb.x, wb.y, wb.z]);
        let c2 = dcm_rows(&q2);
        let (ca, cb) = (dcm_rows(&qa), dcm_rows(&qb));
        for r in 0..3 {
            for c in 0..3 {
                prop_assert_eq!(c2[r][c], Pair([ca[r][c], cb[r][c]]));
            }
        }
        prop_assert_eq!(omega_product(&w2, &q2), lane(omega_product(&wa3, &qa), omega_product(&wb3, &qb)));
        prop_assert_eq!(rk4_increment(&q2, &w2, dt), lane(rk4_increment(&qa, &wa3, dt), rk4_increment(&qb, &wb3, dt)));
        prop_assert_eq!(normalised(&q2), lane(normalised(&qa), normalised(&qb)));
        // And the nalgebra functions are those kernels.
        prop_assert_eq!(s(&rk4_step(&a, &wa, dt)), [0, 1, 2, 3].map(|k| qa[k] + rk4_increment(&qa, &wa3, dt)[k]));
        let m = dcm(&a);
        prop_assert_eq!([m[(0, 0)], m[(0, 1)], m[(2, 1)]], [ca[0][0], ca[0][1], ca[2][1]]);
    }
}

proptest! {
    /// `wrap_deg(d)` is `d − 360 k` exactly, inside `(−180°, 180°]`: the
    /// difference `d − w` (checked error-free by the two-sum) is a whole
    /// number of turns.
    #[test]
    fn wrap_deg_is_exact_and_in_range(
        d in -1e5f64..1e5,
        tiny in -1e-3f64..1e-3,
        huge in -1e15f64..1e15,
    ) {
        // Up to 1e15 the whole turns d − w are themselves numbers, so the
        // two-sum can show the subtraction exact.
        for d in [d, tiny, tiny - 360.0, tiny + 720.0, huge] {
            let w = wrap_deg(d);
            prop_assert!(w > -180.0 && w <= 180.0, "{d} → {w}");
            let s = d - w;
            let bb = s - d;
            let err = (d - (s - bb)) + (-w - bb);
            prop_assert_eq!(err, 0.0, "{} − {} is not exact", d, w);
            prop_assert_eq!(s % 360.0, 0.0, "{} → {}", d, w);
        }
    }
}

#[test]
fn wrap_deg_keeps_small_negative_angles_whole() {
    for d in [-1e-5, -1e-300, -f64::MIN_POSITIVE, -179.999_999_999_999_97] {
        assert_eq!(wrap_deg(d), d);
    }
    assert_eq!(wrap_deg(-180.0), 180.0);
    assert_eq!(wrap_deg(180.0), 180.0);
    assert_eq!(wrap_deg(540.0), 180.0);
    assert_eq!(wrap_deg(-540.0), 180.0);
    assert!(wrap_deg(f64::NAN).is_nan() && wrap_deg(f64::INFINITY).is_nan());
}
