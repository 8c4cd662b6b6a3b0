//! The fast path (`sins_strapdown::fast`) against the straightforward
//! sigma-point UKF of algorithm §5 (`sins_ukf::Ukf` with the sigma-point update),
//! and its lanes and instruction sets against each other.
//!
//! Agreement is measured per component as `|Δx| / max(|x|, σ)` for the
//! state and `|Δσ| / σ` for the standard deviations, over a full 60-s run.
//! CI runs these tests in the release profile too, the one real runs use.

use nalgebra::{SMatrix, SVector, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha12Rng;
use rand_distr::{Distribution, StandardNormal};
use sins_strapdown::Integrator;
use sins_strapdown::paper::batch::{FastUkf, Isa};
use sins_strapdown::paper::layout::normalise_quaternion;
use sins_ukf::{Cubature, JulierSymmetric, MerweScaled, Options, SigmaScheme, SigmaSet, Ukf};

mod support;
use support::{ACCEL_N, GYRO_N, level_start, meas, p0, p0_sd, process};

/// Realisation `lane`'s start: the paper's P₀ groups, a random initial
/// error, and (28 states) random scale factors and biases.
fn start<const N: usize>(lane: u64) -> (SVector<f64, N>, SMatrix<f64, N, N>, [f64; 12]) {
    let mut rng = ChaCha12Rng::seed_from_u64(lane);
    let mut n = || -> f64 { StandardNormal.sample(&mut rng) };
    let sd = p0_sd();
    let mut x = level_start::<N>();
    for i in 0..16 {
        x[i] += sd[i] * n();
    }
    normalise_quaternion(&mut x);
    let mut errs = [0.0; 12];
    for (i, e) in errs.iter_mut().enumerate() {
        *e = sd[16 + i] * n();
    }
    (x, p0::<N>(), errs)
}

/// The IMU samples of lane `lane`: 20 m/s² north while turning slowly, with
/// white noise (and, for 28 states, the lane's scale factors and biases).
struct Samples {
    rng: ChaCha12Rng,
    errs: [f64; 12],
    sd: [f64; 2],
    k: u64,
    dt: f64,
}

impl Samples {
    fn new(lane: u64, errs: [f64; 12], dt: f64) -> Self {
        Self {
            rng: ChaCha12Rng::seed_from_u64(1000 + lane),
            errs,
            sd: [ACCEL_N / dt.sqrt(), GYRO_N / dt.sqrt()],
            k: 0,
            dt,
        }
    }

    fn next(&mut self, real: bool) -> [f64; 6] {
        self.k += 1;
        let t = self.k as f64 * self.dt;
        let f = Vector3::new(20.0 * t.cos() * 0.1, 0.5, -9.806_65);
        let w = Vector3::new(0.01, -0.02 * (0.3 * t).sin(), 0.05);
        let mut z = [0.0; 6];
        for i in 0..3 {
            let (s_a, s_w, b_a, b_w) = if real {
                (
                    self.errs[i],
                    self.errs[3 + i],
                    self.errs[6 + i],
                    self.errs[9 + i],
                )
            } else {
                (0.0, 0.0, 0.0, 0.0)
            };
            let na: f64 = StandardNormal.sample(&mut self.rng);
            let nw: f64 = StandardNormal.sample(&mut self.rng);
            z[i] = (1.0 + s_a) * f[i] + b_a + self.sd[0] * na;
            z[3 + i] = (1.0 + s_w) * w[i] + b_w + self.sd[1] * nw;
        }
        z
    }
}

/// Worst relative differences (state, σ) of `L` fast lanes against `L`
/// reference filters over `steps` steps of `dt`.
fn compare<const N: usize, const L: usize>(set: SigmaSet<N>, dt: f64, steps: u64) -> (f64, f64) {
    let pr = process();
    let m = meas(dt);
    let starts: Vec<_> = (0..L as u64).map(start::<N>).collect();
    let mut fast = FastUkf::<N, L>::new(
        &pr,
        &m,
        set.symmetric_weights(),
        dt,
        &starts[0].0,
        &starts[0].1,
    )
    .expect("supported");
    let mut refs: Vec<_> = starts
        .iter()
        .enumerate()
        .map(|(j, (x, p, _))| {
            fast.set_lane(j, x, p);
            Ukf::new(*x, *p, set.clone())
                .unwrap()
                .with_options(Options {
                    linear_shortcut: false,
                    ..Options::default()
                })
                .with_post_update(normalise_quaternion)
        })
        .collect();
    let mut samples: Vec<_> = starts
        .iter()
        .enumerate()
        .map(|(j, s)| Samples::new(j as u64, s.2, dt))
        .collect();
    let (mut dx, mut ds) = (0.0_f64, 0.0_f64);
    for _ in 0..steps {
        let mut z = [[0.0; 6]; L];
        for (zj, s) in z.iter_mut().zip(&mut samples) {
            *zj = s.next(N == 28);
        }
        let st = fast.step(&z);
        for (j, f) in refs.iter_mut().enumerate() {
            assert!(st.error(j, fast.steps()).is_none(), "lane {j}: {st:?}");
            f.predict(&pr, dt).unwrap();
            f.update(&m, &SVector::<f64, 6>::from_column_slice(&z[j]))
                .unwrap();
            let (xr, pr_) = (f.state(), f.covariance());
            let (xf, pf) = (fast.state(j), fast.covariance(j));
            for i in 0..N {
                let sr = pr_[(i, i)].sqrt();
                let sf = pf[(i, i)].sqrt();
                dx = dx.max((xf[i] - xr[i]).abs() / xr[i].abs().max(sr));
                ds = ds.max((sf - sr).abs() / sr);
            }
        }
    }
    (dx, ds)
}

fn merwe<const N: usize>() -> SigmaSet<N> {
    MerweScaled::default().sigma_set::<N>().unwrap()
}

/// `L` fast paper-mode filters (scaled sigma points) at `(x, p)`.
fn fast_at<const N: usize, const L: usize>(
    dt: f64,
    x: &SVector<f64, N>,
    p: &SMatrix<f64, N, N>,
) -> Option<FastUkf<N, L>> {
    FastUkf::new(
        &process(),
        &meas(dt),
        merwe::<N>().symmetric_weights(),
        dt,
        x,
        p,
    )
}

#[test]
fn agrees_with_reference_16_over_60_s() {
    let (dx, ds) = compare::<16, 4>(merwe(), 0.01, 6000);
    eprintln!("n=16, dt=0.01, 6000 steps: state {dx:.2e}, sigma {ds:.2e}");
    assert!(dx < 1e-9 && ds < 1e-9, "state {dx:e}, sigma {ds:e}");
}

#[test]
fn agrees_with_reference_28_over_60_s() {
    let (dx, ds) = compare::<28, 4>(merwe(), 0.01, 6000);
    eprintln!("n=28, dt=0.01, 6000 steps: state {dx:.2e}, sigma {ds:.2e}");
    assert!(dx < 1e-9 && ds < 1e-9, "state {dx:e}, sigma {ds:e}");
}

/// The paper's data rate: 60 000 steps of 1 ms (release only: the reference
/// filter is slow in debug builds).
#[test]
#[cfg_attr(debug_assertions, ignore = "release only")]
fn agrees_with_reference_at_1_ms_over_60_s() {
    let (dx, ds) = compare::<28, 2>(merwe(), 0.001, 60_000);
    eprintln!("n=28, dt=0.001, 60000 steps: state {dx:.2e}, sigma {ds:.2e}");
    assert!(dx < 1e-9 && ds < 1e-9, "state {dx:e}, sigma {ds:e}");
    let (dx, ds) = compare::<16, 2>(merwe(), 0.001, 60_000);
    eprintln!("n=16, dt=0.001, 60000 steps: state {dx:.2e}, sigma {ds:.2e}");
    assert!(dx < 1e-9 && ds < 1e-9, "state {dx:e}, sigma {ds:e}");
}

#[test]
fn agrees_for_other_symmetric_sets() {
    let julier = JulierSymmetric { kappa: 1.0 }.sigma_set::<28>().unwrap();
    let scaled = MerweScaled {
        alpha: 0.5,
        beta: 2.0,
        kappa: 0.0,
    }
    .sigma_set::<16>()
    .unwrap();
    for (name, (dx, ds)) in [
        ("julier 28", compare::<28, 2>(julier, 0.01, 500)),
        (
            "cubature 28",
            compare::<28, 2>(Cubature.sigma_set().unwrap(), 0.01, 500),
        ),
        ("merwe a=0.5 16", compare::<16, 2>(scaled, 0.01, 500)),
    ] {
        eprintln!("{name}: state {dx:.2e}, sigma {ds:.2e}");
        assert!(dx < 1e-9 && ds < 1e-9, "{name}: state {dx:e}, sigma {ds:e}");
    }
}

/// Runs lanes `0..L` of the shared starts on `isa` and returns every
/// lane's state and covariance bits after `steps` steps.
fn run_lanes<const N: usize, const L: usize>(isa: Isa, steps: u64) -> Vec<Vec<u64>> {
    let dt = 0.01;
    let starts: Vec<_> = (0..L as u64).map(start::<N>).collect();
    let mut f = fast_at::<N, L>(dt, &starts[0].0, &starts[0].1)
        .unwrap()
        .with_isa(isa);
    for (j, s) in starts.iter().enumerate() {
        f.set_lane(j, &s.0, &s.1);
    }
    let mut samples: Vec<_> = starts
        .iter()
        .enumerate()
        .map(|(j, s)| Samples::new(j as u64, s.2, dt))
        .collect();
    for _ in 0..steps {
        let mut z = [[0.0; 6]; L];
        for (zj, s) in z.iter_mut().zip(&mut samples) {
            *zj = s.next(N == 28);
        }
        f.step(&z);
    }
    (0..L)
        .map(|j| {
            f.state(j)
                .iter()
                .chain(f.covariance(j).iter())
                .map(|v| v.to_bits())
                .collect()
        })
        .collect()
}

#[test]
fn lanes_and_instruction_sets_are_bit_identical() {
    let steps = 300;
    let reference = run_lanes::<28, 8>(Isa::Generic, steps);
    let single = run_lanes::<28, 1>(Isa::Generic, steps);
    assert_eq!(single[0], reference[0], "L = 1 vs lane 0 of L = 8");
    let four = run_lanes::<28, 4>(Isa::Generic, steps);
    assert_eq!(four[..], reference[..4], "L = 4 vs L = 8");
    for isa in Isa::ALL {
        if !isa.available() {
            eprintln!("{} not available on this CPU: not tested", isa.name());
            continue;
        }
        assert_eq!(run_lanes::<28, 8>(isa, steps), reference, "{}", isa.name());
        assert_eq!(
            run_lanes::<16, 4>(isa, steps),
            run_lanes::<16, 4>(Isa::Generic, steps),
            "{} (16 states)",
            isa.name()
        );
    }
}

#[test]
fn a_failing_lane_is_flagged_alone() {
    let dt = 0.01;
    let (x, p, _) = start::<16>(0);
    let mut f = fast_at::<16, 4>(dt, &x, &p).unwrap();
    let mut bad = p;
    bad[(4, 4)] = -1.0;
    f.set_lane(2, &x, &bad);
    let z = [[0.0, 0.0, -9.8, 0.0, 0.0, 0.0]; 4];
    let st = f.step(&z);
    for j in [0, 1, 3] {
        assert!(st.error(j, 1).is_none());
    }
    let e = st.error(2, 1).expect("lane 2 fails");
    assert_eq!(
        e.to_string(),
        "predict at step 1: the state covariance is not positive definite"
    );
    // The healthy lanes go on exactly as if lane 2 had never been there.
    let mut g = fast_at::<16, 4>(dt, &x, &p).unwrap();
    g.step(&z);
    for _ in 0..50 {
        let a = f.step(&z);
        g.step(&z);
        assert!(a.error(0, 0).is_none());
    }
    assert_eq!(f.state(0), g.state(0));
    assert_eq!(f.covariance(3), g.covariance(3));
}

#[test]
fn a_lane_whose_update_is_not_finite_is_flagged_alone() {
    let dt = 0.01;
    let (x, p, _) = start::<28>(0);
    let mut f = fast_at::<28, 4>(dt, &x, &p).unwrap();
    let mut g = fast_at::<28, 4>(dt, &x, &p).unwrap();
    let good = [0.0, 0.0, -9.8, 0.0, 0.0, 0.0];
    let mut z = [good; 4];
    z[1][2] = f64::NAN;
    z[3][4] = f64::INFINITY;
    let st = f.step(&z);
    g.step(&[good; 4]);
    for j in [1, 3] {
        assert_eq!(
            st.error(j, 1)
                .expect("a non-finite sample fails its lane")
                .to_string(),
            "update at step 1: the updated state is not finite"
        );
    }
    for j in [0, 2] {
        assert!(st.error(j, 1).is_none());
        assert_eq!(f.state(j), g.state(j));
        assert_eq!(f.covariance(j), g.covariance(j));
    }
}

#[test]
fn unsupported_configurations_are_refused() {
    let dt = 0.01;
    let (x, p, _) = start::<16>(0);
    let mut heun = process();
    heun.integrator = Integrator::Heun;
    assert!(
        FastUkf::<16, 4>::new(
            &heun,
            &meas(dt),
            merwe::<16>().symmetric_weights(),
            dt,
            &x,
            &p
        )
        .is_none()
    );
    let simplex = sins_ukf::SphericalSimplex { w0: 0.0 }
        .sigma_set::<16>()
        .unwrap();
    assert!(simplex.symmetric_weights().is_none());
    let (x7, p7) = (SVector::<f64, 7>::zeros(), SMatrix::<f64, 7, 7>::identity());
    assert!(fast_at::<7, 4>(dt, &x7, &p7).is_none());
}
