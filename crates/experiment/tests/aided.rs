//! The aided run over logs: a simulated drive closes the loop (the filter
//! must be consistent where the truth is known), and bad input gets a clear
//! error naming the file and what is wrong.

use std::path::{Path, PathBuf};

use sins_experiment::Scenario;
use sins_experiment::files::earth::simulate;
use sins_experiment::realdata::aided::{AidedOptions, AidedRun, navigate_aided};

/// A drive with a stop, turns and a hill; an ADIS16488 with every error term
/// (turn-on biases of up to 0.2 °/s and 16 mg); RTK-like GNSS at 4 Hz.
const SIM: &str = r#"
name = "sim-drive"
dt_s = 0.01
duration_s = 150.0
seed = 3
[earth]
model = "wgs84"
[motion]
lat_deg = 40.0966
lon_deg = -105.1474
h_m = 1601.5
yaw_deg = -6.0
start_gps_s = 1436038458.5
segments = [
    { duration_s = 20.0 },
    { duration_s = 8.0, accel_body_mps2 = [1.5, 0.0, 0.0] },
    { duration_s = 20.0 },
    { duration_s = 6.0, euler_rate_dps = [0.0, 0.0, 15.0] },
    { duration_s = 15.0, accel_body_mps2 = [0.3, 0.0, 0.0] },
    { duration_s = 10.0, euler_rate_dps = [0.0, 0.5, 0.0] },
    { duration_s = 10.0, euler_rate_dps = [0.0, -0.5, 0.0] },
    { duration_s = 24.0, euler_rate_dps = [0.0, 0.0, -15.0] },
    { duration_s = 37.0, accel_body_mps2 = [-0.2, 0.0, 0.0] },
]
[imu]
output = "increments"
[gnss]
rate_hz = 4.0
sigma_horizontal_m = 0.02
sigma_vertical_m = 0.04
sigma_velocity_mps = 0.03
lever_arm_m = [0.0, -0.05, -0.65]
[sensor]
preset = "adis16488"
errors = "all"
[filter]
kind = "none"
"#;

