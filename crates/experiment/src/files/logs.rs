//! One realisation's files (`simulate`), filtering a recorded log
//! (`navigate`), and the Allan deviation of a log (`allan`).

use nalgebra::{UnitQuaternion, Vector3};
use sins_attitude::error_angle;
use sins_imu::allan::{NoiseFigures, overlapping_adev, read_off};
use sins_strapdown::NavState;
use sins_strapdown::paper::batch::Isa;
use sins_strapdown::paper::initial::{InitialError, LaneStart, SensorErrors, SensorStart};
use sins_strapdown::paper::{PaperBatch, StateSize};

use super::table::{Table, TableError, to_csv};
use crate::monte_carlo::{Simulated, Sink, Source, Truth, walk};
use crate::scenario::Scenario;

/// Columns of `truth.csv` (the sensor-error columns follow).
pub const TRUTH_COLUMNS: [&str; 17] = [
    "t", "x", "y", "z", "vx", "vy", "vz", "q0", "q1", "q2", "q3", "fx", "fy", "fz", "wx", "wy",
    "wz",
];
/// The realisation's sensor errors, optional trailing columns of `truth.csv`.
pub const SENSOR_ERROR_COLUMNS: [&str; 12] = [
    "sax", "say", "saz", "swx", "swy", "swz", "bax", "bay", "baz", "bwx", "bwy", "bwz",
];
/// Columns of `imu.csv`.
pub const IMU_COLUMNS: [&str; 7] = ["t", "fx", "fy", "fz", "wx", "wy", "wz"];
/// Columns of `nav.csv`.
pub const NAV_COLUMNS: [&str; 17] = [
    "t", "x", "y", "z", "vx", "vy", "vz", "q0", "q1", "q2", "q3", "sx", "sy", "sz", "svx", "svy",
    "svz",
];
/// Columns of `nav.csv` after [`NAV_COLUMNS`]: the attitude as roll,
/// pitch, yaw (Z-Y-X Euler angles of `Q_b^E`), degrees; then, for 28
/// states, the sensor-error estimates named as in [`SENSOR_ERROR_COLUMNS`].
pub const EULER_COLUMNS: [&str; 3] = ["roll_deg", "pitch_deg", "yaw_deg"];
/// Columns of `errors.csv`.
pub const ERROR_COLUMNS: [&str; 11] = [
    "t",
    "ex",
    "ey",
    "ez",
    "evx",
    "evy",
    "evz",
    "eatt_deg",
    "eroll_deg",
    "epitch_deg",
    "eyaw_deg",
];

/// `simulate`: realisation `index` of the scenario — the truth at
/// `t_0 … t_N` with the realisation's sensor errors, and the sensor output
/// at `t_1 … t_N` — as `(truth.csv, imu.csv)` text. It walks exactly what
/// `run` walks for the same realisation, so the data are the ones that
/// realisation's filter saw.
#[must_use]
pub fn simulate(sc: &Scenario, seed: u64, index: u64) -> (String, String) {
    struct Rows {
        truth: Vec<Vec<f64>>,
        imu: Vec<Vec<f64>>,
    }
    impl Sink<Simulated<'_>, dyn PaperBatch> for Rows {
        fn sample(&mut self, k: u64, s: &Simulated<'_>) {
            let t = s.time();
            let tr = s.truth().expect("simulated");
            let (r, v, q) = (tr.nav.r, tr.nav.v, tr.nav.q);
            let mut row = vec![t, r.x, r.y, r.z, v.x, v.y, v.z, q.w, q.i, q.j, q.k];
            row.extend(tr.f.iter().chain(tr.w.iter()));
            row.extend(s.errors(0));
            self.truth.push(row);
            if k > 0 {
                let mut r = vec![t];
                r.extend(s.z()[0]);
                self.imu.push(r);
            }
        }
    }
    let n = sc.steps() as usize;
    let mut rows = Rows {
        truth: Vec::with_capacity(n + 1),
        imu: Vec::with_capacity(n),
    };
    let mut source = Simulated::new(sc, seed, &[index]).tracking_errors();
    walk::<_, dyn PaperBatch, _>(&mut source, None, &mut rows, sc.steps(), 1);
    let mut header: Vec<&str> = TRUTH_COLUMNS.to_vec();
    header.extend(SENSOR_ERROR_COLUMNS);
    (to_csv(&header, rows.truth), to_csv(&IMU_COLUMNS, rows.imu))
}

