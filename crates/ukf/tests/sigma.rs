//! Sigma-point schemes: weights, and the unscented transform's exactness for
//! linear maps and its known closed-form moments for quadratic ones, for
//! every scheme and dimensions 1 … 30.

use nalgebra::{SMatrix, SVector, Vector1};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha12Rng;
use sins_ukf::{Cubature, JulierSymmetric, MerweScaled, SigmaScheme, SigmaSet, SphericalSimplex};

fn random_spd<const D: usize>(rng: &mut ChaCha12Rng) -> SMatrix<f64, D, D> {
    let a = SMatrix::<f64, D, D>::from_fn(|_, _| rng.random_range(-1.0..1.0));
    a * a.transpose() + SMatrix::identity() * 0.1
}

fn random_vec<const D: usize>(rng: &mut ChaCha12Rng) -> SVector<f64, D> {
    SVector::from_fn(|_, _| rng.random_range(-2.0..2.0))
}

fn max_abs<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> f64 {
    m.iter().fold(0.0, |a, v| a.max(v.abs()))
}

/// Every scheme, with its name and its `α²(n − 1 + κ) + β` (the UT's value of
/// `Var(x₁²)/σ⁴ − 4μ²/σ²`, when it belongs to the scaled family).
fn sets<const D: usize>() -> Vec<(String, SigmaSet<D>, Option<f64>)> {
    let n = D as f64;
    let mut v = Vec::new();
    for (a, b, k) in [
        (1.0, 2.0, 0.0),
        (0.5, 2.0, 0.0),
        (1.0, 0.0, 1.0),
        (0.3, 2.0, 3.0 - n),
    ] {
        if let Ok(set) = (MerweScaled {
            alpha: a,
            beta: b,
            kappa: k,
        })
        .sigma_set::<D>()
        {
            v.push((
                format!("merwe α={a} β={b} κ={k}"),
                set,
                Some(a * a * (n - 1.0 + k) + b),
            ));
        }
    }
    for k in [0.0, 3.0 - n, 1.0] {
        if let Ok(set) = (JulierSymmetric { kappa: k }).sigma_set::<D>() {
            v.push((format!("julier κ={k}"), set, Some(n - 1.0 + k)));
        }
    }
    v.push((
        "cubature".into(),
        Cubature.sigma_set::<D>().unwrap(),
        Some(n - 1.0),
    ));
    for w0 in [0.0, 0.5] {
        v.push((
            format!("simplex W₀={w0}"),
            (SphericalSimplex { w0 }).sigma_set::<D>().unwrap(),
            None,
        ));
    }
    v
}

fn check_dimension<const D: usize>() {
    let mut rng = ChaCha12Rng::seed_from_u64(D as u64);
    let x = random_vec::<D>(&mut rng);
    let p = random_spd::<D>(&mut rng);
    let a = SMatrix::<f64, 3, D>::from_fn(|_, _| rng.random_range(-1.0..1.0));
    let b = SVector::<f64, 3>::new(0.5, -1.0, 2.0);
    let scale = 1.0 + max_abs(&p);
    for (name, set, quad) in sets::<D>() {
        // Weights: mean weights sum to one; for the scaled family the
        // covariance weights sum to 1 + (1 − α² + β).
        let sm: f64 = set.mean_weights().iter().sum();
        assert!((sm - 1.0).abs() < 1e-12, "{name} n={D}: Σ W_m = {sm}");
        // The offsets reproduce the mean and covariance exactly.
        let mut d = vec![SVector::<f64, D>::zeros(); set.len()];
        let l = nalgebra::Cholesky::new(p).unwrap().l();
        set.offsets(&l, &mut d);
        let m1: SVector<f64, D> = d
            .iter()
            .zip(set.mean_weights())
            .fold(SVector::zeros(), |s, (di, w)| s + di * *w);
        assert!(max_abs(&m1) < 1e-12 * scale, "{name} n={D}: Σ W_m δ = {m1}");
        // Linear map y = A x + b: mean and covariance exact.
        let (mean, cov, cross) = set.transform(&x, &p, |v| a * v + b).unwrap();
        let err_m = max_abs(&(mean - (a * x + b)));
        let err_c = max_abs(&(cov - a * p * a.transpose()));
        let err_x = max_abs(&(cross - p * a.transpose()));
        assert!(
            err_m < 1e-10 * scale,
            "{name} n={D}: linear mean error {err_m}"
        );
        assert!(
            err_c < 1e-10 * scale * scale,
            "{name} n={D}: linear covariance error {err_c}"
        );
        assert!(
            err_x < 1e-10 * scale * scale,
            "{name} n={D}: cross-covariance error {err_x}"
        );
        // Quadratic form y = xᵀ Q x + cᵀ x: E y = tr(Q P) + μᵀ Q μ + cᵀ μ,
        // exact for every set that matches the first two moments.
        let q = random_spd::<D>(&mut rng);
        let c = random_vec::<D>(&mut rng);
        let (mq, _, _) = set
            .transform(&x, &p, |v| Vector1::new(v.dot(&(q * v)) + c.dot(v)))
            .unwrap();
        let exact = (q * p).trace() + x.dot(&(q * x)) + c.dot(&x);
        assert!(
            (mq[0] - exact).abs() < 1e-9 * exact.abs().max(1.0),
            "{name} n={D}: quadratic mean {} vs {exact}",
            mq[0]
        );
        // Var(x₁²) with a diagonal P: the Gaussian value is 4μ²σ² + 2σ⁴; the
        // scaled family's UT gives 4μ²σ² + σ⁴ (α²(n − 1 + κ) + β).
        if let Some(k4) = quad {
            let pd = SMatrix::<f64, D, D>::from_diagonal(&p.diagonal());
            let (_, vq, _) = set
                .transform(&x, &pd, |v| Vector1::new(v[0] * v[0]))
                .unwrap();
            let (mu, s2) = (x[0], pd[(0, 0)]);
            let ut = 4.0 * mu * mu * s2 + s2 * s2 * k4;
            assert!(
                (vq[(0, 0)] - ut).abs() < 1e-9 * ut.abs().max(1.0),
                "{name} n={D}: Var(x₁²) {} vs closed form {ut}",
                vq[(0, 0)]
            );
            if (k4 - 2.0).abs() < 1e-12 {
                let gauss = 4.0 * mu * mu * s2 + 2.0 * s2 * s2;
                assert!((vq[(0, 0)] - gauss).abs() < 1e-9 * gauss, "{name} n={D}");
            }
        }
    }
}