struct Dir(PathBuf);
impl Drop for Dir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn temp(name: &str) -> Dir {
    let d = std::env::temp_dir().join(format!("sins-aided-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    Dir(d)
}

/// Simulates the drive into `dir` (truth.csv, imu.csv, gnss.csv).
fn simulate_into(dir: &Path) {
    simulate_from(dir, SIM);
}

/// Simulates another scenario's files into `dir`.
fn simulate_from(dir: &Path, base: &str) {
    let sc = Scenario::from_text(base, Path::new("sim.toml")).unwrap();
    let files = simulate(&sc, sc.earth().unwrap(), 3, 0);
    std::fs::write(dir.join("truth.csv"), &files.truth).unwrap();
    std::fs::write(dir.join("imu.csv"), &files.imu).unwrap();
    std::fs::write(dir.join("gnss.csv"), files.gnss.unwrap()).unwrap();
}

/// The aided scenario over the simulated files (paths relative to `dir`).
fn aided_text(kind: &str, extra: &str) -> String {
    aided_text_from(SIM, kind, extra)
}

/// The same over the files simulated from another `base` scenario.
fn aided_text_from(base: &str, kind: &str, extra: &str) -> String {
    format!(
        "{}\n[log]\nimu = \"imu.csv\"\nimu_start_gps_s = 1436038458.5\ngnss = \"gnss.csv\"\n\
         truth = \"truth.csv\"\n[gnss.outages]\nstart_s = 30.0\nlength_s = 15.0\nperiod_s = 30.0\n\
         end_margin_s = 10.0\n{extra}",
        base.replace(
            "kind = \"none\"",
            &format!("kind = \"{kind}\"\nstates = 15")
        )
    )
}

fn run(dir: &Path, text: &str) -> Result<AidedRun, String> {
    let sc = Scenario::from_text(text, &dir.join("aided.toml")).map_err(|e| e.to_string())?;
    navigate_aided(&sc, AidedOptions::default()).map_err(|e| e.to_string())
}

#[test]
fn a_simulated_drive_closes_the_loop_consistently() {
    let dir = temp("loop");
    simulate_into(&dir.0);
    let mut medians = Vec::new();
    for kind in ["ekf", "ukf"] {
        let r = run(&dir.0, &aided_text(kind, "")).unwrap();
        let s = &r.summary;
        let x = s.scores.as_ref().unwrap();
        medians.push(x.end_h_median_m);
        eprintln!(
            "{kind}: outage-end median {:.3} m, max {:.3} m, inside 3σ {:.3}, position NIS {:.2}, velocity NIS {:.2}",
            x.end_h_median_m,
            x.end_h_max_m,
            x.inside_3sigma,
            s.nis.position_mean,
            s.nis.velocity_mean
        );
        assert_eq!(x.truth, "trajectory");
        assert_eq!(x.outages, 4);
        // Consistent on a known model: the mean NIS of ~300 epochs of 3 dof
        // within ±25 % of 3 (its 99.9 % interval is ±12 % for independent
        // epochs; neighbouring epochs are correlated), and the withheld
        // epochs inside 3σ about as often as a Gaussian's 98.9 %.
        for (what, v) in [
            ("position", s.nis.position_mean),
            ("velocity", s.nis.velocity_mean),
        ] {
            assert!((2.25..3.75).contains(&v), "{kind} {what} NIS {v}");
        }
        assert!(x.inside_3sigma > 0.9, "{kind}: {}", x.inside_3sigma);
        // An ADIS16488 coasts 15 s to a couple of metres.
        assert!(x.end_h_max_m < 4.0, "{kind}: {}", x.end_h_max_m);
        // Nothing rejected on clean data.
        assert_eq!(s.counts.position_rejected, 0);
    }
    // The square-root UKF is the UKF.
    let u = run(&dir.0, &aided_text("ukf", "")).unwrap();
    let q = run(&dir.0, &aided_text("srukf", "")).unwrap();
    let (a, b) = (
        u.summary.scores.unwrap().end_h_mean_m,
        q.summary.scores.unwrap().end_h_mean_m,
    );
    assert!((a - b).abs() < 1e-6 * a, "{a} vs {b}");
    // The EKF and the UKF run one model (the EKF's Φ is the derivative of
    // the propagation): on a drive this gentle they end the outages alike.
    // (When the EKF let its bias errors decay as Gauss–Markov errors, it
    // forgot the 16 mg turn-on accelerometer bias before the first turn
    // told it from the tilt, and ended at 1.2 m median against 0.5 m.)
    let (me, mu) = (medians[0], medians[1]);
    assert!((me - mu).abs() < 0.1 * mu, "EKF {me} m, UKF {mu} m");
}

#[test]
fn the_course_heading_takes_the_earth_rate_out_of_the_gyro_biases() {
    // A start without gyrocompassing: the standing period's mean rate holds
    // the Earth's horizontal rate (ω_ie cos φ ≈ 11.5 °/h at 40° N), which
    // levelling cannot tell from a gyro bias without the heading. Once the
    // course sets the heading, the runner removes it, and the gyro biases
    // are the gyros' own to the averaging noise. The gyros here are quieter
    // than the ADIS16488 (0.03 °/√h, no in-run drift: 0.4 °/h over 20 s)
    // but keep its 0.2 °/s turn-on bias, so gyrocompassing stays refused
    // and the Earth rate (5.7 °/h on x, −9.9 °/h on y heading 60°) stands
    // far out of the noise; both axes are checked, so a wrong sign of the
    // heading (y flips) fails too. With a fine alignment, zero-velocity
    // updates run while the heading is unknown; they must not read the
    // Earth rate's misplaced part as a tilt and push it into the biases.
    let dir = temp("earth-rate");
    let base = SIM.replace("yaw_deg = -6.0", "yaw_deg = 60.0").replace(
        "errors = \"all\"",
        "errors = \"all\"\ngyro = { noise_density_deg_rth = 0.03, bias_instability_deg_h = 0.001 }",
    );
    assert_ne!(base, SIM);
    simulate_from(&dir.0, &base);
    for extra in ["", "[aided]\nfine_align_s = 10.0\n"] {
        let r = run(&dir.0, &aided_text_from(&base, "ekf", extra)).unwrap();
        assert_eq!(r.summary.start.heading, "course", "{extra}");
        let yaw_t = r.summary.start.yaw_t_s.unwrap();
        let truth = std::fs::read_to_string(dir.0.join("truth.csv")).unwrap();
        let th: Vec<&str> = truth.lines().next().unwrap().split(',').collect();
        let tc = |n: &str| th.iter().position(|h| *h == n).unwrap();
        let sh: Vec<&str> = r.states.lines().next().unwrap().split(',').collect();
        let sc = |n: &str| sh.iter().position(|h| *h == n).unwrap();
        let parse = |l: &str| -> Vec<f64> {
            l.split(',')
                .map(|v| v.parse().unwrap_or(f64::NAN))
                .collect()
        };
        // The first states row after the heading was set, and the truth then.
        let row = r
            .states
            .lines()
            .skip(1)
            .map(parse)
            .find(|v| v[sc("t")] > yaw_t + 0.5)
            .unwrap();
        let tr = truth
            .lines()
            .skip(1)
            .map(parse)
            .find(|v| (v[tc("t_gps_s")] - row[sc("t_gps_s")]).abs() < 1e-6)
            .unwrap();
        for (est, truth) in [("bgx_dps", "bwx"), ("bgy_dps", "bwy")] {
            let err_dph = (row[sc(est)] - tr[tc(truth)].to_degrees()) * 3600.0;
            eprintln!(
                "{} start: {est} − truth at {:.2} s: {err_dph:+.2} °/h",
                if extra.is_empty() { "coarse" } else { "fine" },
                row[sc("t")]
            );
            assert!(err_dph.abs() < 2.5, "{extra} {est}: {err_dph} °/h");
        }
    }
}

#[test]
fn nav_rows_and_outputs_follow_the_formats() {
    let dir = temp("rows");
    simulate_into(&dir.0);
    let r = run(&dir.0, &aided_text("ekf", "")).unwrap();
    let head = r.nav.lines().next().unwrap();
    assert!(head.starts_with("t_gps_s,lat_deg,lon_deg,h_m,vn_mps"));
    assert!(head.contains(",gnss_used"));
    // Withheld epochs have gnss_used = 0, the others 1.
    let cols: Vec<&str> = head.split(',').collect();
    let used = cols.iter().position(|c| *c == "gnss_used").unwrap();
    let zeros = r
        .nav
        .lines()
        .skip(1)
        .filter(|l| l.split(',').nth(used) == Some("0"))
        .count();
    assert_eq!(zeros as u64, r.summary.counts.withheld);
    // GPS time: the simulated start plus the alignment's 20 s.
    let t0: f64 = r
        .nav
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!((t0 - (1_436_038_458.5 + 20.0)).abs() < 1e-6, "{t0}");
    // With --rate imu, a row per IMU sample.
    let sc = Scenario::from_text(&aided_text("ekf", ""), &dir.0.join("a.toml")).unwrap();
    let per_sample = navigate_aided(
        &sc,
        AidedOptions {
            rate_imu: true,
            smooth: false,
        },
    )
    .unwrap();
    assert_eq!(
        per_sample.nav.lines().count() as u64 - 1,
        per_sample.summary.imu_samples
    );
}

/// Writes `text` as `name` in `dir` and runs the aided scenario with
/// `log.<key>` pointing at it; returns the error message.
fn error_with(dir: &Path, key: &str, name: &str, text: &str) -> String {
    std::fs::write(dir.join(name), text).unwrap();
    let t = aided_text("ekf", "").replace(
        &format!("{key} = \"{}.csv\"", key),
        &format!("{key} = \"{name}\""),
    );
    match run(dir, &t) {
        Ok(_) => panic!("{name}: no error"),
        Err(e) => e,
    }
}

#[test]
fn bad_logs_get_clear_errors() {
    let dir = temp("bad");
    simulate_into(&dir.0);
    let imu = std::fs::read_to_string(dir.0.join("imu.csv")).unwrap();
    let gnss = std::fs::read_to_string(dir.0.join("gnss.csv")).unwrap();
    let lines: Vec<&str> = imu.lines().collect();
    let join = |v: &[String]| v.join("\n") + "\n";
    let rows = |f: &dyn Fn(usize, &str) -> String| -> String {
        join(
            &lines
                .iter()
                .enumerate()
                .map(|(i, l)| f(i, l))
                .collect::<Vec<_>>(),
        )
    };

    // Accelerometers in g in a rates CSV.
    let rates = {
        let sc = Scenario::from_text(
            &SIM.replace("output = \"increments\"", "output = \"rates\""),
            Path::new("s.toml"),
        )
        .unwrap();
        simulate(&sc, sc.earth().unwrap(), 3, 0).imu
    };
    let in_g: Vec<String> = rates
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i == 0 {
                return l.to_owned();
            }
            let mut f: Vec<f64> = l.split(',').map(|v| v.parse().unwrap()).collect();
            for v in &mut f[1..4] {
                *v /= 9.806_65;
            }
            f.iter()
                .map(ToString::to_string)
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect();
    let e = error_with(&dir.0, "imu", "in_g.csv", &join(&in_g));
    assert!(e.contains("in_g.csv") && e.contains("look like g"), "{e}");

    // A missing column (the last one, dvz, on every line).
    let e = error_with(
        &dir.0,
        "imu",
        "missing.csv",
        &rows(&|_, l| l.split(',').take(6).collect::<Vec<_>>().join(",")),
    );
    assert!(e.contains("missing.csv") && e.contains("dvz"), "{e}");

    // Swapped columns: the header names them, so the reader follows the names
    // (a file whose header lies cannot be told from a correct one; the units
    // check catches accelerometers and gyros swapped in a rates file).
    let swapped: Vec<String> = rates
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i == 0 {
                return "t,wx,wy,wz,fx,fy,fz".to_owned();
            }
            let f: Vec<&str> = l.split(',').collect();
            [f[0], f[1], f[2], f[3], f[4], f[5], f[6]].join(",")
        })
        .collect();
    let e = error_with(&dir.0, "imu", "swapped.csv", &join(&swapped));
    assert!(
        e.contains("swapped.csv") && e.contains("specific force"),
        "{e}"
    );

    // Time going backwards, and repeating.
    let back = rows(&|i, l| {
        if i == 500 {
            lines[498].to_owned()
        } else {
            l.to_owned()
        }
    });
    let e = error_with(&dir.0, "imu", "back.csv", &back);
    assert!(e.contains("back.csv") && e.contains("line 501"), "{e}");
    let again = rows(&|i, l| {
        if i == 500 {
            lines[499].to_owned()
        } else {
            l.to_owned()
        }
    });
    let e = error_with(&dir.0, "imu", "again.csv", &again);
    assert!(e.contains("again.csv") && e.contains("line 501"), "{e}");

    // NaN in a row.
    let nan = rows(&|i, l| {
        if i == 700 {
            let mut f: Vec<&str> = l.split(',').collect();
            f[2] = "NaN";
            f.join(",")
        } else {
            l.to_owned()
        }
    });
    let e = error_with(&dir.0, "imu", "nan.csv", &nan);
    assert!(e.contains("nan.csv") && e.contains("line 701"), "{e}");

