//! The error-state models against their definitions: the manifold laws,
//! the Jacobians against finite differences of the full models, and the
//! filters on a simulated drive with GNSS.

use nalgebra::{Matrix3, SMatrix, SVector, UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha12Rng;
use rand_distr::{Distribution, StandardNormal};
use sins_aided::state::idx;
use sins_aided::{
    GnssPosition, GnssVelocity, GyroMean, ImuNoise, InsProcess, InsState, TriadNoise,
    initial_covariance,
};
use sins_earth::Geodetic;
use sins_strapdown::mechanization::wgs84::{EarthNav, Increment, Mechanization};
use sins_strapdown::trajectory::earth::{EarthTruth, MotionStart, Profile, ProfileSegment};
use sins_ukf::{Ekf, Filter, Manifold, Measurement, MerweScaled, Process, SigmaScheme, Ukf};

fn state() -> InsState {
    InsState {
        nav: EarthNav {
            pos: Geodetic::from_degrees(40.1, -105.1, 1601.0),
            vel: Vector3::new(8.0, -3.0, 0.2),
            att: UnitQuaternion::from_euler_angles(0.02, -0.03, 1.2),
        },
        bg: Vector3::new(1e-3, -2e-3, 3e-3),
        ba: Vector3::new(0.05, -0.02, 0.1),
        sg: Vector3::new(1e-3, 0.0, -2e-3),
        sa: Vector3::new(-1e-3, 2e-3, 0.0),
    }
}

fn noise() -> ImuNoise {
    let t = |d: f64, b: f64| TriadNoise {
        density: Vector3::repeat(d),
        bias_markov: Some((Vector3::repeat(b), 300.0)),
        bias_walk: Vector3::zeros(),
        bias_sigma: Vector3::repeat(b * 10.0),
        scale_sigma: Vector3::repeat(1e-3),
    };
    ImuNoise {
        gyro: t(1e-4, 1e-5),
        accel: t(1e-3, 1e-3),
    }
}

#[test]
fn retract_and_local_are_inverse() {
    let x = state();
    let e = SVector::<f64, 21>::from_fn(|i, _| ((i as f64) * 0.37).sin() * 1e-2);
    let y = Manifold::<21>::retract(&x, &e);
    let back: SVector<f64, 21> = x.local(&y);
    // Position round-off: latitude increments of 1e-9 rad near 0.7 rad.
    assert!((back - e).amax() < 1e-8, "{}", (back - e).amax());
    let z: SVector<f64, 21> = x.local(&x);
    assert_eq!(z.amax(), 0.0);
    let y2 = Manifold::<21>::retract(&x, &x.local(&y));
    assert!(y.nav.pos.ned_to(&y2.nav.pos).norm() < 1e-8);
    // 15 states leave the scale factors alone.
    let e15 = SVector::<f64, 15>::from_fn(|i, _| e[i]);
    let y15 = Manifold::<15>::retract(&x, &e15);
    assert_eq!(y15.sg, x.sg);
}

fn raw_increment(dt: f64) -> Increment {
    Increment {
        dtheta: Vector3::new(0.01, -0.02, 0.15) * dt,
        dv: Vector3::new(1.5, 0.4, -9.7) * dt,
        dt,
    }
}

/// The process of one interval `raw` from `x` (its previous increment that
/// of `x` itself).
fn process_at<'a>(
    mech: &'a Mechanization,
    noise: &'a ImuNoise,
    x: &InsState,
    raw: Increment,
    gyro_mean: Option<GyroMean>,
) -> InsProcess<'a> {
    InsProcess {
        mech,
        noise,
        raw,
        prev: x.compensate(&raw),
        gyro_mean,
    }
}

