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
