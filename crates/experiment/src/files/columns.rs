//! The columns of paper mode's logs ([`LOG_COLUMNS`]) and of Earth mode's
//! files ([`EARTH_COLUMNS`]) — name, unit, meaning — and the
//! `NAME.columns.json` sidecar made from a column table. (`rms.csv`'s and
//! `finals.csv`'s tables are beside their writers in `output.rs`.)

use serde_json::json;

/// One column of a CSV this crate writes: its name, unit and meaning (for
/// the header and the `columns.json` beside it).
#[derive(Clone, Copy, Debug)]
pub struct Column {
    /// The header's name.
    pub name: &'static str,
    /// SI unit (`"1"`: dimensionless).
    pub unit: &'static str,
    /// What it is.
    pub meaning: &'static str,
}

pub(crate) const fn col(name: &'static str, unit: &'static str, meaning: &'static str) -> Column {
    Column {
        name,
        unit,
        meaning,
    }
}

/// The columns of paper mode's `simulate` and `navigate` files
/// (`truth.csv`, `imu.csv`, `nav.csv`, `errors.csv`), by name; frame `E`
/// is the flat NED navigation frame, `b` the body.
pub const LOG_COLUMNS: [Column; 48] = [
    col("t", "s", "time"),
    col("x", "m", "position in E, north"),
    col("y", "m", "position in E, east"),
    col("z", "m", "position in E, down"),
    col("vx", "m/s", "velocity in E, north"),
    col("vy", "m/s", "velocity in E, east"),
    col("vz", "m/s", "velocity in E, down"),
    col("q0", "1", "attitude quaternion Q_b^E, scalar part"),
    col("q1", "1", "attitude quaternion Q_b^E, x"),
    col("q2", "1", "attitude quaternion Q_b^E, y"),
    col("q3", "1", "attitude quaternion Q_b^E, z"),
    col(
        "fx",
        "m/s^2",
        "specific force in b, x (true in truth.csv, measured in imu.csv)",
    ),
    col("fy", "m/s^2", "specific force in b, y"),
    col("fz", "m/s^2", "specific force in b, z"),
    col(
        "wx",
        "rad/s",
        "body rate in b, x (true in truth.csv, measured in imu.csv)",
    ),
    col("wy", "rad/s", "body rate in b, y"),
    col("wz", "rad/s", "body rate in b, z"),
    col(
        "sax",
        "1",
        "accelerometer scale-factor error, x (the realisation's in truth.csv, the filter's estimate in nav.csv)",
    ),
    col("say", "1", "accelerometer scale-factor error, y"),
    col("saz", "1", "accelerometer scale-factor error, z"),
    col("swx", "1", "gyro scale-factor error, x"),
    col("swy", "1", "gyro scale-factor error, y"),
    col("swz", "1", "gyro scale-factor error, z"),
    col("bax", "m/s^2", "accelerometer bias, x"),
    col("bay", "m/s^2", "accelerometer bias, y"),
    col("baz", "m/s^2", "accelerometer bias, z"),
    col("bwx", "rad/s", "gyro bias, x"),
    col("bwy", "rad/s", "gyro bias, y"),
    col("bwz", "rad/s", "gyro bias, z"),
    col("sx", "m", "the filter's position sigma, north"),
    col("sy", "m", "the filter's position sigma, east"),
    col("sz", "m", "the filter's position sigma, down"),
    col("svx", "m/s", "the filter's velocity sigma, north"),
    col("svy", "m/s", "the filter's velocity sigma, east"),
    col("svz", "m/s", "the filter's velocity sigma, down"),
    col("roll_deg", "deg", "roll of Q_b^E (Z-Y-X Euler angles)"),
    col("pitch_deg", "deg", "pitch of Q_b^E"),
    col("yaw_deg", "deg", "yaw (heading) of Q_b^E"),
    col("ex", "m", "position error (estimate − truth), north"),
    col("ey", "m", "position error, east"),
    col("ez", "m", "position error, down"),
    col("evx", "m/s", "velocity error, north"),
    col("evy", "m/s", "velocity error, east"),
    col("evz", "m/s", "velocity error, down"),
    col(
        "eatt_deg",
        "deg",
        "attitude-error angle (the angle of the relative rotation)",
    ),
    col("eroll_deg", "deg", "roll error, wrapped to ±180°"),
    col("epitch_deg", "deg", "pitch error"),
    col("eyaw_deg", "deg", "yaw error, wrapped to ±180°"),
];

