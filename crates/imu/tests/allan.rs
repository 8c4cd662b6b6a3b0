//! Allan deviation: exactness on deterministic data, and recovery of the
//! noise figures from long simulated records.
//!
//! Statistical tolerances: the expected Allan variance of the simulated
//! discrete-time processes is computed exactly (below), and an estimate at
//! cluster size `m` is accepted within `Z = 4` standard errors, `SE(σ̂)/σ =
//! 1/√(2·edf)`. The equivalent degrees of freedom `edf` of the overlapping
//! estimator are the usual approximations (Riley, *Handbook of Frequency
//! Stability Analysis*, NIST SP 1065, §5.2) for white and for random-walk
//! frequency noise; the smaller of the two is used, which is conservative for
//! any mixture of them (the Gauss–Markov process behaves as random walk below
//! its correlation time and as white noise above it).

use nalgebra::Vector3;
use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha12Rng;
use sins_imu::allan::{AllanPoint, FLICKER_FLOOR, overlapping_adev, read_off};
use sins_imu::{DiscreteImu, GaussMarkov, ImuModel, TriadModel, units::Triad};

const Z: f64 = 4.0;

/// The definition, literally: cluster means and differences, no cumulative sums.
fn brute_force(y: &[f64], m: usize) -> f64 {
    let n = y.len();
    let mean_at = |j: usize| y[j..j + m].iter().sum::<f64>() / m as f64;
    let k = n - 2 * m + 1;
    let s: f64 = (0..k).map(|j| (mean_at(j + m) - mean_at(j)).powi(2)).sum();
    (s / (2.0 * k as f64)).sqrt()
}

proptest! {
    #[test]
    fn cumulative_sums_give_the_definition(
        y in prop::collection::vec(-100.0f64..100.0, 3..200), dt in 1e-3f64..10.0
    ) {
        let pts = overlapping_adev(&y, dt).unwrap();
        let mut m = 1;
        for p in &pts {
            prop_assert_eq!(p.m, m);
            prop_assert_eq!(p.differences, y.len() - 2 * m + 1);
            prop_assert!(p.differences >= 2);
            prop_assert!((p.tau - m as f64 * dt).abs() <= 1e-15 * p.tau);
            let b = brute_force(&y, m);
            prop_assert!((p.adev - b).abs() <= 1e-9 * (1.0 + b), "m {}: {} vs {}", m, p.adev, b);
            m *= 2;
        }
        // The next octave would have fewer than two differences.
        prop_assert!(y.len() < 2 * m + 1);
    }

    #[test]
    fn adding_a_constant_changes_nothing(y in prop::collection::vec(-1.0f64..1.0, 3..100), c in -1e3f64..1e3) {
        let a = overlapping_adev(&y, 1.0).unwrap();
        let shifted: Vec<f64> = y.iter().map(|v| v + c).collect();
        let b = overlapping_adev(&shifted, 1.0).unwrap();
        for (p, q) in a.iter().zip(&b) {
            prop_assert!((p.adev - q.adev).abs() < 1e-9);
        }
    }
}

#[test]
fn a_ramp_has_the_closed_form() {
    // y_i = r·i: cluster means m apart differ by r·m, so σ(m) = r m / √2.
    let r = 0.37;
    let y: Vec<f64> = (0..1000).map(|i| r * i as f64).collect();
    let pts = overlapping_adev(&y, 0.01).unwrap();
    assert_eq!(pts.len(), 9); // m = 1 … 256; 512 would leave -23 differences
    for p in pts {
        let expect = r * p.m as f64 / 2f64.sqrt();
        assert!((p.adev - expect).abs() < 1e-9 * expect, "{p:?}");
    }
}

#[test]
fn bad_input_is_an_error() {
    assert!(overlapping_adev(&[1.0, 2.0], 1.0).is_err());
    assert!(overlapping_adev(&[1.0, 2.0, 3.0], 0.0).is_err());
    assert!(overlapping_adev(&[1.0, 2.0, 3.0], f64::NAN).is_err());
    let e = overlapping_adev(&[1.0, f64::INFINITY, 3.0], 1.0).unwrap_err();
    assert_eq!(e.to_string(), "sample 1 is not finite (inf)");
    assert!(read_off(&[]).is_none());
}

/// Expected Allan variance at cluster size `m` of a stationary sequence with
/// autocovariance `r(k)`: `σ² = (Var ȳ − Cov(ȳ_j, ȳ_{j+m}))` with both sums
/// over the triangular lag weights.
fn stationary_avar(m: usize, r: impl Fn(i64) -> f64) -> f64 {
    let mi = m as i64;
    let lagged = |shift: i64| -> f64 {
        (-(mi - 1)..mi)
            .map(|d| (mi - d.abs()) as f64 * r(d + shift))
            .sum::<f64>()
            / (m * m) as f64
    };
    lagged(0) - lagged(mi)
}

