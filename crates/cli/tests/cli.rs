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
        "sigma_attitude_deg",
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
    check_rms_columns(&d.join("o"));
    check_finals(&d.join("o"), &summary, 6);
}

/// Without `--out`, `run` writes into the current directory (the
/// contract's default) and says so.
#[test]
fn run_without_out_says_where_the_result_goes() {
    let d = tmp("no-out");
    let sc = write(&d, "s.toml", SMALL);
    let o = sins()
        .current_dir(&d)
        .args(["run", sc.to_str().unwrap(), "--quiet"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("no --out given") && err.contains("current directory"),
        "{err}"
    );
    for f in ["rms.csv", "finals.csv", "summary.json"] {
        assert!(d.join(f).is_file(), "{f}");
    }
}

/// `finals.csv`: one row per realisation in index order, its errors those
/// whose RMS is `rms.csv`'s last row, its percentiles `summary.json`'s
/// (which are read from 0.1 % bins: within 0.1 % above the order
/// statistic), and a sidecar naming its columns.
fn check_finals(dir: &Path, summary: &serde_json::Value, runs: usize) {
    let text = std::fs::read_to_string(dir.join("finals.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("realisation,horizontal_m,position_m"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), runs);
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r[0], i as f64);
        assert!(r[1] > 0.0 && r[1] <= r[2], "{r:?}");
    }
    let ms = |k: usize| rows.iter().map(|r| r[k] * r[k]).sum::<f64>() / runs as f64;
    let rms = summary["final"]["rms_position_m"].as_f64().unwrap();
    assert!(
        (ms(2).sqrt() / rms - 1.0).abs() < 1e-12,
        "{} vs {rms}",
        ms(2).sqrt()
    );
    for (key, k, p) in [
        ("cep50_m", 1, 0.5),
        ("cep95_m", 1, 0.95),
        ("sep50_m", 2, 0.5),
    ] {
        let mut v: Vec<f64> = rows.iter().map(|r| r[k]).collect();
        v.sort_by(f64::total_cmp);
        let exact = v[((p * runs as f64).ceil() as usize).max(1) - 1];
        let got = summary["final"][key].as_f64().unwrap();
        assert!(
            got >= exact * (1.0 - 1e-12) && got <= exact * 1.001,
            "{key}: {got} vs {exact}"
        );
    }
    let cols: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("finals.columns.json")).unwrap())
            .unwrap();
    let names: Vec<&str> = cols
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["realisation", "horizontal_m", "position_m"]);
}

/// `rms.csv`'s per-axis columns add up to its 3-D ones (velocity RMS², the
/// σ's variances), a level trajectory heading north has its attitude
/// errors small in every axis, and `rms.columns.json` names every column
/// with a unit, in the file's order.
fn check_rms_columns(dir: &Path) {
    let rms = std::fs::read_to_string(dir.join("rms.csv")).unwrap();
    let mut lines = rms.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let columns: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("rms.columns.json")).unwrap())
            .unwrap();
    let listed: Vec<&str> = columns
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            assert!(c["unit"].is_string() && c["meaning"].is_string(), "{c}");
            c["name"].as_str().unwrap()
        })
        .collect();
    assert_eq!(header, listed);
    let at = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let last: Vec<f64> = lines
        .last()
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap_or(f64::NAN))
        .collect();
    let sq = |n: &str| last[at(n)].powi(2);
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs().max(1e-300);
    assert!(
        rel(
            sq("rms_vel_x") + sq("rms_vel_y") + sq("rms_vel_z"),
            sq("rms_vel")
        ) < 1e-12
    );
    assert!(
        rel(
            sq("sigma_pos_x") + sq("sigma_pos_y") + sq("sigma_pos_z"),
            sq("sigma_pos")
        ) < 1e-12
    );
    assert!(
        rel(
            sq("sigma_vel_x") + sq("sigma_vel_y") + sq("sigma_vel_z"),
            sq("sigma_vel")
        ) < 1e-12
    );
    // Small attitude errors: each Euler error within the attitude-error
    // angle's RMS, and the three together that angle (to first order).
    let att = last[at("rms_att_deg")];
    let euler = sq("rms_roll_deg") + sq("rms_pitch_deg") + sq("rms_yaw_deg");
    assert!(
        att > 0.0 && rel(euler.sqrt(), att) < 0.05,
        "{euler} vs {att}²"
    );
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

fn read_csv(p: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(p).unwrap();
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_owned)
        .collect();
    let rows = lines
        .map(|l| {
            l.split(',')
                .map(|c| {
                    if c.is_empty() {
                        f64::NAN
                    } else {
                        c.parse().unwrap()
                    }
                })
                .collect()
        })
        .collect();
    (header, rows)
}

fn col(h: &[String], name: &str) -> usize {
    h.iter().position(|c| c == name).unwrap()
}