/// The columns of Earth mode's files (`simulate`: `truth.csv`, `imu.csv`,
/// `gnss.csv`; `navigate`: `nav.csv`, `forward.csv`, `errors.csv`,
/// `outages.csv`, `updates.csv`, `states.csv`), by name; `n` is the
/// local-level NED frame, `s` the IMU's axes. The sensor errors `sax … bwz`
/// of `truth.csv` are named and in the units of paper mode's
/// ([`LOG_COLUMNS`]).
pub const EARTH_COLUMNS: [Column; 99] = [
    col(
        "t",
        "s",
        "time: the log's own time base (aided nav.csv, updates.csv, states.csv: seconds since the first GNSS epoch)",
    ),
    col(
        "t_gps_s",
        "s",
        "GPS time, seconds since 1980-01-06T00:00:00, continuous (no leap seconds)",
    ),
    col(
        "lat_deg",
        "deg",
        "geodetic latitude (of the IMU; of the antenna in gnss.csv)",
    ),
    col("lon_deg", "deg", "geodetic longitude"),
    col("h_m", "m", "height above the WGS-84 ellipsoid"),
    col("vn_mps", "m/s", "velocity in n, north"),
    col("ve_mps", "m/s", "velocity in n, east"),
    col("vd_mps", "m/s", "velocity in n, down"),
    col("roll_deg", "deg", "roll (Z-Y-X Euler angles of C_b^n)"),
    col("pitch_deg", "deg", "pitch"),
    col("yaw_deg", "deg", "yaw (heading), in (-180, 180]"),
    col(
        "sax",
        "1",
        "accelerometer scale-factor error, x (the realisation's)",
    ),
    col("say", "1", "accelerometer scale-factor error, y"),
    col("saz", "1", "accelerometer scale-factor error, z"),
    col("swx", "1", "gyro scale-factor error, x"),
    col("swy", "1", "gyro scale-factor error, y"),
    col("swz", "1", "gyro scale-factor error, z"),
    col(
        "bax",
        "m/s^2",
        "accelerometer bias, x (with the in-run processes at that sample)",
    ),
    col("bay", "m/s^2", "accelerometer bias, y"),
    col("baz", "m/s^2", "accelerometer bias, z"),
    col(
        "bwx",
        "rad/s",
        "gyro bias, x (with the in-run processes at that sample)",
    ),
    col("bwy", "rad/s", "gyro bias, y"),
    col("bwz", "rad/s", "gyro bias, z"),
    col("fx", "m/s^2", "specific force in s, x (the sample)"),
    col("fy", "m/s^2", "specific force in s, y"),
    col("fz", "m/s^2", "specific force in s, z"),
    col("wx", "rad/s", "body rate in s, x (the sample)"),
    col("wy", "rad/s", "body rate in s, y"),
    col("wz", "rad/s", "body rate in s, z"),
    col(
        "dthx",
        "rad",
        "angle increment in s over the interval ending at t, x",
    ),
    col("dthy", "rad", "angle increment, y"),
    col("dthz", "rad", "angle increment, z"),
    col(
        "dvx",
        "m/s",
        "velocity increment in s over the interval ending at t, x",
    ),
    col("dvy", "m/s", "velocity increment, y"),
    col("dvz", "m/s", "velocity increment, z"),
    col(
        "sn_m",
        "m",
        "1 sigma of the position, north (gnss.csv: of the fix; nav.csv: the filter's, empty without one)",
    ),
    col("se_m", "m", "1 sigma of the position, east"),
    col("sd_m", "m", "1 sigma of the position, down"),
    col("svn_mps", "m/s", "1 sigma of the velocity, north"),
    col("sve_mps", "m/s", "1 sigma of the velocity, east"),
    col("svd_mps", "m/s", "1 sigma of the velocity, down"),
    col(
        "ant_lat_deg",
        "deg",
        "the antenna's latitude (the IMU moved by gnss.lever_arm_m)",
    ),
    col("ant_lon_deg", "deg", "the antenna's longitude"),
    col("ant_h_m", "m", "the antenna's ellipsoidal height"),
    col(
        "sroll_deg",
        "deg",
        "the filter's 1 sigma of roll (empty without a filter)",
    ),
    col("spitch_deg", "deg", "the filter's 1 sigma of pitch"),
    col("syaw_deg", "deg", "the filter's 1 sigma of yaw"),
    col(
        "gnss_used",
        "1",
        "1 if that epoch's GNSS updated the filter (and at the start epoch), 0 if withheld or rejected",
    ),
    col(
        "en_m",
        "m",
        "position error (estimate - truth) in the truth's n, north",
    ),
    col("ee_m", "m", "position error, east"),
    col("ed_m", "m", "position error, down"),
    col("evn_mps", "m/s", "velocity error in n, north"),
    col("eve_mps", "m/s", "velocity error, east"),
    col("evd_mps", "m/s", "velocity error, down"),
    col(
        "eatt_deg",
        "deg",
        "attitude-error angle (the angle of the relative rotation)",
    ),
    col("outage", "1", "the outage's index, from 0"),
    col(
        "start_s",
        "s",
        "its start, seconds after the first GNSS epoch",
    ),
    col("end_s", "s", "its end, seconds after the first GNSS epoch"),
    col(
        "t_gps_end_s",
        "s",
        "GPS time of its last withheld truth epoch",
    ),
    col("end_h_m", "m", "horizontal error at the antenna there"),
    col("end_v_m", "m", "vertical error at the antenna there"),
    col(
        "max_h_m",
        "m",
        "the largest horizontal error inside the outage",
    ),
    col(
        "rms_h_m",
        "m",
        "RMS of the horizontal error inside the outage",
    ),
    col("epochs", "1", "withheld truth epochs"),
    col(
        "inside_3sigma",
        "1",
        "fraction (0-1) of those inside the filter's 3 sigma ellipse",
    ),
    col(
        "pos_nis",
        "1",
        "the position update's normalised innovation squared (3 dof)",
    ),
    col(
        "pos_used",
        "1",
        "1 applied, 0 rejected by the gate, empty when not made",
    ),
    col(
        "vel_nis",
        "1",
        "the velocity update's normalised innovation squared (3 dof)",
    ),
    col(
        "vel_used",
        "1",
        "1 applied, 0 rejected by the gate, empty when not made",
    ),
    col(
        "pos_in_m",
        "m",
        "position innovation (GNSS - prediction), north",
    ),
    col("pos_ie_m", "m", "position innovation, east"),
    col("pos_id_m", "m", "position innovation, down"),
    col("vel_in_mps", "m/s", "velocity innovation, north"),
    col("vel_ie_mps", "m/s", "velocity innovation, east"),
    col("vel_id_mps", "m/s", "velocity innovation, down"),
    col("bgx_dps", "deg/s", "estimated gyro bias, x"),
    col("bgy_dps", "deg/s", "estimated gyro bias, y"),
    col("bgz_dps", "deg/s", "estimated gyro bias, z"),
    col(
        "bax_mg",
        "mg",
        "estimated accelerometer bias, x (1 mg = 9.80665e-3 m/s^2)",
    ),
    col("bay_mg", "mg", "estimated accelerometer bias, y"),
    col("baz_mg", "mg", "estimated accelerometer bias, z"),
    col(
        "sgx_ppm",
        "ppm",
        "estimated gyro scale-factor error, x (0 with 15 states)",
    ),
    col("sgy_ppm", "ppm", "estimated gyro scale-factor error, y"),
    col("sgz_ppm", "ppm", "estimated gyro scale-factor error, z"),
    col(
        "sax_ppm",
        "ppm",
        "estimated accelerometer scale-factor error, x (0 with 15 states)",
    ),
    col(
        "say_ppm",
        "ppm",
        "estimated accelerometer scale-factor error, y",
    ),
    col(
        "saz_ppm",
        "ppm",
        "estimated accelerometer scale-factor error, z",
    ),
    col("sbgx_dps", "deg/s", "1 sigma of bgx_dps"),
    col("sbgy_dps", "deg/s", "1 sigma of bgy_dps"),
    col("sbgz_dps", "deg/s", "1 sigma of bgz_dps"),
    col("sbax_mg", "mg", "1 sigma of bax_mg"),
    col("sbay_mg", "mg", "1 sigma of bay_mg"),
    col("sbaz_mg", "mg", "1 sigma of baz_mg"),
    col(
        "ssgx_ppm",
        "ppm",
        "1 sigma of sgx_ppm (empty with 15 states)",
    ),
    col("ssgy_ppm", "ppm", "1 sigma of sgy_ppm"),
    col("ssgz_ppm", "ppm", "1 sigma of sgz_ppm"),
    col(
        "ssax_ppm",
        "ppm",
        "1 sigma of sax_ppm (empty with 15 states)",
    ),
    col("ssay_ppm", "ppm", "1 sigma of say_ppm"),
    col("ssaz_ppm", "ppm", "1 sigma of saz_ppm"),
];