    // A GNSS log that does not overlap the IMU in time.
    let late: Vec<String> = gnss
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i == 0 {
                return l.to_owned();
            }
            let mut f: Vec<f64> = l.split(',').map(|v| v.parse().unwrap()).collect();
            f[1] += 86_400.0;
            f.iter()
                .map(ToString::to_string)
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect();
    let e = error_with(&dir.0, "gnss", "late.csv", &join(&late));
    assert!(e.contains("does not overlap"), "{e}");

    // A bad line after the last GNSS epoch, where the filter has stopped:
    // the rest of the log is read and checked all the same.
    let last_t: f64 = lines[lines.len() - 1]
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    let tail = format!("{imu}{},abc,0,0,0,0,0\n", last_t + 1.0);
    let e = error_with(&dir.0, "imu", "tail.csv", &tail);
    assert!(
        e.contains("tail.csv")
            && e.contains(&format!("line {}", lines.len() + 1))
            && e.contains("`abc` is not a number"),
        "{e}"
    );

    // A GNSS log of one epoch.
    let one: String = gnss.lines().take(2).map(|l| format!("{l}\n")).collect();
    let e = error_with(&dir.0, "gnss", "one.csv", &one);
    assert!(e.contains("one.csv has one epoch"), "{e}");

    // A log that is not there, or a directory: the error names the key.
    for (key, to) in [("gnss", "not_there.csv"), ("imu", ".")] {
        let t = aided_text("ekf", "").replace(
            &format!("{key} = \"{key}.csv\""),
            &format!("{key} = \"{to}\""),
        );
        let e = run(&dir.0, &t).err().unwrap();
        assert!(e.starts_with(&format!("log.{key} = ")), "{e}");
    }

    // An absurd lever arm is refused by the scenario.
    let t = aided_text("ekf", "").replace(
        "lever_arm_m = [0.0, -0.05, -0.65]",
        "lever_arm_m = [0.0, -50.0, -65.0]",
    );
    let e = run(&dir.0, &t).err().unwrap();
    assert!(
        e.contains("gnss.lever_arm_m") && e.contains("not a lever arm"),
        "{e}"
    );
}

#[test]
fn gyros_in_degrees_are_warned_of_by_the_innovations() {
    // The simulated increments with the angles in degrees: nothing in a
    // line is wrong, but the GNSS then disagrees with the filter at nearly
    // every epoch. The right log gets no such warning.
    let dir = temp("degrees");
    simulate_into(&dir.0);
    let imu = std::fs::read_to_string(dir.0.join("imu.csv")).unwrap();
    let mut lines = imu.lines();
    let head = lines.next().unwrap();
    let cols: Vec<&str> = head.split(',').collect();
    let deg: String = lines
        .map(|l| {
            l.split(',')
                .zip(&cols)
                .map(|(v, c)| {
                    let x: f64 = v.parse().unwrap();
                    if c.starts_with("dth") {
                        x.to_degrees()
                    } else {
                        x
                    }
                    .to_string()
                })
                .collect::<Vec<_>>()
                .join(",")
                + "\n"
        })
        .collect();
    std::fs::write(dir.0.join("imu_deg.csv"), format!("{head}\n{deg}")).unwrap();
    let warned = |r: &AidedRun| r.warnings.iter().any(|w| w.contains("NIS lie above"));
    let good = run(&dir.0, &aided_text("ekf", "")).unwrap();
    assert!(!warned(&good), "{:?}", good.warnings);
    let text = aided_text("ekf", "").replace("imu = \"imu.csv\"", "imu = \"imu_deg.csv\"");
    let bad = run(&dir.0, &text).unwrap();
    assert!(warned(&bad), "{:?}", bad.warnings);
}

#[test]
fn a_markov_gyro_bias_needs_a_standing_start_and_a_markov_model() {
    let dir = temp("markov");
    simulate_into(&dir.0);
    let markov = "[aided]\ngyro_bias = \"markov\"\n";
    let held = run(&dir.0, &aided_text("ekf", "")).unwrap();
    let r = run(&dir.0, &aided_text("ekf", markov)).unwrap();
    assert!(
        !r.warnings.iter().any(|w| w.contains("markov")),
        "{:?}",
        r.warnings
    );
    // The bias now relaxes between updates: a different run, as good.
    let (a, b) = (held.summary.scores.unwrap(), r.summary.scores.unwrap());
    eprintln!(
        "held: median {:.3} m, max {:.3} m, inside 3σ {:.3}; markov: {:.3}, {:.3}, {:.3}",
        a.end_h_median_m,
        a.end_h_max_m,
        a.inside_3sigma,
        b.end_h_median_m,
        b.end_h_max_m,
        b.inside_3sigma
    );
    assert_ne!(held.states, r.states);
    assert!(b.end_h_median_m < 2.0 * a.end_h_median_m + 0.1);
    assert!(b.inside_3sigma > 0.9 * a.inside_3sigma);
    // Inside the first outage (30–45 s; no update of any kind on this
    // drive) the estimate relaxes to the mean the summary reports as
    // e^{−Δt/τ} from epoch to epoch (τ = 5 s here).
    let text = aided_text("ekf", markov).replace(
        "errors = \"all\"",
        "errors = \"all\"\ngyro = { bias_instability_tau_s = 5.0 }",
    );
    let r5 = run(&dir.0, &text).unwrap();
    let m = r5
        .summary
        .start
        .gyro_bias_mean
        .expect("the mean is reported");
    assert!(m.t_s < 30.0, "taken at {} s", m.t_s);
    assert!(held.summary.start.gyro_bias_mean.is_none());
    let head: Vec<&str> = r5.states.lines().next().unwrap().split(',').collect();
    let col = |n: &str| head.iter().position(|h| *h == n).unwrap();
    let (t, bx, by) = (col("t"), col("bgx_dps"), col("bgy_dps"));
    let rows: Vec<Vec<f64>> = r5
        .states
        .lines()
        .skip(1)
        .map(|l| {
            l.split(',')
                .map(|v| v.parse().unwrap_or(f64::NAN))
                .collect()
        })
        .filter(|v: &Vec<f64>| (31.0..44.0).contains(&v[t]))
        .collect();
    assert!(rows.len() > 20, "{} rows", rows.len());
    for w in rows.windows(2) {
        let a = (-(w[1][t] - w[0][t]) / 5.0).exp();
        for (c, mean) in [(bx, m.dps[0]), (by, m.dps[1])] {
            let want = mean + (w[0][c] - mean) * a;
            assert!(
                (w[1][c] - want).abs() < 1e-9,
                "t {}: {} vs {want}",
                w[1][t],
                w[1][c]
            );
        }
    }
    // A start in motion has no measured turn-on bias: held, with a warning.
    let motion = run(
        &dir.0,
        &aided_text(
            "ekf",
            "[aided]\ngyro_bias = \"markov\"\nstart = \"motion\"\n",
        ),
    )
    .unwrap();
    assert!(
        motion
            .warnings
            .iter()
            .any(|w| w.contains("aided.gyro_bias = \"markov\"") && w.contains("held")),
        "{:?}",
        motion.warnings
    );
    let plain = run(&dir.0, &aided_text("ekf", "[aided]\nstart = \"motion\"\n")).unwrap();
    assert_eq!(motion.states, plain.states);
    // Without an in-run Gauss–Markov process there is nothing to relax by.
    let text = aided_text("ekf", markov).replace(
        "errors = \"all\"",
        "errors = \"all\"\ngyro = { bias_instability_dps = 0.0 }",
    );
    let refused = |text: &str| match run(&dir.0, text) {
        Ok(_) => panic!("accepted: {text}"),
        Err(e) => e,
    };
    let e = refused(&text);
    assert!(
        e.contains("aided.gyro_bias") && e.contains("Gauss–Markov"),
        "{e}"
    );
    let e = refused(&aided_text("ekf", "[aided]\ngyro_bias = \"decay\"\n"));
    assert!(e.contains("aided.gyro_bias") && e.contains("markov"), "{e}");
}

