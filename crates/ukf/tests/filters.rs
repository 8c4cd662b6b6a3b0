//! The filters against each other and against the Kalman filter.

use nalgebra::{Matrix2, SMatrix, SVector, Vector1, Vector2};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha12Rng;
use rand_distr::{Distribution, StandardNormal};
use sins_ukf::{
    Cov, Cubature, Ekf, Filter, FilterError, JulierSymmetric, Manifold, Measurement, MerweScaled,
    Options, Process, SigmaScheme, SigmaSet, SphericalSimplex, SquareRootUkf, Stage, Ukf,
    consistency,
};

const D: usize = 4;
const M: usize = 2;
type X = SVector<f64, D>;
type Z = SVector<f64, M>;

struct Linear {
    f: SMatrix<f64, D, D>,
    q: Cov<D>,
}
impl Process<X, D> for Linear {
    fn propagate(&self, x: &X, _dt: f64) -> X {
        self.f * x
    }
    fn noise(&self, _: &X, _dt: f64) -> Cov<D> {
        self.q
    }
    fn jacobian(&self, _: &X, _: f64) -> Option<SMatrix<f64, D, D>> {
        Some(self.f)
    }
}

struct LinearObs {
    h: SMatrix<f64, M, D>,
    r: Cov<M>,
    declare: bool,
}
impl Measurement<X, D, M> for LinearObs {
    fn predict(&self, x: &X) -> Z {
        self.h * x
    }
    fn noise(&self, _: &X) -> Cov<M> {
        self.r
    }
    fn linear(&self) -> Option<SMatrix<f64, M, D>> {
        self.declare.then_some(self.h)
    }
    fn jacobian(&self, _: &X) -> Option<SMatrix<f64, M, D>> {
        Some(self.h)
    }
}

fn rng(seed: u64) -> ChaCha12Rng {
    ChaCha12Rng::seed_from_u64(seed)
}

fn normal<const N: usize>(r: &mut ChaCha12Rng) -> SVector<f64, N> {
    SVector::from_fn(|_, _| StandardNormal.sample(r))
}

fn problem(r: &mut ChaCha12Rng) -> (Linear, LinearObs) {
    let dt = 0.1;
    let mut f = SMatrix::<f64, D, D>::identity();
    f[(0, 2)] = dt;
    f[(1, 3)] = dt;
    f[(2, 3)] = 0.05;
    f[(3, 2)] = -0.05;
    let a = SMatrix::<f64, D, D>::from_fn(|_, _| r.random_range(-0.1..0.1));
    let q = a * a.transpose() + Cov::<D>::identity() * 1e-3;
    let h = SMatrix::<f64, M, D>::new(1.0, 0.0, 0.0, 0.0, 0.2, 1.0, 0.1, 0.0);
    let rr = Matrix2::new(0.04, 0.01, 0.01, 0.09);
    (
        Linear { f, q },
        LinearObs {
            h,
            r: rr,
            declare: false,
        },
    )
}

/// The Kalman filter, literally.
fn kf(x: &X, p: &Cov<D>, m: &Linear, o: &LinearObs, z: &Z) -> (X, Cov<D>) {
    let xm = m.f * x;
    let pm = m.f * p * m.f.transpose() + m.q;
    let s = o.h * pm * o.h.transpose() + o.r;
    let k = pm * o.h.transpose() * s.try_inverse().unwrap();
    let x = xm + k * (z - o.h * xm);
    let p = pm - k * s * k.transpose();
    (x, (p + p.transpose()) / 2.0)
}

fn p0() -> Cov<D> {
    Cov::<D>::from_diagonal(&SVector::from([1.0, 2.0, 0.5, 0.3]))
}

fn max_rel<const R: usize, const C: usize>(a: &SMatrix<f64, R, C>, b: &SMatrix<f64, R, C>) -> f64 {
    let scale = b.iter().fold(1e-300f64, |s, v| s.max(v.abs()));
    (a - b).iter().fold(0.0f64, |s, v| s.max(v.abs())) / scale
}

