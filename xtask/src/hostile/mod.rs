//! `cargo xtask hostile`: the `sins` binary against hostile input and
//! faults, counted.
//!
//! Every trial runs the release binary as a separate process under a 2 GiB
//! address-space limit (`ulimit -v`), with a time limit, and is classified:
//!
//! - **panic**: exit 101 or a panic message;
//! - **abort**: killed by `SIGABRT`, or an allocation failure (what a
//!   request for more than 2 GiB becomes under the limit);
//! - **hang**: still running at its time limit;
//! - **wrong exit**: exit 0 with non-finite statistics or an empty result,
//!   or exit 0 where the trial must fail;
//! - **valid rejected**: a non-zero exit where the input is valid;
//! - **partial**: after a failure the output directory is not exactly as it
//!   was (the previous result is pre-populated), or after a success it is
//!   not a complete result or holds leftovers.
//!
//! Families: every value of every mode's resolved scenario replaced by
//! extreme, non-finite and wrongly typed ones (`check`, then `run` or
//! `navigate` when accepted); command-line arguments; paper-mode, Earth-mode
//! and the real drive's logs with structured mutations (and valid variants
//! that must be accepted); faults — `SIGINT`/`SIGTERM`/`SIGKILL` at several
//! moments, a file-size limit, outputs blocked by files, directories and
//! links.

use std::collections::BTreeMap;
use std::ffi::{OsStr, OsString};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

use anyhow::{Context, Result, bail};

mod arguments;
mod faults;
mod lab;
mod logs;
mod mutate;
mod report;
mod values;

use self::lab::Lab;

/// What a trial must do.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Expect {
    /// Either, as long as it is clean.
    Any,
    /// Exit 0: the input is valid.
    Success,
    /// A non-zero exit: the input is invalid.
    Failure,
}

/// What a result directory must hold after a success.
#[derive(Clone, Copy, Debug)]
enum Product {
    /// No output directory.
    None,
    /// `rms.csv`, `summary.json`.
    Run,
    /// `nav.csv` at least.
    Nav,
    /// The aided run's five files.
    Aided,
}

