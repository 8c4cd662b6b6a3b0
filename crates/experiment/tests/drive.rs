//! The aided run on the real drive of `data/drive_0708` (RTK GNSS, 15 s
//! outages): the whole pipeline from the raw files to the scores.

use std::path::PathBuf;

use sins_experiment::Scenario;
use sins_experiment::realdata::aided::{AidedOptions, navigate_aided};

fn config() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../configs/real/drive_0708.toml")
}

#[test]
fn the_drive_is_navigated_and_scored() {
    let sc = Scenario::from_file(&config()).unwrap();
    let run = navigate_aided(&sc, AidedOptions::default()).unwrap();
    let s = &run.summary;
    // Every epoch from the alignment on has a row; the 11 outages of 15 s
    // withhold 60 epochs each.
    let rows = run.nav.lines().count() - 1;
    assert_eq!(rows as u64 + s.counts.before_start, s.gnss_epochs as u64);
    assert_eq!(s.counts.withheld, 11 * 60);
    let scores = s.scores.as_ref().expect("RTK-fixed epochs score the run");
    assert_eq!(scores.outages, 11);
    // The start: standing for ~34 s, then the heading from the course.
    assert!(s.start.static_s > 30.0, "{}", s.start.static_s);
    assert!(s.start.yaw_t_s.is_some());
    // A working navigator: outage-end errors of metres, not kilometres
    // (the publisher's tool: median 6.8 m), innovations not far from
    // their χ²(3) mean of 3 over the whole drive.
    eprintln!(
        "drive_0708 EKF: median {:.2} m, max {:.2} m, inside 3σ {:.3}, position NIS {:.2}",
        scores.end_h_median_m, scores.end_h_max_m, scores.inside_3sigma, s.nis.position_mean
    );
    assert!(scores.end_h_median_m < 10.0, "{}", scores.end_h_median_m);
    assert!(s.nis.position_mean < 10.0, "{}", s.nis.position_mean);
    // The outages file has one row per outage.
    assert_eq!(run.outages.lines().count(), 12);
}

/// The fraction of the epochs `pick`ed whose time lies inside a period.
fn inside(
    run: &sins_experiment::realdata::aided::AidedRun,
    pick: impl Fn(f64) -> bool,
) -> (f64, usize) {
    let periods = &run.summary.still.as_ref().unwrap().periods_s;
    let t0 = run.summary.start.t_s;
    let picked: Vec<f64> = run
        .gnss_speed
        .iter()
        .filter(|(t, v)| *t > t0 && pick(*v))
        .map(|(t, _)| *t)
        .collect();
    let hit = picked
        .iter()
        .filter(|t| periods.iter().any(|[a, b]| (*a..=*b).contains(*t)))
        .count();
    (hit as f64 / picked.len().max(1) as f64, picked.len())
}

#[test]
fn the_stationarity_detector_finds_the_drives_stops_and_not_its_driving() {
    // The detector alone (no GNSS veto): the scenario's thresholds, judged
    // against the GNSS speed of every epoch after the filter's start.
    let o = sins_experiment::Overrides::none()
        .set("constraints.zupt", true)
        .set("constraints.still_gnss_speed_mps", 1e9);
    let sc = Scenario::from_file_with(&config(), &o).unwrap();
    let run = navigate_aided(&sc, AidedOptions::default()).unwrap();
    let (found, n_still) = inside(&run, |v| v < 0.05);
    let (false_alarm, n_moving) = inside(&run, |v| v > 0.3);
    let (fast, n_fast) = inside(&run, |v| v > 1.0);
    let st = run.summary.still.as_ref().unwrap();
    eprintln!(
        "detector alone: {:.1} % of {n_still} standing epochs (GNSS speed < 5 cm/s) inside its \
         periods, {:.2} % of {n_moving} moving ones (> 0.3 m/s), {:.2} % of {n_fast} faster than \
         1 m/s; periods {:?}",
        100.0 * found,
        100.0 * false_alarm,
        100.0 * fast,
        st.periods_s
    );
    // Three stops after the start (at about 200, 264 and 530 s): most of
    // their time is found (the window delays each by 1 s), and driving
    // faster than 1 m/s never fires it.
    assert!(n_still > 100 && found > 0.8, "{found}");
    assert!(false_alarm < 0.01, "{false_alarm}");
    assert_eq!(fast, 0.0);
    for stop in [205.0, 266.0, 540.0] {
        assert!(
            st.periods_s.iter().any(|[a, b]| (*a..=*b).contains(&stop)),
            "the stop at {stop} s was not found: {:?}",
            st.periods_s
        );
    }
    // With the veto, it never fires while a visible epoch says the car moves.
    let o = sins_experiment::Overrides::none().set("constraints.zupt", true);
    let run = navigate_aided(
        &Scenario::from_file_with(&config(), &o).unwrap(),
        AidedOptions::default(),
    )
    .unwrap();
    let periods = &run.summary.still.as_ref().unwrap().periods_s;
    for (t, v) in &run.gnss_speed {
        let visible = run.epochs.iter().any(|e| e.t == *t && e.outage.is_none());
        if visible && *v > 0.3 {
            assert!(
                !periods.iter().any(|[a, b]| (*a..=*b).contains(t)),
                "fired at {t} s, {v} m/s"
            );
        }
    }
}