/// Why `navigate` could not run.
#[derive(Debug, thiserror::Error)]
pub enum NavigateError {
    /// An input file is malformed.
    #[error(transparent)]
    Table(#[from] TableError),
    /// The inputs do not fit together or with the scenario.
    #[error("{0}")]
    Input(String),
}

/// What `navigate` produced: `nav.csv` (and `errors.csv` with a truth) text,
/// and, if the filter failed, the step and reason (the files then hold the
/// rows up to the last good step).
#[derive(Clone, Debug, PartialEq)]
pub struct Navigation {
    /// `nav.csv`.
    pub nav: String,
    /// `errors.csv`, when a truth was given.
    pub errors: Option<String>,
    /// `(step, reason)` of a divergence.
    pub failure: Option<(u64, String)>,
}

struct TruthLog {
    t: Vec<f64>,
    nav: Vec<NavState>,
    imu0: (Vector3<f64>, Vector3<f64>),
    sensor_errors: Option<[f64; 12]>,
}

fn read_truth(t: &Table) -> Result<TruthLog, NavigateError> {
    let cols = t.columns(&TRUTH_COLUMNS)?;
    let sensor_errors = if SENSOR_ERROR_COLUMNS.iter().all(|c| t.has(c)) {
        let e = t.columns(&SENSOR_ERROR_COLUMNS)?;
        let mut a = [0.0; 12];
        a.copy_from_slice(&e[0]);
        Some(a)
    } else {
        None
    };
    for (k, r) in cols.iter().enumerate() {
        let norm = nalgebra::Quaternion::new(r[7], r[8], r[9], r[10]).norm();
        if (norm - 1.0).abs() > 1e-6 {
            return Err(NavigateError::Input(format!(
                "truth row {} (line {}): the attitude quaternion q0 … q3 has norm {norm}, not 1",
                k + 1,
                k + 2
            )));
        }
    }
    let nav = cols
        .iter()
        .map(|r| NavState {
            r: Vector3::new(r[1], r[2], r[3]),
            v: Vector3::new(r[4], r[5], r[6]),
            q: nalgebra::Quaternion::new(r[7], r[8], r[9], r[10]),
        })
        .collect();
    Ok(TruthLog {
        t: cols.iter().map(|r| r[0]).collect(),
        nav,
        imu0: (
            Vector3::new(cols[0][11], cols[0][12], cols[0][13]),
            Vector3::new(cols[0][14], cols[0][15], cols[0][16]),
        ),
        sensor_errors,
    })
}

/// A recorded IMU log (and its truth, if given) as a one-lane source.
struct LogSource<'a> {
    rows: &'a [&'a Vec<f64>],
    truth: Option<&'a TruthLog>,
    t0: f64,
    now: Option<Truth>,
    t: f64,
    z: [[f64; 6]; 1],
}

impl Source for LogSource<'_> {
    type Truth = Truth;

    fn advance(&mut self, k: u64) {
        let r = self.rows[k as usize - 1];
        self.t = r[0];
        self.z[0].copy_from_slice(&r[1..7]);
        self.now = self
            .truth
            .map(|tr| Truth::new(tr.nav[k as usize], Vector3::zeros(), Vector3::zeros()));
    }
    fn time(&self) -> f64 {
        self.t
    }
    fn truth(&self) -> Option<&Truth> {
        self.now.as_ref()
    }
    fn z(&self) -> &[[f64; 6]] {
        &self.z
    }
}

/// `nav.csv` and `errors.csv` rows.
struct NavRows {
    nav: Vec<Vec<f64>>,
    errors: Vec<Vec<f64>>,
    with_truth: bool,
}