#[test]
fn phi_matches_the_full_models_derivative() {
    // local(f(x), f(x ⊞ ε e_j)) / ε against Φ e_j, column by column.
    let dt = 0.01;
    let mech = Mechanization::default();
    let n = noise();
    let x = state();
    let raw = raw_increment(dt);
    let p = process_at(&mech, &n, &x, raw, None);
    let phi: SMatrix<f64, 21, 21> = Process::<InsState, 21>::jacobian(&p, &x, dt).unwrap();
    let fx = Process::<InsState, 21>::propagate(&p, &x, dt);
    let scale = [
        1.0, 1.0, 1.0, 0.1, 0.1, 0.1, 1e-3, 1e-3, 1e-3, 1e-4, 1e-4, 1e-4, 1e-2, 1e-2, 1e-2, 1e-3,
        1e-3, 1e-3, 1e-3, 1e-3, 1e-3,
    ];
    let mut worst = 0.0_f64;
    for j in 0..21 {
        let eps = scale[j] * 1e-3;
        let mut e = SVector::<f64, 21>::zeros();
        e[j] = eps;
        let fy = Process::<InsState, 21>::propagate(&p, &Manifold::<21>::retract(&x, &e), dt);
        let col: SVector<f64, 21> = fx.local(&fy) / eps;
        let d = col - phi.column(j);
        // Relative to the column's size (Φ = I + F dt is first order: the
        // neglected terms are O(dt²) and the small couplings KF-GINS drops).
        let rel = d.amax() / col.amax().max(1e-12);
        worst = worst.max(rel);
        assert!(
            rel < 2e-3,
            "column {j}: Φ {} vs numerical {}",
            phi.column(j).transpose(),
            col.transpose()
        );
    }
    eprintln!("Φ against finite differences: worst column deviation {worst:.2e} (relative)");
}

/// The noise model with the gyro bias's Gauss–Markov time `tau` (s).
fn noise_with_gyro_tau(tau: f64) -> ImuNoise {
    let mut n = noise();
    n.gyro.bias_markov = Some((Vector3::repeat(2e-4), tau));
    n
}

#[test]
fn a_gauss_markov_gyro_bias_relaxes_to_its_mean_in_the_model_and_in_phi() {
    // τ = 1 s against dt = 0.01: the propagation's e^{−dt/τ} is Φ_bb's; a Φ
    // without the decay (1) or a propagation without it would be 1e-2 off
    // in those columns.
    let (tau, mean) = (1.0, Vector3::new(2e-3, -1e-3, 0.5e-3));
    let gm = GyroMean {
        bias: mean,
        variance: Vector3::repeat(1e-8),
    };
    let mech = Mechanization::default();
    let n = noise_with_gyro_tau(tau);
    let x = state();
    for dt in [0.01, 3.0] {
        let raw = raw_increment(dt);
        let p = process_at(&mech, &n, &x, raw, Some(gm));
        let fx = Process::<InsState, 15>::propagate(&p, &x, dt);
        let a = (-dt / tau).exp();
        for k in 0..3 {
            // b̄ + (b − b̄) a, whatever the step (a closed form, not the code's).
            let want = mean[k] * (1.0 - a) + x.bg[k] * a;
            assert!(
                (fx.bg[k] - want).abs() < 1e-18,
                "{k}: {} vs {want}",
                fx.bg[k]
            );
        }
        assert_eq!(fx.ba, x.ba, "only the gyro bias relaxes");
        let phi: SMatrix<f64, 15, 15> = Process::<InsState, 15>::jacobian(&p, &x, dt).unwrap();
        for j in idx::BG..idx::BG + 3 {
            // Positive and exact also for a step (an IMU gap) 3 τ long.
            assert_eq!(phi[(j, j)], a);
            if dt > 0.1 {
                continue;
            }
            let eps = 1e-6;
            let mut e = SVector::<f64, 15>::zeros();
            e[j] = eps;
            let fy = Process::<InsState, 15>::propagate(&p, &Manifold::<15>::retract(&x, &e), dt);
            let col: SVector<f64, 15> = fx.local(&fy) / eps;
            let rel = (col - phi.column(j)).amax() / col.amax();
            assert!(
                rel < 2e-3,
                "column {j}: Φ {} vs {}",
                phi.column(j).transpose(),
                col.transpose()
            );
        }
        // Without a mean the bias is held and Φ_bb = 1, whatever τ.
        let held = InsProcess {
            gyro_mean: None,
            ..p
        };
        assert_eq!(Process::<InsState, 15>::propagate(&held, &x, dt).bg, x.bg);
        let phi0: SMatrix<f64, 15, 15> = Process::<InsState, 15>::jacobian(&held, &x, dt).unwrap();
        assert_eq!(phi0[(idx::BG, idx::BG)], 1.0);
    }
}

