//! `sins`: the command line over the experiment crate.
//!
//! Exit status: 0 success; 2 bad usage or invalid input (scenario, CSV);
//! 1 anything else (e.g. every realisation diverged, statistics that stop
//! being finite, a file could not be written); 3 `run --fail-inconsistent`
//! with a NEES outside its band for most of the run; 130 / 143 stopped by
//! `SIGINT` / `SIGTERM` (nothing written, the previous result kept).

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};

use clap::{Parser, Subcommand};
use indicatif::ProgressBar;
use sins_experiment::files::earth as earth_files;
use sins_experiment::table::Table;
use sins_experiment::{Observer, Overrides, Scenario, logs, output, realdata, stop};
use sins_strapdown::paper::batch::Isa;

mod montecarlo;

#[derive(Parser)]
#[command(
    name = "sins",
    version,
    about = "Strapdown inertial navigation with sigma-point Kalman filtering: Monte Carlo runs of TOML scenarios"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run the scenario's Monte Carlo; write DIR/summary.json, DIR/rms.csv
    /// and DIR/finals.csv (each realisation's final position error).
    Run {
        /// The scenario file.
        scenario: PathBuf,
        /// Output directory (default: the current directory, said on
        /// stderr).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Realisations (overrides the file).
        #[arg(long)]
        runs: Option<u64>,
        /// Seed (overrides the file).
        #[arg(long)]
        seed: Option<u64>,
        /// Worker threads, 0 for all cores (overrides the file).
        #[arg(long)]
        threads: Option<u64>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
        /// Instruction set of the structured filter: generic, avx2 or avx512
        /// (default: the widest this CPU has; results do not depend on it).
        #[arg(long, value_parser = parse_isa)]
        isa: Option<Isa>,
        /// Exit 3 (after writing the result) when the average position NEES
        /// is outside its 99.9 % band for more than half the run; without
        /// it, that verdict is a warning.
        #[arg(long)]
        fail_inconsistent: bool,
        /// Set a scenario value, KEY=VALUE with VALUE as TOML (`0.1`,
        /// `"heun"`, `[1, 2, 3]`; a bare word is a string); repeatable,
        /// applied over the file and its base chain.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Run only shard K of N (K = 0 … N−1): the reduction groups K, K+N,
        /// … of the whole run, written as partial sums into DIR (resumed
        /// from its checkpoint when DIR already holds this shard); `sins
        /// merge` makes the whole run's result from all N.
        #[arg(long, value_name = "K/N", value_parser = sins_experiment::Shard::parse)]
        shard: Option<sins_experiment::Shard>,
    },
    /// Merge the N shard directories of one run (`sins run --shard K/N`, any
    /// order) into OUT/rms.csv, OUT/finals.csv, OUT/summary.json and
    /// OUT/scenario.toml: the bytes of the unsplit run, timing aside.
    Merge {
        /// The shard directories.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
        /// As for `run`.
        #[arg(long)]
        fail_inconsistent: bool,
    },
    /// Sweeps: a grid or list of scenarios from one file with a sweep
    /// table, as tasks (a point × a shard) for a batch scheduler.
    Sweep {
        #[command(subcommand)]
        command: SweepCommand,
    },
    /// Parse and validate the scenario; print it fully resolved as TOML.
    Check {
        /// The scenario file.
        scenario: PathBuf,
        /// Print every resolved value as `key = value  # source` instead,
        /// the source being the file of the base chain that set it,
        /// `default` or `override`.
        #[arg(long)]
        explain: bool,
        /// Set a scenario value, KEY=VALUE with VALUE as TOML (`0.1`,
        /// `"heun"`, `[1, 2, 3]`; a bare word is a string); repeatable,
        /// applied over the file and its base chain.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// One realisation's truth and sensor output, no filter: DIR/truth.csv,
    /// DIR/imu.csv (and DIR/gnss.csv in Earth mode when gnss.rate_hz > 0).
    Simulate {
        /// The scenario file.
        scenario: PathBuf,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
        /// Seed (overrides the file).
        #[arg(long)]
        seed: Option<u64>,
        /// Which realisation (the same data `run` gives realisation K).
        #[arg(long, default_value_t = 0)]
        realization: u64,
        /// Set a scenario value, KEY=VALUE with VALUE as TOML (`0.1`,
        /// `"heun"`, `[1, 2, 3]`; a bare word is a string); repeatable,
        /// applied over the file and its base chain.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// The scenario's filter over recorded logs. Paper mode: the filter (or
    /// plain strapdown for filter.kind = "none") over --imu: DIR/nav.csv, and
    /// DIR/errors.csv with --truth. Earth mode (earth.model = "wgs84") with an
    /// aided filter (filter.kind = "ekf", "ukf", "srukf"): the IMU and GNSS
    /// logs of `[log]`, outages of `[gnss.outages]`: DIR/nav.csv (a row per
    /// GNSS epoch), DIR/outages.csv, DIR/updates.csv, DIR/states.csv,
    /// DIR/summary.json (the
    /// scores against the RTK-fixed epochs or log.truth); with --smooth also
    /// DIR/forward.csv. Earth mode with
    /// filter.kind = "none": free-inertial navigation from the truth's first
    /// row, one nav.csv row per truth row.
    Navigate {
        /// The scenario file.
        scenario: PathBuf,
        /// The IMU log (default: log.imu of the scenario): CSV of rates
        /// (t,fx,fy,fz,wx,wy,wz) or, in Earth mode, of increments
        /// (t,dthx,dthy,dthz,dvx,dvy,dvz), or a KF-GINS IMU text.
        #[arg(long)]
        imu: Option<PathBuf>,
        /// The truth (default: log.truth); for free inertial navigation its
        /// first row is t_0. Paper mode: t,x,y,z,vx,vy,vz,q0..q3,fx..wz (then
        /// optionally sax..bwz). Earth mode: t,t_gps_s
        /// (optional),lat_deg,lon_deg,h_m,vn_mps,ve_mps,vd_mps,roll_deg,pitch_deg,yaw_deg
        /// or a KF-GINS truth text.
        #[arg(long)]
        truth: Option<PathBuf>,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
        /// nav.csv rows of the aided run: one per GNSS epoch ("gnss") or
        /// one per IMU sample ("imu").
        #[arg(long, default_value = "gnss", value_parser = ["gnss", "imu"])]
        rate: String,
        /// Aided run only: smooth the whole log with the Rauch–Tung–Striebel
        /// smoother (unscented RTS for "ukf" and "srukf"); DIR/nav.csv,
        /// DIR/states.csv and the scores are then the smoothed solution and
        /// DIR/forward.csv the forward one (the same columns).
        #[arg(long)]
        smooth: bool,
        /// Instruction set of the structured filter (as for `run`).
        #[arg(long, value_parser = parse_isa)]
        isa: Option<Isa>,
        /// Set a scenario value, KEY=VALUE with VALUE as TOML (`0.1`,
        /// `"heun"`, `[1, 2, 3]`; a bare word is a string); repeatable,
        /// applied over the file and its base chain.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// Static alignment of an IMU log on the rotating Earth: roll and pitch
    /// by levelling, the heading by gyrocompassing where the gyros can see
    /// the Earth's rotation (refused, with the reason, where the predicted
    /// σ exceeds --max-yaw-sigma-deg: MEMS), each with its predicted σ:
    /// DIR/alignment.json.
    Align {
        /// The IMU log: CSV of rates (t,fx,fy,fz,wx,wy,wz) or increments
        /// (t,dthx,dthy,dthz,dvx,dvy,dvz), a KF-GINS IMU text, or a raw CSV
        /// with --timetag.
        imu: PathBuf,
        /// Latitude, degrees.
        #[arg(long, allow_hyphen_values = true)]
        lat_deg: f64,
        /// Longitude, degrees.
        #[arg(long, allow_hyphen_values = true)]
        lon_deg: f64,
        /// Ellipsoidal height, m.
        #[arg(long, allow_hyphen_values = true)]
        h_m: f64,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
        /// The RTKLIB TIMETAG of a raw IMU CSV (g, °/s, logger ms).
        #[arg(long)]
        timetag: Option<PathBuf>,
        /// The static window's start, in the log's time stamps (s; a raw CSV
        /// with --timetag: seconds since its start). Default: the first sample.
        #[arg(long, allow_hyphen_values = true)]
        from: Option<f64>,
        /// The window's end (default: the last sample).
        #[arg(long, allow_hyphen_values = true)]
        to: Option<f64>,
        /// The IMU's mount: roll, pitch, yaw of IMU axes → body axes,
        /// degrees (as imu.mount_rpy_deg); default: the IMU's own axes.
        #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
        mount_rpy_deg: Option<Vec<f64>>,
        /// The sensor preset whose bias figures give the predicted σ (the
        /// noise is measured from the window).
        #[arg(long, default_value = "adis16488")]
        sensor: String,
        /// The largest heading σ accepted from gyrocompassing, degrees.
        #[arg(long, default_value_t = 5.0)]
        max_yaw_sigma_deg: f64,
    },
    /// Figures of a `run` result: DIR/rms.png and .svg (RMS of position per
    /// axis and 3-D, velocity and attitude against time, each with the
    /// filter's mean σ where the run had a filter) and, when the run
    /// had a filter, DIR/nees.png and .svg (the average position NEES with
    /// its 95 % and 99.9 % bands). Each figure is drawn privately and
    /// renamed into place.
    Plot {
        /// A directory written by `sins run` (rms.csv, summary.json).
        dir: PathBuf,
        /// Where the figures go (default: DIR).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// The sensor presets: without NAME a list; with NAME (a preset or a
    /// sensor file NAME.toml) its figures in datasheet units with their
    /// sources, then in SI units as the simulation uses them.
    Sensors {
        /// A preset name or a sensor file.
        name: Option<String>,
    },
    /// Overlapping Allan deviation of each IMU column: DIR/adev.csv, and the
    /// noise figures N, B, K read off it, printed and written as a
    /// sensor-file fragment DIR/sensor.toml.
    Allan {
        /// The IMU log.
        imu: PathBuf,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
    },
}

#[derive(Subcommand)]
enum SweepCommand {
    /// Print one task per line: `I<TAB>point<TAB>K/N<TAB>key=value …`
    /// (the count on stderr).
    Plan {
        /// The sweep file.
        sweep: PathBuf,
    },
    /// Run task I: shard K of its point into DIR/POINT/shard-K (resumed
    /// when it is there already).
    Run {
        /// The sweep file.
        sweep: PathBuf,
        /// The task's index (as `plan` prints it; a job array's index).
        #[arg(long)]
        task: u64,
        /// The sweep's output directory (the same for every task).
        #[arg(long)]
        out: PathBuf,
        /// Worker threads, 0 for all cores (overrides the file).
        #[arg(long)]
        threads: Option<u64>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
        /// Instruction set of the structured filter (as for `run`).
        #[arg(long, value_parser = parse_isa)]
        isa: Option<Isa>,
    },
    /// Merge every point's shards: DIR/POINT/result/ (as `sins merge`
    /// writes), DIR/sweep.csv (the swept values and the final RMS and NEES
    /// of each point) and DIR/sweep.png/.svg.
    Collect {
        /// The sweep file.
        sweep: PathBuf,
        /// The sweep's output directory.
        #[arg(long)]
        out: PathBuf,
    },
}

fn parse_isa(s: &str) -> Result<Isa, String> {
    let isa = Isa::from_name(s).ok_or_else(|| {
        format!("unknown instruction set `{s}`; expected generic, avx2 or avx512")
    })?;
    if isa.available() {
        Ok(isa)
    } else {
        Err(format!("this CPU does not have {s}"))
    }
}

/// The `--set` assignments as overrides.
fn overrides(set: &[String]) -> Result<Overrides, ExitCode> {
    set.iter()
        .try_fold(Overrides::none(), |o, a| o.parse_assignment(a))
        .map_err(|e| {
            eprintln!("error: --set {e}");
            ExitCode::from(2)
        })
}

fn load(path: &std::path::Path, set: &[String]) -> Result<Scenario, ExitCode> {
    let o = overrides(set)?;
    Scenario::from_file_with(path, &o).map_err(|e| {
        eprintln!("error: {e}");
        ExitCode::from(2)
    })
}

/// `scenario.toml` of an output directory: the resolved scenario, headed by
/// the program's version and the command's source file. The files it names
/// (`[log]`, a sensor file as `sensor.preset`) are made absolute, so that it
/// loads from wherever it is copied.
fn resolved(sc: &Scenario, source: &std::path::Path) -> String {
    let body = sc.resolved_toml();
    format!(
        "# The scenario exactly as sins {} resolved it (base chain, defaults and --set\n\
         # applied) from {}, its files named by absolute path; `sins run` of this\n\
         # file gives the same numbers.\n{body}",
        env!("CARGO_PKG_VERSION"),
        source.display(),
    )
}

fn table(path: &std::path::Path) -> Result<Table, ExitCode> {
    Table::read(path).map_err(|e| {
        eprintln!("error: {e}");
        ExitCode::from(2)
    })
}

/// The flags set by `SIGINT` and `SIGTERM` (besides [`stop::flag`]).
static SIGNALS: OnceLock<(Arc<AtomicBool>, Arc<AtomicBool>)> = OnceLock::new();

/// On `SIGINT` / `SIGTERM`: ask the loops to stop at their next safe point
/// (nothing is written, the previous result stays), and exit at once on a
/// second signal of the same kind.
fn install_signal_handlers() {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let int = Arc::new(AtomicBool::new(false));
    let term = Arc::new(AtomicBool::new(false));
    for (sig, flag, code) in [(SIGINT, &int, 130), (SIGTERM, &term, 143)] {
        // The order matters: the shutdown looks at the flag before the
        // second registration sets it, so only a repeated signal exits.
        let _ = signal_hook::flag::register_conditional_shutdown(sig, code, Arc::clone(flag));
        let _ = signal_hook::flag::register(sig, Arc::clone(flag));
        let _ = signal_hook::flag::register(sig, stop::flag());
    }
    let _ = SIGNALS.set((int, term));
}

/// 143 after `SIGTERM`, else 130 (`SIGINT`).
fn interrupted_code() -> ExitCode {
    match SIGNALS.get() {
        Some((_, term)) if term.load(Ordering::SeqCst) => ExitCode::from(143),
        _ => ExitCode::from(130),
    }
}

fn interrupted(out: &std::path::Path) -> ExitCode {
    eprintln!(
        "interrupted: nothing was written; {} is as it was",
        out.display()
    );
    interrupted_code()
}

fn stage(out: &std::path::Path, kind: &[&str]) -> Result<output::ResultDir, ExitCode> {
    output::ResultDir::new(out, kind).map_err(|e| {
        eprintln!("error: --out: {e}");
        ExitCode::FAILURE
    })
}

fn put(dir: &mut output::ResultDir, name: &str, text: &str) -> Result<(), ExitCode> {
    dir.put(name, text.as_bytes()).map_err(|e| {
        eprintln!("error: {e}");
        ExitCode::FAILURE
    })
}

/// Stages the sidecar `NAME.columns.json` of each paper-mode CSV text (the
/// units and meanings of its columns).
fn put_columns(dir: &mut output::ResultDir, files: &[(&str, &str)]) -> Result<(), ExitCode> {
    put_sidecars(dir, files, output::columns_json_of)
}

/// The same for Earth-mode CSV texts ([`output::EARTH_COLUMNS`]).
fn put_earth_columns(dir: &mut output::ResultDir, files: &[(&str, &str)]) -> Result<(), ExitCode> {
    put_sidecars(dir, files, output::earth_columns_json_of)
}

fn put_sidecars(
    dir: &mut output::ResultDir,
    files: &[(&str, &str)],
    of: fn(&str, &str) -> Result<String, String>,
) -> Result<(), ExitCode> {
    for (name, text) in files {
        let json = of(name, text).map_err(|e| {
            eprintln!("error: {e} (a bug: please report it)");
            ExitCode::FAILURE
        })?;
        put(dir, &output::columns_file(name), &json)?;
    }
    Ok(())
}

/// Commits the staged result unless a stop was asked for meanwhile.
fn commit(dir: output::ResultDir, out: &std::path::Path) -> Result<(), ExitCode> {
    if stop::requested() {
        drop(dir);
        return Err(interrupted(out));
    }
    dir.commit().map(|_| ()).map_err(|e| {
        eprintln!("error: {e}; the previous result (if any) is untouched");
        ExitCode::FAILURE
    })
}

fn simulate_cmd(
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
struct AlignArgs<'a> {
    imu: &'a std::path::Path,
    lat_deg: f64,
    lon_deg: f64,
    h_m: f64,
    out: &'a std::path::Path,
    timetag: Option<&'a std::path::Path>,
    from: Option<f64>,
    to: Option<f64>,
    mount_rpy_deg: Option<&'a [f64]>,
    sensor: &'a str,
    max_yaw_sigma_deg: f64,
}

fn align_cmd(a: &AlignArgs<'_>) -> Result<(), ExitCode> {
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

fn navigate_cmd(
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
            let run = realdata::aided::navigate_aided(&sc, opts).map_err(|e| match e {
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
            put(&mut dir, "scenario.toml", &resolved(&sc, scenario))?;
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
            return Ok(());
        }
        if opts.smooth {
            eprintln!(
                "error: --smooth smooths an aided filter's run: filter.kind = \"none\" has no \
                 covariance to smooth (choose \"ekf\", \"ukf\" or \"srukf\")"
            );
            return Err(ExitCode::from(2));
        }
        let (Some(imu), Some(truth)) = (earth.log.imu.as_deref(), earth.log.truth.as_deref())
        else {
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
        put(&mut dir, "scenario.toml", &resolved(&sc, scenario))?;
        commit(dir, out)?;
        println!(
            "{}: {} IMU samples navigated (free inertial, WGS-84)",
            sc.name(),
            run.imu_samples
        );
        return Ok(());
    }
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
    let nav = logs::navigate(&sc, &imu, truth.as_ref(), isa).map_err(|e| {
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
    put(&mut dir, "scenario.toml", &resolved(&sc, scenario))?;
    commit(dir, out)?;
    if let Some((step, reason)) = nav.failure {
        eprintln!(
            "error: the filter diverged at step {step}: {reason}; the files hold the rows up to the last good step"
        );
        return Err(ExitCode::FAILURE);
    }
    Ok(())
}

/// The Allan figures as a sensor-file fragment in datasheet units (the
/// form of `sins sensors NAME`): white noise, bias instability (as a
/// Gauss–Markov process with the minimum's τ, the median over the axes)
/// and random walk, each key only where all three axes have the figure.
fn allan_fragment(
    imu: &std::path::Path,
    figures: &[(String, sins_imu::allan::NoiseFigures)],
) -> String {
    use std::fmt::Write as _;
    const G0: f64 = 9.806_65;
    let deg = 180.0 / std::f64::consts::PI;
    let mut s = format!(
        "# Noise figures read off the overlapping Allan deviation of {} by `sins allan`\n\
         # (white noise at τ = 1 s, bias instability = min σ / 0.664 at the minimum's τ,\n\
         # random walk from the +½-slope line). A fragment of a sensor file: lay it over\n\
         # a preset's figures, or complete it into one (`sins sensors NAME` shows the form).\n\
         # The bias instability is written as a Gauss–Markov process with that σ and τ: an\n\
         # approximation of the flicker floor the Allan minimum measures.\n",
        imu.display()
    );
    let mut sources = Vec::new();
    for (triad, names, to_white, white_key, to_b, b_key, to_k, k_key) in [
        (
            "gyro",
            ["wx", "wy", "wz"],
            deg,
            "noise_density_dps_rthz",
            deg * 3600.0,
            "bias_instability_deg_h",
            deg * 3600.0 * 60.0,
            "random_walk_deg_h_rth",
        ),
        (
            "accel",
            ["fx", "fy", "fz"],
            1e6 / G0,
            "noise_density_ug_rthz",
            1e3 / G0,
            "bias_instability_mg",
            1e6 / G0 * 60.0,
            "random_walk_ug_rth",
        ),
    ] {
        let f: Vec<&sins_imu::allan::NoiseFigures> = names
            .iter()
            .filter_map(|n| figures.iter().find(|(c, _)| c == n).map(|(_, f)| f))
            .collect();
        if f.len() != 3 {
            continue;
        }
        let _ = writeln!(s, "\n[{triad}]");
        let arr = |v: Vec<Option<f64>>, k: f64| -> Option<String> {
            let v: Option<Vec<f64>> = v.into_iter().collect();
            v.map(|v| {
                format!(
                    "[{}]",
                    v.iter()
                        .map(|x| format!("{:.6e}", x * k))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            })
        };
        let mut put = |key: &str, value: Option<String>, what: &str| {
            if let Some(v) = value {
                let _ = writeln!(s, "{key} = {v}");
                sources.push(format!(
                    "\"{triad}.{key}\" = \"sins allan of {}: {what}\"",
                    imu.display()
                ));
            }
        };
        put(
            white_key,
            arr(f.iter().map(|x| x.white).collect(), to_white),
            "ADEV at τ = 1 s",
        );
        put(
            b_key,
            arr(f.iter().map(|x| Some(x.bias_instability)).collect(), to_b),
            "minimum ADEV / 0.664",
        );
        let mut taus: Vec<f64> = f.iter().map(|x| x.bias_instability_tau).collect();
        taus.sort_by(f64::total_cmp);
        put(
            "bias_instability_tau_s",
            Some(format!("{:.6e}", taus[1])),
            "τ of the minimum, median over the axes",
        );
        put(
            k_key,
            arr(f.iter().map(|x| x.random_walk).collect(), to_k),
            "+½-slope line at τ = 3 s",
        );
    }
    let _ = writeln!(s, "\n[sources]");
    for l in sources {
        let _ = writeln!(s, "{l}");
    }
    s
}

fn allan_cmd(imu: &std::path::Path, out: &std::path::Path) -> Result<(), ExitCode> {
    let t = table(imu)?;
    let (csv, figures) = logs::allan(&t).map_err(|e| {
        eprintln!("error: {}: {e}", imu.display());
        ExitCode::from(2)
    })?;
    let mut dir = stage(out, output::kind::ALLAN)?;
    put(&mut dir, "adev.csv", &csv)?;
    put(&mut dir, "sensor.toml", &allan_fragment(imu, &figures))?;
    commit(dir, out)?;
    let opt = |v: Option<f64>| v.map_or_else(|| "-".to_owned(), |x| format!("{x:.4e}"));
    println!(
        "axis  N (units/√Hz at τ = 1 s)  B (min σ / 0.664)  at τ (s)  K (units/√s at τ = 3 s)"
    );
    for (name, f) in figures {
        println!(
            "{name:<5} {:<27} {:<18.4e} {:<9.3} {}",
            opt(f.white),
            f.bias_instability,
            f.bias_instability_tau,
            opt(f.random_walk)
        );
    }
    Ok(())
}

fn sensors_cmd(name: Option<&str>) -> Result<(), ExitCode> {
    use sins_imu::presets;
    let bad = |msg: String| {
        eprintln!("error: {msg}");
        ExitCode::from(2)
    };
    let Some(name) = name else {
        for n in presets::names() {
            let spec: sins_imu::SensorSpec = toml::from_str(presets::source(n).unwrap_or(""))
                .map_err(|e| bad(format!("preset {n}: {e}")))?;
            println!("{n:<10} {}", spec.description.unwrap_or_default());
        }
        println!(
            "\n`sins sensors NAME` prints one; sensor.preset also takes a sensor file NAME.toml \
             of the same form (relative to the scenario)."
        );
        return Ok(());
    };
    let text = if name.ends_with(".toml") {
        let path = std::path::Path::new(name);
        let len = std::fs::metadata(path)
            .map_err(|e| bad(format!("{name}: {e}")))?
            .len();
        if len > 1 << 20 {
            return Err(bad(format!("{name}: larger than 1 MiB: not a sensor file")));
        }
        std::fs::read_to_string(path).map_err(|e| bad(format!("{name}: {e}")))?
    } else {
        presets::source(name)
            .ok_or_else(|| {
                bad(format!(
                    "unknown preset `{name}`; the presets are {}",
                    presets::names().collect::<Vec<_>>().join(", ")
                ))
            })?
            .to_owned()
    };
    let spec: sins_imu::SensorSpec =
        toml::from_str(&text).map_err(|e| bad(format!("{name}: {e}")))?;
    let model = spec.to_model().map_err(|errs| {
        bad(format!(
            "{name}: {}",
            errs.iter()
                .map(|e| format!("{}: {}", e.key, e.message))
                .collect::<Vec<_>>()
                .join("; ")
        ))
    })?;
    println!("# {name}, datasheet units\n{}", text.trim_end());
    println!("\n# {name}, SI units (per axis x, y, z), as simulated");
    let v = |x: nalgebra::Vector3<f64>| format!("[{:.6e}, {:.6e}, {:.6e}]", x.x, x.y, x.z);
    for (triad, unit, m) in [
        ("gyro", "rad/s", model.gyro()),
        ("accel", "m/s²", model.accel()),
    ] {
        println!("[{triad}]  # signal in {unit}");
        println!("noise_density = {}  # {unit}/√Hz", v(m.noise_density()));
        println!("bias_sigma = {}  # {unit}, 1σ turn-on", v(m.bias_sigma()));
        println!(
            "scale_factor_sigma = {}  # 1σ, fraction",
            v(m.scale_factor_sigma())
        );
        if let Some(gm) = m.bias_instability() {
            println!(
                "bias_instability = {{ sigma = {}, tau_s = {} }}  # {unit}, Gauss–Markov",
                v(gm.sigma),
                gm.tau
            );
        }
        println!("random_walk = {}  # {unit}/√s", v(m.random_walk()));
        if let Some(r) = m.range() {
            println!("range = {r:.6e}  # {unit}");
        }
        if let Some(q) = m.quantum() {
            println!("quantum = {q:.6e}  # {unit}");
        }
    }
    Ok(())
}

/// `rms.csv` as columns by name (an empty field is NaN).
fn read_rms(path: &std::path::Path) -> Result<Vec<(String, Vec<f64>)>, String> {
    const MAX: u64 = 1 << 29;
    let len = std::fs::metadata(path)
        .map_err(|e| format!("{}: {e}", path.display()))?
        .len();
    if len > MAX {
        return Err(format!("{}: larger than {MAX} bytes", path.display()));
    }
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut lines = text.lines();
    let header = lines
        .next()
        .ok_or_else(|| format!("{}: empty", path.display()))?;
    let mut cols: Vec<(String, Vec<f64>)> = header
        .split(',')
        .map(|h| (h.trim().to_owned(), Vec::new()))
        .collect();
    for (i, l) in lines.enumerate() {
        let fields: Vec<&str> = l.split(',').collect();
        if fields.len() != cols.len() {
            return Err(format!(
                "{}, line {}: {} fields, the header has {}",
                path.display(),
                i + 2,
                fields.len(),
                cols.len()
            ));
        }
        for (c, f) in cols.iter_mut().zip(fields) {
            let f = f.trim();
            let v = if f.is_empty() {
                f64::NAN
            } else {
                f.parse::<f64>().map_err(|_| {
                    format!("{}, line {}: `{f}` is not a number", path.display(), i + 2)
                })?
            };
            c.1.push(v);
        }
    }
    Ok(cols)
}

fn plot_cmd(dir: &std::path::Path, out: &std::path::Path) -> Result<(), ExitCode> {
    use sins_plot::{COLORS, Chart, Legend, Series};
    let bad = |msg: String| {
        eprintln!("error: {msg}");
        ExitCode::from(2)
    };
    let cols = read_rms(&dir.join("rms.csv")).map_err(bad)?;
    let col = |name: &str| -> Result<&[f64], ExitCode> {
        cols.iter()
            .find(|(h, _)| h == name)
            .map(|(_, v)| v.as_slice())
            .ok_or_else(|| {
                bad(format!(
                    "{}: no column `{name}` (not an rms.csv of `sins run`?)",
                    dir.join("rms.csv").display()
                ))
            })
    };
    // The summary gives the title and the NEES bounds; a directory without
    // a readable one (an older sins, a copied rms.csv) is still plotted.
    let summary = std::fs::read_to_string(dir.join("summary.json"))
        .ok()
        .and_then(|t| sins_experiment::files::summary::RunSummary::from_json(&t).ok());
    let name = summary
        .as_ref()
        .map_or_else(|| "run".to_owned(), |s| s.scenario.clone());
    let runs = summary.as_ref().map_or(0, |s| s.runs);
    let t = col("t")?;
    let pts = |y: &[f64]| t.iter().copied().zip(y.iter().copied()).collect::<Vec<_>>();
    let chart = |title: String, y_label: &str, series: Vec<Series>| Chart {
        title,
        x_label: "t, s".into(),
        y_label: y_label.into(),
        series,
        log_x: false,
        log_y: false,
        band: None,
        vbands: None,
        legend: Legend::Upper,
    };
    let mut position = vec![
        Series::line("3-D", pts(col("rms_pos")?), COLORS[5]),
        Series::line("x (north)", pts(col("rms_pos_x")?), COLORS[0]),
        Series::line("y (east)", pts(col("rms_pos_y")?), COLORS[1]),
        Series::line("z (down)", pts(col("rms_pos_z")?), COLORS[2]),
    ];
    // The 3-D RMS's 95 % band and the filter's mean σ, where the file has
    // them (an rms.csv of an older sins may not).
    let optional = |name: &str| {
        cols.iter()
            .find(|(h, _)| h == name)
            .map(|(_, v)| v.as_slice())
            .filter(|v| v.iter().any(|x| x.is_finite()))
    };
    if let (Some(lo), Some(hi)) = (optional("rms_pos_lo95"), optional("rms_pos_hi95")) {
        position.push(Series::line("3-D, 95 % band", pts(lo), COLORS[5]).dashed());
        position.push(Series::line("", pts(hi), COLORS[5]).dashed());
    }
    if let Some(sigma) = optional("sigma_pos") {
        position.push(Series::line("3-D, the filter's σ", pts(sigma), COLORS[4]));
    }
    let mut velocity = vec![Series::line("3-D", pts(col("rms_vel")?), COLORS[0])];
    if let Some(sigma) = optional("sigma_vel") {
        velocity.push(Series::line("3-D, the filter's σ", pts(sigma), COLORS[4]));
    }
    let mut attitude = vec![Series::line("angle", pts(col("rms_att_deg")?), COLORS[3])];
    if let Some(sigma) = optional("sigma_att_deg") {
        attitude.push(Series::line("the filter's σ", pts(sigma), COLORS[4]));
    }
    let rms = [
        chart(
            format!("{name}: position RMS over {runs} realisations"),
            "m",
            position,
        ),
        chart("velocity RMS".into(), "m/s", velocity),
        chart("attitude-error RMS".into(), "deg", attitude),
    ];
    sins_plot::register_font().map_err(|e| bad(e.to_string()))?;
    let fail = |e: sins_plot::PlotError| {
        eprintln!("error: {e}");
        ExitCode::FAILURE
    };
    sins_plot::save(&out.join("rms"), &rms).map_err(fail)?;
    let nees = col("nees_pos")?;
    let mut written = vec!["rms.png", "rms.svg"];
    if nees.iter().any(|v| v.is_finite()) {
        let finite = |[a, b]: [f64; 2]| (a.is_finite() && b.is_finite()).then_some((a, b));
        let b95 = summary
            .as_ref()
            .and_then(|s| finite(s.last.nees_position_bounds_95));
        let b999 = summary
            .as_ref()
            .and_then(|s| s.consistency.as_ref())
            .and_then(|c| finite(c.nees_position_band_999));
        let mut series = vec![Series::line("average position NEES", pts(nees), COLORS[0])];
        if let Some((lo, hi)) = b95 {
            let flat = |v: f64| vec![(t[0], v), (t[t.len() - 1], v)];
            series.push(Series::line("95 % lower bound", flat(lo), COLORS[2]).dashed());
            series.push(Series::line("95 % upper bound", flat(hi), COLORS[4]).dashed());
        }
        let (lo, hi) = nees
            .iter()
            .filter(|v| v.is_finite() && **v > 0.0)
            .fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(*v), b.max(*v)));
        let mut c = chart(
            format!("{name}: average position NEES (3 dof)"),
            "NEES",
            series,
        );
        c.log_y = hi > 100.0 * lo;
        c.band = b999.map(|(a, b)| (a, b, "99.9 % band".to_owned()));
        sins_plot::save(&out.join("nees"), &[c]).map_err(fail)?;
        written.extend(["nees.png", "nees.svg"]);
    }
    println!("{}: {}", out.display(), written.join(", "));
    Ok(())
}

fn done(r: Result<(), ExitCode>) -> ExitCode {
    r.err().unwrap_or(ExitCode::SUCCESS)
}

struct Bar(ProgressBar);
impl Observer for Bar {
    fn realisation_done(&self, _index: u64, done: u64, _total: u64) {
        self.0.set_position(done);
    }
}

fn main() -> ExitCode {
    install_signal_handlers();
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    match cli.command {
        Command::Simulate {
            scenario,
            out,
            seed,
            realization,
            set,
        } => done(simulate_cmd(&scenario, &out, seed, realization, &set)),
        Command::Navigate {
            scenario,
            imu,
            truth,
            out,
            rate,
            smooth,
            isa,
            set,
        } => done(navigate_cmd(
            &scenario,
            imu.as_deref(),
            truth.as_deref(),
            &out,
            realdata::aided::AidedOptions {
                rate_imu: rate == "imu",
                smooth,
            },
            isa,
            &set,
        )),
        Command::Align {
            imu,
            lat_deg,
            lon_deg,
            h_m,
            out,
            timetag,
            from,
            to,
            mount_rpy_deg,
            sensor,
            max_yaw_sigma_deg,
        } => done(align_cmd(&AlignArgs {
            imu: &imu,
            lat_deg,
            lon_deg,
            h_m,
            out: &out,
            timetag: timetag.as_deref(),
            from,
            to,
            mount_rpy_deg: mount_rpy_deg.as_deref(),
            sensor: &sensor,
            max_yaw_sigma_deg,
        })),
        Command::Allan { imu, out } => done(allan_cmd(&imu, &out)),
        Command::Sensors { name } => done(sensors_cmd(name.as_deref())),
        Command::Plot { dir, out } => done(plot_cmd(&dir, out.as_deref().unwrap_or(&dir))),
        Command::Check {
            scenario,
            explain,
            set,
        } => {
            let o = match overrides(&set) {
                Ok(o) => o,
                Err(code) => return code,
            };
            match Scenario::explain(&scenario, &o) {
                Ok((sc, explained)) => {
                    for w in sc.warnings() {
                        eprintln!("warning: {w}");
                    }
                    if explain {
                        print!("{explained}");
                    } else {
                        print!("{}", sc.spec().to_toml());
                    }
                    let threads = match sc.threads() {
                        0 => std::thread::available_parallelism().map_or(1, |n| n.get() as u64),
                        t => t,
                    };
                    eprintln!(
                        "{}: {} steps per realisation × {} realisations = {:.3e} realisation-steps \
                     (limits.max_work = {:.3e}); run needs at most about {:.0} MiB on {threads} \
                     thread(s), whatever the number of realisations",
                        sc.name(),
                        sc.steps(),
                        sc.runs(),
                        sc.work(),
                        sc.spec().limits.max_work,
                        sc.run_memory(threads) / 1_048_576.0
                    );
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::from(2)
                }
            }
        }
        Command::Run {
            scenario,
            out,
            runs,
            seed,
            threads,
            quiet,
            isa,
            fail_inconsistent,
            set,
            shard,
        } => montecarlo::run_cmd(montecarlo::RunArgs {
            scenario,
            out: out.unwrap_or_else(|| {
                eprintln!(
                    "note: no --out given: the result goes into the current directory \
                     (give --out DIR to choose one)"
                );
                PathBuf::from(".")
            }),
            runs,
            seed,
            threads,
            quiet,
            isa,
            fail_inconsistent,
            set,
            shard,
        }),
        Command::Merge {
            dirs,
            out,
            fail_inconsistent,
        } => montecarlo::merge_cmd(&dirs, &out, fail_inconsistent),
        Command::Sweep { command } => match command {
            SweepCommand::Plan { sweep } => montecarlo::sweep_plan(&sweep),
            SweepCommand::Run {
                sweep,
                task,
                out,
                threads,
                quiet,
                isa,
            } => montecarlo::sweep_run(&sweep, task, &out, threads, quiet, isa),
            SweepCommand::Collect { sweep, out } => montecarlo::sweep_collect(&sweep, &out),
        },
    }
}
