//! Workspace tasks, run as `cargo xtask <task>` (alias in `.cargo/config.toml`).

mod hostile;
mod paper;
mod publish;
mod realdata;

use std::path::PathBuf;
use std::process::ExitCode;

const HELP: &str = "\
cargo xtask <task>

Tasks:
  reproduce-paper [--quick] [--out DIR] [--check] [--force]
      Run the scenarios of configs/paper/ in-process, draw the figures (PNG
      and SVG) and write results.json and the report README.md to DIR
      (default docs/reproduction/; with --quick, docs/reproduction/quick/).
      The run goes to target/reproduction[-quick]/ first; DIR is rewritten
      only when a number or the report's text changed (timings aside) or
      with --force, so that a rerun leaves the tree clean.
      --quick: fewer realisations and rates (about 9 s on two cores; the
               whole run about two minutes).
      --check: rerun the quick version and fail if the committed
               docs/reproduction/quick/results.json is stale.
  real-data [--out DIR] [--check] [--force] [--select]
      Run every filter of configs/real/manifest.toml on every outage schedule
      of it over the real drive data/drive_0708; draw the figures and write
      results.json and the report README.md to DIR (default
      docs/real-data/drive_0708/). About ten seconds. Through
      target/real-data/ and into DIR as for reproduce-paper.
      --check: rerun it and fail if the committed results.json is stale.
      --select: instead, rerun the choice of the settings chosen by scores
               (every combination of [selection] of the manifest on its
               tuning schedule, and the rule there) and write selection.md
               beside the report. About ten seconds.
  hostile [--quick] [--out DIR]
      Run the release sins against hostile input and faults (every scenario
      value replaced by extreme ones, mutated logs, bad arguments, signals,
      a file-size limit, blocked outputs), each under a 2 GiB memory limit
      and a time limit; count panics, aborts, hangs, wrong exit codes, valid
      inputs rejected and partial results; write hostile.csv and README.md to
      DIR (default target/hostile). Fails if any invocation is not clean.
      About three minutes on two cores (--quick: about a seventh of the trials).
  help
      Print this help.
";

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        None | Some("help" | "-h" | "--help") => {
            print!("{HELP}");
            ExitCode::SUCCESS
        }
        Some("reproduce-paper") => {
            let mut quick = false;
            let mut check = false;
            let mut force = false;
            let mut out: Option<PathBuf> = None;
            let mut it = args[1..].iter();
            while let Some(a) = it.next() {
                match a.as_str() {
                    "--quick" => quick = true,
                    "--check" => check = true,
                    "--force" => force = true,
                    "--out" => match it.next() {
                        Some(d) => out = Some(PathBuf::from(d)),
                        None => {
                            eprintln!("--out needs a directory\n\n{HELP}");
                            return ExitCode::from(2);
                        }
                    },
                    other => {
                        eprintln!("unknown argument `{other}`\n\n{HELP}");
                        return ExitCode::from(2);
                    }
                }
            }
            let root = workspace_root();
            let result = if check {
                paper::check(&root)
            } else {
                let default = if quick {
                    root.join("docs/reproduction/quick")
                } else {
                    root.join("docs/reproduction")
                };
                let scratch = root.join("target").join(if quick {
                    "reproduction-quick"
                } else {
                    "reproduction"
                });
                let _ = std::fs::remove_dir_all(&scratch);
                paper::reproduce(&root, &scratch, quick).and_then(|results| {
                    publish::publish(&scratch, &out.unwrap_or(default), &results, force)
                })
            };
            match result {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("error: {e:#}");
                    ExitCode::FAILURE
                }
            }
        }
        Some("real-data") => {
            let mut check = false;
            let mut force = false;
            let mut selecting = false;
            let mut out: Option<PathBuf> = None;
            let mut it = args[1..].iter();
            while let Some(a) = it.next() {
                match a.as_str() {
                    "--check" => check = true,
                    "--select" => selecting = true,
                    "--force" => force = true,
                    "--out" => match it.next() {
                        Some(d) => out = Some(PathBuf::from(d)),
                        None => {
                            eprintln!("--out needs a directory\n\n{HELP}");
                            return ExitCode::from(2);
                        }
                    },
                    other => {
                        eprintln!("unknown argument `{other}`\n\n{HELP}");
                        return ExitCode::from(2);
                    }
                }
            }
            let root = workspace_root();
            let result = if selecting {
                realdata::select(&root)
            } else if check {
                realdata::check(&root)
            } else {
                let scratch = root.join("target/real-data");
                let _ = std::fs::remove_dir_all(&scratch);
                let out = out.unwrap_or_else(|| realdata::default_out(&root));
                realdata::real_data(&root, Some(&scratch))
                    .and_then(|results| publish::publish(&scratch, &out, &results, force))
            };
            match result {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("error: {e:#}");
                    ExitCode::FAILURE
                }
            }
        }
        Some("hostile") => {
            let mut quick = false;
            let mut out: Option<PathBuf> = None;
            let mut it = args[1..].iter();
            while let Some(a) = it.next() {
                match a.as_str() {
                    "--quick" => quick = true,
                    "--out" => match it.next() {
                        Some(d) => out = Some(PathBuf::from(d)),
                        None => {
                            eprintln!("--out needs a directory\n\n{HELP}");
                            return ExitCode::from(2);
                        }
                    },
                    other => {
                        eprintln!("unknown argument `{other}`\n\n{HELP}");
                        return ExitCode::from(2);
                    }
                }
            }
            let root = workspace_root();
            let out = out.unwrap_or_else(|| root.join("target/hostile"));
            match hostile::hostile(&root, &out, quick) {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("error: {e:#}");
                    ExitCode::FAILURE
                }
            }
        }
        Some(other) => {
            eprintln!("unknown task `{other}`\n\n{HELP}");
            ExitCode::from(2)
        }
    }
}

fn workspace_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask lives in the workspace")
        .to_owned()
}
