//! `sins simulate`, `sins align` and `sins navigate`: the commands over
//! recorded (or simulated) IMU and GNSS logs.

use std::process::ExitCode;

use sins_experiment::files::earth as earth_files;
use sins_experiment::{Scenario, logs, output, realdata};
use sins_strapdown::paper::batch::Isa;

use crate::common::{
    commit, interrupted, load, overrides, put, put_columns, put_earth_columns, resolved, stage,
    table,
};

pub(crate) fn simulate_cmd(
    scenario: &std::path::Path,
    out: &std::path::Path,
    seed: Option<u64>,
    k: u64,
    set: &[String],
) -> Result<(), ExitCode> {
    let sc = load(scenario, set)?;
    for w in sc.warnings() {
        eprintln!("warning: {w}");
    }
    if let Err(msg) = sc.check_simulate_rows() {
        eprintln!("error: {}: {msg}", scenario.display());
        return Err(ExitCode::from(2));
    }
    let seed = seed.unwrap_or(sc.seed());
    if let Some(earth) = sc.earth() {
        let files = earth_files::simulate(&sc, earth, seed, k);
        let mut dir = stage(out, output::kind::SIMULATE)?;
        put(&mut dir, "truth.csv", &files.truth)?;
        put(&mut dir, "imu.csv", &files.imu)?;
        let mut texts = vec![("truth.csv", files.truth.as_str()), ("imu.csv", &files.imu)];
        if let Some(g) = &files.gnss {
            put(&mut dir, "gnss.csv", g)?;
            texts.push(("gnss.csv", g));
        }
        put_earth_columns(&mut dir, &texts)?;
        put(&mut dir, "scenario.toml", &resolved(&sc, scenario))?;
        commit(dir, out)?;
        println!(
            "{}: realisation {k} (seed {seed}) on WGS-84: {} samples at dt = {} s{}",
            sc.name(),
            sc.steps(),
            sc.dt(),
            if files.gnss.is_some() {
                ", with GNSS"
            } else {
                ""
            }
        );
        return Ok(());
    }
    let (truth, imu) = logs::simulate(&sc, seed, k);
    let mut dir = stage(out, output::kind::SIMULATE)?;
    put(&mut dir, "truth.csv", &truth)?;
    put(&mut dir, "imu.csv", &imu)?;
    put_columns(&mut dir, &[("truth.csv", &truth), ("imu.csv", &imu)])?;
    put(&mut dir, "scenario.toml", &resolved(&sc, scenario))?;
    commit(dir, out)?;
    println!(
        "{}: realisation {k} (seed {seed}): {} samples at dt = {} s",
        sc.name(),
        sc.steps(),
        sc.dt()
    );
    Ok(())
}

/// `sins align`'s arguments.
pub(crate) struct AlignArgs<'a> {
    pub(crate) imu: &'a std::path::Path,
    pub(crate) lat_deg: f64,
    pub(crate) lon_deg: f64,
    pub(crate) h_m: f64,
    pub(crate) out: &'a std::path::Path,
    pub(crate) timetag: Option<&'a std::path::Path>,
    pub(crate) from: Option<f64>,
    pub(crate) to: Option<f64>,
    pub(crate) mount_rpy_deg: Option<&'a [f64]>,
    pub(crate) sensor: &'a str,
    pub(crate) max_yaw_sigma_deg: f64,
}

