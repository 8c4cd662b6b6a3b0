//! `hostile.csv` and `README.md`: every invocation, and the counts by
//! family and verdict.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use anyhow::Result;

use super::{Record, Verdict};

/// Writes the report to `report` and prints it; returns how many
/// invocations were not clean.
pub(super) fn write(records: &[Record], quick: bool, report: &Path) -> Result<usize> {
    let mut csv = String::from("family,label,verdict,exit,detail\n");
    let q = |s: &str| format!("\"{}\"", s.replace('"', "\"\"").replace('\n', " "));
    for r in records {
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
    for r in records {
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
        records.len()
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
    let bad: Vec<&Record> = records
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
    Ok(bad.len())
}