impl Sink<LogSource<'_>, dyn PaperBatch> for NavRows {
    fn estimate(&mut self, k: u64, s: &LogSource<'_>, lane: usize, batch: &dyn PaperBatch) {
        let t = if k == 0 { s.t0 } else { s.time() };
        let est = batch.estimate(lane);
        let e = &est.nav;
        let mut row = vec![
            t, e.r.x, e.r.y, e.r.z, e.v.x, e.v.y, e.v.z, e.q.w, e.q.i, e.q.j, e.q.k,
        ];
        for i in 0..6 {
            row.push(est.cov.map_or(f64::NAN, |p| p[(i, i)].sqrt()));
        }
        let euler = crate::monte_carlo::metrics::euler(&e.q);
        row.extend([euler.roll, euler.pitch, euler.yaw].map(f64::to_degrees));
        if let Some(s) = batch.sensor_estimate(lane) {
            row.extend(s);
        }
        self.nav.push(row);
        if self.with_truth {
            let tn = match (k, s.truth()) {
                (0, _) => s.truth.expect("with truth").nav[0],
                (_, Some(tr)) => tr.nav,
                (_, None) => return,
            };
            let (er, ev) = (e.r - tn.r, e.v - tn.v);
            self.errors.push(vec![
                t,
                er.x,
                er.y,
                er.z,
                ev.x,
                ev.y,
                ev.z,
                error_angle(&e.q, &tn.q).to_degrees(),
            ]);
            let d = crate::monte_carlo::metrics::euler_err_deg(
                &euler,
                &crate::monte_carlo::metrics::euler(&tn.q),
            );
            self.errors.last_mut().expect("pushed").extend(d);
        }
    }
}

/// The IMU samples after `t_0` start one interval after it, and the truth
/// (if given) has a row at each of their times.
fn check_times(
    samples: &[Vec<f64>],
    rest: &[&Vec<f64>],
    truth: Option<&TruthLog>,
    t0: f64,
    dt: f64,
    tol: f64,
) -> Result<(), NavigateError> {
    if rest.is_empty() {
        return Err(NavigateError::Input(format!(
            "no IMU sample after the truth's first row t_0 = {t0} s: the IMU log spans {} … {} s",
            samples[0][0],
            samples[samples.len() - 1][0]
        )));
    }
    if let Some(r) = rest.first()
        && (r[0] - (t0 + dt)).abs() > tol
    {
        return Err(NavigateError::Input(format!(
            "the first IMU sample after t_0 = {t0} s is at {} s, not one interval ({dt} s) later",
            r[0]
        )));
    }
    if let Some(tr) = truth {
        if tr.t.len() < rest.len() + 1 {
            return Err(NavigateError::Input(format!(
                "the truth has {} rows, fewer than the {} times t_0 … t_N of the IMU log",
                tr.t.len(),
                rest.len() + 1
            )));
        }
        for (k, r) in rest.iter().enumerate() {
            if (tr.t[k + 1] - r[0]).abs() > tol {
                return Err(NavigateError::Input(format!(
                    "truth row {} is at t = {} s, the IMU sample at {} s",
                    k + 2,
                    tr.t[k + 1],
                    r[0]
                )));
            }
        }
    }
    Ok(())
}

/// The initial truth of the walk: the first truth row, else the scenario's
/// initial state; the sensor errors from the truth's columns, else the
/// draws of realisation 0.
fn start_of(sc: &Scenario, truth: Option<&TruthLog>, imu0: Option<[f64; 6]>) -> LaneStart {
    let sim = Simulated::new(sc, sc.seed(), &[0]);
    let mut start: LaneStart = *sim.start(0);
    if let Some(tr) = truth {
        start.nav = tr.nav[0];
        start.nav.q = UnitQuaternion::new_normalize(start.nav.q).into_inner();
        (start.f, start.w) = tr.imu0;
        if let Some(e) = tr.sensor_errors {
            let v = |i: usize| Vector3::new(e[i], e[i + 1], e[i + 2]);
            start.sensor = SensorErrors {
                accel_scale_factor: v(0),
                gyro_scale_factor: v(3),
                accel_bias: v(6),
                gyro_bias: v(9),
            };
        }
    }
    start.imu0 = imu0;
    start
}

