//! The logs as the run needs them: the GNSS epochs with relative times,
//! outages and speeds; the IMU as a stream; the clock; the truth at epoch
//! times.

use std::fs::File;
use std::io::BufReader;
use std::path::Path;

use nalgebra::{Matrix3, UnitQuaternion, Vector2, Vector3};
use sins_aided::outage::outage_at;
use sins_attitude::EulerAngles;
use sins_earth::Geodetic;
use sins_logs::LogError;
use sins_logs::gnss::{self, GnssLog, GnssRecord, Quality, TimeBase};
use sins_logs::imu::{self, ImuFormat, ImuKind, ImuReader, ImuRecord};
use sins_logs::timetag;
use sins_logs::truth::{TruthFormat, TruthReader, TruthRecord, WEEK_S};

use super::input;
use crate::realdata::LogRunError;
use crate::scenario::EarthSettings;

/// One GNSS epoch, its time relative to the first.
#[derive(Clone, Copy, Debug)]
pub(super) struct Epoch {
    pub(super) t: f64,
    pub(super) rec: GnssRecord,
    /// Its outage, if withheld.
    pub(super) outage: Option<usize>,
    /// Horizontal speed and its σ (from the velocity, or from the position
    /// change since the previous epoch), m/s.
    pub(super) speed: f64,
    pub(super) speed_sigma: f64,
    /// Horizontal course, rad.
    pub(super) course: f64,
}

/// The clock: relative time from each log's stamps.
#[derive(Clone, Copy, Debug)]
pub(super) struct Clock {
    /// GPS time of relative time 0, when known.
    pub(super) gps0: Option<f64>,
    /// Seconds of week of relative time 0.
    pub(super) sow0: f64,
}

impl Clock {
    pub(super) fn gps(&self, rel: f64) -> f64 {
        self.gps0.map_or(self.sow0 + rel, |g| g + rel)
    }
}

/// The IMU log as a stream of records with relative times.
pub(super) struct ImuStream {
    pub(super) head: std::collections::VecDeque<ImuRecord>,
    pub(super) rest: Box<dyn Iterator<Item = Result<ImuRecord, LogError>>>,
    pub(super) kind: ImuKind,
    pub(super) dt: f64,
    /// Added to a record's `t` to get relative time.
    pub(super) shift: f64,
}

impl ImuStream {
    pub(super) fn next(&mut self) -> Option<Result<ImuRecord, LogError>> {
        if let Some(r) = self.head.pop_front() {
            return Some(Ok(r));
        }
        let r = self.rest.next()?;
        Some(r.map(|mut r| {
            r.t += self.shift;
            r
        }))
    }
}

pub(super) const LOOKAHEAD: usize = 400;

/// Opens the IMU log of `[log]`: its records (the first checked as a
/// whole), the kind, the nominal interval, and the time base.
pub(super) fn open_imu(
    earth: &EarthSettings,
    warnings: &mut Vec<String>,
) -> Result<(ImuStream, ImuBase), LogRunError> {
    let log = &earth.log;
    let path = log
        .imu
        .as_deref()
        .ok_or_else(|| input("log.imu: no IMU log named (the aided run reads [log])"))?;
    if let Some(tag) = &log.imu_timetag {
        // A log that carries its own time stamps read as a raw logger CSV
        // fails on its first line with a message that hides why (the key
        // is easily inherited through `base`).
        if let Ok(r) = ImuReader::open(path) {
            let kind = match r.format() {
                ImuFormat::Csv(ImuKind::Rates) => "a rates CSV",
                ImuFormat::Csv(ImuKind::Increments) => "an increments CSV",
                ImuFormat::KfGins => "a KF-GINS text",
            };
            return Err(input(format!(
                "log.imu_timetag is set ({}), but the IMU log {} is {kind} with its own time \
                 stamps, not a raw logger CSV: for such a log set log.imu_timetag = \"\" \
                 (a base scenario may have set it)",
                tag.display(),
                path.display()
            )));
        }
        let (mut reader, tt, repeated) = timetag::TimetagReader::open(path, tag, log.imu_repeats)?;
        let mut head = std::collections::VecDeque::with_capacity(LOOKAHEAD);
        for r in reader.by_ref().take(LOOKAHEAD) {
            head.push_back(r?);
        }
        let c = imu::check(head.make_contiguous(), ImuKind::Rates, path)?;
        warnings.extend(c.warnings);
        if repeated > 0 && log.imu_repeats == timetag::Repeats::Keep {
            warnings.push(format!(
                "{}: {repeated} rows repeat the previous one exactly (the logger read a sample \
                 twice?); log.imu_repeats = \"respace\" drops them and spaces the samples evenly",
                path.display()
            ));
        }
        return Ok((
            ImuStream {
                head,
                rest: Box::new(reader),
                kind: ImuKind::Rates,
                dt: c.dt,
                shift: 0.0,
            },
            ImuBase::Gps(tt.start_gps_s),
        ));
    }
    let mut reader = ImuReader::open(path)?;
    let format = reader.format();
    let mut head = std::collections::VecDeque::with_capacity(LOOKAHEAD);
    for r in reader.by_ref().take(LOOKAHEAD) {
        head.push_back(r?);
    }
    let c = imu::check(head.make_contiguous(), format.kind(), path)?;
    warnings.extend(c.warnings);
    let base = match format {
        ImuFormat::KfGins => ImuBase::WeekSeconds,
        ImuFormat::Csv(_) => ImuBase::Gps(log.imu_start_gps_s),
    };
    Ok((
        ImuStream {
            head,
            rest: Box::new(reader),
            kind: format.kind(),
            dt: c.dt,
            shift: 0.0,
        },
        base,
    ))
}

