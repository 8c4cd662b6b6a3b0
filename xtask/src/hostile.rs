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
use std::ffi::OsString;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};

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

/// A directory's entries and their bytes (subdirectories by name only).
fn snapshot(dir: &Path) -> BTreeMap<String, Option<Vec<u8>>> {
    let mut m = BTreeMap::new();
    if let Ok(rd) = std::fs::read_dir(dir) {
        for e in rd.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            let bytes = if e.file_type().is_ok_and(|t| t.is_file()) {
                std::fs::read(e.path()).ok()
            } else {
                None
            };
            m.insert(name, bytes);
        }
    }
    m
}

fn leftovers(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = snapshot(dir)
        .into_keys()
        .filter(|n| n.starts_with('.'))
        .collect();
    if let (Some(parent), Some(name)) = (dir.parent(), dir.file_name()) {
        let prefix = format!(".{}.", name.to_string_lossy());
        v.extend(
            snapshot(parent)
                .into_keys()
                .filter(|n| n.starts_with(&prefix)),
        );
    }
    v
}

/// Whether a successful result is complete and finite; why not.
fn complete(dir: &Path, product: Product) -> Result<(), String> {
    let need: &[&str] = match product {
        Product::None => return Ok(()),
        Product::Run => &["rms.csv", "summary.json"],
        Product::Nav => &["nav.csv"],
        Product::Aided => &[
            "nav.csv",
            "outages.csv",
            "updates.csv",
            "states.csv",
            "summary.json",
        ],
    };
    for f in need {
        if !dir.join(f).is_file() {
            return Err(format!("{f} missing"));
        }
    }
    if let Ok(text) = std::fs::read_to_string(dir.join("summary.json"))
        && serde_json::from_str::<serde_json::Value>(&text).is_err()
    {
        return Err("summary.json does not parse".into());
    }
    if matches!(product, Product::Run) {
        let text = std::fs::read_to_string(dir.join("rms.csv")).map_err(|e| e.to_string())?;
        let mut rows = 0;
        for line in text.lines().skip(1) {
            rows += 1;
            let bad = line
                .split(',')
                .take(7)
                .any(|f| f.parse::<f64>().map_or(true, |v| !v.is_finite()));
            if bad {
                return Err(format!("rms.csv has a non-finite statistic: `{line}`"));
            }
        }
        if rows == 0 {
            return Err("rms.csv has no rows".into());
        }
    } else {
        let text = std::fs::read_to_string(dir.join("nav.csv")).map_err(|e| e.to_string())?;
        if text.lines().count() < 3 {
            return Err("nav.csv has fewer than two rows".into());
        }
    }
    Ok(())
}

struct Lab {
    bin: PathBuf,
    scratch: PathBuf,
    records: Vec<Record>,
    /// A previous result of each kind, put in the output directory first.
    previous: BTreeMap<&'static str, PathBuf>,
}

fn copy_dir(from: &Path, to: &Path) {
    let _ = std::fs::remove_dir_all(to);
    std::fs::create_dir_all(to).expect("scratch is writable");
    if let Ok(rd) = std::fs::read_dir(from) {
        for e in rd.flatten() {
            if e.file_type().is_ok_and(|t| t.is_file()) {
                let _ = std::fs::copy(e.path(), to.join(e.file_name()));
            }
        }
    }
}

