//! The command line's grammar: every subcommand, its arguments and their
//! help text (clap derive).

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};
use sins_strapdown::paper::batch::Isa;

#[derive(Parser)]
#[command(
    name = "sins",
    version,
    about = "Strapdown inertial navigation with sigma-point Kalman filtering: Monte Carlo runs of TOML scenarios"
)]
pub(crate) struct Cli {
    #[command(subcommand)]
    pub(crate) command: Command,
}

/// How a Monte Carlo runs here (`run` and `sweep run`): none of it changes
/// the numbers.
#[derive(Args)]
pub(crate) struct Workers {
    /// Worker threads, 0 for all cores (overrides the file).
    #[arg(long)]
    pub(crate) threads: Option<u64>,
    /// No progress bar.
    #[arg(long)]
    pub(crate) quiet: bool,
    /// Instruction set of the structured filter: generic, avx2 or avx512
    /// (default: the widest this CPU has; results do not depend on it).
    #[arg(long, value_parser = parse_isa)]
    pub(crate) isa: Option<Isa>,
}

#[derive(Subcommand)]
pub(crate) enum Command {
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
        #[command(flatten)]
        workers: Workers,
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
    /// Calibration by innovations over a log: the aided scenario run with
    /// every GNSS epoch (no outage) once per value of one numeric setting
    /// (default imu.time_offset_s, the IMU–GNSS timing), and the value whose
    /// mean NIS is smallest, refined by a parabola through its neighbours:
    /// DIR/calibration.csv (a row per value) and DIR/calibration.json.
    Calibrate {
        /// The scenario file (Earth mode, an aided filter, `[log]`).
        scenario: PathBuf,
        /// The dotted key to scan: a number of the scenario
        /// (gnss.velocity_latency_s with --by velocity; whole values for an
        /// integer key), or one component of an array, `KEY[INDEX]`
        /// (`gnss.lever_arm_m[1]`; the others as the scenario has them).
        #[arg(long, default_value = "imu.time_offset_s")]
        key: String,
        /// The values: a list `--values=-0.3,-0.2,-0.1` or a range
        /// FROM:TO:STEP (`--values=-0.4:0.0:0.025`; write `=`, since a value
        /// may start with a minus).
        #[arg(long, allow_hyphen_values = true)]
        values: String,
        /// Which innovations judge: the position updates' or the
        /// velocity updates'.
        #[arg(long, default_value = "position", value_parser = ["position", "velocity"])]
        by: String,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
        /// Worker threads, 0 for all cores (the default); the numbers do not
        /// depend on it.
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// Set a scenario value, KEY=VALUE with VALUE as TOML (`0.1`,
        /// `"heun"`, `[1, 2, 3]`; a bare word is a string); repeatable,
        /// applied over the file and its base chain.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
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
pub(crate) enum SweepCommand {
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
        #[command(flatten)]
        workers: Workers,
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

pub(crate) fn parse_isa(s: &str) -> Result<Isa, String> {
    let isa = Isa::from_name(s).ok_or_else(|| {
        format!("unknown instruction set `{s}`; expected generic, avx2 or avx512")
    })?;
    if isa.available() {
        Ok(isa)
    } else {
        Err(format!("this CPU does not have {s}"))
    }
}