pub(crate) fn align_cmd(a: &AlignArgs<'_>) -> Result<(), ExitCode> {
    let bad = |msg: String| {
        eprintln!("error: {msg}");
        ExitCode::from(2)
    };
    for (name, v, lim) in [
        ("--lat-deg", a.lat_deg, 90.0),
        ("--lon-deg", a.lon_deg, 360.0),
        ("--h-m", a.h_m, 1e5),
    ] {
        if !v.is_finite() || v.abs() > lim {
            return Err(bad(format!("{name} {v} is out of range (|value| ≤ {lim})")));
        }
    }
    if !(a.max_yaw_sigma_deg.is_finite() && a.max_yaw_sigma_deg > 0.0) {
        return Err(bad(format!(
            "--max-yaw-sigma-deg must be > 0, got {}",
            a.max_yaw_sigma_deg
        )));
    }
    let mount = match a.mount_rpy_deg {
        Some(m) if m.len() == 3 && m.iter().all(|v| v.is_finite()) => {
            realdata::align::mount_from_rpy_deg([m[0], m[1], m[2]])
        }
        Some(m) => {
            return Err(bad(format!(
                "--mount-rpy-deg needs three finite angles (roll,pitch,yaw), got {m:?}"
            )));
        }
        None => realdata::align::mount_from_rpy_deg([0.0; 3]),
    };
    let model = realdata::align::preset(a.sensor).map_err(|e| bad(format!("--sensor: {e}")))?;
    let req = realdata::align::AlignRequest {
        imu: a.imu,
        timetag: a.timetag,
        lat: a.lat_deg.to_radians(),
        lon: a.lon_deg.to_radians(),
        h: a.h_m,
        from: a.from,
        to: a.to,
        mount,
        sensor: &model,
        sensor_name: a.sensor,
        max_yaw_sigma: a.max_yaw_sigma_deg.to_radians(),
    };
    let al = realdata::align::align(&req).map_err(|e| bad(e.to_string()))?;
    for w in &al.warnings {
        eprintln!("warning: {w}");
    }
    let mut dir = stage(a.out, output::kind::ALIGN)?;
    put(&mut dir, "alignment.json", &al.json())?;
    commit(dir, a.out)?;
    match (&al.yaw_deg, &al.heading_refused) {
        (Some(y), _) => println!(
            "{}: roll {:.3}°, pitch {:.3}° (σ {:.3}°), heading {:.2}° (σ {:.2}°) over {} samples",
            al.method,
            al.roll_deg,
            al.pitch_deg,
            al.roll_sigma_deg,
            y,
            al.yaw_sigma_deg,
            al.samples
        ),
        (None, Some(why)) => {
            println!(
                "{}: roll {:.3}°, pitch {:.3}° (σ {:.3}°) over {} samples",
                al.method, al.roll_deg, al.pitch_deg, al.roll_sigma_deg, al.samples
            );
            eprintln!("heading refused: {why}");
        }
        (None, None) => {}
    }
    Ok(())
}

pub(crate) fn navigate_cmd(
    scenario: &std::path::Path,
    imu: Option<&std::path::Path>,
    truth: Option<&std::path::Path>,
    out: &std::path::Path,
    opts: realdata::aided::AidedOptions,
    isa: Option<Isa>,
    set: &[String],
) -> Result<(), ExitCode> {
    let mut overrides = overrides(set)?;
    if let Some(p) = imu {
        overrides = overrides.set("log.imu", p.to_string_lossy().into_owned());
    }
    if let Some(p) = truth {
        overrides = overrides.set("log.truth", p.to_string_lossy().into_owned());
    }
    let sc = Scenario::from_file_with(scenario, &overrides).map_err(|e| {
        eprintln!("error: {e}");
        ExitCode::from(2)
    })?;
    for w in sc.warnings() {
        eprintln!("warning: {w}");
    }
    if let Some(earth) = sc.earth() {
        if earth.filter.is_some() {
            return navigate_aided(&sc, scenario, out, opts);
        }
        return navigate_free(&sc, earth, scenario, out, opts);
    }
    navigate_paper(&sc, scenario, imu, truth, out, opts, isa)
}

/// `sins navigate` with an aided filter over a log (Earth mode).
fn navigate_aided(
    sc: &Scenario,
    scenario: &std::path::Path,
    out: &std::path::Path,
    opts: realdata::aided::AidedOptions,
) -> Result<(), ExitCode> {
    let run = realdata::aided::navigate_aided(sc, opts).map_err(|e| match e {
        realdata::LogRunError::Interrupted { .. } => interrupted(out),
        e => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    })?;
    for w in &run.warnings {
        eprintln!("warning: {w}");
    }
    let mut dir = stage(out, output::kind::NAVIGATE)?;
    let mut texts = vec![
        ("nav.csv", run.nav.as_str()),
        ("outages.csv", &run.outages),
        ("updates.csv", &run.updates),
        ("states.csv", &run.states),
    ];
    if let Some(f) = &run.forward {
        texts.push(("forward.csv", f));
    }
    for (name, text) in &texts {
        put(&mut dir, name, text)?;
    }
    put_earth_columns(&mut dir, &texts)?;
    put(&mut dir, "scenario.toml", &resolved(sc, scenario))?;
    put(&mut dir, "summary.json", &run.summary_json())?;
    commit(dir, out)?;
    let s = &run.summary;
    print!(
        "{}: {} {}-state over {} IMU samples, {} GNSS epochs ({} withheld)",
        sc.name(),
        s.filter,
        s.states,
        s.imu_samples,
        s.gnss_epochs,
        s.counts.withheld
    );
    if s.smoothed {
        print!(", smoothed");
    }
    match &s.scores {
        Some(sc) => println!(
            "; outage-end horizontal error median {:.2} m, mean {:.2} m, max {:.2} m over {} outages (largest inside one {:.2} m); {:.1} % inside 3σ; {:.3} s",
            sc.end_h_median_m,
            sc.end_h_mean_m,
            sc.end_h_max_m,
            sc.outages,
            sc.max_h_m,
            100.0 * sc.inside_3sigma,
            s.wall_s
        ),
        None => println!("; {:.3} s", s.wall_s),
    }
    Ok(())
}