struct Trial {
    family: &'static str,
    label: String,
    args: Vec<OsString>,
    out: Option<PathBuf>,
    product: Product,
    expect: Expect,
    timeout: Duration,
    /// Send this signal after this delay.
    kill: Option<(&'static str, Duration)>,
    /// `ulimit -f` in 512-byte blocks.
    fsize: Option<u64>,
}

impl Trial {
    fn new(family: &'static str, label: impl Into<String>, args: Vec<OsString>) -> Self {
        Self {
            family,
            label: label.into(),
            args,
            out: None,
            product: Product::None,
            expect: Expect::Any,
            timeout: Duration::from_secs(60),
            kill: None,
            fsize: None,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Verdict {
    Clean,
    Panic,
    Abort,
    Hang,
    WrongExit,
    ValidRejected,
    Partial,
}

impl Verdict {
    fn name(self) -> &'static str {
        match self {
            Self::Clean => "clean",
            Self::Panic => "panic",
            Self::Abort => "abort",
            Self::Hang => "hang",
            Self::WrongExit => "wrong exit",
            Self::ValidRejected => "valid rejected",
            Self::Partial => "partial",
        }
    }
}

struct Record {
    family: &'static str,
    label: String,
    verdict: Verdict,
    exit: String,
    detail: String,
}

/// What every family needs: the binary, the scratch directory, and the
/// baselines' scenarios and logs.
struct Setup {
    root: PathBuf,
    bin: PathBuf,
    scratch: PathBuf,
    configs: PathBuf,
    /// Short scenarios of paper mode and Earth mode, and the real drive's.
    paper: PathBuf,
    earth: PathBuf,
    drive: PathBuf,
    /// `sins simulate` of `paper` and of `earth`.
    paper_logs: PathBuf,
    earth_logs: PathBuf,
    /// Every `step`-th scenario value is tried (7 with `--quick`).
    step: usize,
    quick: bool,
}

fn os(v: &[&str]) -> Vec<OsString> {
    v.iter().map(OsString::from).collect()
}

fn p(path: &Path) -> OsString {
    path.as_os_str().to_owned()
}

/// Writes `text` to `dir/name`.
fn file(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, bytes).expect("scratch is writable");
    path
}

/// Runs the trials and writes `hostile.csv` and `README.md` to `out`.
pub fn hostile(root: &Path, report: &Path, quick: bool) -> Result<()> {
    let status = Command::new(env!("CARGO"))
        .args(["build", "--release", "-p", "sins-cli", "--quiet"])
        .current_dir(root)
        .status()
        .context("building the release sins")?;
    if !status.success() {
        bail!("cargo build --release -p sins-cli failed");
    }
    let bin = root.join("target/release/sins");
    let scratch = std::env::temp_dir().join(format!("sins-hostile-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&scratch);
    std::fs::create_dir_all(&scratch)?;
    let mut lab = Lab {
        bin: bin.clone(),
        scratch: scratch.clone(),
        records: Vec::new(),
        previous: BTreeMap::new(),
    };
    let cx = baselines(root, bin, scratch, quick, &mut lab)?;
    values::scenario_values(&mut lab, &cx)?;
    arguments::arguments(&mut lab, &cx);
    logs::logs(&mut lab, &cx)?;
    faults::faults(&mut lab, &cx)?;
    let bad = report::write(&lab.records, quick, report)?;
    let _ = std::fs::remove_dir_all(&cx.scratch);
    if bad > 0 {
        bail!(
            "{bad} invocations were not clean (see {})",
            report.join("hostile.csv").display()
        );
    }
    Ok(())
}

/// Short scenarios of each mode, their results and logs; the results are
/// what a failing command must leave in place.
fn baselines(
    root: &Path,
    bin: PathBuf,
    scratch: PathBuf,
    quick: bool,
    lab: &mut Lab,
) -> Result<Setup> {
    let configs = root.join("configs");
    let o = |n: &str| scratch.join(n);
    let step = if quick { 7 } else { 1 };
    // Baselines: short scenarios of each mode, their results and logs.
    let paper = file(
        &scratch,
        "paper.toml",
        format!(
            "base = {:?}\nduration_s = 2.0\nruns = 2\nthreads = 1\n",
            configs.join("paper/fig2.toml")
        )
        .as_bytes(),
    );
    let earth = file(
        &scratch,
        "earth.toml",
        format!(
            "base = {:?}\nduration_s = 2.0\nruns = 2\nthreads = 1\n",
            configs.join("examples/coning-wgs84.toml")
        )
        .as_bytes(),
    );
    let drive = configs.join("real/drive_0708.toml");
    let must = |parts: &[&dyn AsRef<OsStr>]| -> Result<()> {
        let args: Vec<&OsStr> = parts.iter().map(|a| a.as_ref()).collect();
        let s = Command::new(&bin)
            .args(&args)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()?;
        if !s.success() {
            bail!("baseline `sins {args:?}` failed");
        }
        Ok(())
    };
    let base_run = o("base-run");
    must(&[&"run", &paper, &"--quiet", &"--out", &base_run])?;
    let paper_logs = o("paper-logs");
    must(&[&"simulate", &paper, &"--out", &paper_logs])?;
    let earth_logs = o("earth-logs");
    must(&[&"simulate", &earth, &"--out", &earth_logs])?;
    let base_nav = o("base-nav");
    let imu = paper_logs.join("imu.csv");
    must(&[&"navigate", &paper, &"--imu", &imu, &"--out", &base_nav])?;
    let base_aided = o("base-aided");
    must(&[&"navigate", &drive, &"--out", &base_aided])?;
    lab.previous.insert("run", base_run.clone());
    lab.previous.insert("nav", base_nav.clone());
    lab.previous.insert("aided", base_aided.clone());
    Ok(Setup {
        root: root.to_owned(),
        bin,
        scratch: scratch.clone(),
        configs,
        paper,
        earth,
        drive,
        paper_logs,
        earth_logs,
        step,
        quick,
    })
}
