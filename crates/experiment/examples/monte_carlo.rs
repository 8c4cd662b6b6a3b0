//! A Monte Carlo from a scenario written in code: the paper's 16-state
//! filter with the ADIS16354, 40 realisations of 2 s, the statistics at
//! the end and each realisation's final error through an observer — what
//! `sins run` does, as a library.
//!
//! ```sh
//! cargo run --release -p sins-experiment --example monte_carlo
//! ```

use std::path::Path;
use std::sync::Mutex;

use sins_experiment::{Observer, RunOptions, Scenario, run};

/// Collects the final errors (called in realisation order).
struct Finals(Mutex<Vec<(u64, f64)>>);

impl Observer for Finals {
    fn final_error(&self, index: u64, horizontal_m: f64, _position_m: f64) {
        self.0
            .lock()
            .expect("not poisoned")
            .push((index, horizontal_m));
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // Every key not given takes its documented default (`sins check` on a
    // file prints them all).
    let toml = r#"
        name = "example"
        dt_s = 0.01
        duration_s = 2.0
        runs = 40
        seed = 7
        [sensor]
        preset = "adis16354"
        errors = "ideal"
        [filter]
        kind = "ukf"
        states = 16
    "#;
    let sc = Scenario::from_text(toml, Path::new("example.toml"))?;
    for w in sc.warnings() {
        println!("warning: {w}");
    }
    let finals = Finals(Mutex::new(Vec::new()));
    let mc = run(&sc, RunOptions::default(), &finals)?;
    let last = mc.rows.last().expect("a row per recorded step");
    println!(
        "{} realisations ({} diverged), t = {} s: RMS position {:.3} m [95 %: {:.3}, {:.3}], \
         the filter's σ {:.3} m; attitude {:.4}° (σ {:.4}°)",
        mc.runs,
        mc.diverged.len(),
        last.t,
        last.rms_pos,
        last.rms_pos_ci95.0,
        last.rms_pos_ci95.1,
        last.sigma_pos,
        last.rms_att_deg,
        last.sigma_att_deg
    );
    let p = mc.final_percentiles;
    println!(
        "final horizontal error: CEP50 {:.3} m, CEP95 {:.3} m",
        p.cep50, p.cep95
    );
    let finals = finals.0.into_inner()?;
    let worst = finals
        .iter()
        .copied()
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .expect("realisations");
    println!(
        "{} final errors seen; the largest, {:.3} m, is realisation {} (with this scenario \
         saved as example.toml, `sins simulate example.toml --out DIR --realization {}` writes \
         its truth and IMU logs)",
        finals.len(),
        worst.1,
        worst.0,
        worst.0
    );
    Ok(())
}
