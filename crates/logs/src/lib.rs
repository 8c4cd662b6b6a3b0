//! Navigation log formats: what `sins` reads from recorded drives and
//! writes for others to read.
//!
//! | module | reads | writes |
//! |---|---|---|
//! | [`imu`] | IMU CSV with header `t,fx,fy,fz,wx,wy,wz` (rates, m/s², rad/s) or `t,dthx,dthy,dthz,dvx,dvy,dvz` (increments over the interval ending at `t`, rad, m/s); KF-GINS / awesome-gins-datasets IMU text (GPS seconds of week, Δθ x y z, Δv x y z, FRD) — recognised by content | the two CSVs |
//! | [`truth`] | truth CSV `t,[t_gps_s,]lat_deg,lon_deg,h_m,vn_mps,ve_mps,vd_mps,roll_deg,pitch_deg,yaw_deg`; KF-GINS truth text (week, seconds of week, lat, lon, h, vN, vE, vD, roll, pitch, yaw in degrees) | the CSV |
//! | [`rtklib`] | RTKLIB solution files (`.pos`): both time forms, geodetic or ECEF, with or without (demo5) velocity columns, quality, σ and covariances — all returned in NED | — |
//! | [`gnss`] | any GNSS solution log, recognised by content: RTKLIB `.pos`, the project's `gnss.csv`, the KF-GINS GNSS text (seconds of week, lat, lon, h, σN, σE, σD, optionally velocity and its σ) | — |
//! | [`timetag`] | a raw IMU CSV (g, °/s, logger milliseconds) with its RTKLIB TIMETAG file, mapped to GPS time | — |
//! | [`table`] | paper mode's numeric CSV tables (a header line, columns found by name) | — |
//! | [`commit`] | — | a result directory staged privately and committed as a whole |
//! | [`csv`] | — | numbers as shortest round-trip decimal text, files written whole through a temporary name |
//!
//! CSV inputs may carry a UTF-8 byte-order mark, quoted fields (split by
//! csv-core) and `;` or tab delimiters (the header line's); lines starting
//! with `#` or `%` are comments — except that a GNSS log whose first line
//! starts with `%` is an RTKLIB `.pos` (its header).
//!
//! Every reader streams (a record at a time; a file of any size needs no
//! more memory than one line, which is bounded by [`MAX_LINE`]) and checks
//! what it can, naming the file and the line: numbers finite, time strictly
//! increasing (a repeated or reversed time stamp is an error), a last line
//! that ends where the file was cut is refused. Checks that need several
//! records — gaps longer than two nominal intervals, accelerometers that
//! look like g instead of m/s² — are in [`imu::check`].
//!
//! Times are compared relative to the first stamp, so any epoch works (GPS
//! seconds of week, seconds since 1980, Unix seconds).

pub mod commit;
pub mod csv;
mod error;
pub mod gnss;
pub mod imu;
mod lines;
pub mod nav;
pub mod rtklib;
pub mod table;
pub mod timetag;
pub mod truth;

pub use error::LogError;
pub use lines::MAX_LINE;