impl Lab {
    fn exec(&self, t: &Trial) -> (Option<i32>, Option<i32>, bool, String) {
        let mut script = String::from("ulimit -v 2097152; ");
        if let Some(f) = t.fsize {
            // Ignored, SIGXFSZ turns into EFBIG on the write: what a full
            // disk (ENOSPC) looks like to the program.
            let _ = write!(script, "trap '' XFSZ; ulimit -f {f}; ");
        }
        script.push_str("exec \"$0\" \"$@\"");
        let err_path = self.scratch.join("stderr.txt");
        let err = std::fs::File::create(&err_path).expect("scratch is writable");
        let mut child = Command::new("sh")
            .arg("-c")
            .arg(script)
            .arg(&self.bin)
            .args(&t.args)
            .current_dir(&self.scratch)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(err)
            .spawn()
            .expect("sh runs");
        let start = Instant::now();
        let mut signalled = false;
        let status = loop {
            if let Some(s) = child.try_wait().expect("wait") {
                break Some(s);
            }
            if let Some((sig, after)) = t.kill
                && !signalled
                && start.elapsed() >= after
            {
                let _ = Command::new("kill")
                    .args([format!("-{sig}"), child.id().to_string()])
                    .status();
                signalled = true;
            }
            if start.elapsed() > t.timeout {
                let _ = child.kill();
                let _ = child.wait();
                break None;
            }
            std::thread::sleep(Duration::from_millis(5));
        };
        let stderr = std::fs::read_to_string(&err_path).unwrap_or_default();
        match status {
            None => (None, None, true, stderr),
            Some(s) => {
                use std::os::unix::process::ExitStatusExt;
                (s.code(), s.signal(), false, stderr)
            }
        }
    }

    fn trial(&mut self, t: &Trial) -> Verdict {
        if let Some(out) = &t.out {
            let kind = match t.product {
                Product::Run => "run",
                Product::Aided => "aided",
                _ => "nav",
            };
            // Without a previous result of its kind (on purpose: a run
            // after a killed one), the directory is left as it is.
            if let Some(p) = self.previous.get(kind) {
                copy_dir(&p.clone(), out);
            }
        }
        let before = t.out.as_deref().map(snapshot);
        let (code, signal, hang, stderr) = self.exec(t);
        let exit = match (code, signal, hang) {
            (_, _, true) => "timeout".to_owned(),
            (Some(c), _, _) => c.to_string(),
            (None, Some(s), _) => format!("signal {s}"),
            _ => "?".to_owned(),
        };
        let first_line = |s: &str| {
            s.lines()
                .filter(|l| !l.starts_with("warning"))
                .take(3)
                .collect::<Vec<_>>()
                .join(" ")
                .chars()
                .take(300)
                .collect::<String>()
        };
        let mut detail = first_line(&stderr);
        let killed = signal.is_some() || t.fsize.is_some();
        let verdict = if hang {
            Verdict::Hang
        } else if code == Some(101) || stderr.contains("panicked at") {
            Verdict::Panic
        } else if signal == Some(6)
            || stderr.contains("memory allocation")
            || (signal.is_some() && t.kill.is_none() && t.fsize.is_none())
        {
            // An abort, or a signal nobody sent (a crash).
            Verdict::Abort
        } else if code == Some(0) && t.expect == Expect::Failure {
            Verdict::WrongExit
        } else if code.is_some_and(|c| c != 0) && t.expect == Expect::Success {
            Verdict::ValidRejected
        } else if !matches!(code, Some(0 | 1 | 2 | 3 | 130 | 143) | None) {
            Verdict::WrongExit
        } else {
            match (&t.out, before) {
                (Some(out), Some(_)) if code == Some(0) => {
                    let left = leftovers(out);
                    match complete(out, t.product) {
                        Err(why) if why.contains("non-finite") || why.contains("fewer") => {
                            detail = why;
                            Verdict::WrongExit
                        }
                        Err(why) => {
                            detail = why;
                            Verdict::Partial
                        }
                        Ok(()) if !left.is_empty() => {
                            detail = format!("leftovers {left:?}");
                            Verdict::Partial
                        }
                        Ok(()) => Verdict::Clean,
                    }
                }
                (Some(out), Some(before)) => {
                    let mut after = snapshot(out);
                    if killed {
                        // A killed process may leave its private staging
                        // directory: the next command removes it (checked
                        // by the fault family); the visible files must not
                        // have changed.
                        after.retain(|k, _| !k.starts_with('.'));
                    }
                    if after == before {
                        Verdict::Clean
                    } else {
                        detail = format!(
                            "the output changed after a failure: {:?} → {:?}",
                            before.keys().collect::<Vec<_>>(),
                            after.keys().collect::<Vec<_>>()
                        );
                        Verdict::Partial
                    }
                }
                _ => Verdict::Clean,
            }
        };
        self.records.push(Record {
            family: t.family,
            label: t.label.clone(),
            verdict,
            exit,
            detail,
        });
        verdict
    }
}