macro_rules! dims {
    ($($d:literal)*) => {
        #[test]
        fn unscented_transform_for_every_scheme_in_dimensions_1_to_30() {
            $( check_dimension::<$d>(); )*
        }
    };
}
dims!(1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30);

#[test]
fn the_paper_default_weights() {
    // α = 1, β = 2, κ = 0: λ = 0, W_m,0 = 0, W_c,0 = 2, W_i = 1/(2n), γ = √n.
    let set = MerweScaled::default().sigma_set::<28>().unwrap();
    assert_eq!(set.len(), 57);
    assert_eq!(set.mean_weights()[0], 0.0);
    assert_eq!(set.cov_weights()[0], 2.0);
    assert!(set.mean_weights()[1..].iter().all(|w| *w == 1.0 / 56.0));
    let mut d = vec![SVector::<f64, 28>::zeros(); 57];
    set.offsets(&SMatrix::identity(), &mut d);
    assert_eq!(d[1][0], 28f64.sqrt());
    assert_eq!(d[29][0], -(28f64.sqrt()));
    let sc: f64 = set.cov_weights().iter().sum();
    assert!((sc - 3.0).abs() < 1e-14);
}

#[test]
fn invalid_parameters_are_named() {
    let e = MerweScaled {
        alpha: 0.1,
        beta: 2.0,
        kappa: -16.0,
    }
    .sigma_set::<16>()
    .unwrap_err();
    assert_eq!(
        e.to_string(),
        "scaled (Van der Merwe) sigma points: n + lambda = alpha²(n + kappa) must be > 0, got 0 (n = 16, alpha = 0.1, kappa = -16)"
    );
    let e = MerweScaled {
        alpha: 0.0,
        ..MerweScaled::default()
    }
    .sigma_set::<4>()
    .unwrap_err();
    assert!(e.message.contains("alpha must be > 0"), "{e}");
    let e = MerweScaled {
        beta: f64::NAN,
        ..MerweScaled::default()
    }
    .sigma_set::<4>()
    .unwrap_err();
    assert!(e.message.contains("beta must be finite"), "{e}");
    assert!(JulierSymmetric { kappa: -4.0 }.sigma_set::<4>().is_err());
    assert!(JulierSymmetric { kappa: -3.9 }.sigma_set::<4>().is_ok());
    assert!(SphericalSimplex { w0: 1.0 }.sigma_set::<4>().is_err());
    assert!(SphericalSimplex { w0: -0.1 }.sigma_set::<4>().is_err());
    assert!(Cubature.sigma_set::<0>().is_err());
}

#[test]
fn small_alpha_earns_a_warning() {
    let set = MerweScaled {
        alpha: 1e-3,
        ..MerweScaled::default()
    }
    .sigma_set::<16>()
    .unwrap();
    assert_eq!(set.warnings().len(), 1);
    assert!(set.warnings()[0].contains("alpha = 0.001 < 0.1"));
    assert!(
        MerweScaled::default()
            .sigma_set::<16>()
            .unwrap()
            .warnings()
            .is_empty()
    );
}

#[test]
fn simplex_points_lie_on_a_sphere() {
    // All non-centre simplex points have the same norm √(n/(n+1)/W₁)… i.e.
    // they are equidistant from the centre.
    let set = SphericalSimplex { w0: 0.2 }.sigma_set::<6>().unwrap();
    let mut d = vec![SVector::<f64, 6>::zeros(); set.len()];
    set.offsets(&SMatrix::identity(), &mut d);
    let r = d[1].norm();
    assert_eq!(d[0], SVector::<f64, 6>::zeros());
    for di in &d[1..] {
        assert!((di.norm() - r).abs() < 1e-12);
    }
    let w1 = set.mean_weights()[1];
    assert!((r * r - 6.0 / (7.0 * w1)).abs() < 1e-10);
}
