//! The run's text outputs: `nav.csv`, `updates.csv`, `states.csv`.

use nalgebra::Vector3;
use sins_aided::navigator::euler_covariance;
use sins_aided::{InsState, state::idx};
use sins_earth::Geodetic;
use sins_logs::csv::CsvText;
use sins_ukf::{Cov, Update};

use super::inputs::Clock;
use sins_attitude::wrap_deg;

/// The outages file's header.
pub const OUTAGE_COLUMNS: [&str; 10] = [
    "outage",
    "start_s",
    "end_s",
    "t_gps_end_s",
    "end_h_m",
    "end_v_m",
    "max_h_m",
    "rms_h_m",
    "epochs",
    "inside_3sigma",
];
/// The updates file's header: each GNSS epoch's normalised innovation
/// squared (3 dof), whether the update was applied (1), rejected by the
/// gate (0) or not made (empty: withheld, or no velocity), and the
/// innovations (GNSS minus the prediction, NED: m, m/s).
pub const UPDATE_COLUMNS: [&str; 12] = [
    "t_gps_s",
    "t",
    "pos_nis",
    "pos_used",
    "vel_nis",
    "vel_used",
    "pos_in_m",
    "pos_ie_m",
    "pos_id_m",
    "vel_in_mps",
    "vel_ie_mps",
    "vel_id_mps",
];

/// The states file's header: the IMU error estimates at each GNSS epoch
/// (gyro biases °/s, accelerometer biases mg, scale factors ppm) and their
/// 1σ.
pub const STATE_COLUMNS: [&str; 26] = [
    "t_gps_s", "t", "bgx_dps", "bgy_dps", "bgz_dps", "bax_mg", "bay_mg", "baz_mg", "sgx_ppm",
    "sgy_ppm", "sgz_ppm", "sax_ppm", "say_ppm", "saz_ppm", "sbgx_dps", "sbgy_dps", "sbgz_dps",
    "sbax_mg", "sbay_mg", "sbaz_mg", "ssgx_ppm", "ssgy_ppm", "ssgz_ppm", "ssax_ppm", "ssay_ppm",
    "ssaz_ppm",
];

/// The filter's attitude σ in degrees (roll, pitch, yaw).
pub(super) fn euler_sigma_deg<const D: usize>(x: &InsState, p: &Cov<D>) -> Vector3<f64> {
    let ppsi = p.fixed_view::<3, 3>(idx::PSI, idx::PSI).into_owned();
    euler_covariance(&x.nav.att, &ppsi).map_or(Vector3::repeat(f64::NAN), |c| {
        c.diagonal().map(|v| v.max(0.0).sqrt().to_degrees())
    })
}

pub(super) struct Out {
    pub(super) nav: CsvText,
    pub(super) updates: CsvText,
    pub(super) states: CsvText,
    pub(super) clock: Clock,
}

pub(super) const MG: f64 = 9.806_65e-3;

impl Out {
    pub(super) fn state<const D: usize>(&mut self, t: f64, x: &InsState, p: &Cov<D>) {
        let sd = |i: usize| {
            if i < D {
                p[(i, i)].max(0.0).sqrt()
            } else {
                f64::NAN
            }
        };
        let mut row = vec![self.clock.gps(t), t];
        row.extend(x.bg.iter().map(|v| v.to_degrees()));
        row.extend(x.ba.iter().map(|v| v / MG));
        row.extend(x.sg.iter().map(|v| v * 1e6));
        row.extend(x.sa.iter().map(|v| v * 1e6));
        row.extend((0..3).map(|k| sd(idx::BG + k).to_degrees()));
        row.extend((0..3).map(|k| sd(idx::BA + k) / MG));
        row.extend((0..3).map(|k| sd(idx::SG + k) * 1e6));
        row.extend((0..3).map(|k| sd(idx::SA + k) * 1e6));
        self.states.row(&row);
    }

    pub(super) fn row<const D: usize>(
        &mut self,
        t: f64,
        x: &InsState,
        p: &Cov<D>,
        ant: &Geodetic,
        used: bool,
    ) {
        let e = x.nav.euler();
        let sd = |i: usize| p[(i, i)].max(0.0).sqrt();
        let se = euler_sigma_deg(x, p);
        self.nav.row(&[
            self.clock.gps(t),
            x.nav.pos.lat_deg(),
            x.nav.pos.lon_deg(),
            x.nav.pos.h,
            x.nav.vel.x,
            x.nav.vel.y,
            x.nav.vel.z,
            e.roll.to_degrees(),
            e.pitch.to_degrees(),
            wrap_deg(e.yaw.to_degrees()),
            ant.lat_deg(),
            ant.lon_deg(),
            ant.h,
            sd(idx::R),
            sd(idx::R + 1),
            sd(idx::R + 2),
            sd(idx::V),
            sd(idx::V + 1),
            sd(idx::V + 2),
            se.x,
            se.y,
            se.z,
            if used { 1.0 } else { 0.0 },
            t,
        ]);
    }
}

pub(super) fn nis_of(u: &Update<3>) -> (f64, f64, Vector3<f64>) {
    match u {
        Update::Applied(i) => (i.nis, 1.0, i.residual),
        Update::Rejected(i) => (i.nis, 0.0, i.residual),
    }
}