#[test]
fn the_drive_cut_to_start_moving_is_aligned_in_motion() {
    // The GNSS log from 300 s on, when the car drives at 16 m/s: the IMU log
    // still starts 300 s earlier, but the filter can only start where the
    // GNSS starts, so there is no standing period to level in.
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../data/drive_0708");
    let pos = std::fs::read_to_string(root.join("gnss_1934_sf.pos")).unwrap();
    let (head, body): (Vec<&str>, Vec<&str>) = pos.lines().partition(|l| l.starts_with('%'));
    let dir = std::env::temp_dir().join(format!("sins-drive-cut-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cut = dir.join("gnss_from_300s.pos");
    let kept: Vec<&str> = head
        .iter()
        .copied()
        .chain(body.iter().copied().skip(1200))
        .collect();
    std::fs::write(&cut, kept.join("\n") + "\n").unwrap();
    // The same without the velocity columns: the velocities of the start
    // then come from the positions.
    let (h0, _) = head[0].split_at(head[0].find("vn(m/s)").unwrap());
    let positions: Vec<String> = std::iter::once(h0.trim_end().to_owned())
        .chain(
            body.iter()
                .skip(1200)
                .map(|l| l.split_whitespace().take(15).collect::<Vec<_>>().join(" ")),
        )
        .collect();
    let cut_p = dir.join("gnss_from_300s_positions.pos");
    std::fs::write(&cut_p, positions.join("\n") + "\n").unwrap();
    let run_cut = |gnss: &std::path::Path, name: &str| {
        let text = format!(
            "base = {:?}\n[log]\ngnss = {:?}\n",
            config().display().to_string(),
            gnss.display().to_string()
        );
        std::fs::write(dir.join(name), text).unwrap();
        let sc = Scenario::from_file(&dir.join(name)).unwrap();
        navigate_aided(&sc, AidedOptions::default())
    };
    let (run, run_p) = (run_cut(&cut, "cut.toml"), run_cut(&cut_p, "cut_p.toml"));
    let _ = std::fs::remove_dir_all(&dir);
    let (run, run_p) = (run.unwrap(), run_p.unwrap());
    let s = &run.summary;
    assert_eq!(s.start.method, "motion", "{:?}", s.start);
    assert!(
        run.warnings
            .iter()
            .any(|w| w.contains("moves at the start"))
    );
    assert!(s.start.yaw_speed_mps.unwrap() > 10.0);
    // Against the whole drive's forward solution at the same time (the
    // filter 300 s into its run): tilt within the accelerometers' turn-on
    // bias over g (30 mg, 1.7°, in the scenario), heading within a degree.
    let whole = navigate_aided(
        &Scenario::from_file(&config()).unwrap(),
        AidedOptions::default(),
    )
    .unwrap();
    let mut lines = whole.nav.lines();
    let cols: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| cols.iter().position(|c| *c == n).unwrap();
    let row: Vec<f64> = lines
        .map(|l| {
            l.split(',')
                .map(|v| v.parse().unwrap_or(f64::NAN))
                .collect::<Vec<f64>>()
        })
        .find(|r| (r[col("t_gps_s")] - s.start.t_gps_s).abs() < 1e-3)
        .expect("the whole run has a row at the cut run's start");
    let d = [
        s.start.roll_deg - row[col("roll_deg")],
        s.start.pitch_deg - row[col("pitch_deg")],
        s.start.yaw_deg.unwrap() - row[col("yaw_deg")],
    ];
    eprintln!("in-motion start against the whole drive's filter: roll, pitch, yaw {d:?}°");
    assert!(d[0].abs() < 1.7 && d[1].abs() < 1.7, "{d:?}");
    assert!(d[2].abs() < 1.0, "{d:?}");
    // gnss.use_velocity (the drive's setting) over a log without them.
    assert!(
        run_p
            .warnings
            .iter()
            .any(|w| w.contains("has no velocities")),
        "{:?}",
        run_p.warnings
    );
    assert!(!run.warnings.iter().any(|w| w.contains("has no velocities")));
    // From positions only (4 Hz RTK: the velocity of an interval to a few
    // cm/s), the start is the same to a fraction of a degree.
    let p = &run_p.summary.start;
    assert_eq!(p.method, "motion", "{p:?}");
    let dp = [
        p.roll_deg - row[col("roll_deg")],
        p.pitch_deg - row[col("pitch_deg")],
        p.yaw_deg.unwrap() - row[col("yaw_deg")],
    ];
    eprintln!("from positions only: roll, pitch, yaw {dp:?}°");
    assert!(dp[0].abs() < 1.7 && dp[1].abs() < 1.7, "{dp:?}");
    assert!(dp[2].abs() < 1.0, "{dp:?}");
    // And it navigates: the outages of the cut log (their own schedule,
    // from its first epoch) end at metres.
    let x = s.scores.as_ref().unwrap();
    eprintln!(
        "cut drive: outage-end median {:.2} m, max {:.2} m over {} outages, inside 3σ {:.3}",
        x.end_h_median_m, x.end_h_max_m, x.outages, x.inside_3sigma
    );
    assert!(x.outages >= 4);
    assert!(x.end_h_median_m < 3.0, "{}", x.end_h_median_m);
    assert!(x.inside_3sigma > 0.9, "{}", x.inside_3sigma);
}

#[test]
fn a_long_outage_keeps_its_nhc() {
    // One 60 s outage over the stop at 265 s, the hard braking at 310 s and
    // the turn after it. Inside it the filter's pitch drifts (6.5° off the
    // fully aided run's at 300 s, against its σ of 0.8°) and the NHC
    // innovations exceed the χ² gate; refused from then on, the constraint
    // let the outage end 407 m off (146 NHC updates rejected). With no fix
    // applied for 1 s, after 1 s of rejections (not broken by a turn) the
    // next one is applied without the gate, as for the fixes: 153 m at the
    // end, 228 m at worst inside. Still far from a 15 s outage's metres; the
    // pitch runs off before the first rejection.
    let text = std::fs::read_to_string(config()).unwrap().replace(
        "start_s = 40.0\nlength_s = 15.0\nperiod_s = 45.0\nend_margin_s = 30.0",
        "list = [[265.0, 325.0]]",
    );
    assert!(text.contains("list = [[265.0, 325.0]]"));
    let sc = Scenario::from_text(&text, &config()).unwrap();
    let run = navigate_aided(&sc, AidedOptions::default()).unwrap();
    let s = &run.summary;
    let scores = s.scores.as_ref().unwrap();
    eprintln!(
        "drive_0708, one 60 s outage: end {:.1} m, max {:.1} m, inside 3σ {:.3}; NHC {} used, \
         {} rejected, {} without the gate",
        scores.end_h_max_m,
        scores.max_h_m,
        scores.inside_3sigma,
        s.counts.nhc_used,
        s.counts.nhc_rejected,
        s.counts.nhc_recoveries
    );
    assert_eq!(scores.outages, 1);
    assert!(s.counts.nhc_recoveries >= 1, "{:?}", s.counts);
    // Without the recovery: 407 m for both.
    assert!(scores.end_h_max_m < 200.0, "{}", scores.end_h_max_m);
    assert!(scores.max_h_m < 300.0, "{}", scores.max_h_m);
}

#[test]
fn a_log_with_its_own_times_under_an_inherited_timetag_is_named() {
    // A scenario built on the drive's inherits its log.imu_timetag; an IMU
    // log with its own time stamps must not then be read as the raw
    // logger CSV (whose first-line error hid the cause).
    let dir = std::env::temp_dir().join(format!("sins-drive-tag-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let imu = dir.join("imu_rates.csv");
    let rows: String = (0..20)
        .map(|k| format!("{},0,0,-9.8,0,0,0\n", f64::from(k) * 0.01))
        .collect();
    std::fs::write(&imu, format!("t,fx,fy,fz,wx,wy,wz\n{rows}")).unwrap();
    let text = format!(
        "base = {:?}\n[log]\nimu = {:?}\nimu_start_gps_s = 1436038461.854\n",
        config().display().to_string(),
        imu.display().to_string()
    );
    std::fs::write(dir.join("own.toml"), text).unwrap();
    let sc = Scenario::from_file(&dir.join("own.toml")).unwrap();
    let e = navigate_aided(&sc, AidedOptions::default())
        .unwrap_err()
        .to_string();
    let _ = std::fs::remove_dir_all(&dir);
    assert!(
        e.contains("log.imu_timetag is set")
            && e.contains("a rates CSV")
            && e.contains("imu_timetag = \"\""),
        "{e}"
    );
}