/// What the IMU's `t` counts.
#[derive(Clone, Copy, Debug)]
pub(super) enum ImuBase {
    /// Seconds since this GPS time.
    Gps(f64),
    /// Seconds of the GPS week.
    WeekSeconds,
}

/// The clock and the IMU's shift to relative time.
pub(super) fn clock(
    earth: &EarthSettings,
    imu_base: ImuBase,
    g: &GnssLog,
    warnings: &mut Vec<String>,
) -> Result<(Clock, f64), LogRunError> {
    let g0 = g.records[0].t;
    let week = earth.log.gps_week.map(f64::from);
    let gps0 = match (g.base, week) {
        (TimeBase::Gps, _) => Some(g0),
        (TimeBase::WeekSeconds, Some(w)) => Some(w * WEEK_S + g0),
        (TimeBase::WeekSeconds, None) => None,
    };
    let sow0 = match g.base {
        TimeBase::Gps => g0 - (g0 / WEEK_S).floor() * WEEK_S,
        TimeBase::WeekSeconds => g0,
    };
    let off = earth.time_offset_s;
    let shift = match imu_base {
        ImuBase::Gps(start) => {
            let Some(gps0) = gps0 else {
                return Err(input(
                    "the GNSS log counts seconds of week and the IMU log GPS time: set log.gps_week \
                     (the GPS week of the GNSS log)",
                ));
            };
            (start - gps0) + off
        }
        ImuBase::WeekSeconds => -sow0 + off,
    };
    if gps0.is_none() {
        warnings.push(
            "t_gps_s holds GPS seconds of week: no file gives the week (set log.gps_week)".into(),
        );
    }
    Ok((Clock { gps0, sow0 }, shift))
}

/// How long before epoch `k` its horizontal speed refers to, s: the log's
/// velocity is `gnss.velocity_latency_s` old, one from the positions the
/// mean over the interval before (half of it).
pub(super) fn velocity_age(earth: &EarthSettings, epochs: &[Epoch], k: usize) -> f64 {
    if epochs[k].rec.vel.is_some() || k == 0 {
        earth.aiding.velocity_latency_s
    } else {
        0.5 * (epochs[k].t - epochs[k - 1].t)
    }
}

/// The epochs with relative times, outages, speeds and courses.
pub(super) fn epochs(g: &GnssLog, windows: &[(f64, f64)]) -> Vec<Epoch> {
    let g0 = g.records[0].t;
    let mut out: Vec<Epoch> = Vec::with_capacity(g.records.len());
    for (i, r) in g.records.iter().enumerate() {
        let t = r.t - g0;
        let (v, sv) = match (r.vel, i) {
            (Some((v, c)), _) => (
                Vector2::new(v.x, v.y),
                (0.5 * (c[(0, 0)] + c[(1, 1)])).sqrt(),
            ),
            (None, 0) => (Vector2::zeros(), f64::INFINITY),
            (None, _) => {
                let p = &g.records[i - 1];
                let dt = r.t - p.t;
                let d = p.pos.ned_to(&r.pos);
                let s = (0.5
                    * (p.pos_cov[(0, 0)]
                        + p.pos_cov[(1, 1)]
                        + r.pos_cov[(0, 0)]
                        + r.pos_cov[(1, 1)]))
                    .sqrt();
                (Vector2::new(d.x, d.y) / dt, s / dt)
            }
        };
        out.push(Epoch {
            t,
            rec: *r,
            outage: outage_at(windows, t),
            speed: v.norm(),
            speed_sigma: sv,
            course: v.y.atan2(v.x),
        });
    }
    out
}