/// `navigate`: the scenario's filter (or plain strapdown for
/// `filter = "none"`) over a recorded IMU log. The sample interval comes from
/// the log's `t` column and replaces the scenario's (it sets `Q` and `R`).
/// The initial state is the first truth row when a truth is given, else the
/// scenario's; `t_0` is the first truth row's time, else one interval before
/// the first IMU row. IMU rows at or before `t_0` are the sample at `t_0`
/// (used for the first step of plain strapdown instead of the initial
/// state's `a, ω`). `isa` picks the structured filter's instruction set
/// (`None`: the widest).
pub fn navigate(
    sc: &Scenario,
    imu: &Table,
    truth: Option<&Table>,
    isa: Option<Isa>,
) -> Result<Navigation, NavigateError> {
    let dt = imu.uniform_dt()?;
    let samples = imu.columns(&IMU_COLUMNS)?;
    let truth = truth.map(read_truth).transpose()?;
    let t0 = truth.as_ref().map_or(samples[0][0] - dt, |t| t.t[0]);
    // Stamps far from zero (a Unix-epoch time) carry their own rounding.
    let last_t = samples.last().map_or(t0, |r| r[0]);
    let tol = (1e-6 * dt).max(4.0 * f64::EPSILON * t0.abs().max(last_t.abs()));
    let imu0 = samples
        .iter()
        .take_while(|r| r[0] <= t0 + tol)
        .next()
        .map(|r| [r[1], r[2], r[3], r[4], r[5], r[6]]);
    let rest: Vec<&Vec<f64>> = samples.iter().filter(|r| r[0] > t0 + tol).collect();
    check_times(&samples, &rest, truth.as_ref(), t0, dt, tol)?;
    let calibrated = sc.states() == StateSize::Real28
        && matches!(
            sc.sensor_start(),
            SensorStart::Calibrated | SensorStart::Exact
        );
    if calibrated && truth.as_ref().and_then(|t| t.sensor_errors).is_none() {
        return Err(NavigateError::Input(
            "initial_sensor_errors = \"calibrated\" or \"true\" needs the sensor-error columns sax … bwz in --truth".into(),
        ));
    }
    let start = start_of(sc, truth.as_ref(), imu0);
    let filter = sc.paper_filter(dt, InitialError::Zero, isa);
    let mut batch = filter
        .batch(1)
        .map_err(|e| NavigateError::Input(e.to_string()))?;
    batch.start(0, &start);
    let mut source = LogSource {
        rows: &rest,
        truth: truth.as_ref(),
        t0,
        now: None,
        t: t0,
        z: [[0.0; 6]],
    };
    let mut rows = NavRows {
        nav: Vec::with_capacity(rest.len() + 1),
        errors: Vec::with_capacity(rest.len() + 1),
        with_truth: truth.is_some(),
    };
    walk(
        &mut source,
        Some(&mut *batch),
        &mut rows,
        rest.len() as u64,
        1,
    );
    let mut header: Vec<&str> = NAV_COLUMNS.to_vec();
    header.extend(EULER_COLUMNS);
    if batch.sensor_estimate(0).is_some() {
        header.extend(SENSOR_ERROR_COLUMNS);
    }
    Ok(Navigation {
        nav: to_csv(&header, rows.nav),
        errors: truth.as_ref().map(|_| to_csv(&ERROR_COLUMNS, rows.errors)),
        failure: batch.failure(0).map(|e| (e.step(), e.to_string())),
    })
}

/// `allan`: the overlapping Allan deviation of each IMU column (`adev.csv`
/// text) and the noise figures read off each, in the column order
/// `fx, fy, fz, wx, wy, wz`.
pub fn allan(imu: &Table) -> Result<(String, Vec<(String, NoiseFigures)>), NavigateError> {
    let missing: Vec<&str> = IMU_COLUMNS
        .iter()
        .copied()
        .filter(|c| !imu.has(c))
        .collect();
    if !missing.is_empty() {
        let names: Vec<String> = missing.iter().map(|c| format!("`{c}`")).collect();
        return Err(NavigateError::Input(format!(
            "not a rates CSV (missing column{} {}): sins allan reads a rates CSV with the \
             columns {} (s, m/s², rad/s) over a standing stretch; convert an increments CSV, a \
             KF-GINS text or a raw logger CSV to one first",
            if names.len() == 1 { "" } else { "s" },
            names.join(", "),
            IMU_COLUMNS.join(", ")
        )));
    }
    let dt = imu.uniform_dt()?;
    let cols = imu.columns(&IMU_COLUMNS)?;
    let mut curves = Vec::new();
    for c in 1..7 {
        let y: Vec<f64> = cols.iter().map(|r| r[c]).collect();
        curves.push(
            overlapping_adev(&y, dt)
                .map_err(|e| NavigateError::Input(format!("column {}: {e}", IMU_COLUMNS[c])))?,
        );
    }
    let rows = (0..curves[0].len()).map(|i| {
        let mut r = vec![curves[0][i].tau];
        r.extend(curves.iter().map(|c| c[i].adev));
        r
    });
    let csv = to_csv(&["tau", "fx", "fy", "fz", "wx", "wy", "wz"], rows);
    let figures = curves
        .iter()
        .zip(&IMU_COLUMNS[1..])
        .map(|(c, n)| ((*n).to_owned(), read_off(c).expect("a curve has points")))
        .collect();
    Ok((csv, figures))
}