/// `sins navigate` free inertial from the truth's first row (Earth mode,
/// `filter.kind = "none"`).
fn navigate_free(
    sc: &Scenario,
    earth: &sins_experiment::EarthSettings,
    scenario: &std::path::Path,
    out: &std::path::Path,
    opts: realdata::aided::AidedOptions,
) -> Result<(), ExitCode> {
    if opts.smooth {
        eprintln!(
            "error: --smooth smooths an aided filter's run: filter.kind = \"none\" has no \
             covariance to smooth (choose \"ekf\", \"ukf\" or \"srukf\")"
        );
        return Err(ExitCode::from(2));
    }
    let (Some(imu), Some(truth)) = (earth.log.imu.as_deref(), earth.log.truth.as_deref()) else {
        eprintln!(
            "error: with earth.model = \"wgs84\" and filter.kind = \"none\" navigate starts \
             from the truth's first row: give --imu and --truth (or log.imu and log.truth)"
        );
        return Err(ExitCode::from(2));
    };
    let run = realdata::navigate(earth, imu, truth).map_err(|e| {
        eprintln!("error: {e}");
        ExitCode::from(2)
    })?;
    for w in &run.warnings {
        eprintln!("warning: {w}");
    }
    let mut dir = stage(out, output::kind::NAVIGATE)?;
    put(&mut dir, "nav.csv", &run.nav)?;
    put(&mut dir, "errors.csv", &run.errors)?;
    put_earth_columns(
        &mut dir,
        &[("nav.csv", &run.nav), ("errors.csv", &run.errors)],
    )?;
    put(&mut dir, "scenario.toml", &resolved(sc, scenario))?;
    commit(dir, out)?;
    println!(
        "{}: {} IMU samples navigated (free inertial, WGS-84)",
        sc.name(),
        run.imu_samples
    );
    Ok(())
}

/// `sins navigate` in paper mode: the paper's filter over an IMU table.
fn navigate_paper(
    sc: &Scenario,
    scenario: &std::path::Path,
    imu: Option<&std::path::Path>,
    truth: Option<&std::path::Path>,
    out: &std::path::Path,
    opts: realdata::aided::AidedOptions,
    isa: Option<Isa>,
) -> Result<(), ExitCode> {
    if opts.smooth {
        eprintln!("error: --smooth is for the aided run of Earth mode (earth.model = \"wgs84\")");
        return Err(ExitCode::from(2));
    }
    let Some(imu) = imu else {
        eprintln!("error: paper-mode navigate needs --imu");
        return Err(ExitCode::from(2));
    };
    let imu = table(imu)?;
    let truth = truth.map(table).transpose()?;
    let nav = logs::navigate(sc, &imu, truth.as_ref(), isa).map_err(|e| {
        eprintln!("error: {e}");
        ExitCode::from(2)
    })?;
    let mut dir = stage(out, output::kind::NAVIGATE)?;
    put(&mut dir, "nav.csv", &nav.nav)?;
    let mut files = vec![("nav.csv", nav.nav.as_str())];
    if let Some(e) = &nav.errors {
        put(&mut dir, "errors.csv", e)?;
        files.push(("errors.csv", e));
    }
    put_columns(&mut dir, &files)?;
    put(&mut dir, "scenario.toml", &resolved(sc, scenario))?;
    commit(dir, out)?;
    if let Some((step, reason)) = nav.failure {
        eprintln!(
            "error: the filter diverged at step {step}: {reason}; the files hold the rows up to the last good step"
        );
        return Err(ExitCode::FAILURE);
    }
    Ok(())
}
