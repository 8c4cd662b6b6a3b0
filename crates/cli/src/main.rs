//! `sins`: the command line over the experiment crate.
//!
//! Exit status: 0 success; 2 bad usage or invalid input (scenario, CSV);
//! 1 anything else (e.g. every realisation diverged, statistics that stop
//! being finite, a file could not be written); 3 `run --fail-inconsistent`
//! with a NEES outside its band for most of the run; 130 / 143 stopped by
//! `SIGINT` / `SIGTERM` (nothing written, the previous result kept).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use sins_experiment::{Scenario, realdata};

mod args;
mod calibrate;
mod common;
mod logs;
mod montecarlo;
mod plot;
mod sensors;
mod sweep;

use args::{Cli, Command, SweepCommand, Workers};
use common::{done, install_signal_handlers, overrides};
use logs::{AlignArgs, align_cmd, navigate_cmd, simulate_cmd};
use plot::plot_cmd;
use sensors::{allan_cmd, sensors_cmd};

fn main() -> ExitCode {
    install_signal_handlers();
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    match cli.command {
        Command::Simulate {
            scenario,
            out,
            seed,
            realization,
            set,
        } => done(simulate_cmd(&scenario, &out, seed, realization, &set)),
        Command::Navigate {
            scenario,
            imu,
            truth,
            out,
            rate,
            smooth,
            isa,
            set,
        } => done(navigate_cmd(
            &scenario,
            imu.as_deref(),
            truth.as_deref(),
            &out,
            realdata::aided::AidedOptions {
                rate_imu: rate == "imu",
                smooth,
            },
            isa,
            &set,
        )),
        c @ Command::Align { .. } => done(align(c)),
        Command::Calibrate {
            scenario,
            key,
            values,
            by,
            out,
            set,
            threads,
        } => done(calibrate::calibrate_cmd(&calibrate::CalibrateArgs {
            threads,
            scenario: &scenario,
            key: &key,
            values: &values,
            by: &by,
            out: &out,
            set: &set,
        })),
        Command::Allan { imu, out } => done(allan_cmd(&imu, &out)),
        Command::Sensors { name } => done(sensors_cmd(name.as_deref())),
        Command::Plot { dir, out } => done(plot_cmd(&dir, out.as_deref().unwrap_or(&dir))),
        Command::Check {
            scenario,
            explain,
            set,
        } => check_cmd(&scenario, explain, &set),
        c @ Command::Run { .. } => run(c),
        Command::Merge {
            dirs,
            out,
            fail_inconsistent,
        } => montecarlo::merge_cmd(&dirs, &out, fail_inconsistent),
        Command::Sweep { command } => sweep(command),
    }
}

/// `sins align`.
fn align(c: Command) -> Result<(), ExitCode> {
    let Command::Align {
        imu,
        lat_deg,
        lon_deg,
        h_m,
        out,
        timetag,
        from,
        to,
        mount_rpy_deg,
        sensor,
        max_yaw_sigma_deg,
    } = c
    else {
        unreachable!("align() is called with Command::Align")
    };
    align_cmd(&AlignArgs {
        imu: &imu,
        lat_deg,
        lon_deg,
        h_m,
        out: &out,
        timetag: timetag.as_deref(),
        from,
        to,
        mount_rpy_deg: mount_rpy_deg.as_deref(),
        sensor: &sensor,
        max_yaw_sigma_deg,
    })
}

/// `sins run`.
fn run(c: Command) -> ExitCode {
    let Command::Run {
        scenario,
        out,
        runs,
        seed,
        workers: Workers {
            threads,
            quiet,
            isa,
        },
        fail_inconsistent,
        set,
        shard,
    } = c
    else {
        unreachable!("run() is called with Command::Run")
    };
    montecarlo::run_cmd(montecarlo::RunArgs {
        scenario,
        out: out.unwrap_or_else(|| {
            eprintln!(
                "note: no --out given: the result goes into the current directory \
                     (give --out DIR to choose one)"
            );
            PathBuf::from(".")
        }),
        runs,
        seed,
        threads,
        quiet,
        isa,
        fail_inconsistent,
        set,
        shard,
    })
}

/// `sins sweep plan | run | collect`.
fn sweep(command: SweepCommand) -> ExitCode {
    match command {
        SweepCommand::Plan { sweep } => sweep::sweep_plan(&sweep),
        SweepCommand::Run {
            sweep,
            task,
            out,
            workers:
                Workers {
                    threads,
                    quiet,
                    isa,
                },
        } => sweep::sweep_run(&sweep, task, &out, threads, quiet, isa),
        SweepCommand::Collect { sweep, out } => sweep::sweep_collect(&sweep, &out),
    }
}

/// `sins check`: validates a scenario and prints it resolved (or, with
/// `--explain`, where each value came from) and the size of its job.
fn check_cmd(scenario: &std::path::Path, explain: bool, set: &[String]) -> ExitCode {
    let o = match overrides(set) {
        Ok(o) => o,
        Err(code) => return code,
    };
    match Scenario::explain(scenario, &o) {
        Ok((sc, explained)) => {
            for w in sc.warnings() {
                eprintln!("warning: {w}");
            }
            if explain {
                print!("{explained}");
            } else {
                print!("{}", sc.spec().to_toml());
            }
            if let Some(earth) = sc.earth()
                && let Some(imu) = &earth.log.imu
            {
                let gnss = earth
                    .log
                    .gnss
                    .as_ref()
                    .map_or("no GNSS log".to_owned(), |g| {
                        format!("GNSS {}", g.display())
                    });
                eprintln!(
                    "{}: a scenario for recorded logs (IMU {}, {gnss}), for `sins navigate`; \
                     no Monte Carlo job",
                    sc.name(),
                    imu.display()
                );
                return ExitCode::SUCCESS;
            }
            let threads = sins_experiment::worker_threads(sc.threads());
            eprintln!(
                "{}: {} steps per realisation × {} realisations = {:.3e} realisation-steps \
             (limits.max_work = {:.3e}); run needs at most about {:.0} MiB on {threads} \
             thread(s), whatever the number of realisations",
                sc.name(),
                sc.steps(),
                sc.runs(),
                sc.work(),
                sc.spec().limits.max_work,
                sc.run_memory(threads as u64) / 1_048_576.0
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