/// Expected Allan variance of a discrete random walk with increments of
/// standard deviation `K √dt`: `K² τ/3 · (1 + 1/(2m²))`.
fn random_walk_avar(m: usize, k: f64, dt: f64) -> f64 {
    let tau = m as f64 * dt;
    k * k * tau / 3.0 * (1.0 + 1.0 / (2.0 * (m * m) as f64))
}

/// Conservative edf of the overlapping estimator: the smaller of the white-FM
/// and random-walk-FM approximations, with `N` phase points = samples + 1.
fn edf(samples: usize, m: usize) -> f64 {
    let n = (samples + 1) as f64;
    let m = m as f64;
    let white =
        (3.0 * (n - 1.0) / (2.0 * m) - 2.0 * (n - 2.0) / n) * 4.0 * m * m / (4.0 * m * m + 5.0);
    let rw =
        (n - 2.0) / m * ((n - 1.0).powi(2) - 3.0 * m * (n - 1.0) + 4.0 * m * m) / (n - 3.0).powi(2);
    white.min(rw)
}

fn simulate(model: &ImuModel, dt: f64, n: usize, seed: u64) -> Vec<f64> {
    let d = DiscreteImu::new(model, dt).unwrap();
    let mut rng = ChaCha12Rng::seed_from_u64(seed);
    let mut s = model.realise(&mut rng);
    (0..n)
        .map(|_| {
            d.measure(&mut s, &Vector3::zeros(), &Vector3::zeros(), &mut rng)
                .w
                .x
        })
        .collect()
}

fn gyro(b: sins_imu::TriadModelBuilder) -> ImuModel {
    ImuModel::new(TriadModel::ideal(Triad::Accel), b.build().unwrap()).unwrap()
}

/// Checks every point with edf ≥ 10 against the expected curve; returns the
/// estimated and expected curves.
fn check_curve(
    y: &[f64],
    dt: f64,
    expect_var: impl Fn(usize) -> f64,
) -> (Vec<AllanPoint>, Vec<AllanPoint>) {
    let est = overlapping_adev(y, dt).unwrap();
    let mut exp = est.clone();
    for (p, e) in est.iter().zip(exp.iter_mut()) {
        e.adev = expect_var(p.m).sqrt();
        let dof = edf(y.len(), p.m);
        if dof >= 10.0 {
            let tol = Z / (2.0 * dof).sqrt();
            assert!(
                (p.adev / e.adev - 1.0).abs() < tol,
                "τ = {}: σ̂ {} vs {} (tolerance {:.1} %)",
                p.tau,
                p.adev,
                e.adev,
                100.0 * tol
            );
        }
    }
    (est, exp)
}

#[test]
fn white_noise_gives_n_at_one_second() {
    // 0.05 °/s/√Hz, 2^20 samples at 100 Hz (about 3 h).
    let nd = 0.05f64.to_radians();
    let dt = 0.01;
    let model = gyro(TriadModel::builder(Triad::Gyro).noise_density(Vector3::repeat(nd)));
    let y = simulate(&model, dt, 1 << 20, 21);
    let (est, _) = check_curve(&y, dt, |m| nd * nd / (m as f64 * dt));
    let fig = read_off(&est).unwrap();
    // τ = 1 s lies between m = 64 and 128; both have edf > 10⁴.
    let tol = Z / (2.0 * edf(y.len(), 128)).sqrt();
    let n = fig.white.unwrap();
    assert!(
        (n / nd - 1.0).abs() < tol,
        "N {n} vs {nd} (tolerance {tol})"
    );
    // No +½ slope in white noise (the tail is too short to fake one).
    assert!(fig.random_walk.is_none(), "{fig:?}");
}