/// Simulated truth and measurements for the linear problem.
fn data(seed: u64, steps: usize, m: &Linear, o: &LinearObs) -> Vec<Z> {
    let mut r = rng(seed);
    let lq = nalgebra::Cholesky::new(m.q).unwrap().l();
    let lr = nalgebra::Cholesky::new(o.r).unwrap().l();
    let mut x = X::new(1.0, -1.0, 0.5, 0.2);
    (0..steps)
        .map(|_| {
            x = m.f * x + lq * normal::<D>(&mut r);
            o.h * x + lr * normal::<M>(&mut r)
        })
        .collect()
}

fn schemes() -> Vec<(&'static str, SigmaSet<D>)> {
    vec![
        ("merwe default", MerweScaled::default().sigma_set().unwrap()),
        (
            "merwe α=0.5 (negative weights)",
            MerweScaled {
                alpha: 0.5,
                beta: 2.0,
                kappa: 0.0,
            }
            .sigma_set()
            .unwrap(),
        ),
        (
            "julier κ=3−n",
            JulierSymmetric { kappa: -1.0 }.sigma_set().unwrap(),
        ),
        ("cubature", Cubature.sigma_set().unwrap()),
        ("simplex", SphericalSimplex { w0: 0.3 }.sigma_set().unwrap()),
    ]
}

#[test]
fn ukf_equals_the_kalman_filter_on_a_linear_gaussian_problem() {
    let (m, mut o) = problem(&mut rng(1));
    let zs = data(2, 200, &m, &o);
    let x0 = X::zeros();
    let mut worst = (0.0f64, 0.0f64);
    for shortcut in [false, true] {
        o.declare = shortcut;
        for (name, set) in schemes() {
            let mut f = Ukf::new(x0, p0(), set).unwrap().with_options(Options {
                linear_shortcut: shortcut,
                ..Options::default()
            });
            let (mut xk, mut pk) = (x0, p0());
            for z in &zs {
                f.predict(&m, 0.1).unwrap();
                f.update(&o, z).unwrap();
                (xk, pk) = kf(&xk, &pk, &m, &o, z);
                let ex = max_rel(f.state(), &xk);
                let ep = max_rel(f.covariance(), &pk);
                worst = (worst.0.max(ex), worst.1.max(ep));
                assert!(
                    ex < 1e-10 && ep < 1e-10,
                    "{name} (shortcut {shortcut}): {ex:e} {ep:e}"
                );
            }
            assert_eq!(
                f.diagnostics().linear_updates,
                if shortcut { 200 } else { 0 }
            );
        }
    }
    eprintln!(
        "UKF vs KF, worst relative difference: state {:e}, covariance {:e}",
        worst.0, worst.1
    );
}

#[test]
fn linear_shortcut_equals_the_sigma_point_update_to_round_off() {
    let (m, mut o) = problem(&mut rng(3));
    let zs = data(4, 500, &m, &o);
    let set = MerweScaled::default().sigma_set::<D>().unwrap();
    let mut a = Ukf::new(X::zeros(), p0(), set.clone()).unwrap();
    let mut b = Ukf::new(X::zeros(), p0(), set).unwrap();
    let mut worst = 0.0f64;
    for z in &zs {
        a.predict(&m, 0.1).unwrap();
        b.predict(&m, 0.1).unwrap();
        o.declare = false;
        let ia = a.update(&o, z).unwrap();
        o.declare = true;
        let ib = b.update(&o, z).unwrap();
        worst = worst
            .max(max_rel(a.state(), b.state()))
            .max(max_rel(a.covariance(), b.covariance()))
            .max((ia.nis - ib.nis).abs() / ib.nis.max(1e-3));
    }
    assert!(worst < 1e-12, "worst {worst:e}");
    eprintln!("linear shortcut vs sigma-point update, worst relative difference {worst:e}");
}

