//! Family 2: command-line arguments out of range, malformed or naming
//! what is not there.

use std::ffi::OsString;

use super::lab::Lab;
use super::{Expect, Product, Setup, Trial, os, p};

pub(super) fn arguments(lab: &mut Lab, cx: &Setup) {
    run_options(lab, cx);
    commands_that_must_fail(lab);
    simulate_realisation(lab, cx);
}

/// `sins run` with each option out of range (and a few in range).
fn run_options(lab: &mut Lab, cx: &Setup) {
    let Setup { scratch, paper, .. } = cx;
    let o = |n: &str| scratch.join(n);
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
            p(paper),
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
}

/// Commands whose input is missing, of the wrong kind or malformed.
fn commands_that_must_fail(lab: &mut Lab) {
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
            "calibrate without --values",
            vec!["calibrate", "/dev/null", "--out", "x"],
        ),
        (
            "calibrate --values 0:1:0",
            vec!["calibrate", "/dev/null", "--values", "0:1:0", "--out", "x"],
        ),
        (
            "calibrate of a scenario that is not aided",
            vec!["calibrate", "/dev/null", "--values", "0", "--out", "x"],
        ),
        (
            "calibrate --by bogus",
            vec![
                "calibrate",
                "/dev/null",
                "--values",
                "0",
                "--by",
                "bogus",
                "--out",
                "x",
            ],
        ),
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
}

/// `sins simulate --realization` at the ends of its range.
fn simulate_realisation(lab: &mut Lab, cx: &Setup) {
    let Setup { scratch, paper, .. } = cx;
    let o = |n: &str| scratch.join(n);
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
                p(paper),
                "--realization".into(),
                k.into(),
                "--out".into(),
                p(&out),
            ],
        );
        t.expect = expect;
        lab.trial(&t);
    }
}
