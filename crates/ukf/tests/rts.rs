//! The smoother of `sins_ukf::rts` against the textbook linear
//! Rauch–Tung–Striebel smoother on a linear model: the EKF, the UKF and the
//! square-root UKF recorded by `Rts` give its smoothed estimates and
//! covariances to 1e-12, whether a node is kept at every step or only at
//! the updates.

use nalgebra::{Matrix2x4, Matrix4, SMatrix, Vector2, Vector4};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use sins_ukf::rts::Rts;
use sins_ukf::{Ekf, Filter, Measurement, MerweScaled, Process, SigmaScheme, SquareRootUkf, Ukf};

const DT: f64 = 0.1;

/// An estimate and its covariance.
type Est = (Vector4<f64>, Matrix4<f64>);

/// Constant velocity in the plane: x = (p_x, p_y, v_x, v_y).
struct Cv;
fn f_mat() -> Matrix4<f64> {
    let mut f = Matrix4::identity();
    f[(0, 2)] = DT;
    f[(1, 3)] = DT;
    f
}
fn q_mat() -> Matrix4<f64> {
    let (a, b, c) = (DT.powi(3) / 3.0, DT * DT / 2.0, DT);
    let q = 0.3;
    Matrix4::new(
        a, 0.0, b, 0.0, 0.0, a, 0.0, b, b, 0.0, c, 0.0, 0.0, b, 0.0, c,
    ) * q
        + Matrix4::identity() * 1e-6
}
impl Process<Vector4<f64>, 4> for Cv {
    fn propagate(&self, x: &Vector4<f64>, _dt: f64) -> Vector4<f64> {
        f_mat() * x
    }
    fn noise(&self, _x: &Vector4<f64>, _dt: f64) -> Matrix4<f64> {
        q_mat()
    }
    fn jacobian(&self, _x: &Vector4<f64>, _dt: f64) -> Option<Matrix4<f64>> {
        Some(f_mat())
    }
}

/// The position, or (with `sigma_points`) the same measurement made
/// through the sigma points.
struct Pos {
    sigma_points: bool,
}
fn h_mat() -> Matrix2x4<f64> {
    Matrix2x4::new(1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0)
}
fn r_mat() -> nalgebra::Matrix2<f64> {
    nalgebra::Matrix2::new(0.5, 0.1, 0.1, 0.3)
}
impl Measurement<Vector4<f64>, 4, 2> for Pos {
    fn predict(&self, x: &Vector4<f64>) -> Vector2<f64> {
        h_mat() * x
    }
    fn noise(&self, _x: &Vector4<f64>) -> nalgebra::Matrix2<f64> {
        r_mat()
    }
    fn linear(&self) -> Option<Matrix2x4<f64>> {
        (!self.sigma_points).then(h_mat)
    }
    fn jacobian(&self, _x: &Vector4<f64>) -> Option<Matrix2x4<f64>> {
        Some(h_mat())
    }
}

fn normal(rng: &mut ChaCha8Rng) -> f64 {
    StandardNormal.sample(rng)
}

/// Measurements at steps 3, 6, 9, … of `n` steps (seeded).
fn measurements(n: usize) -> Vec<Option<Vector2<f64>>> {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut x = Vector4::new(0.0, 0.0, 1.0, -0.5);
    (1..=n)
        .map(|k| {
            x = f_mat() * x + Vector4::from_fn(|_, _| 0.05 * normal(&mut rng));
            (k % 3 == 0).then(|| h_mat() * x + Vector2::from_fn(|_, _| 0.5 * normal(&mut rng)))
        })
        .collect()
}

fn p0() -> Matrix4<f64> {
    Matrix4::from_diagonal(&Vector4::new(4.0, 4.0, 1.0, 1.0))
}

/// The textbook Kalman filter and RTS smoother at every step 0 … n.
fn textbook(zs: &[Option<Vector2<f64>>]) -> Vec<Est> {
    let (f, q, h, r) = (f_mat(), q_mat(), h_mat(), r_mat());
    let mut filt = vec![(Vector4::zeros(), p0())];
    let mut pred = vec![(Vector4::zeros(), p0())];
    for z in zs {
        let (x, p) = *filt.last().unwrap();
        let (xp, pp) = (f * x, f * p * f.transpose() + q);
        pred.push((xp, pp));
        let (mut xu, mut pu) = (xp, pp);
        if let Some(z) = z {
            let s = h * pp * h.transpose() + r;
            let k = pp * h.transpose() * s.try_inverse().unwrap();
            xu = xp + k * (z - h * xp);
            pu = pp - k * s * k.transpose();
        }
        filt.push((xu, pu));
    }
    let mut out = filt.clone();
    for k in (0..zs.len()).rev() {
        let (x, p) = filt[k];
        let (xp, pp) = pred[k + 1];
        let a = p * f.transpose() * pp.try_inverse().unwrap();
        let (xs, ps) = out[k + 1];
        out[k] = (x + a * (xs - xp), p + a * (ps - pp) * a.transpose());
    }
    out
}

