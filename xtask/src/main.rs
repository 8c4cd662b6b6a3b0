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

/// A task's flags: the boolean ones it accepts, and `--out DIR`.
#[derive(Default)]
struct Flags {
    set: Vec<&'static str>,
    out: Option<PathBuf>,
}

impl Flags {
    fn has(&self, flag: &str) -> bool {
        self.set.contains(&flag)
    }
}

/// Parses `args` against the boolean flags `known` and `--out DIR`; the
/// message on a mistake.
fn parse(args: &[String], known: &[&'static str]) -> Result<Flags, String> {
    let mut f = Flags::default();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        if a == "--out" {
            let d = it.next().ok_or("--out needs a directory")?;
            f.out = Some(PathBuf::from(d));
        } else if let Some(k) = known.iter().find(|k| **k == a) {
            f.set.push(k);
        } else {
            return Err(format!("unknown argument `{a}`"));
        }
    }
    Ok(f)
}

fn reproduce_paper(f: &Flags) -> anyhow::Result<()> {
    let root = workspace_root();
    let quick = f.has("--quick");
    if f.has("--check") {
        return paper::check(&root);
    }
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
    let results = paper::reproduce(&root, &scratch, quick)?;
    let out = f.out.clone().unwrap_or(default);
    publish::publish(&scratch, &out, &results, f.has("--force"))
}

fn real_data(f: &Flags) -> anyhow::Result<()> {
    let root = workspace_root();
    if f.has("--select") {
        return realdata::select(&root);
    }
    if f.has("--check") {
        return realdata::check(&root);
    }
    let scratch = root.join("target/real-data");
    let _ = std::fs::remove_dir_all(&scratch);
    let out = f
        .out
        .clone()
        .unwrap_or_else(|| realdata::default_out(&root));
    let results = realdata::real_data(&root, Some(&scratch))?;
    publish::publish(&scratch, &out, &results, f.has("--force"))
}

fn hostile_task(f: &Flags) -> anyhow::Result<()> {
    let root = workspace_root();
    let out = f.out.clone().unwrap_or_else(|| root.join("target/hostile"));
    hostile::hostile(&root, &out, f.has("--quick"))
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    type Task = fn(&Flags) -> anyhow::Result<()>;
    let (task, known): (Task, &[&'static str]) = match args.first().map(String::as_str) {
        None | Some("help" | "-h" | "--help") => {
            print!("{HELP}");
            return ExitCode::SUCCESS;
        }
        Some("reproduce-paper") => (reproduce_paper, &["--quick", "--check", "--force"]),
        Some("real-data") => (real_data, &["--check", "--force", "--select"]),
        Some("hostile") => (hostile_task, &["--quick"]),
        Some(other) => {
            eprintln!("unknown task `{other}`\n\n{HELP}");
            return ExitCode::from(2);
        }
    };
    let flags = match parse(&args[1..], known) {
        Ok(f) => f,
        Err(e) => {
            eprintln!("{e}\n\n{HELP}");
            return ExitCode::from(2);
        }
    };
    match task(&flags) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn workspace_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask lives in the workspace")
        .to_owned()
}