/// splitmix64: the trials' fixed pseudo-random choices.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

const TOKENS: &[&str] = &[
    "nan",
    "inf",
    "-inf",
    "1e308",
    "-1.7e308",
    "1e-320",
    "",
    ",",
    "\n",
    "\r\n",
    "\0",
    "#",
    "99999999999999999999999",
    "é",
    "1,2,3,4,5,6,7,8,9,10,11,12,13,14",
];

/// One to three structured changes to a file's bytes.
fn mutate(b: &[u8], rng: &mut Rng) -> (Vec<u8>, String) {
    let mut b = b.to_vec();
    let mut what = Vec::new();
    for _ in 0..=rng.below(3) {
        let len = b.len();
        let at = rng.below(len + 1);
        match rng.below(5) {
            0 => {
                b.truncate(at);
                what.push(format!("cut at {at}"));
            }
            1 if len > 0 => {
                let v = (rng.next() & 0xff) as u8;
                b[at.min(len - 1)] = v;
                what.push(format!("byte {at} = {v}"));
            }
            2 => {
                let t = TOKENS[rng.below(TOKENS.len())];
                b.splice(at..at, t.bytes());
                what.push(format!("insert {t:?} at {at}"));
            }
            3 => {
                let n = rng.below(64);
                let e = (at + n).min(len);
                b.drain(at..e);
                what.push(format!("delete {at}..{e}"));
            }
            _ => {
                // Repeat the line holding `at` (a repeated time stamp).
                let s = b[..at]
                    .iter()
                    .rposition(|c| *c == b'\n')
                    .map_or(0, |i| i + 1);
                let e = b[at..]
                    .iter()
                    .position(|c| *c == b'\n')
                    .map_or(len, |i| at + i + 1);
                let line = b[s..e].to_vec();
                b.splice(e..e, line);
                what.push(format!("repeat the line at {at}"));
            }
        }
    }
    (b, what.join("; "))
}

fn os(v: &[&str]) -> Vec<OsString> {
    v.iter().map(OsString::from).collect()
}

fn p(path: &Path) -> OsString {
    path.as_os_str().to_owned()
}

/// Every leaf of a TOML table: its dotted path (array elements as indices).
fn leaves(v: &toml::Value, path: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
    match v {
        toml::Value::Table(t) => {
            for (k, v) in t {
                path.push(k.clone());
                leaves(v, path, out);
                path.pop();
            }
        }
        toml::Value::Array(a) if a.iter().any(|x| x.is_table()) => {
            for (i, v) in a.iter().enumerate() {
                path.push(i.to_string());
                leaves(v, path, out);
                path.pop();
            }
        }
        _ => out.push(path.clone()),
    }
}

fn set(v: &mut toml::Value, path: &[String], new: toml::Value) {
    let Some((k, rest)) = path.split_first() else {
        *v = new;
        return;
    };
    let child = match v {
        toml::Value::Table(t) => t.get_mut(k),
        toml::Value::Array(a) => k.parse::<usize>().ok().and_then(|i| a.get_mut(i)),
        _ => None,
    };
    if let Some(c) = child {
        set(c, rest, new);
    }
}