/// Runs `f` forward with `Rts`, a node at every step or only at the
/// updates; returns (step, smoothed) for each node.
fn recorded<F: Filter<Vector4<f64>, 4>>(
    f: F,
    zs: &[Option<Vector2<f64>>],
    sigma_points: bool,
    every_step: bool,
) -> Vec<(usize, Est)> {
    let mut rts = Rts::new(f);
    let mut steps = vec![0];
    for (k, z) in zs.iter().enumerate() {
        rts.predict(&Cv, DT).unwrap();
        if let Some(z) = z {
            rts.update(&Pos { sigma_points }, z).unwrap();
        }
        if every_step || z.is_some() {
            let i = rts.mark();
            if i == steps.len() {
                steps.push(k + 1);
            }
        }
    }
    // The last steps without an update: one more node at the end.
    if *steps.last().unwrap() != zs.len() {
        rts.mark();
        steps.push(zs.len());
    }
    assert_eq!(steps.len(), rts.nodes().len());
    steps.into_iter().zip(rts.smooth().unwrap()).collect()
}

fn close<const R: usize, const C: usize>(a: &SMatrix<f64, R, C>, b: &SMatrix<f64, R, C>) -> f64 {
    (a - b)
        .iter()
        .zip(b.iter())
        .map(|(d, v)| d.abs() / v.abs().max(1.0))
        .fold(0.0, f64::max)
}

fn check(name: &str, got: &[(usize, Est)], want: &[Est]) {
    let mut worst = 0.0_f64;
    for (k, (x, p)) in got {
        worst = worst.max(close(x, &want[*k].0)).max(close(p, &want[*k].1));
    }
    assert!(
        worst <= 1e-12,
        "{name}: worst relative difference {worst:e}"
    );
}

#[test]
fn every_filter_with_rts_is_the_textbook_smoother_on_a_linear_model() {
    let zs = measurements(200);
    let want = textbook(&zs);
    // The smoother changes the filter's answer, so the comparison can fail:
    // the filtered estimates differ from the smoothed ones.
    let ekf = Ekf::new(Vector4::zeros(), p0()).unwrap();
    let forward: Vec<_> = {
        let r = recorded(ekf, &zs, false, true);
        let mut rts = Rts::new(Ekf::new(Vector4::zeros(), p0()).unwrap());
        for z in &zs {
            rts.predict(&Cv, DT).unwrap();
            if let Some(z) = z {
                rts.update(
                    &Pos {
                        sigma_points: false,
                    },
                    z,
                )
                .unwrap();
            }
            rts.mark();
        }
        assert_eq!(r.len(), rts.nodes().len());
        rts.nodes().iter().map(|n| n.post).collect()
    };
    let moved = (0..zs.len() - 1)
        .map(|k| (forward[k] - want[k].0).norm())
        .fold(0.0, f64::max);
    assert!(moved > 0.1, "{moved}");
    let set = || MerweScaled::default().sigma_set::<4>().unwrap();
    for every_step in [true, false] {
        for sigma_points in [false, true] {
            let tag = format!("every_step {every_step}, sigma-point update {sigma_points}");
            let ekf = Ekf::new(Vector4::zeros(), p0()).unwrap();
            check(
                &format!("EKF, {tag}"),
                &recorded(ekf, &zs, sigma_points, every_step),
                &want,
            );
            let ukf = Ukf::new(Vector4::zeros(), p0(), set()).unwrap();
            check(
                &format!("UKF, {tag}"),
                &recorded(ukf, &zs, sigma_points, every_step),
                &want,
            );
            let sr = SquareRootUkf::new(Vector4::zeros(), p0(), set()).unwrap();
            check(
                &format!("SRUKF, {tag}"),
                &recorded(sr, &zs, sigma_points, every_step),
                &want,
            );
        }
    }
}

#[test]
fn smoothing_tightens_the_covariance_and_moves_the_estimate() {
    let zs = measurements(60);
    let ekf = Ekf::new(Vector4::zeros(), p0()).unwrap();
    let mut rts = Rts::new(ekf);
    for z in &zs {
        rts.predict(&Cv, DT).unwrap();
        if let Some(z) = z {
            rts.update(
                &Pos {
                    sigma_points: false,
                },
                z,
            )
            .unwrap();
        }
    }
    let nodes = rts.nodes().to_vec();
    let s = rts.smooth().unwrap();
    assert_eq!(s.len(), nodes.len());
    let n = nodes.len();
    assert_eq!(s[n - 1].0, nodes[n - 1].post);
    for (node, (x, p)) in nodes.iter().zip(&s).take(n - 1) {
        // P − P^s is positive semi-definite, and strictly larger on position.
        let e = nalgebra::SymmetricEigen::new(node.post_cov - p).eigenvalues;
        assert!(e.min() > -1e-12, "{e}");
        assert!(p[(0, 0)] < node.post_cov[(0, 0)]);
        assert!((x - node.post).norm() > 0.0);
    }
}

#[test]
fn a_predicted_covariance_that_is_not_positive_definite_names_the_smoother() {
    let ekf = Ekf::new(Vector4::zeros(), p0()).unwrap();
    let mut rts = Rts::new(ekf);
    rts.predict(&Cv, DT).unwrap();
    rts.mark();
    let mut nodes = rts.nodes().to_vec();
    nodes[1].prior_cov = -Matrix4::identity();
    let e = sins_ukf::rts::smooth(&nodes).unwrap_err();
    assert!(e.to_string().contains("smooth"), "{e}");
}
