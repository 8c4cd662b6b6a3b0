//! End-to-end tests of the `sins` binary.

use std::path::{Path, PathBuf};
use std::process::Command;

fn sins() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sins"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sins-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

const SMALL: &str = "name = \"small\"\nduration_s = 1.0\nruns = 6\n[sensor]\nerrors = \"real\"\n";

#[test]
fn run_writes_the_summary_and_the_rms_table() {
    let d = tmp("run");
    let sc = write(&d, "s.toml", SMALL);
    let out = sins()
        .args([
            "run",
            sc.to_str().unwrap(),
            "--out",
            d.join("o").to_str().unwrap(),
            "--quiet",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("o/summary.json")).unwrap()).unwrap();
    assert_eq!(summary["scenario"], "small");
    assert_eq!(summary["runs"], 6);
    assert_eq!(summary["diverged"], 0);
    assert_eq!(summary["filter"]["kind"], "ukf");
    assert_eq!(summary["filter"]["states"], 16);
    assert_eq!(summary["timing"]["steps"], 100);
    for k in [
        "t_s",
        "rms_position_m",
        "rms_velocity_mps",
        "rms_attitude_deg",
        "nees_position",
    ] {
        assert!(summary["final"][k].is_number(), "final.{k}");
    }
    for k in ["filter_wall_s", "ns_per_step", "threads"] {
        assert!(summary["timing"][k].is_number(), "timing.{k}");
    }
    let rms = std::fs::read_to_string(d.join("o/rms.csv")).unwrap();
    let mut lines = rms.lines();
    assert!(
        lines
            .next()
            .unwrap()
            .starts_with("t,rms_pos,rms_pos_x,rms_pos_y,rms_pos_z,rms_vel,rms_att_deg,nees_pos")
    );
    assert_eq!(lines.count(), 101);
}

#[test]
fn thread_count_does_not_change_the_results() {
    let d = tmp("threads");
    let sc = write(&d, "s.toml", SMALL);
    for t in ["1", "2"] {
        let o = d.join(t);
        let s = sins()
            .args([
                "run",
                sc.to_str().unwrap(),
                "--out",
                o.to_str().unwrap(),
                "--threads",
                t,
                "--quiet",
            ])
            .status()
            .unwrap();
        assert!(s.success());
    }
    assert_eq!(
        std::fs::read(d.join("1/rms.csv")).unwrap(),
        std::fs::read(d.join("2/rms.csv")).unwrap()
    );
}

#[test]
fn check_prints_a_resolved_scenario_that_run_accepts() {
    let d = tmp("check");
    let sc = write(&d, "s.toml", SMALL);
    let out = sins()
        .args(["check", sc.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("[filter.process_noise]") && text.contains("dt_s = 0.01"));
    let back = write(&d, "resolved.toml", &text);
    let again = sins()
        .args(["check", back.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(again.status.success());
    assert_eq!(String::from_utf8(again.stdout).unwrap(), text);
}

#[test]
fn bad_input_exits_2_with_a_message_and_writes_nothing() {
    let d = tmp("bad");
    let cases = [
        (
            "unknown.toml",
            "[filter]\nstate = 16\n",
            "unknown field `state`",
        ),
        ("type.toml", "dt_s = \"fast\"\n", "dt_s"),
        ("dt.toml", "dt_s = -0.01\n", "dt_s: must be > 0"),
        (
            "preset.toml",
            "[sensor]\npreset = \"adis\"\n",
            "sensor.preset: unknown preset",
        ),
        (
            "self.toml",
            "base = \"self.toml\"\n",
            "inherits from itself",
        ),
        ("missing.toml", "base = \"nowhere.toml\"\n", "nowhere.toml"),
        (
            "sigma.toml",
            "[filter.sigma_points]\nalpha = 0.1\nkappa = -16.0\n",
            "filter.sigma_points",
        ),
        (
            "quat.toml",
            "[trajectory]\ninitial_quaternion = [1.0, 0.1, 0.0, 0.0]\n",
            "initial_quaternion: must be unit",
        ),
        (
            "noise.toml",
            "[sensor]\npreset = \"ideal\"\n",
            "assumed noise density is zero",
        ),
    ];
    for (name, text, msg) in cases {
        let p = write(&d, name, text);
        let o = d.join(format!("out-{name}"));
        for cmd in ["check", "run"] {
            let out = sins()
                .args(
                    [cmd, p.to_str().unwrap(), "--out", o.to_str().unwrap()]
                        .iter()
                        .take(if cmd == "check" { 2 } else { 4 }),
                )
                .output()
                .unwrap();
            let err = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{cmd} {name}: {err}");
            assert!(err.contains(msg), "{cmd} {name}: {err}");
            assert!(
                err.contains(name),
                "{cmd} {name}: the message names the file: {err}"
            );
            assert!(!o.exists(), "{cmd} {name} wrote output");
        }
    }
    // Bad usage.
    assert_eq!(
        sins().args(["run"]).output().unwrap().status.code(),
        Some(2)
    );
    assert_eq!(
        sins().args(["frobnicate"]).output().unwrap().status.code(),
        Some(2)
    );
    assert_eq!(
        sins().args(["--help"]).output().unwrap().status.code(),
        Some(0)
    );
}
