//! Runs the fast paper-mode step in a loop (for profilers):
//! `cargo run --release -p sins-strapdown --example fast_loop -- 28 8 200000`.
use sins_strapdown::paper::batch::FastUkf;
use sins_ukf::{MerweScaled, SigmaScheme};

#[path = "../tests/support/mod.rs"]
mod support;

fn run<const N: usize, const L: usize>(steps: u64) {
    let dt = 0.001;
    let (pr, m) = (support::process(), support::meas(dt));
    let (x, p) = (support::level_start::<N>(), support::p0::<N>());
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
        (16, 2) => run::<16, 2>(steps),
        (28, 1) => run::<28, 1>(steps),
        (28, 2) => run::<28, 2>(steps),
        (28, 4) => run::<28, 4>(steps),
        (28, 8) => run::<28, 8>(steps),
        _ => {
            eprintln!(
                "fast_loop N L STEPS: N is 16 or 28, L is 1, 2, 4 or 8 (got N = {n}, L = {l})"
            );
            std::process::exit(2);
        }
    }
}