#[test]
fn a_gap_of_seconds_in_the_imu_is_reported_and_crossed() {
    let dir = temp("gap");
    simulate_into(&dir.0);
    let imu = std::fs::read_to_string(dir.0.join("imu.csv")).unwrap();
    // Remove 3 s of samples in the middle of a GNSS-aided stretch.
    let kept: Vec<&str> = imu
        .lines()
        .filter(|l| {
            l.split(',')
                .next()
                .and_then(|t| t.parse::<f64>().ok())
                .is_none_or(|t| !(60.0..63.0).contains(&t))
        })
        .collect();
    std::fs::write(dir.0.join("gap.csv"), kept.join("\n") + "\n").unwrap();
    let t = aided_text("ekf", "").replace("imu = \"imu.csv\"", "imu = \"gap.csv\"");
    let r = run(&dir.0, &t).unwrap();
    assert!(
        r.warnings
            .iter()
            .any(|w| w.contains("gap(s)") && w.contains("predicted across")),
        "{:?}",
        r.warnings
    );
}

#[test]
fn the_earth_monte_carlo_refuses_an_aided_filter() {
    let text = SIM.replace("kind = \"none\"", "kind = \"ekf\"\nstates = 15");
    let sc = Scenario::from_text(&text, Path::new("mc.toml")).unwrap();
    let e = sins_experiment::run(
        &sc,
        sins_experiment::RunOptions::default(),
        &sins_experiment::Silent,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("free inertial only") && e.contains("sins navigate"),
        "{e}"
    );
}

#[test]
fn the_smoother_keeps_the_forward_run_and_shrinks_the_outage_errors() {
    let dir = temp("smooth");
    simulate_into(&dir.0);
    for kind in ["ekf", "ukf"] {
        let text = aided_text(kind, "");
        let plain = run(&dir.0, &text).unwrap();
        let sc = Scenario::from_text(&text, &dir.0.join("aided.toml")).unwrap();
        let opts = AidedOptions {
            rate_imu: false,
            smooth: true,
        };
        let sm = navigate_aided(&sc, opts).unwrap();
        // Recording for the smoother does not change the forward filter.
        assert_eq!(sm.forward.as_deref(), Some(plain.nav.as_str()), "{kind}");
        assert!(sm.summary.smoothed && !plain.summary.smoothed);
        assert_eq!(sm.nav.lines().count(), plain.nav.lines().count());
        let (f, s) = (
            plain.summary.scores.as_ref().unwrap(),
            sm.summary.scores.as_ref().unwrap(),
        );
        assert_eq!(
            sm.summary.forward_scores.as_ref().unwrap().max_h_m,
            f.max_h_m
        );
        eprintln!(
            "{kind}: largest error inside an outage forward {:.3} m, smoothed {:.3} m; \
             smoothed inside 3σ {:.3}",
            f.max_h_m, s.max_h_m, s.inside_3sigma
        );
        // The smoother sees the fixes after each outage: its largest error
        // inside one is a fraction of the forward filter's, and on a known
        // model its covariance still covers the errors.
        assert!(
            s.max_h_m < 0.5 * f.max_h_m,
            "{kind}: {} vs {}",
            s.max_h_m,
            f.max_h_m
        );
        assert!(s.inside_3sigma > 0.9, "{kind}: {}", s.inside_3sigma);
        // The last row is the filter's own (nothing after it to smooth with).
        let last = |t: &str| t.lines().last().unwrap().to_owned();
        assert_eq!(last(&sm.nav), last(&plain.nav));
    }
}

#[test]
fn zero_velocity_updates_find_a_simulated_stop_and_hold_it_through_an_outage() {
    // The drive of SIM, braking to a stop at 113–128 s and standing to the
    // end (150 s); the last outage (120–135 s) covers the stop's start.
    let stop = SIM.replace(
        "{ duration_s = 37.0, accel_body_mps2 = [-0.2, 0.0, 0.0] },",
        "{ duration_s = 15.0, accel_body_mps2 = [-1.1, 0.0, 0.0] },\n    { duration_s = 22.0 },",
    );
    assert_ne!(stop, SIM);
    let dir = temp("stop");
    simulate_from(&dir.0, &stop);
    let text = |zupt: bool| {
        aided_text_from(
            &stop,
            "ekf",
            &format!("[constraints]\nzupt = {zupt}\nzaru = {zupt}\n"),
        )
    };
    let with = run(&dir.0, &text(true)).unwrap();
    let without = run(&dir.0, &text(false)).unwrap();
    let st = with.summary.still.as_ref().unwrap();
    let c = &with.summary.counts;
    eprintln!(
        "stop: periods {:?}; ZUPT {} used, {} rejected; ZARU {} used; last outage end error {:.3} m \
         with, {:.3} m without",
        st.periods_s,
        c.zupt_used,
        c.zupt_rejected,
        c.zaru_used,
        end_error(&with, 3),
        end_error(&without, 3)
    );
    // The stop (128–150 s) is found within the detector's 1 s window.
    let covered: f64 = st
        .periods_s
        .iter()
        .map(|[a, b]| (b.min(150.0) - a.max(128.0)).max(0.0))
        .sum();
    assert!(covered > 20.0, "{covered}");
    // A simulated IMU cannot tell a constant velocity from standing: outside
    // the outages GNSS vetoes it; inside, the χ² gate refuses the
    // zero-velocity updates that would stop a moving car.
    for [a, b] in &st.periods_s {
        let in_outage = |t: f64| {
            [(30.0, 45.0), (60.0, 75.0), (90.0, 105.0), (120.0, 135.0)]
                .iter()
                .any(|(x, y)| (*x..=*y).contains(&t))
        };
        assert!(
            *a >= 127.0 || in_outage(*a),
            "fired from {a} to {b} s while moving"
        );
    }
    assert!(c.zupt_used > 100 && c.zaru_used > 10, "{c:?}");
    // Held at zero through the outage, the stop ends it with a smaller error.
    assert!(end_error(&with, 3) < end_error(&without, 3));
}

fn end_error(run: &AidedRun, outage: usize) -> f64 {
    let row = run.outages.lines().nth(outage + 1).unwrap();
    row.split(',').nth(4).unwrap().parse().unwrap()
}

#[test]
fn a_gyro_that_sees_the_earth_turning_sets_the_heading_while_standing() {
    // SIM's drive with a sensor that can gyrocompass (0.7 °/h turn-on gyro
    // bias) instead of the MEMS part: the heading comes from the 20 s
    // standing period, not from the course.
    let good = SIM.replace(
        "preset = \"adis16488\"",
        "preset = \"ideal\"\ngyro = { noise_density_dps_rthz = 0.0001, bias_sigma_dps = 0.0002 }\n\
         accel = { noise_density_mg_rthz = 0.02, bias_sigma_mg = 0.5 }",
    );
    assert_ne!(good, SIM);
    let dir = temp("compass");
    simulate_from(&dir.0, &good);
    let r = run(&dir.0, &aided_text_from(&good, "ekf", "")).unwrap();
    let s = &r.summary.start;
    assert_eq!(s.heading, "gyrocompass", "{s:?}");
    assert!(s.yaw_t_s.is_none());
    let sigma = s.gyrocompass_sigma_deg.unwrap();
    // The first row's heading against the truth's −6°, within 3σ.
    let row: Vec<f64> = r
        .nav
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    let yaw = row[9];
    eprintln!("gyrocompass heading {yaw:.3}° (truth −6°), σ {sigma:.3}°");
    assert!(sigma < 5.0);
    assert!((yaw + 6.0).abs() < 3.0 * sigma, "{yaw} vs −6 (σ {sigma})");
    // The MEMS part of SIM cannot: the course sets it.
    let mems = run(&dir.0, &aided_text("ekf", "")).unwrap();
    assert_eq!(mems.summary.start.heading, "course");
    assert!(mems.summary.start.gyrocompass_sigma_deg.unwrap() > 5.0);
}