#[test]
fn simulate_then_navigate_without_a_filter_has_the_closed_form_error() {
    // Constant acceleration, perfect IMU: the paper integrator's position
    // error is exactly −½ a t dt; a constant rate gives attitude error at
    // round-off.
    let d = tmp("nav");
    let sc = write(
        &d,
        "s.toml",
        "duration_s = 5.0\ndt_s = 0.01\n[sensor]\npreset = \"ideal\"\n[filter]\nkind = \"none\"\n\
         [trajectory]\nsegments = [{ kind = \"constant\", duration_s = 5.0, accel_mps2 = [20.0, 0.0, 0.0], rate_dps = [0.0, 0.0, 3.0] }]\n",
    );
    let o = d.join("o");
    let s = sins()
        .args([
            "simulate",
            sc.to_str().unwrap(),
            "--out",
            o.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(s.status.success(), "{}", String::from_utf8_lossy(&s.stderr));
    let (th, truth) = read_csv(&o.join("truth.csv"));
    assert_eq!(
        th[..17].join(","),
        "t,x,y,z,vx,vy,vz,q0,q1,q2,q3,fx,fy,fz,wx,wy,wz"
    );
    assert_eq!(truth.len(), 501);
    let (ih, imu) = read_csv(&o.join("imu.csv"));
    assert_eq!(ih.join(","), "t,fx,fy,fz,wx,wy,wz");
    assert_eq!(imu.len(), 500);
    assert_eq!(imu[0][0], 0.01);
    let n = sins()
        .args([
            "navigate",
            sc.to_str().unwrap(),
            "--imu",
            o.join("imu.csv").to_str().unwrap(),
            "--truth",
            o.join("truth.csv").to_str().unwrap(),
            "--out",
            o.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(n.status.success(), "{}", String::from_utf8_lossy(&n.stderr));
    let (eh, errors) = read_csv(&o.join("errors.csv"));
    assert_eq!(
        eh.join(","),
        "t,ex,ey,ez,evx,evy,evz,eatt_deg,eroll_deg,epitch_deg,eyaw_deg"
    );
    assert_eq!(errors.len(), 501);
    let (ex, eatt) = (col(&eh, "ex"), col(&eh, "eatt_deg"));
    for r in &errors {
        let t = r[0];
        // The truth rotates, so the error rotates with it: compare the norm.
        let e = (r[ex] * r[ex] + r[ex + 1] * r[ex + 1] + r[ex + 2] * r[ex + 2]).sqrt();
        let expect = 0.5 * 20.0 * t * 0.01;
        assert!(
            (e - expect).abs() < 1e-6 * (1.0 + t * t),
            "t {t}: |e| {e} vs {expect}"
        );
        assert!(r[eatt] < 1e-10, "attitude error {} deg", r[eatt]);
    }
    let (nh, nav) = read_csv(&o.join("nav.csv"));
    assert_eq!(
        nh.join(","),
        "t,x,y,z,vx,vy,vz,q0,q1,q2,q3,sx,sy,sz,svx,svy,svz,roll_deg,pitch_deg,yaw_deg"
    );
    assert_eq!(nav[0][0], 0.0);
    check_sidecars(&o, &["nav", "errors", "truth", "imu"]);
}

/// Every column of every file `NAME.csv` has its unit in the file's
/// sidecar `NAME.columns.json`, in the header's order.
fn check_sidecars(o: &Path, files: &[&str]) {
    for f in files {
        let (header, _) = read_csv(&o.join(format!("{f}.csv")));
        let cols: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(o.join(format!("{f}.columns.json"))).unwrap(),
        )
        .unwrap();
        let names: Vec<&str> = cols
            .as_array()
            .unwrap()
            .iter()
            .map(|c| {
                assert!(c["unit"].is_string() && c["meaning"].is_string(), "{c}");
                c["name"].as_str().unwrap()
            })
            .collect();
        assert_eq!(names, header, "{f}");
    }
}

#[test]
fn simulated_noise_has_the_stated_standard_deviation() {
    let d = tmp("noise");
    let sc = write(
        &d,
        "s.toml",
        "duration_s = 50.0\ndt_s = 0.01\n[sensor]\npreset = \"adis16354\"\n",
    );
    let o = d.join("o");
    assert!(
        sins()
            .args([
                "simulate",
                sc.to_str().unwrap(),
                "--out",
                o.to_str().unwrap()
            ])
            .status()
            .unwrap()
            .success()
    );
    let (_, truth) = read_csv(&o.join("truth.csv"));
    let (_, imu) = read_csv(&o.join("imu.csv"));
    // σ_d = N/√dt: 0.26 mg/√Hz and 0.05 °/s/√Hz at 100 Hz; 5000 samples:
    // a sample standard deviation within 4 standard errors (σ/√(2n)).
    let expect = [0.26e-3 * 9.80665 / 0.1, 0.05f64.to_radians() / 0.1];
    for (c, sigma) in [
        (1, expect[0]),
        (2, expect[0]),
        (4, expect[1]),
        (6, expect[1]),
    ] {
        let e: Vec<f64> = imu
            .iter()
            .zip(&truth[1..])
            .map(|(m, t)| m[c] - t[10 + c])
            .collect();
        let n = e.len() as f64;
        let m = e.iter().sum::<f64>() / n;
        let sd = (e.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        assert!(
            (sd / sigma - 1.0).abs() < 4.0 / (2.0 * n).sqrt(),
            "column {c}: {sd} vs {sigma}"
        );
    }
    // allan reads N back from the same log (within the scatter of 50 s of data).
    let a = sins()
        .args([
            "allan",
            o.join("imu.csv").to_str().unwrap(),
            "--out",
            o.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(a.status.success());
    let (ah, adev) = read_csv(&o.join("adev.csv"));
    assert_eq!(ah.join(","), "tau,fx,fy,fz,wx,wy,wz");
    assert_eq!(adev[0][0], 0.01);
    assert!(String::from_utf8_lossy(&a.stdout).contains("wx"));
}

#[test]
fn bad_csv_input_exits_2_naming_the_file_and_line() {
    let d = tmp("csv");
    let sc = write(&d, "s.toml", "[filter]\nkind = \"none\"\n");
    let cases = [
        ("empty.csv", "", "empty"),
        (
            "missing.csv",
            "t,fx,fy,fz,wx,wy\n0.01,0,0,0,0,0\n0.02,0,0,0,0,0\n",
            "missing column `wz`",
        ),
        (
            "short.csv",
            "t,fx,fy,fz,wx,wy,wz\n0.01,0,0,0,0,0,0\n0.02,0,0\n",
            "line 3",
        ),
        (
            "text.csv",
            "t,fx,fy,fz,wx,wy,wz\n0.01,0,0,zero,0,0,0\n",
            "`zero` is not a number",
        ),
        (
            "uniform.csv",
            "t,fx,fy,fz,wx,wy,wz\n0.01,0,0,0,0,0,0\n0.02,0,0,0,0,0,0\n0.04,0,0,0,0,0,0\n",
            "non-uniform",
        ),
        (
            "order.csv",
            "t,fx,fy,fz,wx,wy,wz\n0.02,0,0,0,0,0,0\n0.01,0,0,0,0,0,0\n0.02,0,0,0,0,0,0\n",
            "does not increase",
        ),
    ];
    for (name, text, msg) in cases {
        let p = write(&d, name, text);
        let o = d.join(format!("out-{name}"));
        for args in [
            vec![
                "navigate",
                sc.to_str().unwrap(),
                "--imu",
                p.to_str().unwrap(),
                "--out",
                o.to_str().unwrap(),
            ],
            vec!["allan", p.to_str().unwrap(), "--out", o.to_str().unwrap()],
        ] {
            let out = sins().args(&args).output().unwrap();
            let err = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
            assert!(err.contains(msg) && err.contains(name), "{args:?}: {err}");
            assert!(!o.exists());
        }
    }
}

#[test]
fn a_diverging_navigation_keeps_the_good_rows_and_exits_1() {
    let d = tmp("diverge");
    let sc = write(&d, "s.toml", "[filter]\ninitial_error = \"zero\"\n");
    let imu = write(
        &d,
        "imu.csv",
        "t,fx,fy,fz,wx,wy,wz\n0.01,20,0,-9.8,0,0,0\n0.02,1e300,0,-9.8,0,0,1e300\n0.03,20,0,-9.8,0,0,0\n0.04,20,0,-9.8,0,0,0\n",
    );
    let o = d.join("o");
    let out = sins()
        .args([
            "navigate",
            sc.to_str().unwrap(),
            "--imu",
            imu.to_str().unwrap(),
            "--out",
            o.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("diverged at step 3"), "{err}");
    let (_, nav) = read_csv(&o.join("nav.csv"));
    assert_eq!(nav.len(), 3); // t_0, t_1, t_2
}

const EARTH: &str = r#"
name = "earth"
dt_s = 0.01
duration_s = 20.0
runs = 3
[earth]
model = "wgs84"
[motion]
lat_deg = 47.0
lon_deg = 11.0
h_m = 600.0
velocity_body_mps = [8.0, 0.0, 0.0]
segments = [{ duration_s = 10.0, euler_rate_dps = [0.0, 0.0, 6.0] }, { duration_s = 10.0 }]
[gnss]
rate_hz = 1.0
[sensor]
preset = "ideal"
[filter]
kind = "none"
"#;

#[test]
fn earth_simulate_then_navigate_follows_the_truth_and_writes_the_documented_columns() {
    let d = tmp("earth");
    let sc = write(&d, "e.toml", EARTH);
    let sim = sins()
        .args([
            "simulate",
            sc.to_str().unwrap(),
            "--out",
            d.join("sim").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        sim.status.success(),
        "{}",
        String::from_utf8_lossy(&sim.stderr)
    );
    for f in ["truth.csv", "imu.csv", "gnss.csv"] {
        assert!(d.join("sim").join(f).exists(), "{f}");
    }
    check_sidecars(&d.join("sim"), &["truth", "imu", "gnss"]);
    let (h, rows) = read_csv(&d.join("sim/imu.csv"));
    assert_eq!(h, ["t", "dthx", "dthy", "dthz", "dvx", "dvy", "dvz"]);
    assert_eq!(rows.len(), 2000);
    let nav = sins()
        .args([
            "navigate",
            sc.to_str().unwrap(),
            "--imu",
            d.join("sim/imu.csv").to_str().unwrap(),
            "--truth",
            d.join("sim/truth.csv").to_str().unwrap(),
            "--out",
            d.join("nav").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        nav.status.success(),
        "{}",
        String::from_utf8_lossy(&nav.stderr)
    );
    check_sidecars(&d.join("nav"), &["nav", "errors"]);
    let (h, rows) = read_csv(&d.join("nav/nav.csv"));
    assert_eq!(&h[..3], ["t_gps_s", "lat_deg", "lon_deg"]);
    assert_eq!(h[22], "gnss_used");
    assert_eq!(rows.len(), 2001, "one row per truth row");
    let (_, err) = read_csv(&d.join("nav/errors.csv"));
    let last = err.last().unwrap();
    let pos = (last[1] * last[1] + last[2] * last[2] + last[3] * last[3]).sqrt();
    assert!(pos < 1e-3, "a perfect IMU stays on the truth: {pos} m");
    // Navigate without a truth in Earth mode: a clear error.
    let e = sins()
        .args([
            "navigate",
            sc.to_str().unwrap(),
            "--imu",
            d.join("sim/imu.csv").to_str().unwrap(),
            "--out",
            d.join("x").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(e.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&e.stderr).contains("--truth"));
}

#[test]
fn earth_logs_in_g_or_out_of_order_are_refused_with_the_line() {
    let d = tmp("earth-bad");
    let sc = write(&d, "e.toml", EARTH);
    let truth = write(
        &d,
        "truth.csv",
        "t,lat_deg,lon_deg,h_m,vn_mps,ve_mps,vd_mps,roll_deg,pitch_deg,yaw_deg\n0,47,11,600,0,0,0,0,0,0\n1,47,11,600,0,0,0,0,0,0\n",
    );
    let mut g_units = String::from("t,fx,fy,fz,wx,wy,wz\n");
    for k in 1..=200 {
        g_units.push_str(&format!("{},0.0,0.0,-1.0,0,0,0\n", k as f64 * 0.01));
    }
    let imu = write(&d, "g.csv", &g_units);
    let run = |imu: &Path| {
        sins()
            .args([
                "navigate",
                sc.to_str().unwrap(),
                "--imu",
                imu.to_str().unwrap(),
                "--truth",
                truth.to_str().unwrap(),
                "--out",
                d.join("o").to_str().unwrap(),
            ])
            .output()
            .unwrap()
    };
    let out = run(&imu);
    assert_eq!(out.status.code(), Some(2));
    let msg = String::from_utf8_lossy(&out.stderr);
    assert!(
        msg.contains("g.csv") && msg.contains("look like g"),
        "{msg}"
    );
    let back = write(
        &d,
        "back.csv",
        "t,fx,fy,fz,wx,wy,wz\n0.01,0,0,-9.8,0,0,0\n0.02,0,0,-9.8,0,0,0\n0.015,0,0,-9.8,0,0,0\n",
    );
    let out = run(&back);
    let msg = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        msg.contains("back.csv, line 4") && msg.contains("goes back"),
        "{msg}"
    );
    assert!(
        !d.join("o/nav.csv").exists(),
        "nothing written on bad input"
    );
}

fn repo(p: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(p)
        .to_string_lossy()
        .into_owned()
}

#[test]
fn align_writes_alignment_json_and_refuses_a_mems_heading() {
    let d = tmp("align");
    let out = sins()
        .args([
            "align",
            &repo("data/drive_0708/imu_1934.csv"),
            "--timetag",
            &repo("data/drive_0708/imu_1934.csv.tag"),
            "--lat-deg",
            "40.0966",
            "--lon-deg",
            "-105.1474",
            "--h-m",
            "1601.5",
            "--from",
            "0",
            "--to",
            "30",
            "--mount-rpy-deg=-179.3639,6.7603,-174.6124",
            "--out",
            d.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains("heading refused") && err.contains("GNSS course"),
        "{err}"
    );
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("alignment.json")).unwrap()).unwrap();
    for k in [
        "roll_deg",
        "pitch_deg",
        "roll_sigma_deg",
        "pitch_sigma_deg",
        "yaw_sigma_deg",
    ] {
        assert!(j[k].as_f64().is_some(), "{k}: {j}");
    }
    assert!(j["yaw_deg"].is_null());
    assert_eq!(j["method"], "levelling (heading refused)");
    assert!((j["roll_deg"].as_f64().unwrap() + 1.17).abs() < 0.05);
    // Bad arguments: exit 2 with the reason, nothing written.
    let d2 = tmp("align-bad");
    for (args, want) in [
        (vec!["--lat-deg", "95"], "--lat-deg 95 is out of range"),
        (
            vec!["--lat-deg", "40", "--sensor", "nope"],
            "unknown sensor preset",
        ),
        (
            vec!["--lat-deg", "40", "--mount-rpy-deg", "1,2"],
            "three finite angles",
        ),
    ] {
        let mut a = vec![
            "align".to_owned(),
            repo("data/drive_0708/imu_1934.csv"),
            "--timetag".into(),
            repo("data/drive_0708/imu_1934.csv.tag"),
            "--lon-deg".into(),
            "0".into(),
            "--h-m".into(),
            "0".into(),
            "--out".into(),
            d2.to_string_lossy().into_owned(),
        ];
        a.extend(args.iter().map(|s| (*s).to_owned()));
        let out = sins().args(&a).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(err.contains(want), "{want}: {err}");
        assert!(!d2.join("alignment.json").exists());
    }
}

#[test]
fn navigate_smooth_writes_the_forward_solution_beside_the_smoothed_one() {
    let d = tmp("smooth");
    let out = sins()
        .args([
            "navigate",
            &repo("configs/real/drive_0708.toml"),
            "--out",
            d.to_str().unwrap(),
            "--smooth",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let nav = std::fs::read_to_string(d.join("nav.csv")).unwrap();
    let fwd = std::fs::read_to_string(d.join("forward.csv")).unwrap();
    assert_eq!(nav.lines().next(), fwd.lines().next());
    assert_eq!(nav.lines().count(), fwd.lines().count());
    assert_ne!(nav, fwd);
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap()).unwrap();
    assert_eq!(j["smoothed"], true);
    assert!(
        j["forward_scores"]["max_h_m"].as_f64().unwrap() > j["scores"]["max_h_m"].as_f64().unwrap()
    );
}

#[test]
fn calibrate_finds_the_drives_imu_timing_and_writes_its_table() {
    let d = tmp("calibrate");
    let out = sins()
        .args([
            "calibrate",
            &repo("configs/real/drive_0708.toml"),
            "--values=-0.25:-0.15:0.05",
            "--out",
            d.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
    );
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains("best imu.time_offset_s = -0.2 "),
        "{stderr}"
    );
    assert!(
        stderr.contains("the scenario has imu.time_offset_s = -0.2"),
        "{stderr}"
    );
    // stdout is the table alone, as written to calibration.csv.
    assert_eq!(
        stdout,
        std::fs::read_to_string(d.join("calibration.csv")).unwrap()
    );
    let (h, rows) = read_csv(&d.join("calibration.csv"));
    assert_eq!(h[0], "value");
    assert_eq!(
        rows.iter().map(|r| r[0]).collect::<Vec<_>>(),
        [-0.25, -0.2, -0.15]
    );
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("calibration.json")).unwrap())
            .unwrap();
    assert_eq!(j["best"], -0.2);
    let r = j["refined"].as_f64().unwrap();
    assert!((-0.25..-0.15).contains(&r), "{r}");
    // Bad values: exit 2 naming the option, nothing written.
    let bad = tmp("calibrate-bad");
    let out = sins()
        .args([
            "calibrate",
            &repo("configs/real/drive_0708.toml"),
            "--values=0.1:0:0.05",
            "--out",
            bad.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--values") && err.contains("below FROM"),
        "{err}"
    );
    assert!(!bad.join("calibration.csv").exists());
}

#[test]
fn job_size_is_bounded_by_the_limits_and_check_says_the_work() {
    let d = tmp("limits");
    for (text, want) in [
        (
            "name = \"x\"\ndt_s = 1e-300\nduration_s = 1.0\n",
            "1e-300 s is 1.000e300 steps",
        ),
        ("name = \"x\"\nduration_s = 1e9\n", "limits.max_steps"),
        (
            "name = \"x\"\nduration_s = 60.0\nruns = 100000000\n",
            "above limits.max_runs",
        ),
        (
            "name = \"x\"\nduration_s = 1e6\nruns = 10000\n",
            "above limits.max_work",
        ),
    ] {
        let sc = write(&d, "s.toml", text);
        let o = d.join("o");
        let check = vec!["check", sc.to_str().unwrap()];
        let run = vec!["run", sc.to_str().unwrap(), "--out", o.to_str().unwrap()];
        for args in [check, run] {
            let out = sins().args(&args).output().unwrap();
            let err = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{}: {err}", args[0]);
            assert!(err.contains(want), "{}: {want}: {err}", args[0]);
        }
    }
    assert!(!d.join("o").exists());
    // --runs: 0, and above the limit, refused before anything runs.
    let sc = write(&d, "ok.toml", "name = \"x\"\nduration_s = 1.0\nruns = 2\n");
    for (r, want) in [
        ("0", "must be ≥ 1"),
        ("18446744073709551615", "limits.max_runs"),
    ] {
        let out = sins()
            .args([
                "run",
                sc.to_str().unwrap(),
                "--runs",
                r,
                "--out",
                d.join("o").to_str().unwrap(),
            ])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(
            err.contains(&format!("--runs {r}")) && err.contains(want),
            "{err}"
        );
    }
    // A limit raised explicitly admits the job; check states its size.
    let sc = write(
        &d,
        "big.toml",
        "name = \"x\"\nduration_s = 1.0\nruns = 2\n[limits]\nmax_runs = 1e12\n",
    );
    let out = sins()
        .args(["check", sc.to_str().unwrap()])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains("100 steps per realisation × 2 realisations = 2.000e2 realisation-steps"),
        "{err}"
    );
    // A trajectory segment far longer than the run does not hang check.
    let sc = write(
        &d,
        "long.toml",
        "name = \"x\"\nduration_s = 60.0\n[trajectory]\nsegments = [{ kind = \"constant\", duration_s = 1e12, accel_mps2 = [1.0, 0.0, 0.0], rate_dps = [0.0, 0.0, 1.0] }]\n",
    );
    let out = sins()
        .args(["check", sc.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn a_non_finite_number_is_refused_wherever_it_is() {
    let d = tmp("nan");
    for (text, key) in [
        (
            "name = \"x\"\nduration_s = 1.0\n[filter]\nkind = \"none\"\n[filter.initial_sigma]\nposition_m = nan\n",
            "filter.initial_sigma.position_m: NaN is not finite",
        ),
        (
            "name = \"x\"\nduration_s = 1.0\n[gnss]\nsigma_velocity_mps = inf\n",
            "gnss.sigma_velocity_mps: inf is not finite",
        ),
    ] {
        let sc = write(&d, "s.toml", text);
        let out = sins()
            .args(["check", sc.to_str().unwrap()])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(err.contains(key), "{key}: {err}");
    }
}

/// Writes `rows` (with `head`) as a CSV.
fn write_csv(p: &Path, head: &[String], rows: &[Vec<f64>]) {
    let mut s = head.join(",");
    s.push('\n');
    for r in rows {
        s.push_str(&r.iter().map(f64::to_string).collect::<Vec<_>>().join(","));
        s.push('\n');
    }
    std::fs::write(p, s).unwrap();
}

#[test]
fn paper_navigate_refuses_bad_truths_and_takes_unix_epoch_stamps() {
    let d = tmp("navbad");
    let sc = write(
        &d,
        "s.toml",
        "duration_s = 2.0\ndt_s = 0.01\n[sensor]\npreset = \"ideal\"\n[filter]\nkind = \"none\"\n",
    );
    let o = d.join("o");
    let s = sins()
        .args([
            "simulate",
            sc.to_str().unwrap(),
            "--out",
            o.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(s.status.success(), "{}", String::from_utf8_lossy(&s.stderr));
    let (th, truth) = read_csv(&o.join("truth.csv"));
    let (ih, imu) = read_csv(&o.join("imu.csv"));
    let navigate = |imu_rows: &[Vec<f64>], truth_rows: &[Vec<f64>]| {
        let (ip, tp) = (d.join("i.csv"), d.join("t.csv"));
        write_csv(&ip, &ih, imu_rows);
        write_csv(&tp, &th, truth_rows);
        let out = sins()
            .args([
                "navigate",
                sc.to_str().unwrap(),
                "--imu",
                ip.to_str().unwrap(),
                "--truth",
                tp.to_str().unwrap(),
                "--out",
                d.join("n").to_str().unwrap(),
            ])
            .output()
            .unwrap();
        (
            out.status.code(),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    };
    // A zero quaternion in the truth.
    let mut bad = truth.clone();
    bad[3][7..11].fill(0.0);
    let (code, err) = navigate(&imu, &bad);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("line 5") && err.contains("norm 0"), "{err}");
    // A truth that starts after the IMU log.
    let late: Vec<Vec<f64>> = truth
        .iter()
        .map(|r| {
            let mut r = r.clone();
            r[0] += 1000.0;
            r
        })
        .collect();
    let (code, err) = navigate(&imu, &late);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("no IMU sample after"), "{err}");
    // A huge stamp: the interval is not finite.
    let mut huge = imu.clone();
    let n = huge.len();
    huge[n - 1][0] = 1.7e308;
    huge[0][0] = -1.7e308;
    let (code, err) = navigate(&huge, &truth);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("no finite, increasing sample interval"),
        "{err}"
    );
    // Unix-epoch stamps (a valid log): accepted, the same solution.
    let shift = |rows: &[Vec<f64>]| -> Vec<Vec<f64>> {
        rows.iter()
            .map(|r| {
                let mut r = r.clone();
                r[0] += 1.7e9;
                r
            })
            .collect()
    };
    let (code, err) = navigate(&shift(&imu), &shift(&truth));
    assert_eq!(code, Some(0), "{err}");
}

#[test]
fn a_run_whose_statistics_stop_being_finite_exits_1_with_a_verdict() {
    let d = tmp("inf");
    let sc = write(
        &d,
        "s.toml",
        "name = \"x\"\nduration_s = 1.0\nruns = 2\n[trajectory]\ninitial_velocity_mps = [1e300, 0.0, 0.0]\n",
    );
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
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("stop being finite") && err.contains("rms_pos"),
        "{err}"
    );
    // Not a result: nothing replaces what --out held.
    assert!(!d.join("o").exists());
}

fn run_into(sc: &Path, out: &Path, seed: &str) -> std::process::Output {
    sins()
        .args(["run", sc.to_str().unwrap(), "--out"])
        .arg(out)
        .args(["--quiet", "--seed", seed])
        .output()
        .unwrap()
}

fn entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// A process id no process has (a child that has exited).
fn dead_pid() -> u32 {
    let mut c = Command::new("true").spawn().unwrap();
    let pid = c.id();
    c.wait().unwrap();
    pid
}

#[test]
fn a_result_is_committed_whole_and_a_failed_commit_keeps_the_previous_one() {
    let d = tmp("commit");
    let sc = write(&d, "s.toml", SMALL);
    let out = d.join("r");
    assert!(run_into(&sc, &out, "1").status.success());
    let first = std::fs::read(out.join("rms.csv")).unwrap();
    // A leftover of a killed process beside and inside the target is removed.
    let dead = dead_pid();
    std::fs::create_dir(d.join(format!(".r.sins-stage-{dead}-0-0"))).unwrap();
    write(&out, &format!(".rms.csv.{dead}-0-000000001.tmp"), "junk");
    // The directory holds only result files: replaced as a whole (one
    // rename), leaving nothing else beside it.
    assert!(run_into(&sc, &out, "2").status.success());
    let second = std::fs::read(out.join("rms.csv")).unwrap();
    assert_ne!(first, second, "seed 2 differs from seed 1");
    assert_eq!(entries(&d), ["r", "s.toml"]);
    assert_eq!(
        entries(&out),
        [
            "finals.columns.json",
            "finals.csv",
            "rms.columns.json",
            "rms.csv",
            "scenario.toml",
            "summary.json"
        ]
    );
    // A file of the user's own makes it a file-by-file commit that keeps it.
    write(&out, "notes.txt", "mine");
    assert!(run_into(&sc, &out, "1").status.success());
    assert_eq!(std::fs::read(out.join("rms.csv")).unwrap(), first);
    assert_eq!(
        entries(&out),
        [
            "finals.columns.json",
            "finals.csv",
            "notes.txt",
            "rms.columns.json",
            "rms.csv",
            "scenario.toml",
            "summary.json"
        ]
    );
    // A directory where a result file goes: refused before anything moves.
    std::fs::remove_file(out.join("summary.json")).unwrap();
    std::fs::create_dir(out.join("summary.json")).unwrap();
    let o = run_into(&sc, &out, "2");
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("summary.json") && err.contains("not a regular file"),
        "{err}"
    );
    assert_eq!(std::fs::read(out.join("rms.csv")).unwrap(), first);
    assert_eq!(
        entries(&out),
        [
            "finals.columns.json",
            "finals.csv",
            "notes.txt",
            "rms.columns.json",
            "rms.csv",
            "scenario.toml",
            "summary.json"
        ]
    );
    // A file where the directory goes.
    let o = run_into(&sc, &d.join("s.toml"), "1");
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("not a directory"));
}

#[cfg(unix)]
#[test]
fn a_signal_stops_the_run_and_keeps_the_previous_result() {
    let d = tmp("signal");
    let sc = write(&d, "s.toml", SMALL);
    let big = write(
        &d,
        "big.toml",
        "name = \"big\"\nduration_s = 20.0\nruns = 100000\n[sensor]\nerrors = \"real\"\n",
    );
    let out = d.join("r");
    assert!(run_into(&sc, &out, "1").status.success());
    let before = std::fs::read(out.join("rms.csv")).unwrap();
    for (signal, code) in [("INT", 130), ("TERM", 143)] {
        let child = sins()
            .args(["run", big.to_str().unwrap(), "--out"])
            .arg(&out)
            .args(["--quiet", "--threads", "1"])
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(700));
        let k = Command::new("kill")
            .args([format!("-{signal}"), child.id().to_string()])
            .status()
            .unwrap();
        assert!(k.success());
        let o = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(code), "SIG{signal}: {err}");
        assert!(err.contains("interrupted"), "{err}");
        assert_eq!(std::fs::read(out.join("rms.csv")).unwrap(), before);
        assert_eq!(entries(&d), ["big.toml", "r", "s.toml"]);
    }
}

#[cfg(unix)]
#[test]
fn a_signal_stops_a_calibration_and_writes_nothing() {
    let d = tmp("signal-calibrate");
    let out = d.join("c");
    // 401 runs over the drive: far longer than the signal's delay.
    let child = sins()
        .args([
            "calibrate",
            &repo("configs/real/drive_0708.toml"),
            "--values=-0.4:0:0.001",
            "--out",
        ])
        .arg(&out)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(700));
    let k = Command::new("kill")
        .args(["-INT".to_owned(), child.id().to_string()])
        .status()
        .unwrap();
    assert!(k.success());
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted"), "{err}");
    assert!(o.stdout.is_empty());
    assert!(entries(&d).is_empty(), "{:?}", entries(&d));
}

#[cfg(unix)]
#[test]
fn endless_inputs_are_refused_at_their_stated_limit() {
    let d = tmp("endless");
    let base = write(&d, "b.toml", "base = \"/dev/zero\"\n");
    for sc in [Path::new("/dev/zero"), base.as_path()] {
        let o = sins().arg("check").arg(sc).output().unwrap();
        assert_eq!(o.status.code(), Some(2));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains("/dev/zero") && err.contains("1048576 bytes"),
            "{err}"
        );
    }
    let o = sins()
        .args(["allan", "/dev/zero", "--out"])
        .arg(d.join("o"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("longer than 65536 bytes"));
    assert!(!d.join("o").exists());
}

#[test]
fn an_overconfident_filter_gets_a_verdict_and_exit_3_when_asked() {
    let d = tmp("nees");
    // With the paper's integrator the filter does not model the integration
    // error (about 0.1 m/ms · dt at 20 m/s²): its NEES climbs to ~50 by 1 s.
    // With RK4 the same filter is consistent (NEES ≈ 3).
    for (integrator, inconsistent) in [("paper", true), ("rk4", false)] {
        let sc = write(
            &d,
            &format!("{integrator}.toml"),
            &format!(
                "name = \"n\"\nduration_s = 1.0\nruns = 24\n[sensor]\nerrors = \"ideal\"\n\
                 [filter]\nintegrator = \"{integrator}\"\n"
            ),
        );
        let out = d.join(integrator);
        let o = sins()
            .args([
                "run",
                sc.to_str().unwrap(),
                "--quiet",
                "--fail-inconsistent",
                "--out",
            ])
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        let c = &summary["consistency"];
        if inconsistent {
            assert_eq!(o.status.code(), Some(3), "{err}");
            assert!(err.contains("overconfident"), "{err}");
            assert_eq!(c["verdict"], "inconsistent");
            assert!(c["fraction_above"].as_f64().unwrap() > 0.5, "{c}");
        } else {
            assert!(o.status.success(), "{err}");
            assert!(!err.contains("inconsistent"), "{err}");
            assert_eq!(c["verdict"], "consistent");
        }
    }
}

#[test]
fn result_rows_are_bounded_and_check_says_the_memory() {
    let d = tmp("rows");
    // 2e6 steps: 2e6 + 1 rows of rms.csv, above limits.max_rows = 1e6.
    let big = write(
        &d,
        "big.toml",
        "name = \"rows\"\ndt_s = 0.001\nduration_s = 2000.0\n[earth]\nmodel = \"wgs84\"\n\
         [filter]\nkind = \"none\"\n[motion]\nsegments = [{ duration_s = 2000.0 }]\n",
    );
    let o = sins().arg("check").arg(&big).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("output.decimation") && err.contains("limits.max_rows"),
        "{err}"
    );
    // Decimated, run fits; simulate (a row per step) does not.
    let ok = write(
        &d,
        "ok.toml",
        "base = \"big.toml\"\n[output]\ndecimation = 10\n",
    );
    let o = sins().arg("check").arg(&ok).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("MiB") && err.contains("whatever the number of realisations"),
        "{err}"
    );
    let o = sins()
        .args(["simulate", ok.to_str().unwrap(), "--out"])
        .arg(d.join("sim"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("limits.max_rows"), "{err}");
    assert!(!d.join("sim").exists());
    // Raised explicitly, it is accepted.
    let raised = write(
        &d,
        "raised.toml",
        "base = \"big.toml\"\n[limits]\nmax_rows = 3e6\n",
    );
    assert!(
        sins()
            .arg("check")
            .arg(&raised)
            .output()
            .unwrap()
            .status
            .success()
    );
}

#[test]
fn plot_draws_a_run_as_png_and_svg() {
    let d = tmp("plot");
    let sc = write(&d, "s.toml", SMALL);
    let out = d.join("r");
    assert!(run_into(&sc, &out, "1").status.success());
    let o = sins().arg("plot").arg(&out).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for stem in ["rms", "nees"] {
        let png = std::fs::read(out.join(format!("{stem}.png"))).unwrap();
        assert!(png.starts_with(b"\x89PNG"), "{stem}.png");
        let svg = std::fs::read_to_string(out.join(format!("{stem}.svg"))).unwrap();
        assert!(svg.contains("<svg"), "{stem}.svg");
    }
    // The figures belong to the result: the next run still commits whole.
    assert!(run_into(&sc, &out, "2").status.success());
    assert_eq!(
        entries(&out),
        [
            "finals.columns.json",
            "finals.csv",
            "rms.columns.json",
            "rms.csv",
            "scenario.toml",
            "summary.json"
        ]
    );
    // Without a filter there is no NEES figure.
    let free = write(
        &d,
        "free.toml",
        "name = \"free\"\nduration_s = 1.0\nruns = 2\n[filter]\nkind = \"none\"\n",
    );
    let fo = d.join("free");
    assert!(run_into(&free, &fo, "1").status.success());
    assert!(
        sins()
            .arg("plot")
            .arg(&fo)
            .output()
            .unwrap()
            .status
            .success()
    );
    assert!(fo.join("rms.png").is_file() && !fo.join("nees.png").exists());
    // Not a run's directory.
    let o = sins().arg("plot").arg(&d).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("rms.csv"));
}

#[test]
fn set_overrides_any_value_and_the_resolved_scenario_reruns_the_same() {
    let d = tmp("set");
    let sc = write(&d, "s.toml", SMALL);
    let out = d.join("r");
    let o = sins()
        .args([
            "run",
            sc.to_str().unwrap(),
            "--quiet",
            "--set",
            "runs=3",
            "--set",
        ])
        .arg("filter.integrator=\"rk4\"")
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["runs"], 3);
    assert_eq!(summary["filter"]["integrator"], "rk4");
    // The resolved scenario written beside the result gives the same bytes.
    let again = d.join("again");
    let o = sins()
        .arg("run")
        .arg(out.join("scenario.toml"))
        .args(["--quiet", "--out"])
        .arg(&again)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        std::fs::read(out.join("rms.csv")).unwrap(),
        std::fs::read(again.join("rms.csv")).unwrap()
    );
    // `sins check` with one bad --set: exit 2 and its message.
    let refused = |bad: &str| {
        let o = sins()
            .args(["check", sc.to_str().unwrap(), "--set", bad])
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2));
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    // A bad assignment or key is an error naming it.
    for bad in ["noequals", "bogus=1"] {
        let err = refused(bad);
        assert!(err.contains(bad.split('=').next().unwrap()), "{err}");
    }
    // An assignment the schema refuses is blamed on the --set, not on the
    // file it is laid over.
    for (bad, says) in [
        ("bogus.key=1", "unknown field `bogus`"),
        ("output.decimation=\"ten\"", "output.decimation"),
    ] {
        let err = refused(bad);
        assert!(
            err.starts_with(&format!("error: --set {}", bad.split('=').next().unwrap()))
                && err.contains(says)
                && err.contains("laid over"),
            "{err}"
        );
    }
}