#[test]
fn ekf_equals_the_kalman_filter_on_a_linear_problem() {
    let (m, o) = problem(&mut rng(5));
    let zs = data(6, 200, &m, &o);
    let mut f = Ekf::new(X::zeros(), p0()).unwrap();
    let (mut xk, mut pk) = (X::zeros(), p0());
    for z in &zs {
        f.predict(&m, 0.1).unwrap();
        f.update(&o, z).unwrap();
        (xk, pk) = kf(&xk, &pk, &m, &o, z);
    }
    assert!(max_rel(f.state(), &xk) < 1e-12);
    assert!(max_rel(f.covariance(), &pk) < 1e-12);
}

// A nonlinear toy: a pendulum (θ, ω) observed through its horizontal position.
const G_L: f64 = 9.81;

struct Pendulum;
impl Process<Vector2<f64>, 2> for Pendulum {
    fn propagate(&self, x: &Vector2<f64>, dt: f64) -> Vector2<f64> {
        Vector2::new(x[0] + x[1] * dt, x[1] - G_L * x[0].sin() * dt)
    }
    fn noise(&self, _: &Vector2<f64>, dt: f64) -> Matrix2<f64> {
        Matrix2::new(1e-6, 0.0, 0.0, 1e-3) * dt
    }
    fn jacobian(&self, x: &Vector2<f64>, dt: f64) -> Option<Matrix2<f64>> {
        Some(Matrix2::new(1.0, dt, -G_L * x[0].cos() * dt, 1.0))
    }
}

struct Horizontal;
impl Measurement<Vector2<f64>, 2, 1> for Horizontal {
    fn predict(&self, x: &Vector2<f64>) -> Vector1<f64> {
        Vector1::new(x[0].sin())
    }
    fn noise(&self, _: &Vector2<f64>) -> nalgebra::Matrix1<f64> {
        nalgebra::Matrix1::new(0.05f64.powi(2))
    }
    fn jacobian(&self, x: &Vector2<f64>) -> Option<SMatrix<f64, 1, 2>> {
        Some(SMatrix::<f64, 1, 2>::new(x[0].cos(), 0.0))
    }
}

#[test]
fn the_toy_jacobians_agree_with_central_differences() {
    let mut r = rng(7);
    for _ in 0..100 {
        let x = Vector2::new(r.random_range(-1.5..1.5), r.random_range(-3.0..3.0));
        let dt = 0.01;
        let f = Pendulum.jacobian(&x, dt).unwrap();
        let h = Horizontal.jacobian(&x).unwrap();
        let e = 1e-6;
        for j in 0..2 {
            let mut dx = Vector2::zeros();
            dx[j] = e;
            let df =
                (Pendulum.propagate(&(x + dx), dt) - Pendulum.propagate(&(x - dx), dt)) / (2.0 * e);
            let dh = (Horizontal.predict(&(x + dx)) - Horizontal.predict(&(x - dx))) / (2.0 * e);
            assert!((f.column(j) - df).norm() < 1e-8);
            assert!((h[(0, j)] - dh[0]).abs() < 1e-8);
        }
    }
}

fn pendulum_run(seed: u64, steps: usize) -> (Vector2<f64>, Vec<Vector1<f64>>, Vec<Vector2<f64>>) {
    let mut r = rng(seed);
    let p0 = Matrix2::new(0.01, 0.0, 0.0, 0.04);
    let x0 = Vector2::new(0.3, 0.0);
    let start = x0 + nalgebra::Cholesky::new(p0).unwrap().l() * normal::<2>(&mut r);
    let q = nalgebra::Cholesky::new(Pendulum.noise(&x0, 0.01))
        .unwrap()
        .l();
    let mut x = start;
    let (mut zs, mut xs) = (Vec::new(), Vec::new());
    for _ in 0..steps {
        x = Pendulum.propagate(&x, 0.01) + q * normal::<2>(&mut r);
        let v: f64 = StandardNormal.sample(&mut r);
        zs.push(Horizontal.predict(&x) + Vector1::new(0.05 * v));
        xs.push(x);
    }
    (x0, zs, xs)
}