/// The `[gnss]` covariance of an epoch: σ × the quality's factor, at least
/// the floor per axis.
pub(super) fn position_cov(e: &Epoch, earth: &EarthSettings) -> Matrix3<f64> {
    let a = &earth.aiding;
    let k = quality_factor(e.rec.quality, a.float_sigma_factor, a.single_sigma_factor);
    floor(e.rec.pos_cov * (k * k), a.position_sigma_floor_m)
}

pub(super) fn velocity_cov(c: &Matrix3<f64>, q: Quality, earth: &EarthSettings) -> Matrix3<f64> {
    let a = &earth.aiding;
    let k = quality_factor(q, a.float_sigma_factor, a.single_sigma_factor);
    floor(c * (k * k), a.velocity_sigma_floor_mps)
}

pub(super) fn quality_factor(q: Quality, float: f64, single: f64) -> f64 {
    match q {
        Quality::Fix | Quality::Unknown => 1.0,
        Quality::Float | Quality::Ppp => float,
        Quality::Single | Quality::Sbas | Quality::Dgps => single,
    }
}

/// Raises each variance to at least `s²` (the correlations scaled with
/// them).
pub(super) fn floor(c: Matrix3<f64>, s: f64) -> Matrix3<f64> {
    let mut d = Vector3::zeros();
    for i in 0..3 {
        d[i] = if c[(i, i)] < s * s && c[(i, i)] > 0.0 {
            (s * s / c[(i, i)]).sqrt()
        } else {
            1.0
        };
    }
    let mut out = Matrix3::from_diagonal(&d) * c * Matrix3::from_diagonal(&d);
    for i in 0..3 {
        if out[(i, i)] <= 0.0 {
            out[(i, i)] = (s * s).max(1e-12);
        }
    }
    out
}

/// The truth at epoch times, from a trajectory file streamed alongside.
pub(super) struct TruthCursor {
    pub(super) reader: TruthReader<BufReader<File>>,
    /// Relative time of a truth row from its stamps.
    pub(super) rel: Box<dyn Fn(&TruthRecord) -> f64>,
    pub(super) prev: Option<(f64, TruthRecord)>,
    pub(super) next: Option<(f64, TruthRecord)>,
    pub(super) done: bool,
}

/// A truth state: position, velocity, attitude.
pub(super) type TruthAt = (Geodetic, Vector3<f64>, UnitQuaternion<f64>);

/// The longest interval between truth rows that is interpolated across, s.
pub(super) const TRUTH_MAX_GAP_S: f64 = 1.0;

impl TruthCursor {
    pub(super) fn open(
        path: &Path,
        clock: &Clock,
        imu_shift: f64,
        off: f64,
    ) -> Result<Self, LogRunError> {
        let reader = TruthReader::open(path)?;
        let fmt = reader.format();
        let clock = *clock;
        let rel: Box<dyn Fn(&TruthRecord) -> f64> = match (fmt, clock.gps0) {
            (TruthFormat::KfGins, Some(g0)) => Box::new(move |r| r.t_gps_s.unwrap_or(r.t) - g0),
            (TruthFormat::KfGins, None) => Box::new(move |r| r.t - clock.sow0),
            (TruthFormat::Csv, Some(g0)) => {
                Box::new(move |r| r.t_gps_s.map_or(r.t + imu_shift - off, |t| t - g0))
            }
            (TruthFormat::Csv, None) => Box::new(move |r| r.t + imu_shift - off),
        };
        Ok(Self {
            reader,
            rel,
            prev: None,
            next: None,
            done: false,
        })
    }

    /// The truth at relative time `t` (non-decreasing between calls), or
    /// `None` outside the file or across a gap.
    pub(super) fn at(&mut self, t: f64) -> Result<Option<TruthAt>, LogError> {
        while !self.done && self.next.as_ref().is_none_or(|(tn, _)| *tn < t) {
            match self.reader.next().transpose()? {
                Some(r) => {
                    let tr = (self.rel)(&r);
                    self.prev = self.next.take();
                    self.next = Some((tr, r));
                }
                None => self.done = true,
            }
        }
        let (Some((ta, a)), Some((tb, b))) = (&self.prev, &self.next) else {
            return Ok(match &self.next {
                Some((tn, r)) if (*tn - t).abs() < 1e-9 => Some(truth_state(r)),
                _ => None,
            });
        };
        if t < *ta || t > *tb || tb - ta > TRUTH_MAX_GAP_S {
            return Ok(None);
        }
        let u = if tb > ta { (t - ta) / (tb - ta) } else { 0.0 };
        let (pa, va, qa) = truth_state(a);
        let (pb, vb, qb) = truth_state(b);
        let d = pa.ned_to(&pb);
        let q = qa.try_slerp(&qb, u, 1e-12).unwrap_or(qa);
        Ok(Some((pa.offset_ned(&(d * u)), va + (vb - va) * u, q)))
    }
}