#[test]
fn a_gauss_markov_gyro_bias_reaches_its_steady_variance() {
    // With no update the EKF's gyro-bias variance goes from its turn-on σ²
    // to the process's steady state σ² + σ_b̄² (the in-run part's and the
    // mean's error), to first order in Δt/τ, and the estimate to the mean
    // as e^{−t/τ}; held, the variance grows as q t.
    let (dt, tau, sigma) = (0.01, 2.0, 2e-4);
    let mech = Mechanization::default();
    let mut n = noise_with_gyro_tau(tau);
    n.gyro.bias_sigma = Vector3::repeat(1e-3);
    let x0 = state();
    let gm = GyroMean {
        bias: Vector3::new(1e-3, -1e-3, 2e-3),
        variance: Vector3::repeat(sigma * sigma / 4.0),
    };
    let p0 = initial_covariance::<15>(
        &Vector3::repeat(0.5),
        &Vector3::repeat(0.1),
        &Vector3::repeat(0.01),
        &n,
    );
    let var0 = p0[(idx::BG, idx::BG)];
    let run = |mean: Option<GyroMean>| {
        let mut f = Ekf::new(x0, p0).unwrap();
        let raw = raw_increment(dt);
        for _ in 0..2000 {
            let p = process_at(&mech, &n, f.state(), raw, mean);
            f.predict(&p, dt).unwrap();
        }
        (f.state().bg, f.covariance()[(idx::BG, idx::BG)])
    };
    let t = 2000.0 * dt;
    let (bg, var) = run(Some(gm));
    let steady = sigma * sigma * 1.25;
    assert!(
        (var / steady - 1.0).abs() < dt / tau,
        "{var:e} vs {steady:e} (from {var0:e})"
    );
    assert!(
        var0 > 10.0 * var,
        "the start's variance is the turn-on σ², far above"
    );
    let a = (-t / tau).exp();
    for k in 0..3 {
        let e = gm.bias[k] + (x0.bg[k] - gm.bias[k]) * a;
        assert!((bg[k] - e).abs() < 1e-12, "{k}: {} vs {e}", bg[k]);
    }
    let (bg_held, var_held) = run(None);
    assert_eq!(bg_held, x0.bg);
    let q = 2.0 * sigma * sigma / tau;
    assert!(
        (var_held - (var0 + q * t)).abs() < 1e-3 * var_held,
        "{var_held:e}"
    );
}

#[test]
fn gnss_jacobians_match_finite_differences() {
    let x = state();
    let lever = Vector3::new(0.3, -0.4, -1.2);
    let pos = GnssPosition {
        fix: x.nav.pos.offset_ned(&Vector3::new(2.0, -1.0, 0.5)),
        lever,
        cov: Matrix3::identity(),
    };
    let vel = GnssVelocity {
        vel: x.nav.vel + Vector3::new(0.1, 0.2, 0.0),
        lever,
        raw_rate: Vector3::new(0.05, -0.1, 0.4),
        cov: Matrix3::identity(),
    };
    let scale = [
        1.0, 1.0, 1.0, 0.1, 0.1, 0.1, 1e-3, 1e-3, 1e-3, 1e-4, 1e-4, 1e-4, 1e-2, 1e-2, 1e-2, 1e-3,
        1e-3, 1e-3, 1e-3, 1e-3, 1e-3,
    ];
    let check = |m: &dyn Fn(&InsState) -> SVector<f64, 3>, h: SMatrix<f64, 3, 21>, name: &str| {
        for j in 0..21 {
            let eps = scale[j] * 1e-3;
            let mut e = SVector::<f64, 21>::zeros();
            e[j] = eps;
            let d = (m(&Manifold::<21>::retract(&x, &e)) - m(&x)) / eps;
            assert!(
                (d - h.column(j)).amax() < 1e-5 * d.amax() + 1e-9,
                "{name} column {j}: H {} vs numerical {}",
                h.column(j).transpose(),
                d.transpose()
            );
        }
    };
    let hp: SMatrix<f64, 3, 21> = Measurement::<InsState, 21, 3>::jacobian(&pos, &x).unwrap();
    check(
        &|s| Measurement::<InsState, 21, 3>::predict(&pos, s),
        hp,
        "position",
    );
    let hv: SMatrix<f64, 3, 21> = Measurement::<InsState, 21, 3>::jacobian(&vel, &x).unwrap();
    check(
        &|s| Measurement::<InsState, 21, 3>::predict(&vel, s),
        hv,
        "velocity",
    );
}