#[test]
fn square_root_ukf_equals_the_ukf() {
    let mut worst = 0.0f64;
    for (name, set) in [
        ("merwe", MerweScaled::default().sigma_set::<2>().unwrap()),
        (
            "merwe α=0.5",
            MerweScaled {
                alpha: 0.5,
                ..MerweScaled::default()
            }
            .sigma_set::<2>()
            .unwrap(),
        ),
        ("cubature", Cubature.sigma_set::<2>().unwrap()),
        (
            "simplex",
            SphericalSimplex { w0: 0.2 }.sigma_set::<2>().unwrap(),
        ),
    ] {
        let (x0, zs, _) = pendulum_run(8, 2000);
        let p0 = Matrix2::new(0.01, 0.0, 0.0, 0.04);
        let mut a = Ukf::new(x0, p0, set.clone()).unwrap();
        let mut b = SquareRootUkf::new(x0, p0, set).unwrap();
        for z in &zs {
            a.predict(&Pendulum, 0.01).unwrap();
            b.predict(&Pendulum, 0.01).unwrap();
            let ia = a.update(&Horizontal, z).unwrap();
            let ib = b.update(&Horizontal, z).unwrap();
            let e = max_rel(b.state(), a.state())
                .max(max_rel(&b.covariance(), a.covariance()))
                .max((ia.nis - ib.nis).abs() / ia.nis.max(1e-3));
            worst = worst.max(e);
            assert!(e < 1e-9, "{name}: {e:e}");
        }
    }
    // And on the linear problem with the linear shortcut.
    let (m, mut o) = problem(&mut rng(9));
    o.declare = true;
    let zs = data(10, 300, &m, &o);
    let set = MerweScaled::default().sigma_set::<D>().unwrap();
    let mut a = Ukf::new(X::zeros(), p0(), set.clone()).unwrap();
    let mut b = SquareRootUkf::new(X::zeros(), p0(), set).unwrap();
    for z in &zs {
        a.predict(&m, 0.1).unwrap();
        b.predict(&m, 0.1).unwrap();
        a.update(&o, z).unwrap();
        b.update(&o, z).unwrap();
        let e = max_rel(b.state(), a.state()).max(max_rel(&b.covariance(), a.covariance()));
        worst = worst.max(e);
        assert!(e < 1e-9, "linear: {e:e}");
    }
    assert_eq!(b.diagnostics().linear_updates, 300);
    eprintln!("square-root UKF vs UKF, worst relative difference {worst:e}");
}

#[test]
fn the_ukf_is_consistent_on_the_nonlinear_toy() {
    // 200 independent runs of 300 steps. Under consistency the NEES at one
    // step, averaged over the runs, is χ²(200·2)/200; the NIS is white, so
    // its average over all runs and steps is χ²(200·300·1)/(200·300).
    let runs = 200;
    let steps = 300;
    let mut nees_end = 0.0;
    let mut nis_sum = 0.0;
    for k in 0..runs {
        let (x0, zs, xs) = pendulum_run(1000 + k, steps);
        let p0 = Matrix2::new(0.01, 0.0, 0.0, 0.04);
        let mut f = Ukf::new(x0, p0, MerweScaled::default().sigma_set::<2>().unwrap()).unwrap();
        for z in &zs {
            f.predict(&Pendulum, 0.01).unwrap();
            nis_sum += f.update(&Horizontal, z).unwrap().nis;
        }
        let e = xs[steps - 1] - f.state();
        nees_end += consistency::nees(&e, f.covariance()).unwrap();
    }
    let nees = nees_end / runs as f64;
    let (lo, hi) = consistency::nees_bounds(2, runs as usize, 0.95);
    assert!(
        lo < nees && nees < hi,
        "average NEES {nees} outside [{lo}, {hi}]"
    );
    let nis = nis_sum / (runs as usize * steps) as f64;
    let (lo, hi) = consistency::nees_bounds(1, runs as usize * steps, 0.99);
    assert!(
        lo < nis && nis < hi,
        "average NIS {nis} outside [{lo}, {hi}]"
    );
    eprintln!("NEES {nees:.3} (95 % bounds for 2 dof, 200 runs), NIS {nis:.4}");
}