#[test]
fn a_fine_alignment_runs_the_filter_with_zero_velocity_over_the_standing() {
    let dir = temp("fine");
    simulate_into(&dir.0);
    let coarse = run(&dir.0, &aided_text("ekf", "")).unwrap();
    let fine = run(
        &dir.0,
        &aided_text("ekf", "").replace("[filter]", "[aided]\nfine_align_s = 10.0\n[filter]"),
    )
    .unwrap();
    let (c, f) = (&coarse.summary, &fine.summary);
    // The filter starts 10 s earlier and holds zero velocity at 10 Hz
    // until the standing period's end (20 s).
    assert!(
        (c.start.t_s - f.start.t_s - 10.0).abs() < 0.3,
        "{} {}",
        c.start.t_s,
        f.start.t_s
    );
    assert_eq!(c.counts.fine_zupt_used, 0);
    assert!(
        (95..=101).contains(&f.counts.fine_zupt_used),
        "{}",
        f.counts.fine_zupt_used
    );
    assert_eq!(f.counts.fine_zupt_rejected, 0);
    // Still consistent on a known model, and no worse than the coarse one.
    let (x, y) = (f.scores.as_ref().unwrap(), c.scores.as_ref().unwrap());
    eprintln!(
        "fine: outage-end median {:.3} m, inside 3σ {:.3}; coarse {:.3} m, {:.3}",
        x.end_h_median_m, x.inside_3sigma, y.end_h_median_m, y.inside_3sigma
    );
    assert!(x.inside_3sigma > 0.9, "{}", x.inside_3sigma);
    assert!(
        x.end_h_max_m < 1.2 * y.end_h_max_m,
        "{} vs {}",
        x.end_h_max_m,
        y.end_h_max_m
    );
    assert!(
        (2.25..3.75).contains(&f.nis.position_mean),
        "{}",
        f.nis.position_mean
    );
}

/// SIM with the IMU's scale factors at zero, so that the filter's 15
/// states model every error of it.
fn sim_without_scale_factors() -> String {
    SIM.replace(
        "errors = \"all\"",
        "errors = \"all\"\ngyro = { scale_factor_sigma_pct = 0.0 }\naccel = { scale_factor_sigma_pct = 0.0 }",
    )
}

