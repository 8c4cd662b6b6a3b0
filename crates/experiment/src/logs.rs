//! One realisation's files (`simulate`), filtering a recorded log
//! (`navigate`), and the Allan deviation of a log (`allan`).

use nalgebra::{SVector, Vector3};
use sins_attitude::error_angle;
use sins_imu::DiscreteImu;
use sins_imu::allan::{NoiseFigures, overlapping_adev, read_off};
use sins_strapdown::{A, ImuMeasurement, NavState, StrapdownProcess, W, nav_state, set_nav_state};
use sins_ukf::{Cov, Measurement, Process};

use crate::run::{Start, TruthWalk, build_filter, initial, models, start};
use crate::scenario::Scenario;
use crate::table::{Table, TableError, to_csv};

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
/// Columns of `errors.csv`.
pub const ERROR_COLUMNS: [&str; 8] = ["t", "ex", "ey", "ez", "evx", "evy", "evz", "eatt_deg"];

/// `simulate`: realisation `index` of the scenario — the truth at
/// `t_0 … t_N` with the realisation's sensor errors, and the sensor output
/// at `t_1 … t_N` — as `(truth.csv, imu.csv)` text. It draws exactly what
/// `run` draws for the same realisation, so the data are the ones that
/// realisation's filter saw.
#[must_use]
pub fn simulate(sc: &Scenario, seed: u64, index: u64) -> (String, String) {
    let Start {
        mut rng,
        imu: mut state,
        ..
    } = start(sc, seed, index);
    let imu = DiscreteImu::new(&sc.sensor, sc.dt).expect("dt validated");
    let mut truth_rows = Vec::with_capacity(sc.steps as usize + 1);
    let mut imu_rows = Vec::with_capacity(sc.steps as usize);
    let mut walk = TruthWalk::new(sc);
    for k in 0..=sc.steps {
        let t = k as f64 * sc.dt;
        let s = if k == 0 {
            sc.trajectory.sample(0.0)
        } else {
            walk.advance(k)
        };
        let nav = *walk.nav();
        let errs = [
            state.accel.scale_factor,
            state.gyro.scale_factor,
            state.accel.bias(),
            state.gyro.bias(),
        ];
        let mut row = vec![
            t, nav.r.x, nav.r.y, nav.r.z, nav.v.x, nav.v.y, nav.v.z, nav.q.w, nav.q.i, nav.q.j,
            nav.q.k,
        ];
        row.extend(s.f.iter().chain(s.w.iter()));
        row.extend(errs.iter().flat_map(|v| v.iter().copied()));
        truth_rows.push(row);
        if k > 0 {
            let y = imu.measure(&mut state, &s.f, &s.w, &mut rng);
            let mut r = vec![t];
            r.extend(y.f.iter().chain(y.w.iter()));
            imu_rows.push(r);
        }
    }
    let mut header: Vec<&str> = TRUTH_COLUMNS.to_vec();
    header.extend(SENSOR_ERROR_COLUMNS);
    (to_csv(&header, truth_rows), to_csv(&IMU_COLUMNS, imu_rows))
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

struct Truth {
    t: Vec<f64>,
    nav: Vec<NavState>,
    imu0: (Vector3<f64>, Vector3<f64>),
    sensor_errors: Option<[f64; 12]>,
}

fn read_truth(t: &Table) -> Result<Truth, NavigateError> {
    let cols = t.columns(&TRUTH_COLUMNS)?;
    let sensor_errors = if SENSOR_ERROR_COLUMNS.iter().all(|c| t.has(c)) {
        let e = t.columns(&SENSOR_ERROR_COLUMNS)?;
        let mut a = [0.0; 12];
        a.copy_from_slice(&e[0]);
        Some(a)
    } else {
        None
    };
    let nav = cols
        .iter()
        .map(|r| NavState {
            r: Vector3::new(r[1], r[2], r[3]),
            v: Vector3::new(r[4], r[5], r[6]),
            q: nalgebra::Quaternion::new(r[7], r[8], r[9], r[10]),
        })
        .collect();
    Ok(Truth {
        t: cols.iter().map(|r| r[0]).collect(),
        nav,
        imu0: (
            Vector3::new(cols[0][11], cols[0][12], cols[0][13]),
            Vector3::new(cols[0][14], cols[0][15], cols[0][16]),
        ),
        sensor_errors,
    })
}

/// `navigate`: the scenario's filter (or plain strapdown for
/// `filter = "none"`) over a recorded IMU log. The sample interval comes from
/// the log's `t` column and replaces the scenario's (it sets `Q` and `R`).
/// The initial state is the first truth row when a truth is given, else the
/// scenario's; `t_0` is the first truth row's time, else one interval before
/// the first IMU row. IMU rows at or before `t_0` are the sample at `t_0`
/// (used for the first step instead of the initial state's `a, ω`).
pub fn navigate(
    base: &Scenario,
    imu: &Table,
    truth: Option<&Table>,
) -> Result<Navigation, NavigateError> {
    let dt = imu.uniform_dt()?;
    let samples = imu.columns(&IMU_COLUMNS)?;
    let mut sc = base.clone();
    sc.dt = dt;
    let truth = truth.map(read_truth).transpose()?;
    let t0 = truth.as_ref().map_or(samples[0][0] - dt, |t| t.t[0]);
    let tol = 1e-6 * dt;
    let mut first = samples.iter().take_while(|r| r[0] <= t0 + tol);
    let imu0_sample = first.next().map(|r| {
        (
            Vector3::new(r[1], r[2], r[3]),
            Vector3::new(r[4], r[5], r[6]),
        )
    });
    let rest: Vec<&Vec<f64>> = samples.iter().filter(|r| r[0] > t0 + tol).collect();
    if let Some(r) = rest.first()
        && (r[0] - (t0 + dt)).abs() > tol
    {
        return Err(NavigateError::Input(format!(
            "the first IMU sample after t_0 = {t0} s is at {} s, not one interval ({dt} s) later",
            r[0]
        )));
    }
    if let Some(tr) = &truth
        && tr.t.len() < rest.len() + 1
    {
        return Err(NavigateError::Input(format!(
            "the truth has {} rows, fewer than the {} times t_0 … t_N of the IMU log",
            tr.t.len(),
            rest.len() + 1
        )));
    }
    if let Some(tr) = &truth {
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
    if sc.states == 28 && sc.calibrated && truth.as_ref().and_then(|t| t.sensor_errors).is_none() {
        return Err(NavigateError::Input(
            "initial_sensor_errors = \"calibrated\" needs the sensor-error columns sax … bwz in --truth".into(),
        ));
    }
    match sc.states {
        28 => Ok(navigate_n::<28>(
            &sc,
            t0,
            imu0_sample,
            &rest,
            truth.as_ref(),
        )),
        _ => Ok(navigate_n::<16>(
            &sc,
            t0,
            imu0_sample,
            &rest,
            truth.as_ref(),
        )),
    }
}

fn navigate_n<const N: usize>(
    sc: &Scenario,
    t0: f64,
    imu0_sample: Option<(Vector3<f64>, Vector3<f64>)>,
    rest: &[&Vec<f64>],
    truth: Option<&Truth>,
) -> Navigation
where
    StrapdownProcess: Process<SVector<f64, N>, N>,
    ImuMeasurement: Measurement<SVector<f64, N>, N, 6>,
{
    let dt = sc.dt;
    // Initial truth: the first truth row, else the scenario's initial state.
    let s0 = sc.trajectory.sample(0.0);
    let (nav0, imu0) = match truth {
        Some(t) => (t.nav[0], t.imu0),
        None => (
            NavState {
                r: s0.r,
                v: s0.v,
                q: s0.q.into_inner(),
            },
            (s0.f, s0.w),
        ),
    };
    let mut t0s = s0;
    t0s.r = nav0.r;
    t0s.v = nav0.v;
    t0s.q = nalgebra::UnitQuaternion::new_normalize(nav0.q);
    t0s.f = imu0.0;
    t0s.w = imu0.1;
    let st = start(sc, sc.spec.seed, 0);
    let mut imu_state = st.imu.clone();
    if let Some(e) = truth.and_then(|t| t.sensor_errors) {
        imu_state.accel.scale_factor = Vector3::new(e[0], e[1], e[2]);
        imu_state.gyro.scale_factor = Vector3::new(e[3], e[4], e[5]);
        imu_state.accel.turn_on_bias = Vector3::new(e[6], e[7], e[8]);
        imu_state.gyro.turn_on_bias = Vector3::new(e[9], e[10], e[11]);
        imu_state.accel.gauss_markov = Vector3::zeros();
        imu_state.gyro.gauss_markov = Vector3::zeros();
    }
    let e0 = SVector::<f64, N>::from_column_slice(&st.e0[..N]);
    let random = sc.random_initial_error.unwrap_or(false);
    let (x0, p0) = initial::<N>(sc, &t0s, &imu_state, &e0, &st.cal, random);
    let (process, meas) = models(sc, dt);
    let mut nav_rows = Vec::with_capacity(rest.len() + 1);
    let mut err_rows = Vec::with_capacity(rest.len() + 1);
    let push = |nav_rows: &mut Vec<Vec<f64>>,
                err_rows: &mut Vec<Vec<f64>>,
                k: usize,
                t: f64,
                x: &SVector<f64, N>,
                p: Option<&Cov<N>>| {
        let s = nav_state(x);
        let mut row = vec![
            t, s.r.x, s.r.y, s.r.z, s.v.x, s.v.y, s.v.z, s.q.w, s.q.i, s.q.j, s.q.k,
        ];
        for i in 0..6 {
            row.push(p.map_or(f64::NAN, |p| p[(i, i)].sqrt()));
        }
        nav_rows.push(row);
        if let Some(tr) = truth {
            let tn = &tr.nav[k];
            let (er, ev) = (s.r - tn.r, s.v - tn.v);
            err_rows.push(vec![
                t,
                er.x,
                er.y,
                er.z,
                ev.x,
                ev.y,
                ev.z,
                error_angle(&s.q, &tn.q).to_degrees(),
            ]);
        }
    };
    let mut failure = None;
    match build_filter::<N>(sc, x0, p0) {
        None => {
            // Plain strapdown: step k → k+1 uses the sample at t_k.
            let mut nav = nav_state(&x0);
            let mut x = x0;
            let mut used = imu0_sample.unwrap_or((
                Vector3::new(x0[A], x0[A + 1], x0[A + 2]),
                Vector3::new(x0[W], x0[W + 1], x0[W + 2]),
            ));
            push(&mut nav_rows, &mut err_rows, 0, t0, &x, None);
            for (k, r) in rest.iter().enumerate() {
                nav = sc
                    .integrator
                    .step(&nav, &used.0, &used.1, &sc.trajectory.gravity(), dt);
                set_nav_state(&mut x, &nav);
                push(&mut nav_rows, &mut err_rows, k + 1, r[0], &x, None);
                used = (
                    Vector3::new(r[1], r[2], r[3]),
                    Vector3::new(r[4], r[5], r[6]),
                );
            }
        }
        Some(Err(e)) => failure = Some((0, e.to_string())),
        Some(Ok(mut f)) => {
            push(
                &mut nav_rows,
                &mut err_rows,
                0,
                t0,
                &f.state(),
                Some(&f.covariance()),
            );
            for (k, r) in rest.iter().enumerate() {
                let z = SVector::<f64, 6>::from_column_slice(&r[1..7]);
                let step = (k + 1) as u64;
                if let Err(e) = f
                    .predict(&process, dt)
                    .and_then(|()| f.update(&meas, &z).map(|_| ()))
                {
                    failure = Some((step, e.to_string()));
                    break;
                }
                push(
                    &mut nav_rows,
                    &mut err_rows,
                    k + 1,
                    r[0],
                    &f.state(),
                    Some(&f.covariance()),
                );
            }
        }
    }
    Navigation {
        nav: to_csv(&NAV_COLUMNS, nav_rows),
        errors: truth.map(|_| to_csv(&ERROR_COLUMNS, err_rows)),
        failure,
    }
}

/// `allan`: the overlapping Allan deviation of each IMU column (`adev.csv`
/// text) and the noise figures read off each, in the column order
/// `fx, fy, fz, wx, wy, wz`.
pub fn allan(imu: &Table) -> Result<(String, Vec<(String, NoiseFigures)>), NavigateError> {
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