#[test]
fn a_sensor_file_works_as_a_preset_and_sensors_prints_it() {
    let d = tmp("sensorfile");
    std::fs::create_dir_all(d.join("sub")).unwrap();
    write(
        &d,
        "sub/my-imu.toml",
        "name = \"my-imu\"\ndescription = \"a bench IMU\"\n[gyro]\nnoise_density_dps_rthz = 0.01\n\
         [accel]\nnoise_density_ug_rthz = 100.0\n",
    );
    // Named relative to the file that names it, inherited from elsewhere.
    write(
        &d,
        "sub/base.toml",
        "name = \"b\"\nduration_s = 1.0\nruns = 2\n[sensor]\npreset = \"my-imu.toml\"\nerrors = \"real\"\n",
    );
    let top = write(&d, "top.toml", "base = \"sub/base.toml\"\n");
    let o = sins().arg("check").arg(&top).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("my-imu.toml"));
    assert!(run_into(&top, &d.join("r"), "1").status.success());
    let o = sins()
        .arg("sensors")
        .arg(d.join("sub/my-imu.toml"))
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success());
    // 0.01 °/s/√Hz = 1.745329e-4 rad/s/√Hz
    assert!(text.contains("1.745329e-4"), "{text}");
    let o = sins().arg("sensors").output().unwrap();
    assert!(String::from_utf8_lossy(&o.stdout).contains("mpu6050"));
    // A missing or malformed sensor file is an error naming the key.
    write(&d, "sub/base.toml", "[sensor]\npreset = \"nothere.toml\"\n");
    let o = sins().arg("check").arg(&top).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("sensor.preset") && err.contains("nothere.toml"),
        "{err}"
    );
    let o = sins().args(["sensors", "adis9999"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn allan_writes_a_sensor_fragment_that_reads_back() {
    let d = tmp("allanfrag");
    let sc = write(
        &d,
        "rest.toml",
        "name = \"rest\"\ndt_s = 0.01\nduration_s = 200.0\n[trajectory]\nsegments = [{ kind = \
         \"constant\", duration_s = 200.0, accel_mps2 = [0.0, 0.0, 0.0], rate_dps = [0.0, 0.0, \
         0.0] }]\n[sensor]\npreset = \"adis16488\"\nerrors = \"ideal\"\n[filter]\nkind = \"none\"\n",
    );
    let sim = d.join("sim");
    let o = sins()
        .args(["simulate", sc.to_str().unwrap(), "--out"])
        .arg(&sim)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let a = d.join("a");
    let o = sins()
        .arg("allan")
        .arg(sim.join("imu.csv"))
        .arg("--out")
        .arg(&a)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // The fragment is a sensor file: a scenario can name it as its preset.
    let frag = std::fs::read_to_string(a.join("sensor.toml")).unwrap();
    let key = "noise_density_dps_rthz = [";
    let i = frag.find(key).expect("gyro white noise") + key.len();
    let first: f64 = frag[i..].split(',').next().unwrap().trim().parse().unwrap();
    // The ADIS16488's 0.005 °/s/√Hz, within the estimate's spread (20 000
    // samples: a few per cent).
    assert!((first / 0.005 - 1.0).abs() < 0.1, "{first}");
    let use_it = write(
        &d,
        "use.toml",
        "base = \"rest.toml\"\n[sensor]\npreset = \"a/sensor.toml\"\n",
    );
    let o = sins().arg("check").arg(&use_it).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn another_commands_files_are_kept_when_a_result_lands_beside_them() {
    let d = tmp("kinds");
    let sc = write(&d, "s.toml", SMALL);
    let out = d.join("r");
    let o = sins()
        .args(["simulate", sc.to_str().unwrap(), "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let imu = std::fs::read(out.join("imu.csv")).unwrap();
    // A run into the simulation's directory keeps the logs (and replaces
    // simulate's scenario.toml with its own).
    assert!(run_into(&sc, &out, "1").status.success());
    assert_eq!(
        entries(&out),
        [
            "finals.columns.json",
            "finals.csv",
            "imu.columns.json",
            "imu.csv",
            "rms.columns.json",
            "rms.csv",
            "scenario.toml",
            "summary.json",
            "truth.columns.json",
            "truth.csv"
        ]
    );
    assert_eq!(std::fs::read(out.join("imu.csv")).unwrap(), imu);
    // The resolved scenario loads from anywhere (its files by absolute path).
    let elsewhere = tmp("kinds-elsewhere");
    std::fs::copy(out.join("scenario.toml"), elsewhere.join("copy.toml")).unwrap();
    let o = sins()
        .arg("check")
        .arg(elsewhere.join("copy.toml"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn the_resolved_scenario_of_a_log_run_reruns_from_another_directory() {
    let d = tmp("logcopy");
    let drive = repo("configs/real/drive_0708.toml");
    let a = d.join("a");
    let o = sins()
        .args(["navigate", &drive, "--out"])
        .arg(&a)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let copy = d.join("elsewhere");
    std::fs::create_dir_all(&copy).unwrap();
    std::fs::copy(a.join("scenario.toml"), copy.join("s.toml")).unwrap();
    let b = d.join("b");
    let o = sins()
        .arg("navigate")
        .arg(copy.join("s.toml"))
        .arg("--out")
        .arg(&b)
        .current_dir(&copy)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        std::fs::read(a.join("nav.csv")).unwrap(),
        std::fs::read(b.join("nav.csv")).unwrap()
    );
}

/// The 28-state filter's `nav.csv` carries its sensor-error estimates,
/// named as in `truth.csv`: started at the realisation's own errors
/// (`initial_sensor_errors = "true"`), its first row is the truth's.
#[test]
fn navigate_writes_the_sensor_error_estimates_of_28_states() {
    let d = tmp("nav28");
    let sc = write(
        &d,
        "s.toml",
        "duration_s = 0.5\n[sensor]\nerrors = \"real\"\n[sensor.gyro]\nbias_sigma_dps = 0.015\n\
         [sensor.accel]\nbias_sigma_mg = 0.5\n[filter]\nstates = 28\ninitial_sensor_errors = \"true\"\n",
    );
    let o = d.join("o");
    let sim = sins()
        .args([
            "simulate",
            sc.to_str().unwrap(),
            "--out",
            o.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        sim.status.success(),
        "{}",
        String::from_utf8_lossy(&sim.stderr)
    );
    let n = sins()
        .args([
            "navigate",
            sc.to_str().unwrap(),
            "--imu",
            o.join("imu.csv").to_str().unwrap(),
            "--truth",
            o.join("truth.csv").to_str().unwrap(),
            "--out",
            d.join("n").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(n.status.success(), "{}", String::from_utf8_lossy(&n.stderr));
    let (th, truth) = read_csv(&o.join("truth.csv"));
    let (nh, nav) = read_csv(&d.join("n/nav.csv"));
    let names = [
        "sax", "say", "saz", "swx", "swy", "swz", "bax", "bay", "baz", "bwx", "bwy", "bwz",
    ];
    assert!(nh.ends_with(&names.map(String::from)), "{nh:?}");
    for name in names {
        let (a, b) = (nav[0][col(&nh, name)], truth[0][col(&th, name)]);
        assert!(b != 0.0 && a == b, "{name}: {a} vs {b}");
    }
}

#[test]
fn check_of_a_log_scenario_names_its_logs_not_a_monte_carlo_job() {
    let o = sins()
        .args(["check", &repo("configs/real/drive_0708.toml")])
        .output()
        .unwrap();
    assert!(o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("a scenario for recorded logs")
            && err.contains("imu_1934.csv")
            && !err.contains("realisation"),
        "{err}"
    );
}