#[test]
fn random_walk_gives_k_from_the_half_slope() {
    // White noise plus a rate random walk crossing over at τ_c = √3 N/K = 20 s.
    let (nd, dt, n) = (1e-3, 0.1, 1 << 20);
    let k = 3f64.sqrt() * nd / 20.0;
    let model = gyro(
        TriadModel::builder(Triad::Gyro)
            .noise_density(Vector3::repeat(nd))
            .random_walk(Vector3::repeat(k)),
    );
    let y = simulate(&model, dt, n, 22);
    let expect = |m: usize| nd * nd / (m as f64 * dt) + random_walk_avar(m, k, dt);
    let (est, exp) = check_curve(&y, dt, expect);
    let fig = read_off(&est).unwrap();
    let tau = fig.random_walk_tau.expect("a +½ slope");
    let m = (tau / dt).round() as usize;
    // The read-off at the chosen point against the same read-off on the
    // expected curve (which includes the white-noise part there) …
    let want = expect(m).sqrt() * (3.0 / tau).sqrt();
    let tol = Z / (2.0 * edf(n, m)).sqrt();
    let got = fig.random_walk.unwrap();
    assert!(
        (got / want - 1.0).abs() < tol,
        "K {got} vs {want} at τ {tau} (±{tol})"
    );
    // … and the read-off of the expected curve recovers the input K within the
    // bias of the method (the white noise left at the chosen τ): 2 % here.
    let ideal = read_off(&exp).unwrap();
    assert!(
        (ideal.random_walk.unwrap() / k - 1.0).abs() < 0.02,
        "{ideal:?}"
    );
    // N is read off the same record.
    let tol_n = Z / (2.0 * edf(n, 8)).sqrt();
    let nn = fig.white.unwrap();
    let want_n = expect(10).sqrt();
    assert!((nn / want_n - 1.0).abs() < tol_n, "N {nn} vs {want_n}");
}

#[test]
fn gauss_markov_peaks_at_the_known_fraction_of_sigma() {
    // A first-order Gauss–Markov process alone has an Allan deviation that
    // peaks at 0.617 σ at T ≈ 1.89 τ_c (the correlated-noise case of
    // IEEE Std 952-1997, annex C); computed here from its autocovariance.
    let (sigma, tau_c, dt): (f64, f64, f64) = (1.0, 50.0, 0.05);
    let phi = (-dt / tau_c).exp();
    let (mut best, mut best_tau) = (0.0, 0.0);
    for m in (100..=8000).step_by(100) {
        let a = stationary_avar(m, |k| sigma * sigma * phi.powi(k.unsigned_abs() as i32)).sqrt();
        if a > best {
            (best, best_tau) = (a, m as f64 * dt);
        }
    }
    assert!((best - 0.617).abs() < 0.001, "peak {best}");
    assert!((best_tau / tau_c - 1.89).abs() < 0.03, "at {best_tau} s");
}

#[test]
fn bias_instability_floor_is_read_off_the_minimum() {
    // White noise, a Gauss–Markov bias (σ = 0.015 °/s, τ = 50 s) and a rate
    // random walk that takes over near 10 τ: a floor between the −½ and +½
    // slopes, as on a datasheet plot.
    let (nd, dt, n) = (0.05f64.to_radians(), 0.05, 1 << 20);
    let (sigma, tau_c) = (0.015f64.to_radians(), 50.0);
    let k = 0.0346 * sigma;
    let model = gyro(
        TriadModel::builder(Triad::Gyro)
            .noise_density(Vector3::repeat(nd))
            .random_walk(Vector3::repeat(k))
            .bias_instability(Some(GaussMarkov {
                sigma: Vector3::repeat(sigma),
                tau: tau_c,
            })),
    );
    let y = simulate(&model, dt, n, 23);
    let phi = (-dt / tau_c).exp();
    let sd2 = nd * nd / dt;
    let expect = |m: usize| {
        stationary_avar(m, |j| {
            sigma * sigma * phi.powi(j.unsigned_abs() as i32) + if j == 0 { sd2 } else { 0.0 }
        }) + random_walk_avar(m, k, dt)
    };
    let (est, exp) = check_curve(&y, dt, expect);
    let fig = read_off(&est).unwrap();
    let want = read_off(&exp).unwrap();
    // The floor is interior: between the GM peak and the random-walk rise.
    assert!(
        (2.0 * tau_c..40.0 * tau_c).contains(&want.bias_instability_tau),
        "{want:?}"
    );
    let m = (want.bias_instability_tau / dt).round() as usize;
    let tol = Z / (2.0 * edf(n, m)).sqrt();
    assert!(
        (fig.bias_instability / want.bias_instability - 1.0).abs() < tol,
        "B {} vs {} (±{tol})",
        fig.bias_instability,
        want.bias_instability
    );
    // B = floor / 0.664 by definition.
    let floor = exp.iter().map(|p| p.adev).fold(f64::INFINITY, f64::min);
    assert_eq!(want.bias_instability, floor / FLICKER_FLOOR);
}

#[test]
fn stationary_formula_matches_white_noise_exactly() {
    // The helper itself: white noise of variance s² gives s²/m.
    for m in [1, 2, 4, 64] {
        let v = stationary_avar(m, |k| if k == 0 { 4.0 } else { 0.0 });
        assert!((v - 4.0 / m as f64).abs() < 1e-12);
    }
}