/// A 120 s drive with turns, its IMU (noise, biases) at 100 Hz and GNSS at
/// 1 Hz, run through a filter; returns the position NEES average and the
/// final position error.
fn drive<F: Filter<InsState, 15>>(
    mut make: impl FnMut(InsState, SMatrix<f64, 15, 15>) -> F,
) -> (f64, f64, f64) {
    let mut segs = Vec::new();
    for i in 0..6 {
        segs.push(ProfileSegment {
            duration: 10.0,
            accel_body: Vector3::new(if i % 2 == 0 { 0.8 } else { -0.4 }, 0.0, 0.0),
            euler_rate: Vector3::zeros(),
            oscillation: None,
        });
        segs.push(ProfileSegment {
            duration: 10.0,
            accel_body: Vector3::zeros(),
            euler_rate: Vector3::new(0.0, 0.0, if i % 2 == 0 { 0.15 } else { -0.2 }),
            oscillation: None,
        });
    }
    let profile = Profile::new(segs).unwrap();
    let start = MotionStart {
        pos: Geodetic::from_degrees(40.0, -105.0, 1600.0),
        velocity_body: Vector3::new(3.0, 0.0, 0.0),
        roll_pitch_yaw: Vector3::new(0.0, 0.0, 0.5),
    };
    let mut truth = EarthTruth::new(&profile, &start);
    let dt = 0.01;
    let n = noise();
    let mut rng = ChaCha12Rng::seed_from_u64(11);
    let mut g = || -> f64 { StandardNormal.sample(&mut rng) };
    let bg = Vector3::new(g(), g(), g()) * 1e-4;
    let ba = Vector3::new(g(), g(), g()) * 1e-2;
    let lever = Vector3::new(0.0, -0.05, -0.65);
    let mech = Mechanization::default();
    let t0 = truth.sample();
    let p0 = initial_covariance::<15>(
        &Vector3::repeat(0.5),
        &Vector3::repeat(0.1),
        &Vector3::repeat(0.01),
        &n,
    );
    let mut x0 = InsState::new(t0.nav);
    x0.nav.pos = x0.nav.pos.offset_ned(&Vector3::new(0.3, -0.2, 0.1));
    let mut f = make(x0, p0);
    let mut prev = Increment::zero(dt);
    let (mut nees_sum, mut count, mut worst) = (0.0, 0, 0.0_f64);
    for k in 1..=12_000 {
        let inc = truth.advance_to(k as f64 * dt);
        let mut rng_step = |s: f64| Vector3::new(g(), g(), g()) * s;
        let raw = Increment {
            dtheta: inc.dtheta + bg * dt + rng_step(n.gyro.density.x * dt.sqrt()),
            dv: inc.dv + ba * dt + rng_step(n.accel.density.x * dt.sqrt()),
            dt,
        };
        let p = InsProcess {
            mech: &mech,
            noise: &n,
            raw,
            prev,
            gyro_mean: None,
        };
        prev = p.compensated(f.state());
        f.predict(&p, dt).unwrap();
        if k % 100 == 0 {
            let tr = truth.sample();
            let (ant, vant) = {
                let s = InsState::new(tr.nav);
                (
                    sins_aided::gnss::antenna_position(&s, &lever),
                    sins_aided::gnss::antenna_velocity(&s, &lever, &tr.w_ib),
                )
            };
            let fix = ant.offset_ned(&Vector3::new(g() * 0.02, g() * 0.02, g() * 0.04));
            let m = GnssPosition {
                fix,
                lever,
                cov: Matrix3::from_diagonal(&Vector3::new(4e-4, 4e-4, 1.6e-3)),
            };
            f.update(&m, &SVector::zeros()).unwrap();
            let mv = GnssVelocity {
                vel: vant + Vector3::new(g(), g(), g()) * 0.03,
                lever,
                raw_rate: raw.dtheta / dt,
                cov: Matrix3::identity() * 9e-4,
            };
            f.update(&mv, &SVector::zeros()).unwrap();
            if k > 2000 {
                let e: SVector<f64, 15> = f.state().local(&InsState::new(tr.nav));
                let er = e.fixed_rows::<3>(idx::R).into_owned();
                let pr = f.covariance().fixed_view::<3, 3>(0, 0).into_owned();
                nees_sum += er.dot(&(pr.try_inverse().unwrap() * er));
                count += 1;
                worst = worst.max(er.norm());
            }
        }
    }
    (
        nees_sum / f64::from(count),
        worst,
        (f.state().bg - bg).norm(),
    )
}

