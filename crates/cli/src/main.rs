//! `sins`: the command line over the experiment crate.
//!
//! Exit status: 0 success; 2 bad usage or invalid input (scenario, CSV);
//! 1 anything else (e.g. every realisation diverged, a file could not be
//! written).

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use sins_experiment::{Observer, RunOptions, Scenario, output, run};

#[derive(Parser)]
#[command(
    name = "sins",
    version,
    about = "Strapdown inertial navigation with sigma-point Kalman filtering: Monte Carlo runs of TOML scenarios"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run the scenario's Monte Carlo; write DIR/summary.json and DIR/rms.csv.
    Run {
        /// The scenario file.
        scenario: PathBuf,
        /// Output directory (default: the current directory).
        #[arg(long, default_value = ".")]
        out: PathBuf,
        /// Realisations (overrides the file).
        #[arg(long)]
        runs: Option<u64>,
        /// Seed (overrides the file).
        #[arg(long)]
        seed: Option<u64>,
        /// Worker threads, 0 for all cores (overrides the file).
        #[arg(long)]
        threads: Option<u64>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Parse and validate the scenario; print it fully resolved as TOML.
    Check {
        /// The scenario file.
        scenario: PathBuf,
    },
}

struct Bar(ProgressBar);
impl Observer for Bar {
    fn realisation_done(&self, _index: u64, done: u64, _total: u64) {
        self.0.set_position(done);
    }
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    match cli.command {
        Command::Check { scenario } => match Scenario::from_file(&scenario) {
            Ok(sc) => {
                for w in &sc.warnings {
                    eprintln!("warning: {w}");
                }
                print!("{}", sc.spec.to_toml());
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::from(2)
            }
        },
        Command::Run {
            scenario,
            out,
            runs,
            seed,
            threads,
            quiet,
        } => {
            let sc = match Scenario::from_file(&scenario) {
                Ok(sc) => sc,
                Err(e) => {
                    eprintln!("error: {e}");
                    return ExitCode::from(2);
                }
            };
            for w in &sc.warnings {
                eprintln!("warning: {w}");
            }
            let opts = RunOptions {
                runs,
                seed,
                threads,
            };
            let total = runs.unwrap_or(sc.spec.runs);
            let bar = if quiet || !std::io::stderr().is_terminal() {
                ProgressBar::hidden()
            } else {
                let b = ProgressBar::new(total);
                b.set_style(
                    ProgressStyle::with_template(
                        "{msg} [{bar:40}] {pos}/{len} realisations, {elapsed}",
                    )
                    .expect("valid template")
                    .progress_chars("=> "),
                );
                b.set_message(sc.name().to_owned());
                b
            };
            let observer = Bar(bar);
            let result = run(&sc, opts, &observer);
            observer.0.finish_and_clear();
            let mc = match result {
                Ok(mc) => mc,
                Err(e) => {
                    eprintln!("error: {e}");
                    return ExitCode::FAILURE;
                }
            };
            for d in &mc.diverged {
                eprintln!(
                    "realisation {} diverged at step {}: {}",
                    d.index, d.step, d.reason
                );
            }
            if let Err(e) = output::write_run(&out, &sc, &mc) {
                eprintln!("error: {e}");
                return ExitCode::FAILURE;
            }
            let last = mc.rows.last().expect("rows");
            println!(
                "{}: {} runs ({} diverged), final t = {} s: RMS position {:.4} m, velocity {:.4} m/s, attitude {:.4} deg, NEES(pos) {:.3} [95 %: {:.3}, {:.3}]; filter wall {:.3} s on {} threads ({:.0} ns per realisation-step)",
                sc.name(),
                mc.runs,
                mc.diverged.len(),
                last.t,
                last.rms_pos,
                last.rms_vel,
                last.rms_att_deg,
                last.nees_pos,
                mc.nees_pos_bounds.0,
                mc.nees_pos_bounds.1,
                mc.filter_wall_s,
                mc.threads,
                mc.ns_per_step()
            );
            ExitCode::SUCCESS
        }
    }
}
