//! Writing a generated report into the tree only when its numbers changed,
//! so that rerunning `reproduce-paper` or `real-data` leaves a clean tree
//! when nothing but the timings moved.

use std::path::Path;

use anyhow::{Context, Result};
use serde_json::Value;

use crate::paper::check::compare;

/// The report just written into `scratch` (its `results.json` is `new`)
/// replaces the files of `out` only when its numbers differ from those of
/// `out/results.json` (timing keys aside, 1e-9 relative), when its text
/// (every number aside) differs from `out/README.md`, when `out` has none
/// yet, or with `force`. Otherwise `out` is left as it is and the run's
/// files (with its timings) stay in `scratch`.
pub fn publish(scratch: &Path, out: &Path, new: &Value, force: bool) -> Result<()> {
    let committed = out.join("results.json");
    if !force && let Ok(text) = std::fs::read_to_string(&committed) {
        let old: Value = serde_json::from_str(&text)
            .with_context(|| format!("reading {}", committed.display()))?;
        let mut diffs = Vec::new();
        compare("", &old, new, &mut diffs);
        if diffs.is_empty() && same_text(&scratch.join("README.md"), &out.join("README.md")) {
            eprintln!(
                "the numbers are those of {} (timings aside): {} is left as it is; this run's \
                 files, with its timings, are in {} (--force rewrites {} anyway)",
                committed.display(),
                out.display(),
                scratch.display(),
                out.display()
            );
            return Ok(());
        }
    }
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let mut n = 0;
    for e in std::fs::read_dir(scratch).with_context(|| format!("reading {}", scratch.display()))? {
        let e = e?;
        if !e.file_type()?.is_file() {
            continue;
        }
        let bytes = std::fs::read(e.path())?;
        sins_experiment::output::write_atomic(&out.join(e.file_name()), &bytes)?;
        n += 1;
    }
    eprintln!("wrote {n} files to {}", out.display());
    Ok(())
}

/// Whether two reports read the same once every number is masked (the
/// numbers themselves are compared in `results.json`; the timings in the
/// text must not count). A missing file is never the same.
fn same_text(a: &Path, b: &Path) -> bool {
    let mask = |p: &Path| {
        std::fs::read_to_string(p).ok().map(|t| {
            let mut out = String::with_capacity(t.len());
            let mut in_number = false;
            for c in t.chars() {
                let digit = c.is_ascii_digit() || (in_number && c == '.');
                if digit && !in_number {
                    out.push('#');
                } else if !digit {
                    out.push(c);
                }
                in_number = digit;
            }
            out
        })
    };
    matches!((mask(a), mask(b)), (Some(x), Some(y)) if x == y)
}

#[cfg(test)]
mod tests {
    use super::same_text;

    #[test]
    fn only_the_numbers_of_a_text_may_differ() {
        let dir = std::env::temp_dir().join(format!("sins-publish-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (a, b) = (dir.join("a.md"), dir.join("b.md"));
        std::fs::write(&a, "run time 1.52 s, 50 runs\n").unwrap();
        std::fs::write(&b, "run time 12.0 s, 50 runs\n").unwrap();
        assert!(same_text(&a, &b));
        std::fs::write(&b, "run time 12.0 s, 50 realisations\n").unwrap();
        assert!(!same_text(&a, &b));
        assert!(!same_text(&a, &dir.join("missing.md")));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