/// The sidecar of a CSV (`rms.csv` → `rms.columns.json`).
#[must_use]
pub fn columns_file(csv: &str) -> String {
    format!("{}.columns.json", csv.strip_suffix(".csv").unwrap_or(csv))
}

/// The sidecar of a paper-mode CSV text: its header's columns with the
/// unit and meaning [`LOG_COLUMNS`] gives them; an error names a column it
/// does not know.
pub fn columns_json_of(file: &str, text: &str) -> Result<String, String> {
    columns_json_from(file, text, &LOG_COLUMNS)
}

/// The same for an Earth-mode CSV text ([`EARTH_COLUMNS`]).
pub fn earth_columns_json_of(file: &str, text: &str) -> Result<String, String> {
    columns_json_from(file, text, &EARTH_COLUMNS)
}

fn columns_json_from(file: &str, text: &str, table: &[Column]) -> Result<String, String> {
    let header = text.lines().next().unwrap_or("");
    let cols = header
        .split(',')
        .map(|name| {
            table
                .iter()
                .find(|c| c.name == name)
                .copied()
                .ok_or_else(|| format!("{file}: column `{name}` has no unit on record"))
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(columns_json(&cols))
}

/// A CSV's sidecar `NAME.columns.json`: its columns in order, each with
/// `name`, `unit` (SI unless the name says otherwise, as `_deg`, `_mg`,
/// `_ppm`; `1` dimensionless) and `meaning`.
#[must_use]
pub fn columns_json(cols: &[Column]) -> String {
    let list: Vec<serde_json::Value> = cols
        .iter()
        .map(|c| json!({ "name": c.name, "unit": c.unit, "meaning": c.meaning }))
        .collect();
    serde_json::to_string_pretty(&list).expect("JSON serialises") + "\n"
}