#[test]
fn the_ekf_and_the_ukf_track_a_simulated_drive_consistently() {
    let (nees_e, worst_e, bg_e) = drive(|x, p| Ekf::new(x, p).unwrap());
    let set = MerweScaled {
        alpha: 1.0,
        beta: 2.0,
        kappa: 0.0,
    }
    .sigma_set::<15>()
    .unwrap();
    let (nees_u, worst_u, bg_u) = drive(|x, p| Ukf::new(x, p, set.clone()).unwrap());
    eprintln!(
        "simulated drive, GNSS 1 Hz: EKF position NEES {nees_e:.2}, worst error {worst_e:.3} m, gyro bias error {bg_e:.2e}; \
         UKF {nees_u:.2}, {worst_u:.3} m, {bg_u:.2e}"
    );
    for (name, nees, worst) in [("EKF", nees_e, worst_e), ("UKF", nees_u, worst_u)] {
        // 100 epochs of 3-dof NEES: the mean should be near 3.
        assert!(nees > 0.5 && nees < 8.0, "{name}: NEES {nees}");
        assert!(worst < 0.2, "{name}: worst {worst} m");
    }
}

/// `H` of a measurement against central differences of its prediction
/// through the retraction, column by column.
fn check_jacobian<M: Measurement<InsState, 21, K>, const K: usize>(
    m: &M,
    x: &InsState,
    name: &str,
) {
    let scale = [
        1.0, 1.0, 1.0, 0.1, 0.1, 0.1, 1e-3, 1e-3, 1e-3, 1e-4, 1e-4, 1e-4, 1e-2, 1e-2, 1e-2, 1e-3,
        1e-3, 1e-3, 1e-3, 1e-3, 1e-3,
    ];
    let h = m.jacobian(x).unwrap();
    for j in 0..21 {
        let eps = scale[j] * 1e-3;
        let mut e = SVector::<f64, 21>::zeros();
        e[j] = eps;
        let up = m.predict(&Manifold::<21>::retract(x, &e));
        let down = m.predict(&Manifold::<21>::retract(x, &-e));
        let d = (up - down) / (2.0 * eps);
        assert!(
            (d - h.column(j)).amax() < 1e-6 * d.amax() + 1e-10,
            "{name} column {j}: H {} vs numerical {}",
            h.column(j).transpose(),
            d.transpose()
        );
    }
}

