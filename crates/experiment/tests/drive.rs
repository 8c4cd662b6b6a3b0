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
