//! Runs the fast paper-mode step in a loop (for profilers):
//! `cargo run --release -p sins-strapdown --example fast_loop -- 28 8 200000`.
use nalgebra::{SMatrix, SVector, Vector3};
use sins_strapdown::fast::FastUkf;
use sins_strapdown::{GRAVITY_NED, ImuMeasurement, Integrator, ProcessNoise, StrapdownProcess};
use sins_ukf::{MerweScaled, SigmaScheme};

fn run<const N: usize, const L: usize>(steps: u64) {
    let dt = 0.001;
    let pr = StrapdownProcess {
        integrator: Integrator::Paper,
        gravity: GRAVITY_NED,
        noise: ProcessNoise {
            r: 0.0,
            v: 0.0,
            q: 1e-12,
            a: 1e-2,
            w: 1e-4,
            sa: 0.0,
            sw: 0.0,
            ba: 0.0,
            bw: 0.0,
        },
    };
    let m = ImuMeasurement::from_densities(&Vector3::repeat(0.0026), &Vector3::repeat(8.7e-4), dt);
    let mut x = SVector::<f64, N>::zeros();
    x[6] = 1.0;
    x[12] = -9.80665;
    let sd = [0.01, 0.01, 1e-4, 0.05, 1e-3, 3e-3, 5e-3, 0.03, 1e-3];
    let len = [3, 3, 4, 3, 3, 3, 3, 3, 3];
    let d: Vec<f64> = sd
        .iter()
        .zip(len)
        .flat_map(|(s, n)| std::iter::repeat_n(s * s, n))
        .collect();
    let p = if std::env::var("IDENTITY_P0").is_ok() {
        SMatrix::<f64, N, N>::identity() * 1e-4
    } else {
        SMatrix::from_diagonal(&SVector::from_fn(|i, _| d[i]))
    };
    let w = MerweScaled::default()
        .sigma_set::<N>()
        .unwrap()
        .symmetric_weights();
    let mut f = FastUkf::<N, L>::new(&pr, &m, w, dt, &x, &p).unwrap();
    let t = std::time::Instant::now();
    let mut bad = 0;
    for k in 0..steps {
        let s = (k % 7) as f64 * 0.01;
        let st = f.step(&[[20.0 + s, s, -9.8, 1e-3, s * 0.1, 2e-3]; L]);
        bad += usize::from(st.error(0, k).is_some());
    }
    let el = t.elapsed().as_secs_f64();
    let c = f.covariance(0);
    let sub = c.iter().filter(|v| v.is_subnormal()).count();
    let zero = c.iter().filter(|v| **v == 0.0).count();
    let tiny = c.iter().filter(|v| v.abs() < 1e-200 && **v != 0.0).count();
    eprintln!("P entries: {sub} subnormal, {tiny} below 1e-200, {zero} zero");
    println!(
        "n={N} L={L} isa={}: {:.1} ns per realisation-step (bad {bad})",
        f.isa().name(),
        el * 1e9 / (steps as f64 * L as f64)
    );
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let n: usize = a.get(1).map_or(28, |s| s.parse().unwrap());
    let l: usize = a.get(2).map_or(8, |s| s.parse().unwrap());
    let steps: u64 = a.get(3).map_or(100_000, |s| s.parse().unwrap());
    match (n, l) {
        (16, 1) => run::<16, 1>(steps),
        (16, 4) => run::<16, 4>(steps),
        (16, 8) => run::<16, 8>(steps),
        (28, 1) => run::<28, 1>(steps),
        (28, 4) => run::<28, 4>(steps),
        _ => run::<28, 8>(steps),
    }
}
