//! `simulate` in Earth mode: one realisation's truth, IMU output (in sensor
//! axes) and GNSS, as the project's CSVs.

use nalgebra::Vector3;
use rand_distr::{Distribution, StandardNormal};
use sins_logs::csv::CsvText;
use sins_logs::imu::{INCREMENT_COLUMNS, ImuKind, RATE_COLUMNS};
use sins_logs::truth;

use super::logs::SENSOR_ERROR_COLUMNS;
use crate::monte_carlo::earth::{EarthBatch, EarthSimulated, antenna, gnss_rng};
use crate::monte_carlo::{Sink, Source, walk};
use crate::scenario::{EarthSettings, Scenario};

/// The wrap of a yaw to (−180°, 180°], now [`sins_attitude::wrap_deg`]
/// (re-exported where it was).
pub use sins_attitude::wrap_deg;

/// Columns of `gnss.csv`: time, GPS time, the antenna's position and NED
/// velocity, and the 1σ of each.
pub const GNSS_COLUMNS: [&str; 14] = [
    "t", "t_gps_s", "lat_deg", "lon_deg", "h_m", "vn_mps", "ve_mps", "vd_mps", "sn_m", "se_m",
    "sd_m", "svn_mps", "sve_mps", "svd_mps",
];

/// What `simulate` writes in Earth mode.
#[derive(Clone, Debug, PartialEq)]
pub struct EarthFiles {
    /// `truth.csv`.
    pub truth: String,
    /// `imu.csv` (increments or rates, sensor axes).
    pub imu: String,
    /// `gnss.csv`, when the scenario simulates GNSS.
    pub gnss: Option<String>,
}

struct Rows<'a> {
    earth: &'a EarthSettings,
    truth: CsvText,
    imu: CsvText,
    gnss: Option<CsvText>,
    rng: rand_chacha::ChaCha12Rng,
}

impl Sink<EarthSimulated<'_>, EarthBatch> for Rows<'_> {
    fn sample(&mut self, k: u64, s: &EarthSimulated<'_>) {
        let now = s.now();
        let t = now.t;
        let t_gps = self.earth.start_gps_s + t;
        let n = &now.nav;
        let e = n.euler();
        let mut row = vec![
            t,
            t_gps,
            n.pos.lat_deg(),
            n.pos.lon_deg(),
            n.pos.h,
            n.vel.x,
            n.vel.y,
            n.vel.z,
            e.roll.to_degrees(),
            e.pitch.to_degrees(),
            wrap_deg(e.yaw.to_degrees()),
        ];
        row.extend(s.errors(0));
        self.truth.row(&row);
        if k > 0 {
            let z = s.z()[0];
            let r = match self.earth.output {
                ImuKind::Increments => [t, z[3], z[4], z[5], z[0], z[1], z[2]],
                ImuKind::Rates => [t, z[0], z[1], z[2], z[3], z[4], z[5]],
            };
            self.imu.row(&r);
        }
        if let (Some(g), Some(csv)) = (&self.earth.gnss, &mut self.gnss)
            && k.is_multiple_of(g.every)
        {
            let (pos, vel) = antenna(now, &self.earth.lever_arm);
            let mut xi = [0.0; 6];
            for v in &mut xi {
                *v = StandardNormal.sample(&mut self.rng);
            }
            let (sh, sv, svel) = (
                g.sigma_horizontal_m,
                g.sigma_vertical_m,
                g.sigma_velocity_mps,
            );
            let p = pos.offset_ned(&Vector3::new(sh * xi[0], sh * xi[1], sv * xi[2]));
            let v = vel + Vector3::new(xi[3], xi[4], xi[5]) * svel;
            csv.row(&[
                t,
                t_gps,
                p.lat_deg(),
                p.lon_deg(),
                p.h,
                v.x,
                v.y,
                v.z,
                sh,
                sh,
                sv,
                svel,
                svel,
                svel,
            ]);
        }
    }
}

/// `simulate` for an Earth scenario: realisation `index`'s truth (with its
/// sensor errors), IMU output and simulated GNSS. The IMU draws are those
/// `run` makes for the same realisation; the GNSS noise comes from a stream
/// of its own.
#[must_use]
pub fn simulate(sc: &Scenario, earth: &EarthSettings, seed: u64, index: u64) -> EarthFiles {
    let mut header: Vec<&str> = truth::COLUMNS.to_vec();
    header.extend(SENSOR_ERROR_COLUMNS);
    let imu_header: &[&str] = match earth.output {
        ImuKind::Increments => &INCREMENT_COLUMNS,
        ImuKind::Rates => &RATE_COLUMNS,
    };
    let mut rows = Rows {
        earth,
        truth: CsvText::new(&header),
        imu: CsvText::new(imu_header),
        gnss: earth.gnss.as_ref().map(|_| CsvText::new(&GNSS_COLUMNS)),
        rng: gnss_rng(seed, index),
    };
    let mut source = EarthSimulated::new(sc, earth, seed, &[index]).tracking_errors();
    walk::<_, EarthBatch, _>(&mut source, None, &mut rows, sc.steps(), 1);
    EarthFiles {
        truth: rows.truth.into_string(),
        imu: rows.imu.into_string(),
        gnss: rows.gnss.map(CsvText::into_string),
    }
}
