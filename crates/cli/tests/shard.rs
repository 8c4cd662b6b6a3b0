//! Shards, merges, resumes and sweeps through the `sins` binary: the merged
//! bytes are the unsplit run's, for any number of shards and any order.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn sins() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sins"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sins-shard-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run(args: &[&str]) -> Output {
    sins().args(args).output().unwrap()
}

fn ok(args: &[&str]) -> Output {
    let out = run(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `summary.json` without its `timing` (wall time, threads, implementation).
fn summary_without_timing(dir: &Path) -> serde_json::Value {
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    v.as_object_mut().unwrap().remove("timing").unwrap();
    v
}

fn assert_same_result(a: &Path, b: &Path) {
    for f in ["rms.csv", "finals.csv", "scenario.toml"] {
        assert!(
            std::fs::read(a.join(f)).unwrap() == std::fs::read(b.join(f)).unwrap(),
            "{f} of {} and {} differ",
            a.display(),
            b.display()
        );
    }
    assert_eq!(summary_without_timing(a), summary_without_timing(b));
}

/// 37 realisations: five groups of 8, the last of 5; a filter (NEES columns).
const PAPER: &str =
    "name = \"shards\"\nduration_s = 1.0\nruns = 37\nseed = 11\n[sensor]\nerrors = \"real\"\n";

#[test]
fn merged_shards_are_the_unsplit_run_for_any_n_and_order() {
    let d = tmp("identity");
    let sc = d.join("s.toml");
    std::fs::write(&sc, PAPER).unwrap();
    let whole = d.join("whole");
    ok(&[
        "run",
        s(&sc),
        "--out",
        s(&whole),
        "--quiet",
        "--threads",
        "2",
    ]);
    for n in [1u64, 2, 3, 7] {
        let mut dirs: Vec<PathBuf> = (0..n)
            .map(|k| {
                let o = d.join(format!("n{n}-k{k}"));
                ok(&[
                    "run",
                    s(&sc),
                    "--shard",
                    &format!("{k}/{n}"),
                    "--out",
                    s(&o),
                    "--quiet",
                    "--threads",
                    "1",
                ]);
                o
            })
            .collect();
        // Any order: reversed, and rotated by one.
        dirs.reverse();
        dirs.rotate_left(1);
        let merged = d.join(format!("merged-{n}"));
        let mut args = vec!["merge".to_owned()];
        args.extend(dirs.iter().map(|p| s(p).to_owned()));
        args.extend(["--out".to_owned(), s(&merged).to_owned()]);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        ok(&args);
        assert_same_result(&whole, &merged);
    }
}

/// One hour at rest at 45° N on WGS-84 (free inertial), cut short.
fn earth_scenario(d: &Path) -> PathBuf {
    let base =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/examples/static-45n-1h.toml");
    let p = d.join("e.toml");
    std::fs::write(
        &p,
        format!(
            "base = \"{}\"\nname = \"earth-shards\"\nduration_s = 2.0\nruns = 19\n",
            s(&base)
        ),
    )
    .unwrap();
    p
}

#[test]
fn earth_mode_shards_merge_to_the_unsplit_run() {
    let d = tmp("earth");
    let sc = earth_scenario(&d);
    let check = run(&["check", s(&sc)]);
    if !check.status.success() {
        panic!(
            "the Earth scenario of this test is invalid: {}",
            String::from_utf8_lossy(&check.stderr)
        );
    }
    let whole = d.join("whole");
    ok(&["run", s(&sc), "--out", s(&whole), "--quiet"]);
    let dirs: Vec<PathBuf> = (0..2)
        .map(|k| {
            let o = d.join(format!("k{k}"));
            ok(&[
                "run",
                s(&sc),
                "--shard",
                &format!("{k}/2"),
                "--out",
                s(&o),
                "--quiet",
            ]);
            o
        })
        .collect();
    let merged = d.join("merged");
    ok(&["merge", s(&dirs[1]), s(&dirs[0]), "--out", s(&merged)]);
    assert_same_result(&whole, &merged);
}

fn shards(d: &Path, sc: &Path, n: u64, extra: &[&str]) -> Vec<PathBuf> {
    (0..n)
        .map(|k| {
            let o = d.join(format!("k{k}of{n}{}", extra.join("")));
            let shard = format!("{k}/{n}");
            let mut a = vec!["run", s(sc), "--shard", &shard, "--out", s(&o), "--quiet"];
            a.extend_from_slice(extra);
            ok(&a);
            o
        })
        .collect()
}

fn merge_err(dirs: &[&Path], out: &Path) -> String {
    let mut a = vec!["merge"];
    a.extend(dirs.iter().map(|p| s(p)));
    a.extend(["--out", s(out)]);
    let o = run(&a);
    assert_eq!(o.status.code(), Some(2), "{a:?} should be refused");
    assert!(!out.exists(), "a refused merge wrote {}", out.display());
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn merges_of_shards_that_do_not_make_one_run_are_refused() {
    let d = tmp("refused");
    let sc = d.join("s.toml");
    std::fs::write(&sc, PAPER).unwrap();
    let a = shards(&d, &sc, 3, &[]);
    let other_seed = shards(&d, &sc, 3, &["--seed", "12"]);
    let out = d.join("out");
    let e = merge_err(&[&a[0], &a[1]], &out);
    assert!(e.contains("2/3") && e.contains("missing"), "{e}");
    let e = merge_err(&[&a[0], &a[1], &a[1]], &out);
    assert!(e.contains("given twice"), "{e}");
    let e = merge_err(&[&a[0], &a[1], &other_seed[2]], &out);
    assert!(
        e.contains("another run") && e.contains("seed: 12 vs 11"),
        "{e}"
    );
    let two = shards(&d, &sc, 2, &[]);
    let e = merge_err(&[&a[0], &two[1]], &out);
    assert!(e.contains("shards: 2 vs 3"), "{e}");
    let e = merge_err(&[&d, &a[1]], &out);
    assert!(e.contains("not a shard directory"), "{e}");
    // A different scenario under the same name, realisations, seed and rows.
    let sc2 = d.join("s2.toml");
    std::fs::write(
        &sc2,
        format!("{PAPER}[sensor.gyro]\nnoise_density_dps_rthz = 0.01\n"),
    )
    .unwrap();
    let b = shards(&d.join("b"), &sc2, 3, &[]);
    let e = merge_err(&[&a[0], &a[1], &b[2]], &out);
    assert!(e.contains("scenario.toml differs"), "{e}");
    // An unfinished shard (its checkpoint counts fewer groups).
    let cp = a[0].join("checkpoint.json");
    let text = std::fs::read_to_string(&cp).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["groups_done"] = 1.into();
    std::fs::write(&cp, v.to_string()).unwrap();
    let e = merge_err(&[&a[0], &a[1], &a[2]], &out);
    assert!(
        e.contains("not finished") && e.contains("1 of its 2 groups"),
        "{e}"
    );
    std::fs::write(&cp, &text).unwrap();
    // A damaged record.
    let data = a[1].join("groups.bin");
    let mut bytes = std::fs::read(&data).unwrap();
    bytes[100] ^= 0x40;
    std::fs::write(&data, &bytes).unwrap();
    let e = merge_err(&[&a[0], &a[1], &a[2]], &out);
    assert!(e.contains("checksum") || e.contains("damaged"), "{e}");
}

#[test]
fn a_shard_directory_is_refused_to_another_shard_or_a_foreign_directory() {
    let d = tmp("dirs");
    let sc = d.join("s.toml");
    std::fs::write(&sc, PAPER).unwrap();
    let a = shards(&d, &sc, 3, &[]);
    let o = run(&[
        "run",
        s(&sc),
        "--shard",
        "1/3",
        "--out",
        s(&a[0]),
        "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("it holds shard 0/3, not 1/3"));
    let o = run(&[
        "run",
        s(&sc),
        "--shard",
        "0/3",
        "--seed",
        "5",
        "--out",
        s(&a[0]),
        "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("another run"));
    let foreign = d.join("foreign");
    std::fs::create_dir_all(&foreign).unwrap();
    std::fs::write(foreign.join("notes.txt"), "mine").unwrap();
    let o = run(&[
        "run",
        s(&sc),
        "--shard",
        "0/3",
        "--out",
        s(&foreign),
        "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("not a shard directory"));
    assert_eq!(
        std::fs::read_to_string(foreign.join("notes.txt")).unwrap(),
        "mine"
    );
    for bad in ["3/3", "0/0", "1", "a/b", "-1/2"] {
        let o = run(&[
            "run",
            s(&sc),
            "--shard",
            bad,
            "--out",
            s(&d.join("x")),
            "--quiet",
        ]);
        assert_eq!(o.status.code(), Some(2), "--shard {bad}");
    }
}

/// Realisations of the long job: several seconds for shard 1/2 on one
/// thread in either build (the debug build's binary is about 40 times
/// slower, so it runs fewer; the kills below must land inside the run).
const LONG_RUNS: u64 = if cfg!(debug_assertions) { 960 } else { 19200 };
/// Groups of 8 in shard 1/2 of the long job.
const LONG_GROUPS: u64 = LONG_RUNS / 8 / 2;

fn long() -> String {
    format!(
        "name = \"resume\"\nduration_s = 4.0\nruns = {LONG_RUNS}\nseed = 3\n[sensor]\nerrors = \"real\"\n"
    )
}

fn shard_cmd(sc: &Path, out: &Path) -> Command {
    let mut c = sins();
    c.args([
        "run",
        s(sc),
        "--shard",
        "1/2",
        "--out",
        s(out),
        "--quiet",
        "--threads",
        "1",
    ]);
    c
}

#[test]
fn a_killed_shard_resumes_to_the_same_bytes() {
    let d = tmp("resume");
    let sc = d.join("s.toml");
    // LONG_GROUPS groups in this shard, several seconds on one thread: the
    // kills land before the first checkpoint (at 1 s) and after it.
    std::fs::write(&sc, long()).unwrap();
    let clean = d.join("clean");
    assert!(shard_cmd(&sc, &clean).status().unwrap().success());
    let want = std::fs::read(clean.join("groups.bin")).unwrap();
    let mut resumed_inside = 0;
    for (i, ms) in [150u64, 1500, 2500].into_iter().enumerate() {
        let o = d.join(format!("killed-{i}"));
        let mut child = shard_cmd(&sc, &o).spawn().unwrap();
        std::thread::sleep(std::time::Duration::from_millis(ms));
        let _ = child.kill(); // SIGKILL: no chance to tidy up
        let _ = child.wait();
        // Whatever a kill mid-record left beyond the checkpoint.
        if o.join("groups.bin").exists() {
            use std::io::Write as _;
            let mut f = std::fs::OpenOptions::new()
                .append(true)
                .open(o.join("groups.bin"))
                .unwrap();
            f.write_all(b"SGRP\x01\x02torn").unwrap();
        }
        let out = shard_cmd(&sc, &o).output().unwrap();
        assert!(out.status.success());
        let said = String::from_utf8_lossy(&out.stdout).into_owned();
        if let Some(rest) = said.split("resumed after ").nth(1) {
            let n: u64 = rest
                .split(|c: char| !c.is_ascii_digit())
                .next()
                .unwrap()
                .parse()
                .unwrap();
            if n > 0 && n < LONG_GROUPS {
                resumed_inside += 1;
            }
        }
        assert!(
            std::fs::read(o.join("groups.bin")).unwrap() == want,
            "killed after {ms} ms: the resumed shard differs ({said})"
        );
        // Once more: a finished shard is left exactly as it is.
        let cp = std::fs::read(o.join("checkpoint.json")).unwrap();
        let again = shard_cmd(&sc, &o).output().unwrap();
        assert!(again.status.success());
        assert!(String::from_utf8_lossy(&again.stdout).contains("already complete"));
        assert!(std::fs::read(o.join("groups.bin")).unwrap() == want);
        assert!(std::fs::read(o.join("checkpoint.json")).unwrap() == cp);
    }
    assert!(
        resumed_inside > 0,
        "no kill landed after a checkpoint and before the end: resume was not exercised"
    );
}

#[test]
fn sigterm_keeps_the_progress_and_a_second_process_is_locked_out() {
    let d = tmp("term");
    let sc = d.join("s.toml");
    std::fs::write(&sc, long()).unwrap();
    let o = d.join("o");
    let mut child = shard_cmd(&sc, &o).spawn().unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    // The same shard in a second process while the first runs: refused.
    let second = shard_cmd(&sc, &o).output().unwrap();
    assert_eq!(second.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&second.stderr).contains("another process is running this shard"),
        "{}",
        String::from_utf8_lossy(&second.stderr)
    );
    let killed = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(143));
    let cp: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(o.join("checkpoint.json")).unwrap()).unwrap();
    let done = cp["groups_done"].as_u64().unwrap();
    assert!(done > 0 && done < LONG_GROUPS, "{cp}");
    let out = shard_cmd(&sc, &o).output().unwrap();
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains(&format!("resumed after {done}")));
}

#[test]
fn a_sweep_run_as_separate_processes_collects_to_the_single_runs() {
    let d = tmp("sweep");
    let sweep = d.join("sweep.toml");
    std::fs::write(
        &sweep,
        format!(
            "{PAPER}\n[sweep]\nshards = 2\n[sweep.grid]\ndt_s = [0.01, 0.02]\nfilter.integrator = [\"rk4\", \"heun\"]\n"
        ),
    )
    .unwrap();
    let plan = ok(&["sweep", "plan", s(&sweep)]);
    let plan = String::from_utf8(plan.stdout).unwrap();
    let lines: Vec<&str> = plan.lines().collect();
    assert_eq!(lines.len(), 8, "{plan}");
    assert_eq!(
        lines[0], "0\tp000\t0/2\tdt_s=0.01 filter.integrator=rk4",
        "{plan}"
    );
    assert!(lines[7].starts_with("7\tp003\t1/2\tdt_s=0.02 filter.integrator=heun"));
    let out = d.join("out");
    // Every task its own process, in an order of its own.
    for i in [5, 0, 7, 2, 1, 6, 3, 4] {
        ok(&[
            "sweep",
            "run",
            s(&sweep),
            "--task",
            &i.to_string(),
            "--out",
            s(&out),
            "--quiet",
        ]);
    }
    let collected = ok(&["sweep", "collect", s(&sweep), "--out", s(&out)]);
    let table = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    assert_eq!(String::from_utf8(collected.stdout).unwrap(), table);
    let rows: Vec<&str> = table.lines().collect();
    assert_eq!(rows.len(), 5, "{table}");
    assert!(rows[0].starts_with("point,dt_s,filter.integrator,runs,diverged,t_s,rms_pos_m"));
    assert!(out.join("sweep.png").exists() && out.join("sweep.svg").exists());
    // Each point's result is the single run of its scenario (the sweep
    // file's scenario with the point's values set), byte for byte.
    for (p, dt, integ) in [
        ("p000", "0.01", "rk4"),
        ("p001", "0.01", "heun"),
        ("p002", "0.02", "rk4"),
        ("p003", "0.02", "heun"),
    ] {
        let base = d.join("base.toml");
        std::fs::write(&base, PAPER).unwrap();
        let single = d.join(format!("single-{p}"));
        ok(&[
            "run",
            s(&base),
            "--set",
            &format!("dt_s={dt}"),
            "--set",
            &format!("filter.integrator=\"{integ}\""),
            "--out",
            s(&single),
            "--quiet",
        ]);
        let res = out.join(p).join("result");
        for f in ["rms.csv", "finals.csv"] {
            assert!(
                std::fs::read(single.join(f)).unwrap() == std::fs::read(res.join(f)).unwrap(),
                "{p}: {f} differs from the single run"
            );
        }
        assert_eq!(
            summary_without_timing(&single),
            summary_without_timing(&res)
        );
        let row = rows.iter().find(|r| r.starts_with(p)).unwrap();
        assert!(row.starts_with(&format!("{p},{dt},{integ},37,0,")), "{row}");
    }
}

#[test]
fn a_sweep_point_sets_a_preset_and_its_own_figures_and_a_changed_sweep_is_not_collected() {
    let d = tmp("sweep-preset");
    let sweep = d.join("sweep.toml");
    let text = |noise: &str| {
        format!(
            "{PAPER}\n[sweep.grid]\nsensor.preset = [\"mpu6050\"]\nsensor.gyro.noise_density_dps_rthz = [{noise}]\n"
        )
    };
    std::fs::write(&sweep, text("0.005, 0.5")).unwrap();
    let out = d.join("out");
    for i in 0..2 {
        ok(&[
            "sweep",
            "run",
            s(&sweep),
            "--task",
            &i.to_string(),
            "--out",
            s(&out),
            "--quiet",
        ]);
    }
    ok(&["sweep", "collect", s(&sweep), "--out", s(&out)]);
    let a = std::fs::read(out.join("p000/result/rms.csv")).unwrap();
    let b = std::fs::read(out.join("p001/result/rms.csv")).unwrap();
    assert!(
        a != b,
        "the point's own gyro noise was dropped by its preset"
    );
    let resolved = std::fs::read_to_string(out.join("p001/result/scenario.toml")).unwrap();
    assert!(
        resolved.contains("noise_density_dps_rthz = 0.5"),
        "{resolved}"
    );
    // The sweep file edited after its tasks ran: collect refuses.
    std::fs::write(&sweep, text("0.5, 0.005")).unwrap();
    let o = run(&["sweep", "collect", s(&sweep), "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("changed after the tasks ran"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn sweep_files_with_mistakes_get_clear_errors() {
    let d = tmp("sweep-bad");
    for (body, msg) in [
        ("[sweep]\n", "needs a `grid`"),
        (
            "[sweep]\nshards = 0\n[sweep.grid]\ndt_s = [0.01]\n",
            "sweep.shards",
        ),
        ("[sweep.grid]\ndt_s = 0.01\n", "must be an array"),
        ("[sweep.grid]\ndt_s = []\n", "is empty"),
        // An empty table is a mistake named by its key, not dropped.
        (
            "[sweep.grid]\ndt_s = [0.01]\nsensor = {}\n",
            "sweep.grid.sensor",
        ),
        (
            "[[sweep.points]]\ndt_s = 0.01\nsensor = {}\n",
            "sweep.points[0].sensor",
        ),
        ("[sweep.grid]\ndt_s = [0.01, -1.0]\n", "point p001"),
        ("[sweep.grid]\nnot_a_key = [1]\n", "not_a_key"),
        (
            "[sweep]\nextra = 1\n[sweep.grid]\ndt_s = [0.01]\n",
            "sweep.extra",
        ),
        (
            "[[sweep.points]]\nname = \"a\"\ndt_s = 0.01\n[[sweep.points]]\nname = \"a\"\n",
            "names two points",
        ),
        ("[[sweep.points]]\nname = \"../x\"\n", "must be a name"),
    ] {
        let f = d.join("sw.toml");
        std::fs::write(&f, format!("{PAPER}{body}")).unwrap();
        let o = run(&["sweep", "plan", s(&f)]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{body}: {err}");
        assert!(err.contains(msg), "{body}: expected `{msg}` in {err}");
    }
    // A sweep file is not a scenario for `run` or `check`.
    let f = d.join("sw.toml");
    std::fs::write(&f, format!("{PAPER}[sweep.grid]\ndt_s = [0.01]\n")).unwrap();
    let o = run(&["check", s(&f)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("sins sweep plan"));
    let o = run(&[
        "sweep",
        "run",
        s(&f),
        "--task",
        "1",
        "--out",
        s(&d.join("o")),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("tasks 0 … 0"));
}