#[test]
fn constraint_jacobians_match_finite_differences() {
    use sins_aided::constraints::{NonHolonomic, Odometer, ZeroRate, ZeroVelocity};
    let mut x = state();
    x.sg = Vector3::new(0.01, -0.02, 0.005);
    x.bg = Vector3::new(1e-3, -2e-3, 5e-4);
    let raw = Vector3::new(0.05, -0.1, 0.4);
    check_jacobian(
        &NonHolonomic {
            lever: Vector3::new(-1.2, 0.1, 0.4),
            raw_rate: raw,
            sigma: nalgebra::Vector2::new(0.1, 0.1),
        },
        &x,
        "NHC",
    );
    check_jacobian(
        &Odometer {
            lever: Vector3::new(-1.2, 0.1, 0.4),
            raw_rate: raw,
            speed: 12.0,
            sigma: 0.05,
        },
        &x,
        "odometer",
    );
    check_jacobian(&ZeroVelocity { sigma: 0.01 }, &x, "ZUPT");
    check_jacobian(
        &ZeroRate {
            raw_rate: raw,
            sigma: 1e-4,
        },
        &x,
        "ZARU",
    );
}

/// The EKF's `Φ` is the derivative of the propagation the sigma-point
/// filters push their points through, so with no update the two carry the
/// same covariance: here the bias blocks (whose dynamics are exactly
/// linear) over a minute of predictions, and the whole matrix to the
/// linearisation's order. A bias error that `Φ` let decay as a
/// Gauss–Markov error while the propagation holds the estimate constant
/// would fail this (the EKF's bias σ fell by a fifth over the minute
/// against the UKF's).
#[test]
fn the_ekf_and_the_ukf_propagate_the_same_covariance() {
    let dt = 0.01;
    let mech = Mechanization::default();
    let n = noise();
    let x = state();
    let raw = raw_increment(dt);
    let p0 = initial_covariance::<15>(
        &Vector3::repeat(0.5),
        &Vector3::repeat(0.1),
        &Vector3::repeat(0.01),
        &n,
    );
    let mut ekf = Ekf::new(x, p0).unwrap();
    let set = MerweScaled {
        alpha: 1.0,
        beta: 2.0,
        kappa: 0.0,
    }
    .sigma_set::<15>()
    .unwrap();
    let mut ukf = Ukf::new(x, p0, set).unwrap();
    fn step<F: Filter<InsState, 15>>(
        f: &mut F,
        mech: &Mechanization,
        n: &ImuNoise,
        raw: Increment,
    ) {
        let p = process_at(mech, n, f.state(), raw, None);
        f.predict(&p, raw.dt).unwrap();
    }
    for _ in 0..6000 {
        step(&mut ekf, &mech, &n, raw);
        step(&mut ukf, &mech, &n, raw);
    }
    let (pe, pu) = (ekf.covariance(), ukf.covariance());
    for (name, b) in [("gyro bias", idx::BG), ("accel bias", idx::BA)] {
        let (e, u) = (pe.fixed_view::<3, 3>(b, b), pu.fixed_view::<3, 3>(b, b));
        let rel = (e - u).amax() / u.amax();
        eprintln!(
            "{name}: EKF σ {:.4e}, UKF σ {:.4e}, relative difference {rel:.1e}",
            e[(0, 0)].sqrt(),
            u[(0, 0)].sqrt()
        );
        assert!(rel < 1e-9, "{name}: EKF {e} UKF {u}");
    }
    // The navigation blocks agree to the linearisation's order, each
    // against its own size (the position variance dwarfs the others).
    for (name, b) in [
        ("position", idx::R),
        ("velocity", idx::V),
        ("attitude", idx::PSI),
    ] {
        let (e, u) = (pe.fixed_view::<3, 3>(b, b), pu.fixed_view::<3, 3>(b, b));
        let rel = (e - u).amax() / u.amax();
        eprintln!("{name}: relative difference {rel:.1e}");
        assert!(rel < 1e-3, "{name}: EKF {e} UKF {u}");
    }
}
