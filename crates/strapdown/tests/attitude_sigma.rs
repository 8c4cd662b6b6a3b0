//! The attitude σ the paper filter reports from its additive quaternion's
//! covariance (`layout::attitude_variance`) against a Monte Carlo of the
//! error angle itself.

use nalgebra::{Matrix4, Quaternion, Vector4};
use rand::SeedableRng;
use rand_chacha::ChaCha12Rng;
use rand_distr::{Distribution, StandardNormal};
use sins_attitude::error_angle;
use sins_strapdown::paper::layout::attitude_variance;

/// Draws `δq ~ N(0, P)` around a non-unit, rotated quaternion with a
/// correlated covariance that includes a large component along `q` (a norm
/// change, which must not count), and compares the mean squared error angle
/// with the formula. 40 000 draws: the squared angle's relative standard
/// error is about √(2/40 000)·(a few) ≈ 1 %, so 5 % is several of them.
#[test]
fn the_attitude_variance_is_the_mean_squared_error_angle() {
    let q = Vector4::new(0.8, -0.3, 0.5, 0.1) * 1.7;
    let a = Matrix4::new(
        1.0, 0.2, -0.1, 0.0, //
        0.0, 0.7, 0.3, 0.1, //
        0.0, 0.0, 1.3, -0.2, //
        0.0, 0.0, 0.0, 0.4,
    ) * 1e-3;
    let qhat = q.normalize();
    // 3e-3 of norm change along q: larger than the rotation part.
    let l = a + qhat * qhat.transpose() * 3e-3;
    let p = l * l.transpose();
    let mut rng = ChaCha12Rng::seed_from_u64(7);
    let n = 40_000;
    let truth = Quaternion::new(q[0], q[1], q[2], q[3]);
    let mut sum = 0.0;
    for _ in 0..n {
        let z = Vector4::from_fn(|_, _| StandardNormal.sample(&mut rng));
        let d = q + l * z;
        let est = Quaternion::new(d[0], d[1], d[2], d[3]);
        sum += error_angle(&est, &truth).powi(2);
    }
    let mc = sum / f64::from(n);
    let v = attitude_variance(&q, &p);
    assert!((mc / v - 1.0).abs() < 0.05, "Monte Carlo {mc}, formula {v}");
    // Without the rotation part only the norm changes: no attitude error.
    let along = qhat * qhat.transpose() * 1e-4;
    assert!(attitude_variance(&q, &along).abs() < 1e-18);
}