pub(super) fn truth_state(r: &TruthRecord) -> (Geodetic, Vector3<f64>, UnitQuaternion<f64>) {
    let e = r.roll_pitch_yaw;
    (
        r.pos,
        r.vel,
        EulerAngles {
            yaw: e.z,
            pitch: e.y,
            roll: e.x,
        }
        .to_quaternion(),
    )
}

/// Everything read before the first IMU sample is navigated.
pub(super) struct Inputs {
    /// The GNSS epochs.
    pub(super) epochs: Vec<Epoch>,
    /// The outages, relative time.
    pub(super) windows: Vec<(f64, f64)>,
    /// The clock.
    pub(super) clock: Clock,
    /// The IMU log.
    pub(super) imu: ImuStream,
    /// Relative time of the first IMU sample, s.
    pub(super) imu_first: f64,
    /// Relative time of the last GNSS epoch, s.
    pub(super) last_gnss: f64,
    /// The truth trajectory, if any.
    pub(super) truth: Option<TruthCursor>,
}

/// The IMU log's name for messages.
pub(super) fn imu_name(earth: &EarthSettings) -> String {
    earth
        .log
        .imu
        .as_deref()
        .map_or_else(String::new, |p| p.display().to_string())
}

/// Reads the GNSS log, opens the IMU log and the truth, and puts them on
/// one clock; a GNSS log that ends before the IMU log starts is an error.
pub(super) fn read(
    earth: &EarthSettings,
    warnings: &mut Vec<String>,
) -> Result<Inputs, LogRunError> {
    let gnss_path = earth
        .log
        .gnss
        .as_deref()
        .ok_or_else(|| input("log.gnss: no GNSS log named (the aided run reads [log])"))?;
    let log = &earth.log;
    crate::realdata::missing_file([
        ("log.imu", log.imu.as_deref()),
        ("log.imu_timetag", log.imu_timetag.as_deref()),
        ("log.gnss", Some(gnss_path)),
        ("log.truth", log.truth.as_deref()),
    ])?;
    let glog = gnss::read(gnss_path)?;
    if glog.records.len() < 2 {
        return Err(input(format!(
            "the GNSS log {} has one epoch: the run goes from a fix to the last one, so at \
             least two are needed",
            gnss_path.display()
        )));
    }
    if earth.aiding.use_velocity && glog.records.iter().all(|r| r.vel.is_none()) {
        warnings.push(format!(
            "gnss.use_velocity = true, but the GNSS log {} has no velocities: position updates \
             only",
            gnss_path.display()
        ));
    }
    let (mut imu, imu_base) = open_imu(earth, warnings)?;
    let (clock, shift) = clock(earth, imu_base, &glog, warnings)?;
    imu.shift = shift;
    for r in &mut imu.head {
        r.t += shift;
    }
    let last_gnss = glog.records.last().map_or(0.0, |r| r.t) - glog.records[0].t;
    let windows = earth.aiding.outages.windows(0.0, last_gnss);
    let epochs = epochs(&glog, &windows);
    let imu_first = imu.head.front().map_or(f64::NAN, |r| r.t);
    if imu_first.is_nan() || imu_first >= last_gnss {
        return Err(input(format!(
            "the GNSS log ({}) does not overlap the IMU log ({}) in time: the GNSS epochs run \
             {:.3} … {:.3} s GPS, the IMU starts at {:.3} s GPS (check imu.time_offset_s, \
             log.imu_start_gps_s, log.gps_week)",
            gnss_path.display(),
            imu_name(earth),
            clock.gps(0.0),
            clock.gps(last_gnss),
            clock.gps(imu_first)
        )));
    }
    let truth = match &earth.log.truth {
        Some(p) => Some(TruthCursor::open(p, &clock, shift, earth.time_offset_s)?),
        None => None,
    };
    Ok(Inputs {
        epochs,
        windows,
        clock,
        imu,
        imu_first,
        last_gnss,
        truth,
    })
}
