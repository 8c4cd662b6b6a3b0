//! Family 4: faults — `SIGINT`/`SIGTERM`/`SIGKILL` at several moments, a
//! file-size limit, outputs blocked by files, directories and links.

use std::time::Duration;

use anyhow::Result;

use super::lab::Lab;
use super::{Expect, Product, Record, Setup, Trial, Verdict, file, p};

pub(super) fn faults(lab: &mut Lab, cx: &Setup) -> Result<()> {
    signals(lab, cx);
    file_size_limit(lab, cx);
    blocked_outputs(lab, cx)
}

/// Each signal at several moments of a long run (and of the drive), then
/// a run into the same directory.
fn signals(lab: &mut Lab, cx: &Setup) {
    let Setup {
        scratch,
        configs,
        paper,
        drive,
        ..
    } = cx;
    let o = |n: &str| scratch.join(n);
    let long = file(
        scratch,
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
                    p(paper),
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
                    p(drive),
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
}

/// Writes that fail part-way (`ulimit -f`).
fn file_size_limit(lab: &mut Lab, cx: &Setup) {
    let Setup { scratch, paper, .. } = cx;
    let o = |n: &str| scratch.join(n);
    for blocks in [1u64, 8, 64] {
        let out = o("out");
        let mut t = Trial::new(
            "faults",
            format!("file-size limit {} bytes", blocks * 512),
            vec![
                "run".into(),
                p(paper),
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
}

/// `--out` that cannot be written: a file, a dangling link, below a file,
/// a directory in the way.
fn blocked_outputs(lab: &mut Lab, cx: &Setup) -> Result<()> {
    let Setup { scratch, paper, .. } = cx;
    let o = |n: &str| scratch.join(n);
    let blocked = o("blocked");
    let _ = std::fs::remove_dir_all(&blocked);
    std::fs::create_dir_all(blocked.join("summary.json"))?;
    file(scratch, "a-file", b"x");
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
                p(paper),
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
    Ok(())
}