#[test]
fn ukf_beats_or_matches_the_ekf_on_the_nonlinear_toy() {
    // Not a law, a sanity check that both filters work on the same models:
    // their RMS errors over 100 runs agree within 10 %.
    let (mut su, mut se) = (0.0, 0.0);
    for k in 0..100 {
        let (x0, zs, xs) = pendulum_run(5000 + k, 300);
        let p0 = Matrix2::new(0.01, 0.0, 0.0, 0.04);
        let mut u = Ukf::new(x0, p0, MerweScaled::default().sigma_set::<2>().unwrap()).unwrap();
        let mut e = Ekf::new(x0, p0).unwrap();
        for (z, x) in zs.iter().zip(&xs) {
            u.predict(&Pendulum, 0.01).unwrap();
            e.predict(&Pendulum, 0.01).unwrap();
            u.update(&Horizontal, z).unwrap();
            e.update(&Horizontal, z).unwrap();
            su += (x - u.state()).norm_squared();
            se += (x - e.state()).norm_squared();
        }
    }
    let ratio = (su / se).sqrt();
    assert!((0.9..1.1).contains(&ratio), "RMS ratio UKF/EKF {ratio}");
}

#[test]
fn a_non_positive_definite_covariance_is_a_predict_error() {
    let set = MerweScaled::default().sigma_set::<2>().unwrap();
    let mut f = Ukf::new(Vector2::new(0.3, 0.0), Matrix2::identity() * 0.01, set).unwrap();
    f.predict(&Pendulum, 0.01).unwrap();
    f.update(&Horizontal, &Vector1::new(0.3)).unwrap();
    let bad = Matrix2::new(1.0, 2.0, 2.0, 1.0); // eigenvalues 3 and −1
    f.set_estimate(Vector2::new(0.1, 0.2), bad);
    let err = f.predict(&Pendulum, 0.01).unwrap_err();
    assert_eq!(
        err,
        FilterError::NotPositiveDefinite {
            stage: Stage::Predict,
            step: 2,
            what: "state covariance"
        }
    );
    assert_eq!(
        err.to_string(),
        "predict at step 2: the state covariance is not positive definite"
    );
    // Nothing changed.
    assert_eq!(f.state(), &Vector2::new(0.1, 0.2));
    assert_eq!(f.covariance(), &bad);
    assert_eq!(f.step(), 1);
    // An initial covariance that is not positive definite is refused.
    let e = Ukf::new(
        Vector2::zeros(),
        bad,
        MerweScaled::default().sigma_set().unwrap(),
    )
    .unwrap_err();
    assert_eq!(e.stage(), Stage::Init);
    assert!(SquareRootUkf::new(Vector2::zeros(), bad, Cubature.sigma_set().unwrap()).is_err());
    assert!(Ekf::new(Vector2::zeros(), bad).is_err());
}

/// `reset` through the common interface: a covariance that is not
/// positive definite, or a state that is not finite, is refused by name and
/// changes nothing; a good estimate is taken and the step count kept.
fn reset_checks<F: Filter<Vector2<f64>, 2>>(mut f: F) {
    f.predict(&Pendulum, 0.01).unwrap();
    let (x1, p1) = (*f.state(), f.covariance());
    let bad = Matrix2::new(1.0, 2.0, 2.0, 1.0); // eigenvalues 3 and −1
    assert_eq!(
        f.reset(Vector2::new(0.1, 0.2), bad).unwrap_err(),
        FilterError::NotPositiveDefinite {
            stage: Stage::Init,
            step: 1,
            what: "covariance"
        }
    );
    let nan = Vector2::new(f64::NAN, 0.0);
    assert_eq!(
        f.reset(nan, Matrix2::identity()).unwrap_err(),
        FilterError::NonFinite {
            stage: Stage::Init,
            step: 1,
            what: "state"
        }
    );
    assert_eq!((f.state(), f.covariance()), (&x1, p1));
    let good = Matrix2::new(0.04, 0.01, 0.01, 0.09);
    f.reset(Vector2::new(0.1, 0.2), good).unwrap();
    assert_eq!(f.state(), &Vector2::new(0.1, 0.2));
    assert!((f.covariance() - good).abs().max() < 1e-15);
    f.predict(&Pendulum, 0.01).unwrap();
}

