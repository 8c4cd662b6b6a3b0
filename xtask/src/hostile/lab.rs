//! Running one trial: the process under its limits, its verdict, and the
//! output directory before and after.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use super::{Expect, Product, Record, Trial, Verdict};

/// A directory's entries by name, with a file's bytes.
type Snapshot = BTreeMap<String, Option<Vec<u8>>>;

/// A directory's entries and their bytes (subdirectories by name only).
fn snapshot(dir: &Path) -> Snapshot {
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

pub(super) struct Lab {
    pub(super) bin: PathBuf,
    pub(super) scratch: PathBuf,
    pub(super) records: Vec<Record>,
    /// A previous result of each kind, put in the output directory first.
    pub(super) previous: BTreeMap<&'static str, PathBuf>,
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

    pub(super) fn trial(&mut self, t: &Trial) -> Verdict {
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
            let (v, why) = outputs_verdict(t, code, before, killed);
            if let Some(why) = why {
                detail = why;
            }
            v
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

/// The verdict on what a command that exited as it may (`code`) left in
/// its output directory, against the `before` snapshot, with the detail
/// that explains a verdict other than clean: a success must leave a
/// complete result and no leftovers, a failure the directory as it was
/// (a killed process may leave its private staging directory).
fn outputs_verdict(
    t: &Trial,
    code: Option<i32>,
    before: Option<Snapshot>,
    killed: bool,
) -> (Verdict, Option<String>) {
    match (&t.out, before) {
        (Some(out), Some(_)) if code == Some(0) => {
            let left = leftovers(out);
            match complete(out, t.product) {
                Err(why) if why.contains("non-finite") || why.contains("fewer") => {
                    (Verdict::WrongExit, Some(why))
                }
                Err(why) => (Verdict::Partial, Some(why)),
                Ok(()) if !left.is_empty() => {
                    (Verdict::Partial, Some(format!("leftovers {left:?}")))
                }
                Ok(()) => (Verdict::Clean, None),
            }
        }
        (Some(out), Some(before)) => {
            let mut after = snapshot(out);
            if killed {
                // The next command removes the staging directory (checked
                // by the fault family); the visible files must not have
                // changed.
                after.retain(|k, _| !k.starts_with('.'));
            }
            if after == before {
                (Verdict::Clean, None)
            } else {
                let why = format!(
                    "the output changed after a failure: {:?} → {:?}",
                    before.keys().collect::<Vec<_>>(),
                    after.keys().collect::<Vec<_>>()
                );
                (Verdict::Partial, Some(why))
            }
        }
        _ => (Verdict::Clean, None),
    }
}