fn values() -> Vec<(&'static str, toml::Value)> {
    use toml::Value as V;
    vec![
        ("0", V::Integer(0)),
        ("-1", V::Integer(-1)),
        ("1e-300", V::Float(1e-300)),
        ("1e300", V::Float(1e300)),
        ("nan", V::Float(f64::NAN)),
        ("inf", V::Float(f64::INFINITY)),
        ("-inf", V::Float(f64::NEG_INFINITY)),
        ("1e12", V::Float(1e12)),
        ("i64::MAX", V::Integer(i64::MAX)),
        ("i64::MIN", V::Integer(i64::MIN)),
        ("\"\"", V::String(String::new())),
        ("\"/dev/zero\"", V::String("/dev/zero".into())),
        ("[]", V::Array(vec![])),
        ("[1e300; 3]", V::Array(vec![V::Float(1e300); 3])),
        ("true", V::Boolean(true)),
    ]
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
    let must = |args: &[OsString]| -> Result<()> {
        let s = Command::new(&bin)
            .args(args)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()?;
        if !s.success() {
            bail!("baseline `sins {args:?}` failed");
        }
        Ok(())
    };
    let base_run = o("base-run");
    must(
        &[
            os(&["run"]),
            vec![p(&paper), "--quiet".into(), "--out".into(), p(&base_run)],
        ]
        .concat(),
    )?;
    let paper_logs = o("paper-logs");
    must(
        &[
            os(&["simulate"]),
            vec![p(&paper), "--out".into(), p(&paper_logs)],
        ]
        .concat(),
    )?;
    let earth_logs = o("earth-logs");
    must(
        &[
            os(&["simulate"]),
            vec![p(&earth), "--out".into(), p(&earth_logs)],
        ]
        .concat(),
    )?;
    let base_nav = o("base-nav");
    must(
        &[
            os(&["navigate"]),
            vec![
                p(&paper),
                "--imu".into(),
                p(&paper_logs.join("imu.csv")),
                "--out".into(),
                p(&base_nav),
            ],
        ]
        .concat(),
    )?;
    let base_aided = o("base-aided");
    must(
        &[
            os(&["navigate"]),
            vec![p(&drive), "--out".into(), p(&base_aided)],
        ]
        .concat(),
    )?;
    lab.previous.insert("run", base_run.clone());
    lab.previous.insert("nav", base_nav.clone());
    lab.previous.insert("aided", base_aided.clone());

    // 1. Every value of every mode's resolved scenario.
    for (mode, scenario, product) in [
        ("paper", &paper, Product::Run),
        ("earth", &earth, Product::Run),
        ("aided", &drive, Product::Aided),
    ] {
        let resolved = Command::new(&bin)
            .arg("check")
            .arg(scenario)
            .current_dir(root)
            .output()?;
        let text = String::from_utf8(resolved.stdout)?;
        let mut table: toml::Value = toml::Value::Table(text.parse::<toml::Table>()?);
        if mode == "aided" {
            // Absolute log paths (`check` printed them relative to the
            // directory it ran in), so the mutated copy finds them.
            let dir = root;
            if let Some(toml::Value::Table(log)) = table.get_mut("log") {
                for (k, v) in log.iter_mut() {
                    if let toml::Value::String(s) = v
                        && ["imu", "imu_timetag", "gnss", "truth"].contains(&k.as_str())
                        && !s.is_empty()
                    {
                        *s = dir.join(&*s).to_string_lossy().into_owned();
                    }
                }
            }
        }
        let mut paths = Vec::new();
        leaves(&table, &mut Vec::new(), &mut paths);
        let mut n = 0usize;
        for path in &paths {
            for (vname, v) in values() {
                n += 1;
                if !n.is_multiple_of(step) {
                    continue;
                }
                let mut t = table.clone();
                set(&mut t, path, v);
                let Ok(text) = toml::to_string(&t) else {
                    continue;
                };
                let sc = file(&scratch, &format!("{mode}-value.toml"), text.as_bytes());
                let key = path.join(".");
                let mut check = Trial::new(
                    "scenario values",
                    format!("{mode}: {key} = {vname}: check"),
                    vec!["check".into(), p(&sc)],
                );
                check.timeout = Duration::from_secs(20);
                lab.trial(&check);
                let accepted = lab.records.last().is_some_and(|r| r.exit == "0");
                if accepted {
                    let out = o("out");
                    let args = match product {
                        Product::Run => vec![
                            "run".into(),
                            p(&sc),
                            "--quiet".into(),
                            "--runs".into(),
                            "2".into(),
                            "--threads".into(),
                            "1".into(),
                            "--out".into(),
                            p(&out),
                        ],
                        _ => vec!["navigate".into(), p(&sc), "--out".into(), p(&out)],
                    };
                    let mut run = Trial::new(
                        "scenario values",
                        format!("{mode}: {key} = {vname}: run"),
                        args,
                    );
                    run.out = Some(out);
                    run.product = product;
                    run.timeout = Duration::from_secs(120);
                    lab.trial(&run);
                }
            }
        }
    }

    // 2. Command-line arguments.
    let out = o("out");
    for (label, extra, expect) in [
        ("--runs 0", vec!["--runs", "0"], Expect::Failure),
        ("--runs -1", vec!["--runs", "-1"], Expect::Failure),
        ("--runs 1e3", vec!["--runs", "1e3"], Expect::Failure),
        (
            "--runs 1000000000000",
            vec!["--runs", "1000000000000"],
            Expect::Failure,
        ),
        (
            "--runs u64::MAX",
            vec!["--runs", "18446744073709551615"],
            Expect::Failure,
        ),
        (
            "--runs 2^64",
            vec!["--runs", "18446744073709551616"],
            Expect::Failure,
        ),
        (
            "--threads 1000000",
            vec!["--threads", "1000000"],
            Expect::Any,
        ),
        (
            "--threads u64::MAX",
            vec!["--threads", "18446744073709551615"],
            Expect::Any,
        ),
        (
            "--seed u64::MAX",
            vec!["--seed", "18446744073709551615"],
            Expect::Success,
        ),
        ("--isa bogus", vec!["--isa", "bogus"], Expect::Failure),
        ("--runs 2", vec!["--runs", "2"], Expect::Success),
        ("--shard 3/3", vec!["--shard", "3/3"], Expect::Failure),
        ("--shard 0/0", vec!["--shard", "0/0"], Expect::Failure),
        (
            "--shard u64::MAX/u64::MAX",
            vec!["--shard", "18446744073709551615/18446744073709551615"],
            Expect::Failure,
        ),
        ("--shard 1", vec!["--shard", "1"], Expect::Failure),
    ] {
        let mut args = vec![
            "run".into(),
            p(&paper),
            "--quiet".into(),
            "--out".into(),
            p(&out),
        ];
        args.extend(extra.iter().map(OsString::from));
        let mut t = Trial::new("arguments", label, args);
        t.out = Some(out.clone());
        t.product = Product::Run;
        t.expect = expect;
        lab.trial(&t);
    }
    for (label, args) in [
        ("missing scenario", vec!["check", "/nonexistent.toml"]),
        ("scenario is a directory", vec!["check", "/tmp"]),
        ("scenario /dev/zero", vec!["check", "/dev/zero"]),
        ("unknown command", vec!["fly"]),
        (
            "navigate --rate bogus",
            vec!["navigate", "/dev/null", "--rate", "bogus", "--out", "x"],
        ),
        ("allan without --out", vec!["allan", "/dev/null"]),
        (
            "plot of a directory without a result",
            vec!["plot", "/nonexistent-sins-dir"],
        ),
        ("sensors of an unknown preset", vec!["sensors", "adis9999"]),
        (
            "sensors of a missing file",
            vec!["sensors", "/nonexistent/x.toml"],
        ),
        ("merge of nothing", vec!["merge", "--out", "x"]),
        (
            "merge of a directory that is not a shard",
            vec!["merge", "/tmp", "--out", "/nonexistent-sins-dir/x"],
        ),
        (
            "merge of a missing directory",
            vec!["merge", "/nonexistent-sins-dir", "--out", "x"],
        ),
        (
            "sweep plan of /dev/zero",
            vec!["sweep", "plan", "/dev/zero"],
        ),
        (
            "sweep plan of a scenario without [sweep]",
            vec!["sweep", "plan", "/dev/null"],
        ),
        (
            "sweep run --task u64::MAX",
            vec![
                "sweep",
                "run",
                "/dev/null",
                "--task",
                "18446744073709551615",
                "--out",
                "x",
            ],
        ),
        (
            "check --set without =",
            vec!["check", "/dev/null", "--set", "runs"],
        ),
        (
            "allan /dev/zero",
            vec!["allan", "/dev/zero", "--out", "/nonexistent/x"],
        ),
        (
            "align --lat-deg nan",
            vec![
                "align",
                "/dev/null",
                "--lat-deg",
                "nan",
                "--lon-deg",
                "0",
                "--h-m",
                "0",
                "--out",
                "x",
            ],
        ),
        (
            "align --lat-deg 1e308",
            vec![
                "align",
                "/dev/null",
                "--lat-deg",
                "1e308",
                "--lon-deg",
                "0",
                "--h-m",
                "0",
                "--out",
                "x",
            ],
        ),
    ] {
        let mut t = Trial::new("arguments", label, os(&args));
        t.expect = Expect::Failure;
        lab.trial(&t);
    }

    for (label, k, expect) in [
        (
            "simulate --realization u64::MAX",
            "18446744073709551615",
            Expect::Success,
        ),
        ("simulate --realization -1", "-1", Expect::Failure),
    ] {
        let out = o("sim");
        let mut t = Trial::new(
            "arguments",
            label,
            vec![
                "simulate".into(),
                p(&paper),
                "--realization".into(),
                k.into(),
                "--out".into(),
                p(&out),
            ],
        );
        t.expect = expect;
        lab.trial(&t);
    }

    // 3. Logs with structured mutations, and valid variants.
    let mut rng = Rng(2026);
    let per = if quick { 20 } else { 120 };
    let paper_imu = std::fs::read(paper_logs.join("imu.csv"))?;
    let paper_truth = std::fs::read(paper_logs.join("truth.csv"))?;
    let earth_imu = std::fs::read(earth_logs.join("imu.csv"))?;
    let earth_truth = std::fs::read(earth_logs.join("truth.csv"))?;
    let free = file(
        &scratch,
        "free.toml",
        format!("base = {:?}\n", earth.to_string_lossy()).as_bytes(),
    );
    type Case<'a> = (&'static str, &'a [u8], &'a [u8], bool);
    let cases: [Case; 4] = [
        ("paper imu", &paper_imu, &paper_truth, false),
        ("paper truth", &paper_truth, &paper_imu, true),
        ("earth imu", &earth_imu, &earth_truth, false),
        ("earth truth", &earth_truth, &earth_imu, true),
    ];
    for (name, target, other, is_truth) in cases {
        for i in 0..per {
            let (bytes, what) = mutate(target, &mut rng);
            let (imu, truth) = if is_truth {
                (
                    file(&scratch, "imu.csv", other),
                    file(&scratch, "truth.csv", &bytes),
                )
            } else {
                (
                    file(&scratch, "imu.csv", &bytes),
                    file(&scratch, "truth.csv", other),
                )
            };
            let sc = if name.starts_with("paper") {
                &paper
            } else {
                &free
            };
            let out = o("out");
            let mut t = Trial::new(
                "logs",
                format!("{name} #{i}: {what}"),
                vec![
                    "navigate".into(),
                    p(sc),
                    "--imu".into(),
                    p(&imu),
                    "--truth".into(),
                    p(&truth),
                    "--out".into(),
                    p(&out),
                ],
            );
            t.out = Some(out);
            t.product = Product::Nav;
            lab.trial(&t);
        }
    }
    // Valid variants that must be accepted.
    let text = String::from_utf8(paper_imu.clone())?;
    let crlf = text.replace('\n', "\r\n");
    let mut lines = text.lines();
    let head = lines.next().unwrap_or_default();
    let unix: String = std::iter::once(head.to_owned())
        .chain(lines.map(|l| {
            let (t, rest) = l.split_once(',').unwrap_or((l, ""));
            let t: f64 = t.parse().unwrap_or(0.0);
            format!("{},{rest}", t + 1.7e9)
        }))
        .map(|l| l + "\n")
        .collect();
    let semicolons = text.replace(',', ";");
    let quoted: String = text
        .lines()
        .map(|l| {
            let cells: Vec<String> = l.split(',').map(|c| format!("\"{c}\"")).collect();
            cells.join(",") + "\n"
        })
        .collect();
    for (label, bytes) in [
        ("CRLF line ends", crlf.into_bytes()),
        ("Unix-epoch stamps", unix.into_bytes()),
        (
            "a byte-order mark",
            [b"\xef\xbb\xbf".as_slice(), &paper_imu].concat(),
        ),
        ("semicolons", semicolons.into_bytes()),
        ("every field quoted", quoted.into_bytes()),
        (
            "a comment line",
            [b"# logged on a bench\n".as_slice(), &paper_imu].concat(),
        ),
    ] {
        let imu = file(&scratch, "valid.csv", &bytes);
        let out = o("out");
        let mut t = Trial::new(
            "logs",
            format!("valid: {label}"),
            vec![
                "navigate".into(),
                p(&paper),
                "--imu".into(),
                p(&imu),
                "--out".into(),
                p(&out),
            ],
        );
        t.out = Some(out);
        t.product = Product::Nav;
        t.expect = Expect::Success;
        lab.trial(&t);
    }
    // The real drive's GNSS and IMU logs, mutated.
    let drive_dir = root.join("data/drive_0708");
    let gnss = std::fs::read(drive_dir.join("gnss_1934_sf.pos"))?;
    let imu = std::fs::read(drive_dir.join("imu_1934.csv"))?;
    for i in 0..per / 4 {
        let (bytes, what) = mutate(&gnss, &mut rng);
        let g = file(&scratch, "gnss.pos", &bytes);
        let sc = file(
            &scratch,
            "drive.toml",
            format!(
                "base = {:?}\n[log]\ngnss = {:?}\nimu = {:?}\nimu_timetag = {:?}\n",
                drive.to_string_lossy(),
                g.to_string_lossy(),
                drive_dir.join("imu_1934.csv").to_string_lossy(),
                drive_dir.join("imu_1934.csv.tag").to_string_lossy()
            )
            .as_bytes(),
        );
        let out = o("out");
        let mut t = Trial::new(
            "logs",
            format!("drive gnss #{i}: {what}"),
            vec!["navigate".into(), p(&sc), "--out".into(), p(&out)],
        );
        t.out = Some(out);
        t.product = Product::Aided;
        lab.trial(&t);
        let (bytes, what) = mutate(&imu, &mut rng);
        let m = file(&scratch, "imu_raw.csv", &bytes);
        let out = o("out");
        let mut t = Trial::new(
            "logs",
            format!("drive imu #{i}: {what}"),
            vec![
                "navigate".into(),
                p(&drive),
                "--imu".into(),
                p(&m),
                "--out".into(),
                p(&out),
            ],
        );
        t.out = Some(out);
        t.product = Product::Aided;
        lab.trial(&t);
    }

    // 4. Faults.
    let long = file(
        &scratch,
        "long.toml",
        format!(
            "base = {:?}\nruns = 100000\n",
            configs.join("paper/fig2.toml")
        )
        .as_bytes(),
    );
    for sig in ["INT", "TERM", "KILL"] {
        for ms in [50u64, 300, 1000] {
            let out = o("out");
            let mut t = Trial::new(
                "faults",
                format!("SIG{sig} after {ms} ms of a long run"),
                vec![
                    "run".into(),
                    p(&long),
                    "--quiet".into(),
                    "--out".into(),
                    p(&out),
                ],
            );
            t.out = Some(out.clone());
            t.product = Product::Run;
            t.kill = Some((sig, Duration::from_millis(ms)));
            t.expect = Expect::Failure;
            lab.trial(&t);
            // The next command cleans what a killed one left.
            let mut next = Trial::new(
                "faults",
                format!("a run after SIG{sig} at {ms} ms"),
                vec![
                    "run".into(),
                    p(&paper),
                    "--quiet".into(),
                    "--out".into(),
                    p(&out),
                ],
            );
            next.out = Some(out.clone());
            next.product = Product::Run;
            next.expect = Expect::Success;
            // Keep what the killed run left: do not pre-populate.
            let keep = lab.previous.remove("run");
            lab.trial(&next);
            if let Some(k) = keep {
                lab.previous.insert("run", k);
            }
        }
        for ms in [30u64, 120] {
            let out = o("out");
            let mut t = Trial::new(
                "faults",
                format!("SIG{sig} after {ms} ms of the drive"),
                vec![
                    "navigate".into(),
                    p(&drive),
                    "--smooth".into(),
                    "--out".into(),
                    p(&out),
                ],
            );
            t.out = Some(out);
            t.product = Product::Aided;
            t.kill = Some((sig, Duration::from_millis(ms)));
            lab.trial(&t);
        }
    }
    for blocks in [1u64, 8, 64] {
        let out = o("out");
        let mut t = Trial::new(
            "faults",
            format!("file-size limit {} bytes", blocks * 512),
            vec![
                "run".into(),
                p(&paper),
                "--quiet".into(),
                "--out".into(),
                p(&out),
            ],
        );
        t.out = Some(out);
        t.product = Product::Run;
        t.fsize = Some(blocks);
        t.expect = Expect::Failure;
        lab.trial(&t);
    }
    let blocked = o("blocked");
    let _ = std::fs::remove_dir_all(&blocked);
    std::fs::create_dir_all(blocked.join("summary.json"))?;
    file(&scratch, "a-file", b"x");
    let _ = std::fs::remove_file(o("dangling"));
    std::os::unix::fs::symlink("/nonexistent/sins", o("dangling"))?;
    for (label, target) in [
        ("--out is a file", o("a-file")),
        (
            "--out holds a directory named summary.json",
            blocked.clone(),
        ),
        ("--out is a dangling link", o("dangling")),
        ("--out below a file", o("a-file").join("sub")),
    ] {
        let mut t = Trial::new(
            "faults",
            label,
            vec![
                "run".into(),
                p(&paper),
                "--quiet".into(),
                "--out".into(),
                p(&target),
            ],
        );
        t.expect = Expect::Failure;
        lab.trial(&t);
    }
    if std::fs::read_dir(&blocked)?.count() != 1 {
        lab.records.push(Record {
            family: "faults",
            label: "the blocked directory after the refused commit".into(),
            verdict: Verdict::Partial,
            exit: "-".into(),
            detail: "files were added beside the directory named summary.json".into(),
        });
    }

    // The report.
    let mut csv = String::from("family,label,verdict,exit,detail\n");
    let q = |s: &str| format!("\"{}\"", s.replace('"', "\"\"").replace('\n', " "));
    for r in &lab.records {
        let _ = writeln!(
            csv,
            "{},{},{},{},{}",
            q(r.family),
            q(&r.label),
            r.verdict.name(),
            q(&r.exit),
            q(&r.detail)
        );
    }
    let mut counts: BTreeMap<(&str, Verdict), usize> = BTreeMap::new();
    for r in &lab.records {
        *counts.entry((r.family, r.verdict)).or_default() += 1;
    }
    let families = ["scenario values", "arguments", "logs", "faults"];
    let verdicts = [
        Verdict::Clean,
        Verdict::Panic,
        Verdict::Abort,
        Verdict::Hang,
        Verdict::WrongExit,
        Verdict::ValidRejected,
        Verdict::Partial,
    ];
    let mut md = format!(
        "# `cargo xtask hostile{}`\n\n{} invocations of `sins` (release), each under a 2 GiB \
         address-space limit and a time limit.\n\n| family | invocations |",
        if quick { " --quick" } else { "" },
        lab.records.len()
    );
    for v in verdicts {
        let _ = write!(md, " {} |", v.name());
    }
    md.push_str("\n|---|---|");
    md.push_str(&"---|".repeat(verdicts.len()));
    md.push('\n');
    for f in families {
        let total: usize = verdicts
            .iter()
            .map(|v| counts.get(&(f, *v)).copied().unwrap_or(0))
            .sum();
        let _ = write!(md, "| {f} | {total} |");
        for v in verdicts {
            let _ = write!(md, " {} |", counts.get(&(f, v)).copied().unwrap_or(0));
        }
        md.push('\n');
    }
    let bad: Vec<&Record> = lab
        .records
        .iter()
        .filter(|r| r.verdict != Verdict::Clean)
        .collect();
    let _ = writeln!(md, "\nNot clean: {}.", bad.len());
    for r in bad.iter().take(50) {
        let _ = writeln!(
            md,
            "- {} — {}: {} (exit {}) {}",
            r.family,
            r.label,
            r.verdict.name(),
            r.exit,
            r.detail
        );
    }
    std::fs::create_dir_all(report)?;
    std::fs::write(report.join("hostile.csv"), csv)?;
    std::fs::write(report.join("README.md"), &md)?;
    print!("{md}");
    let _ = std::fs::remove_dir_all(&scratch);
    if !bad.is_empty() {
        bail!(
            "{} invocations were not clean (see {})",
            bad.len(),
            report.join("hostile.csv").display()
        );
    }
    Ok(())
}
