//! `--check`: the committed quick results are current.

use std::path::Path;

use anyhow::{Context, Result, bail};
use serde_json::Value;

/// `--check`: rerun the quick version into a temporary directory and compare
/// its `results.json` with the committed `docs/reproduction/quick/results.json`.
/// Timing keys are skipped; every other number must agree to 1e-9 relative
/// (the runs are deterministic: a difference means the code or the scenarios
/// changed since the file was written).
pub fn check(root: &Path) -> Result<()> {
    check_against(
        &root.join("docs/reproduction/quick/results.json"),
        "sins-reproduce-check",
        "cargo xtask reproduce-paper --quick",
        |dir| super::reproduce(root, dir, true),
    )
}

/// Reruns a report into a scratch directory (`run`) and compares its
/// `results.json` with the committed one: timing keys skipped, every other
/// number to 1e-9 relative. Stale: the first 40 differences and an error
/// naming `rerun`, the command that rewrites the file.
pub(crate) fn check_against(
    committed: &Path,
    scratch: &str,
    rerun: &str,
    run: impl FnOnce(&Path) -> Result<Value>,
) -> Result<()> {
    let old: Value = serde_json::from_str(
        &std::fs::read_to_string(committed)
            .with_context(|| format!("reading {}", committed.display()))?,
    )?;
    let dir = std::env::temp_dir().join(format!("{scratch}-{}", std::process::id()));
    let new = run(&dir);
    let _ = std::fs::remove_dir_all(&dir);
    let mut diffs = Vec::new();
    compare("", &old, &new?, &mut diffs);
    if diffs.is_empty() {
        eprintln!("{} is up to date", committed.display());
        Ok(())
    } else {
        for d in diffs.iter().take(40) {
            eprintln!("  {d}");
        }
        bail!(
            "{} is stale ({} values differ beyond 1e-9 relative); rerun `{rerun}`",
            committed.display(),
            diffs.len()
        )
    }
}

const TIMING_KEYS: [&str; 10] = [
    "wall_s",
    "implementation",
    "run_time_s",
    "smoothed_run_time_s",
    "backward_s",
    "ns_per_step",
    "total_wall_s",
    "threads",
    "slowdown_28_vs_16",
    "slowdown_samples",
];

pub(crate) fn compare(path: &str, a: &Value, b: &Value, diffs: &mut Vec<String>) {
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            for (k, v) in x {
                if TIMING_KEYS.contains(&k.as_str()) {
                    continue;
                }
                match y.get(k) {
                    Some(w) => compare(&format!("{path}.{k}"), v, w, diffs),
                    None => diffs.push(format!("{path}.{k}: missing from the new run")),
                }
            }
            for k in y.keys() {
                if !x.contains_key(k) && !TIMING_KEYS.contains(&k.as_str()) {
                    diffs.push(format!("{path}.{k}: new in this run"));
                }
            }
        }
        (Value::Array(x), Value::Array(y)) => {
            if x.len() != y.len() {
                diffs.push(format!("{path}: {} entries, now {}", x.len(), y.len()));
            }
            for (i, (v, w)) in x.iter().zip(y).enumerate() {
                compare(&format!("{path}[{i}]"), v, w, diffs);
            }
        }
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (
                x.as_f64().unwrap_or(f64::NAN),
                y.as_f64().unwrap_or(f64::NAN),
            );
            if (x - y).abs() > 1e-9 * x.abs().max(y.abs()) {
                diffs.push(format!("{path}: committed {x}, now {y}"));
            }
        }
        (x, y) if x != y => diffs.push(format!("{path}: committed {x}, now {y}")),
        _ => {}
    }
}