/// Adds an `odo_mps` column to `dir`'s imu.csv: the truth's forward speed
/// (the IMU is at the vehicle point; the truth has a row per IMU sample)
/// times `1 + scale`, plus 5 cm/s of noise.
fn add_odometer(dir: &Path, scale: f64) {
    let imu = std::fs::read_to_string(dir.join("imu.csv")).unwrap();
    let truth = std::fs::read_to_string(dir.join("truth.csv")).unwrap();
    let th: Vec<&str> = truth.lines().next().unwrap().split(',').collect();
    let col = |n: &str| th.iter().position(|h| *h == n).unwrap();
    let (vn, ve, vd, r, p, y) = (
        col("vn_mps"),
        col("ve_mps"),
        col("vd_mps"),
        col("roll_deg"),
        col("pitch_deg"),
        col("yaw_deg"),
    );
    let mut rng = 12345u64;
    let mut noise = || {
        // A small LCG: uniform in [−√3, √3]·σ has σ = 0.05.
        rng = rng
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((rng >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 2.0 * 3f64.sqrt() * 0.05
    };
    let mut out = String::new();
    let mut tl = truth.lines().skip(1);
    for (i, line) in imu.lines().enumerate() {
        if i == 0 {
            out.push_str(&format!("{line},odo_mps\n"));
            continue;
        }
        let ti: f64 = line.split(',').next().unwrap().parse().unwrap();
        let t = loop {
            let t: Vec<f64> = tl
                .next()
                .unwrap()
                .split(',')
                .map(|v| v.parse().unwrap())
                .collect();
            if (t[0] - ti).abs() < 1e-9 {
                break t;
            }
        };
        let att = nalgebra::UnitQuaternion::from_euler_angles(
            t[r].to_radians(),
            t[p].to_radians(),
            t[y].to_radians(),
        );
        let vb = att.inverse() * nalgebra::Vector3::new(t[vn], t[ve], t[vd]);
        out.push_str(&format!("{line},{}\n", (1.0 + scale) * vb.x + noise()));
    }
    std::fs::write(dir.join("imu.csv"), out).unwrap();
}

#[test]
fn an_odometer_column_holds_the_along_track_error_through_the_outages() {
    // SIM's files with an odo_mps column: the truth's forward speed (the
    // IMU is at the vehicle point; the truth has a row per IMU sample) plus
    // 5 cm/s of noise.
    let dir = temp("odo");
    // The filter's 15 states model every error of this IMU (no scale factors).
    let base = sim_without_scale_factors();
    assert_ne!(base, SIM);
    simulate_from(&dir.0, &base);
    add_odometer(&dir.0, 0.0);
    let without = run(&dir.0, &aided_text_from(&base, "ekf", "")).unwrap();
    let with = run(
        &dir.0,
        &aided_text_from(
            &base,
            "ekf",
            "[constraints]\nodometer = true\nodometer_sigma_mps = 0.05\n",
        ),
    )
    .unwrap();
    let (a, b) = (
        without.summary.scores.as_ref().unwrap(),
        with.summary.scores.as_ref().unwrap(),
    );
    let c = &with.summary.counts;
    eprintln!(
        "odometer: {} used, {} rejected; outage-end median {:.3} → {:.3} m, worst {:.3} → {:.3} m, \
         inside 3σ {:.3}",
        c.odometer_used,
        c.odometer_rejected,
        a.end_h_median_m,
        b.end_h_median_m,
        a.end_h_max_m,
        b.end_h_max_m,
        b.inside_3sigma
    );
    assert!(c.odometer_used > 1000 && c.odometer_rejected < 10, "{c:?}");
    assert_eq!(without.summary.counts.odometer_used, 0);
    // The along-track error of the outages shrinks, the worst outage ends
    // better, and the filter stays consistent. (Before the EKF's bias
    // errors stopped decaying as Gauss–Markov errors and the course heading
    // took the Earth rate out of the gyro biases, the second outage ended
    // worse with the odometer, 1.46 against 1.23 m, 45 % of its epochs
    // inside 3σ: the cross-track error of a filter that had forgotten its
    // turn-on accelerometer bias, which no odometer sees.)
    assert!(b.end_h_median_m < 0.5 * a.end_h_median_m);
    assert!(b.end_h_max_m < a.end_h_max_m);
    assert!(b.inside_3sigma > 0.95, "{}", b.inside_3sigma);
    // On without the column: a warning, no update.
    let plain = temp("odo-none");
    simulate_into(&plain.0);
    let r = run(
        &plain.0,
        &aided_text("ekf", "[constraints]\nodometer = true\n"),
    )
    .unwrap();
    assert!(
        r.warnings.iter().any(|w| w.contains("no odo_mps column")),
        "{:?}",
        r.warnings
    );
}

#[test]
fn an_odometer_with_a_tyre_scale_error_is_calibrated_while_the_fixes_come_in() {
    // The same drive, the odometer reading 3 % fast (a tyre's radius
    // error). Taken as it is, it is 0.1–0.5 m/s off against a σ of 5 cm/s:
    // the gate refuses it while moving and it does little for the outages.
    // With its scale estimated beside the filter (prior σ 5 %), the
    // readings calibrate the scale while the fixes come in, the estimate
    // lands within its σ's band of 3 %, and as a speed update in the
    // outages the odometer does nearly what an exact one does (median
    // 0.25 m against 0.17 m: the exact one is also an update while the
    // fixes come in).
    let dir = temp("odo-scale");
    let base = sim_without_scale_factors();
    simulate_from(&dir.0, &base);
    add_odometer(&dir.0, 0.03);
    let odo = "[constraints]\nodometer = true\nodometer_sigma_mps = 0.05\n";
    let none = run(&dir.0, &aided_text_from(&base, "ekf", ""))
        .unwrap()
        .summary;
    let plain = run(&dir.0, &aided_text_from(&base, "ekf", odo))
        .unwrap()
        .summary;
    let scaled = run(
        &dir.0,
        &aided_text_from(
            &base,
            "ekf",
            &format!("{odo}odometer_scale_sigma_pct = 5.0\n"),
        ),
    )
    .unwrap()
    .summary;
    let k = scaled.odometer_scale.expect("estimated");
    let score = |s: &sins_experiment::realdata::aided::AidedSummary| {
        let x = s.scores.as_ref().unwrap();
        (x.end_h_median_m, x.end_h_max_m, x.inside_3sigma)
    };
    let (n, p, q) = (score(&none), score(&plain), score(&scaled));
    eprintln!(
        "odometer 3 % fast: none {n:?}, as read {p:?} ({} used, {} rejected), scaled {q:?} \
         ({} used, {} rejected; k = {:.3} ± {:.3} % from {} calibrations, {} refused)",
        plain.counts.odometer_used,
        plain.counts.odometer_rejected,
        scaled.counts.odometer_used,
        scaled.counts.odometer_rejected,
        k.scale_pct,
        k.sigma_pct,
        k.calibrations,
        k.refused
    );
    assert!(none.odometer_scale.is_none() && plain.odometer_scale.is_none());
    // The estimate: within 3σ of the truth, and σ well under the prior.
    assert!((k.scale_pct - 3.0).abs() < 3.0 * k.sigma_pct, "{k:?}");
    assert!(k.sigma_pct < 0.1, "{k:?}");
    // One calibration per GNSS epoch with a fix, at 1 m/s or faster.
    assert!(k.calibrations > 200, "{k:?}");
    // As read, the gate refuses most of the moving readings.
    assert!(
        plain.counts.odometer_rejected > plain.counts.odometer_used / 2,
        "{:?}",
        plain.counts
    );
    // Scaled: the outages' median end error well under the filter's
    // without an odometer (0.52 of it; the exact odometer of the test
    // above: 0.36), the worst better, and the filter consistent.
    assert!(q.0 < 0.6 * n.0, "{q:?} vs {n:?}");
    assert!(q.1 < n.1, "{q:?} vs {n:?}");
    assert!(q.2 > 0.95, "{q:?}");
    assert!(scaled.counts.odometer_used > 400 && scaled.counts.odometer_rejected < 10);
    // Without the odometer on, the key is a warning.
    let sc = Scenario::from_text(
        &aided_text_from(
            &base,
            "ekf",
            "[constraints]\nodometer_scale_sigma_pct = 5.0\n",
        ),
        &dir.0.join("aided.toml"),
    )
    .unwrap();
    assert!(
        sc.warnings()
            .iter()
            .any(|w| w.contains("odometer_scale_sigma_pct = 5 has no effect")),
        "{:?}",
        sc.warnings()
    );
    // A negative σ is an error naming the key.
    let e = run(
        &dir.0,
        &aided_text_from(
            &base,
            "ekf",
            &format!("{odo}odometer_scale_sigma_pct = -1.0\n"),
        ),
    )
    .unwrap_err();
    assert!(
        e.contains("constraints.odometer_scale_sigma_pct") && e.contains("[0, 50]"),
        "{e}"
    );
}

/// SIM's drive already moving when the logs begin (10 m/s), speeding up
/// at 1 m/s² and turning at 10 °/s (1.8 m/s² sideways) through its first
/// 20 s, rocking in roll (3°) and pitch (1°) at 0.5 Hz, so that the body
/// turns about every axis at once: no standing period to level in.
fn moving() -> String {
    let s = SIM
        .replace(
            "yaw_deg = -6.0",
            "yaw_deg = -6.0\nvelocity_body_mps = [10.0, 0.0, 0.0]",
        )
        .replace(
            "    { duration_s = 20.0 },\n    { duration_s = 8.0",
            "    { duration_s = 20.0, accel_body_mps2 = [1.0, 0.0, 0.0], euler_rate_dps = [0.0, 0.0, 10.0], oscillation_deg = [3.0, 1.0, 0.0], oscillation_hz = 0.5 },\n    { duration_s = 8.0",
        );
    assert_eq!(s.matches("velocity_body_mps").count(), 1);
    assert_eq!(s.matches("euler_rate_dps = [0.0, 0.0, 10.0]").count(), 1);
    s
}

/// The truth's roll, pitch and yaw (degrees) at the GPS time `t_gps`.
fn truth_attitude(dir: &Path, t_gps: f64) -> [f64; 3] {
    truth_at(dir, t_gps, ["roll_deg", "pitch_deg", "yaw_deg"])
}

/// The truth's columns `names` at the GPS time `t_gps`.
fn truth_at(dir: &Path, t_gps: f64, names: [&str; 3]) -> [f64; 3] {
    let text = std::fs::read_to_string(dir.join("truth.csv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    let (tc, r, p, y) = (col("t_gps_s"), col(names[0]), col(names[1]), col(names[2]));
    let row: Vec<f64> = lines
        .map(|l| {
            l.split(',')
                .map(|v| v.parse().unwrap())
                .collect::<Vec<f64>>()
        })
        .min_by(|a, b| (a[tc] - t_gps).abs().total_cmp(&(b[tc] - t_gps).abs()))
        .unwrap();
    assert!((row[tc] - t_gps).abs() < 1e-6, "no truth row at {t_gps}");
    [row[r], row[p], row[y]]
}

#[test]
fn a_log_that_starts_moving_is_aligned_in_motion() {
    // Exact IMU, GNSS to a millimetre and a mm/s: what is left is the
    // levelling's own error. Not turning the window's specific force with
    // the gyros into the body frame at the start would cost about 0.9° of
    // pitch here (half the window's 10° turn of the 1.8 m/s² sideways),
    // not removing the GNSS acceleration about 10°; the rocking makes the
    // order of the rotations matter.
    let exact = moving()
        .replace("preset = \"adis16488\"", "preset = \"ideal\"")
        .replace("sigma_horizontal_m = 0.02", "sigma_horizontal_m = 0.001")
        .replace("sigma_vertical_m = 0.04", "sigma_vertical_m = 0.001")
        .replace("sigma_velocity_mps = 0.03", "sigma_velocity_mps = 0.001");
    let dir = temp("motion");
    simulate_from(&dir.0, &exact);
    // The filter assumes the MEMS part's errors, as on a real log.
    let r = run(&dir.0, &aided_text_from(&moving(), "ekf", "")).unwrap();
    let s = &r.summary.start;
    assert_eq!(s.method, "motion", "{s:?}");
    assert_eq!(s.heading, "course");
    assert_eq!(s.static_s, 0.0);
    assert!(s.gyrocompass_sigma_deg.is_none());
    // The first epoch with one a second before it inside the IMU log
    // (whose first sample ends at 0.01 s, after the epoch at 0).
    assert!((s.t_s - 1.25).abs() < 1e-9, "{}", s.t_s);
    assert!(
        r.warnings.iter().any(|w| w.contains("aligned in motion")),
        "{:?}",
        r.warnings
    );
    let [roll, pitch, yaw] = truth_attitude(&dir.0, s.t_gps_s);
    let err = [
        s.roll_deg - roll,
        s.pitch_deg - pitch,
        s.yaw_deg.unwrap() - yaw,
    ];
    eprintln!("in-motion start against the truth: roll, pitch, yaw errors {err:?}°");
    // The GNSS velocity's 1 mm/s noise over the 1 s window is 0.008° of
    // tilt (1σ); the bound is six of those.
    assert!(err[0].abs() < 0.05 && err[1].abs() < 0.05, "{err:?}");
    assert!(err[2].abs() < 0.05, "{err:?}");
    // The start's velocity, at the IMU: the antenna's, 0.65 m above it,
    // less the lever arm's velocity (the rocking's roll rate of up to
    // 9 °/s moves the antenna 0.1 m/s sideways).
    let mut nav = r.nav.lines();
    let cols: Vec<&str> = nav.next().unwrap().split(',').collect();
    let first: Vec<f64> = nav
        .next()
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap_or(f64::NAN))
        .collect();
    let v_est =
        ["vn_mps", "ve_mps", "vd_mps"].map(|n| first[cols.iter().position(|c| *c == n).unwrap()]);
    let v_true = truth_at(&dir.0, s.t_gps_s, ["vn_mps", "ve_mps", "vd_mps"]);
    let dv: Vec<f64> = v_est.iter().zip(v_true).map(|(a, b)| a - b).collect();
    eprintln!("in-motion start's velocity against the truth: {dv:?} m/s");
    assert!(dv.iter().all(|d| d.abs() < 0.01), "{dv:?}");
    // Asked for, the same start and no warning.
    let m = run(
        &dir.0,
        &aided_text_from(&moving(), "ekf", "[aided]\nstart = \"motion\"\n"),
    )
    .unwrap();
    assert_eq!(m.summary.start.method, "motion");
    assert_eq!(m.summary.start.roll_deg, s.roll_deg);
    assert!(m.warnings.iter().all(|w| !w.contains("aligned in motion")));
    // Every epoch inside the IMU log withheld: no window to level in, and
    // the error says why the static alignment was not made either.
    let blind = aided_text_from(&moving(), "ekf", "").replace(
        "start_s = 30.0\nlength_s = 15.0\nperiod_s = 30.0\nend_margin_s = 10.0",
        "list = [[0.1, 151.0]]",
    );
    assert!(blind.contains("list = [[0.1, 151.0]]"));
    let e = run(&dir.0, &blind).unwrap_err();
    assert!(
        e.contains("cannot be seen standing") && e.contains("in-motion alignment"),
        "{e}"
    );
    // The velocity declared 0.2 s late, so the window ends 0.2 s before the
    // start epoch (1.25 s), and the IMU log cut at 1.15 s: the window is
    // inside it but the start is not, and the error says why the start came
    // where it did.
    let imu = std::fs::read_to_string(dir.0.join("imu.csv")).unwrap();
    let short: Vec<&str> = imu
        .lines()
        .enumerate()
        .take_while(|(k, l)| *k == 0 || l.split(',').next().unwrap().parse::<f64>().unwrap() < 1.15)
        .map(|(_, l)| l)
        .collect();
    assert!(short.len() > 100 && short.len() < 120, "{}", short.len());
    std::fs::write(dir.0.join("imu_short.csv"), short.join("\n") + "\n").unwrap();
    let late = aided_text_from(&moving(), "ekf", "")
        .replace("imu = \"imu.csv\"", "imu = \"imu_short.csv\"")
        .replace("[gnss]\n", "[gnss]\nvelocity_latency_s = 0.2\n");
    assert!(late.contains("imu_short.csv") && late.contains("velocity_latency_s = 0.2"));
    let e = run(&dir.0, &late).unwrap_err();
    assert!(
        e.contains("before the filter could start")
            && e.contains("aligned in motion: the first visible GNSS epoch faster than"),
        "{e}"
    );
}

#[test]
fn an_in_motion_start_is_consistent_with_every_sensor_error() {
    // The moving drive with the MEMS part's every error (turn-on biases of
    // up to 0.2 °/s and 16 mg, none known at the start): the start's
    // covariance must hold them, so the withheld epochs stay inside 3σ.
    let dir = temp("motion-all");
    simulate_from(&dir.0, &moving());
    let r = run(&dir.0, &aided_text_from(&moving(), "ekf", "")).unwrap();
    let (s, x) = (&r.summary, r.summary.scores.as_ref().unwrap());
    assert_eq!(s.start.method, "motion");
    eprintln!(
        "in motion: outage-end median {:.3} m, max {:.3} m, inside 3σ {:.3}, position NIS {:.2}",
        x.end_h_median_m, x.end_h_max_m, x.inside_3sigma, s.nis.position_mean
    );
    assert_eq!(x.outages, 4);
    assert!(x.inside_3sigma > 0.9, "{}", x.inside_3sigma);
    assert!(x.end_h_max_m < 6.0, "{}", x.end_h_max_m);
    assert!(
        (2.25..3.75).contains(&s.nis.position_mean),
        "{}",
        s.nis.position_mean
    );
    let [roll, pitch, _] = truth_attitude(&dir.0, s.start.t_gps_s);
    // The tilt's error is the horizontal accelerometer bias over g: the
    // ADIS16488's turn-on bias is 16 mg at most, 0.92°.
    let (dr, dp) = (s.start.roll_deg - roll, s.start.pitch_deg - pitch);
    assert!(dr.abs() < 1.0 && dp.abs() < 1.0, "{dr} {dp}");
}

/// `gnss.csv` with each epoch's velocity replaced by the epoch before's
/// (noise and all): a receiver whose velocity refers to 1/rate_hz s before
/// its epoch.
fn delay_velocity_one_epoch(gnss: &str) -> String {
    let mut lines = gnss.lines();
    let header = lines.next().unwrap();
    let names: Vec<&str> = header.split(',').collect();
    let cols: Vec<usize> = ["vn_mps", "ve_mps", "vd_mps"]
        .iter()
        .map(|c| names.iter().position(|n| n == c).unwrap())
        .collect();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let mut out = vec![header.to_owned()];
    for (k, row) in rows.iter().enumerate() {
        let mut r = row.clone();
        for &c in &cols {
            r[c] = rows[k.saturating_sub(1)][c];
        }
        out.push(r.join(","));
    }
    out.join("\n") + "\n"
}

#[test]
fn a_late_gnss_velocity_is_consistent_only_with_its_latency_declared() {
    // The simulated drive's GNSS velocity delayed by one epoch (0.25 s at
    // 4 Hz): while the car accelerates (1.5 m/s²) or turns (15 °/s at up to
    // 12 m/s) it is 0.4–0.8 m/s off the velocity at its epoch, against a σ
    // of 3 cm/s. Declared (`gnss.velocity_latency_s = 0.25`), the filter
    // compares it with its own velocity 0.25 s back and is as consistent
    // as on the on-time log; undeclared, its velocity NIS explodes and the
    // gate refuses the epochs that carry the motion. The standing start
    // must end where the late velocity last says the car stood, less the
    // latency: started at the epoch itself, the filter began 0.25 s into
    // the pull-away with a zero velocity 0.375 m/s off and a standing σ,
    // and the gate refused the next six velocity epochs (velocity NIS 4.48).
    let dir = temp("latency");
    simulate_into(&dir.0);
    let gnss = std::fs::read_to_string(dir.0.join("gnss.csv")).unwrap();
    let late = delay_velocity_one_epoch(&gnss);
    assert_ne!(late, gnss);
    std::fs::write(dir.0.join("gnss_late.csv"), late).unwrap();
    let on_time = run(&dir.0, &aided_text("ekf", "")).unwrap().summary;
    let with = |latency: f64| {
        let text = aided_text("ekf", "")
            .replace("gnss = \"gnss.csv\"", "gnss = \"gnss_late.csv\"")
            .replace(
                "[gnss]\n",
                &format!("[gnss]\nvelocity_latency_s = {latency}\n"),
            );
        assert!(text.contains("gnss_late.csv") && text.contains("velocity_latency_s"));
        run(&dir.0, &text).unwrap().summary
    };
    let (declared, undeclared) = (with(0.25), with(0.0));
    for (what, s) in [
        ("on time", &on_time),
        ("declared", &declared),
        ("undeclared", &undeclared),
    ] {
        let x = s.scores.as_ref().unwrap();
        eprintln!(
            "{what}: velocity NIS {:.2} ({} used, {} rejected), position NIS {:.2}, \
             outage-end median {:.3} m, max {:.3} m, inside 3σ {:.3}",
            s.nis.velocity_mean,
            s.counts.velocity_used,
            s.counts.velocity_rejected,
            s.nis.position_mean,
            x.end_h_median_m,
            x.end_h_max_m,
            x.inside_3sigma
        );
    }
    // Declared: consistent as in a_simulated_drive_closes_the_loop_consistently,
    // and nothing refused.
    assert!(
        (2.25..3.75).contains(&declared.nis.velocity_mean),
        "{}",
        declared.nis.velocity_mean
    );
    assert_eq!(declared.counts.velocity_rejected, 0);
    let (d, o) = (
        declared.scores.as_ref().unwrap(),
        on_time.scores.as_ref().unwrap(),
    );
    assert!(d.inside_3sigma > 0.9, "{}", d.inside_3sigma);
    assert!(
        d.end_h_max_m < 1.5 * o.end_h_max_m,
        "{} vs {}",
        d.end_h_max_m,
        o.end_h_max_m
    );
    // Undeclared: the manoeuvres' epochs fail the gate.
    assert!(
        undeclared.counts.velocity_rejected >= 20,
        "{}",
        undeclared.counts.velocity_rejected
    );
}

#[test]
fn calibrating_finds_the_simulated_drives_timing_and_lever_arm() {
    use sins_experiment::realdata::calibrate::{Judge, ScanError, scan};
    use sins_experiment::scenario::Overrides;
    let dir = temp("calibrate");
    simulate_into(&dir.0);
    let path = dir.0.join("aided.toml");
    std::fs::write(&path, aided_text("ekf", "")).unwrap();
    let at = |key: &str, values: &[f64]| {
        scan(&path, &Overrides::none(), key, values, Judge::Position, 2)
    };
    // The simulated IMU and GNSS share one clock: offset 0. A timing error
    // of δt puts the GNSS position v δt along the track (v up to 12 m/s,
    // against σ of a few cm), so the mean position NIS must rise on both
    // sides of 0 on a grid of 40 ms.
    let values = [0.08, -0.04, 0.0, 0.04, -0.08];
    let s = at("imu.time_offset_s", &values).unwrap();
    let got: Vec<f64> = s.points.iter().map(|p| p.value).collect();
    assert_eq!(got, [-0.08, -0.04, 0.0, 0.04, 0.08], "ascending");
    let nis: Vec<f64> = s
        .points
        .iter()
        .map(|p| p.outcome.as_ref().unwrap().position_nis_mean)
        .collect();
    eprintln!("position NIS means {nis:?}, refined {:?}", s.refined);
    assert_eq!(s.best, Some(2), "{nis:?}");
    assert!(nis[0] > nis[1] && nis[4] > nis[3], "{nis:?}");
    let r = s.refined.unwrap();
    assert!(r.abs() < 0.005, "refined {r}");
    // Two workers or one: the same scan, to the bit.
    let one = scan(
        &path,
        &Overrides::none(),
        "imu.time_offset_s",
        &values,
        Judge::Position,
        1,
    )
    .unwrap();
    assert_eq!(one, s);
    // One component of an array: the antenna's forward lever arm, 0 in the
    // simulation (seen through the turns: the antenna swings by ω × l).
    let s = at("gnss.lever_arm_m[0]", &[-0.3, -0.15, 0.0, 0.15, 0.3]).unwrap();
    let nis: Vec<f64> = s
        .points
        .iter()
        .map(|p| p.outcome.as_ref().unwrap().position_nis_mean)
        .collect();
    eprintln!(
        "forward lever arm: position NIS means {nis:?}, refined {:?}",
        s.refined
    );
    assert_eq!(s.best, Some(2), "{nis:?}");
    let e = at("gnss.lever_arm_m[3]", &[0.0]).unwrap_err().to_string();
    assert!(e.contains("3 component(s)"), "{e}");
    // Not an aided scenario, an unknown key: refused, naming what is wrong.
    let paper = dir.0.join("paper.toml");
    std::fs::write(&paper, "dt_s = 0.01\nduration_s = 1.0\n").unwrap();
    let e = scan(
        &paper,
        &Overrides::none(),
        "imu.time_offset_s",
        &[0.0],
        Judge::Position,
        1,
    )
    .unwrap_err();
    assert!(matches!(e, ScanError::NotAided(_)), "{e}");
    let e = at("imu.time_ofset_s", &[0.0]).unwrap_err().to_string();
    assert!(e.contains("imu.time_ofset_s"), "{e}");
    assert!(at("imu.time_offset_s", &[]).is_err());
    // A value the scenario refuses is kept with its error and judged last,
    // the first (lowest) as any other.
    let s = at("gnss.gate_probability", &[0.999, -1.0]).unwrap();
    assert_eq!(s.best, Some(1));
    let e = s.points[0].outcome.as_ref().unwrap_err();
    assert!(e.contains("gnss.gate_probability"), "{e}");
    // Every epoch: listed outages are lifted too, and a component scanned at
    // the scenario's own value leaves the others as they were (the run is the
    // plain run, to the bit).
    let plain = |s: &sins_experiment::realdata::calibrate::Scan| {
        s.points[0].outcome.as_ref().unwrap().position_nis_mean
    };
    let own = at("imu.time_offset_s", &[0.0]).unwrap();
    assert_eq!(own.current, Some(0.0));
    let listed = Overrides::none().set("gnss.outages.length_s", 0.0).set(
        "gnss.outages.list",
        toml::Value::Array(vec![toml::Value::Array(vec![
            toml::Value::Float(30.0),
            toml::Value::Float(60.0),
        ])]),
    );
    let l = scan(
        &path,
        &listed,
        "imu.time_offset_s",
        &[0.0],
        Judge::Position,
        1,
    )
    .unwrap();
    assert_eq!(plain(&l), plain(&own));
    let c = at("gnss.lever_arm_m[2]", &[-0.65]).unwrap();
    assert_eq!(c.current, Some(-0.65));
    assert_eq!(plain(&c), plain(&own));
    // An integer key takes whole values only; a key that is no number is
    // refused before any run.
    let s = at("seed", &[3.0, 3.5]).unwrap();
    assert!(s.points[0].outcome.is_ok());
    let e = s.points[1].outcome.as_ref().unwrap_err();
    assert!(e.contains("whole numbers"), "{e}");
    for (key, says) in [
        ("gnss", "a table"),
        ("gnss.lever_arm_m", "KEY[INDEX]"),
        ("gnss.use_velocity", "not a number"),
    ] {
        let e = at(key, &[0.0]).unwrap_err().to_string();
        assert!(e.contains(says), "{key}: {e}");
    }
}