#[test]
fn reset_refuses_a_bad_estimate_and_takes_a_good_one_in_every_filter() {
    let p0 = Matrix2::identity() * 0.01;
    let set = MerweScaled::default().sigma_set::<2>().unwrap();
    let x0 = Vector2::new(0.3, 0.0);
    reset_checks(Ukf::new(x0, p0, set.clone()).unwrap());
    reset_checks(SquareRootUkf::new(x0, p0, set).unwrap());
    reset_checks(Ekf::new(x0, p0).unwrap());
    // A first estimate's errors say so.
    let e = Ekf::new(Vector2::new(f64::INFINITY, 0.0), p0).unwrap_err();
    assert_eq!(
        e,
        FilterError::NonFinite {
            stage: Stage::Init,
            step: 0,
            what: "initial state"
        }
    );
}

#[test]
fn a_nan_measurement_is_an_update_error() {
    let p0 = Matrix2::identity() * 0.01;
    let set = MerweScaled::default().sigma_set::<2>().unwrap();
    let mut f = Ukf::new(Vector2::new(0.3, 0.0), p0, set.clone()).unwrap();
    let mut g = SquareRootUkf::new(Vector2::new(0.3, 0.0), p0, set).unwrap();
    let mut e = Ekf::new(Vector2::new(0.3, 0.0), p0).unwrap();
    f.predict(&Pendulum, 0.01).unwrap();
    g.predict(&Pendulum, 0.01).unwrap();
    e.predict(&Pendulum, 0.01).unwrap();
    let (xs, ps) = (*f.state(), *f.covariance());
    let z = Vector1::new(f64::NAN);
    let expect = FilterError::NonFinite {
        stage: Stage::Update,
        step: 1,
        what: "measurement",
    };
    assert_eq!(f.update(&Horizontal, &z).unwrap_err(), expect);
    assert_eq!(g.update(&Horizontal, &z).unwrap_err(), expect);
    assert_eq!(e.update(&Horizontal, &z).unwrap_err(), expect);
    assert_eq!((f.state(), f.covariance()), (&xs, &ps));
    assert_eq!(f.diagnostics().updates, 0);
    // A process model that produces NaN.
    struct Nan;
    impl Process<Vector2<f64>, 2> for Nan {
        fn propagate(&self, _: &Vector2<f64>, _: f64) -> Vector2<f64> {
            Vector2::new(f64::NAN, 0.0)
        }
        fn noise(&self, _: &Vector2<f64>, _: f64) -> Matrix2<f64> {
            Matrix2::identity()
        }
    }
    let err = f.predict(&Nan, 0.01).unwrap_err();
    assert_eq!(err.stage(), Stage::Predict);
    assert!(
        err.to_string()
            .contains("propagated sigma point is not finite"),
        "{err}"
    );
    // The EKF needs a Jacobian.
    assert!(matches!(
        e.predict(&Nan, 0.01).unwrap_err(),
        FilterError::Unsupported { .. }
    ));
}

#[test]
fn jitter_is_explicit_and_counted() {
    // A singular (rank-one) covariance: an error by default, a counted
    // regularisation when jitter is asked for.
    let singular = Matrix2::new(1.0, 1.0, 1.0, 1.0);
    let set = MerweScaled::default().sigma_set::<2>().unwrap();
    let mut f = Ukf::new(Vector2::zeros(), Matrix2::identity(), set.clone()).unwrap();
    f.set_estimate(Vector2::zeros(), singular);
    assert!(f.predict(&Pendulum, 0.01).is_err());
    assert_eq!(f.diagnostics().jitter_applied, 0);
    let mut g = Ukf::new(Vector2::zeros(), Matrix2::identity(), set)
        .unwrap()
        .with_options(Options {
            jitter: Some(1e-9),
            ..Options::default()
        });
    g.set_estimate(Vector2::zeros(), singular);
    g.predict(&Pendulum, 0.01).unwrap();
    assert_eq!(g.diagnostics().jitter_applied, 1);
}

#[test]
fn the_post_update_hook_runs_after_each_update() {
    fn clamp(x: &mut Vector2<f64>) {
        x[1] = x[1].clamp(-0.1, 0.1);
    }
    let set = MerweScaled::default().sigma_set::<2>().unwrap();
    let mut f = Ukf::new(Vector2::new(0.3, 5.0), Matrix2::identity() * 0.01, set)
        .unwrap()
        .with_post_update(clamp);
    f.predict(&Pendulum, 0.01).unwrap();
    assert!(f.state()[1] > 4.0); // not after predict
    f.update(&Horizontal, &Vector1::new(0.3)).unwrap();
    assert_eq!(f.state()[1], 0.1);
}

/// An angle on the circle: retract wraps into (−π, π].
#[derive(Clone, Copy, Debug, PartialEq)]
struct Angle(f64);
fn wrap(a: f64) -> f64 {
    let w =
        (a + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI;
    if w == -std::f64::consts::PI {
        std::f64::consts::PI
    } else {
        w
    }
}
impl Manifold<1> for Angle {
    fn retract(&self, d: &Vector1<f64>) -> Self {
        Angle(wrap(self.0 + d[0]))
    }
    fn local(&self, other: &Self) -> Vector1<f64> {
        Vector1::new(wrap(other.0 - self.0))
    }
    fn is_finite(&self) -> bool {
        self.0.is_finite()
    }
}

struct Still;
impl Process<Angle, 1> for Still {
    fn propagate(&self, x: &Angle, _: f64) -> Angle {
        *x
    }
    fn noise(&self, _: &Angle, _: f64) -> Cov<1> {
        Cov::<1>::new(1e-4)
    }
}
struct Bearing;
impl Measurement<Angle, 1, 2> for Bearing {
    fn predict(&self, x: &Angle) -> Vector2<f64> {
        Vector2::new(x.0.cos(), x.0.sin())
    }
    fn noise(&self, _: &Angle) -> Matrix2<f64> {
        Matrix2::identity() * 1e-4
    }
}

#[test]
fn manifold_laws_hold_for_the_angle_and_vectors() {
    let mut r = rng(11);
    for _ in 0..1000 {
        let x = Angle(r.random_range(-3.1..3.1));
        let y = Angle(wrap(x.0 + r.random_range(-3.0..3.0)));
        let d = Vector1::new(r.random_range(-3.0..3.0));
        // (the wrap costs round-off, so these laws hold to 1e-15 here)
        assert!((x.retract(&Vector1::zeros()).0 - x.0).abs() < 1e-15);
        assert!(x.local(&x).norm() < 1e-15);
        assert!((x.retract(&x.local(&y)).0 - y.0).abs() < 1e-12);
        assert!((x.local(&x.retract(&d)) - d).norm() < 1e-12);
        let v = Vector2::new(r.random_range(-5.0..5.0), r.random_range(-5.0..5.0));
        let w = Vector2::new(r.random_range(-5.0..5.0), r.random_range(-5.0..5.0));
        assert_eq!(v.retract(&Vector2::zeros()), v);
        assert_eq!(v.local(&v), Vector2::zeros());
        assert!((v.retract(&v.local(&w)) - w).norm() < 1e-14);
    }
}

#[test]
fn the_filter_works_through_the_retraction_across_the_wrap() {
    // Truth at 179.9°, prior at −179.5° (0.6° away across ±π). A Euclidean
    // filter would average the two sides to about 0°; on the circle the
    // estimate stays near ±π and converges to the truth.
    let truth = 179.9f64.to_radians();
    let set = MerweScaled::default().sigma_set::<1>().unwrap();
    let mut f = Ukf::new(Angle((-179.5f64).to_radians()), Cov::<1>::new(0.01), set).unwrap();
    for _ in 0..20 {
        f.predict(&Still, 1.0).unwrap();
        f.update(&Bearing, &Vector2::new(truth.cos(), truth.sin()))
            .unwrap();
        assert!(f.state().0.abs() > 3.0, "{:?}", f.state());
    }
    assert!(
        Angle(truth).local(f.state()).norm() < 1e-3,
        "{:?}",
        f.state()
    );
}

#[test]
fn nis_is_returned_with_the_innovation() {
    let set = MerweScaled::default().sigma_set::<2>().unwrap();
    let mut f = Ukf::new(Vector2::new(0.3, 0.0), Matrix2::identity() * 0.01, set).unwrap();
    f.predict(&Pendulum, 0.01).unwrap();
    let inn = f.update(&Horizontal, &Vector1::new(0.4)).unwrap();
    let s = inn.covariance[(0, 0)];
    assert!((inn.nis - inn.residual[0] * inn.residual[0] / s).abs() < 1e-12);
    assert!(s > 0.05f64.powi(2));
}

#[test]
fn chi_square_bounds_match_the_table() {
    // The two-sided 95 % bounds of an average NEES over N = 50 runs:
    // χ²(0.025, 0.975; 50·n)/50 (Bar-Shalom, Li & Kirubarajan, Estimation
    // with Applications to Tracking and Navigation, 2001: the NEES test).
    for (n, lo, hi) in [
        (1, 0.647, 1.428),
        (3, 2.360, 3.716),
        (6, 5.078, 6.998),
        (28, 25.964, 30.112),
    ] {
        let (a, b) = consistency::nees_bounds(n, 50, 0.95);
        assert!(
            (a - lo).abs() < 2e-3 && (b - hi).abs() < 2e-3,
            "{n}: [{a}, {b}]"
        );
    }
    assert!((consistency::normal_quantile(0.001) + 3.090_232_306).abs() < 1e-8);
    assert!(consistency::normal_quantile(0.5).abs() < 1e-15);
    assert!((consistency::normal_quantile(0.9) - 1.281_551_566).abs() < 1e-8);
    assert!(consistency::normal_quantile(1.0).is_nan());
}

#[test]
fn the_exact_chi2_quantile_matches_closed_forms_and_tables() {
    // χ²(2): F(x) = 1 − e^{−x/2}, so q_p = −2 ln(1 − p).
    for p in [0.01, 0.5, 0.95, 0.9999] {
        let q = consistency::chi2_quantile_exact(p, 2.0);
        assert!(
            (q + 2.0 * (1.0 - p).ln()).abs() < 1e-10 * q.max(1.0),
            "{p}: {q}"
        );
    }
    // χ²(1): F(x) = erf(√(x/2)); the 95 % quantile is 1.959964² = 3.841459.
    let q = consistency::chi2_quantile_exact(0.95, 1.0);
    assert!((q - 3.841_459).abs() < 1e-5, "{q}");
    // Tables: χ²_{0.975}(3) = 9.348, χ²_{0.025}(3) = 0.2158, χ²_{0.999}(6) = 22.458.
    for (p, k, v) in [
        (0.975, 3.0, 9.3484),
        (0.025, 3.0, 0.215_795),
        (0.999, 6.0, 22.4577),
    ] {
        let q = consistency::chi2_quantile_exact(p, k);
        assert!((q - v).abs() < 1e-3 * v, "χ²_{p}({k}) = {q}, tables {v}");
    }
    // And the approximation agrees where it is meant to (k ≥ 30).
    let (a, b) = (
        consistency::chi2_quantile(0.975, 150.0),
        consistency::chi2_quantile_exact(0.975, 150.0),
    );
    assert!((a - b).abs() < 1e-3 * b, "{a} vs {b}");
}
