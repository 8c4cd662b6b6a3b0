//! Starting a filter on a log: levelling from the accelerometers while the
//! vehicle stands, the gyro biases from the same window, the heading by
//! gyrocompassing where the gyros can see the Earth's rotation, and from
//! the GNSS course once the vehicle moves where they cannot (MEMS).

use nalgebra::{UnitQuaternion, Vector3};
use sins_earth::Site;
use sins_earth::wgs84::OMEGA_IE;

/// Roll and pitch (rad) from the mean specific force `f` of a vehicle at
/// rest, in body axes: a level body reads `[0, 0, −g]`, so
/// `roll = atan2(−f_y, −f_z)`, `pitch = atan2(f_x, √(f_y² + f_z²))`. The
/// error is about the horizontal accelerometer bias divided by `g`.
///
/// ```
/// let (roll, pitch) = sins_aided::init::level(&nalgebra::Vector3::new(0.0, 0.0, -9.8));
/// assert_eq!((roll, pitch), (0.0, 0.0));
/// ```
#[must_use]
pub fn level(f: &Vector3<f64>) -> (f64, f64) {
    ((-f.y).atan2(-f.z), f.x.atan2(f.y.hypot(f.z)))
}

/// Roll and pitch (rad) of a *moving* vehicle from its mean specific force
/// `f` (body axes, m/s²), its acceleration `a_n` over the same interval
/// (NED, m/s², from the GNSS velocity) and its heading `yaw` (rad, from the
/// GNSS course).
///
/// `f = C_bⁿᵀ (a_n − g_n)`, so `f − C_bⁿᵀ a_n` is what the body would read
/// at rest: [`level`] of it. `C_bⁿ` needs the roll and pitch sought, so the
/// two are found by fixed-point iteration from [`level`] of `f`; each step
/// shrinks the error by about `|a_n| / g`, and the loop stops when a step
/// moves neither angle by more than 1e-13 rad (at most 60 steps, which
/// reach that for accelerations below about 0.6 g). As at rest, the error is
/// about the horizontal accelerometer bias over `g`, plus the acceleration's
/// error over `g`.
///
/// ```
/// use nalgebra::{UnitQuaternion, Vector3};
/// // Braking at 3 m/s² while turning (2 m/s² to the right), rolled 4°,
/// // pitched −2°, heading 120°.
/// let (roll, pitch, yaw) = (4f64.to_radians(), -2f64.to_radians(), 120f64.to_radians());
/// let c = UnitQuaternion::from_euler_angles(roll, pitch, yaw);
/// let a_n = UnitQuaternion::from_euler_angles(0.0, 0.0, yaw) * Vector3::new(-3.0, 2.0, 0.0);
/// let f = c.inverse() * (a_n - Vector3::new(0.0, 0.0, 9.8));
/// let (r, p) = sins_aided::init::level_in_motion(&f, &a_n, yaw);
/// assert!((r - roll).abs() < 1e-12 && (p - pitch).abs() < 1e-12);
/// ```
#[must_use]
pub fn level_in_motion(f: &Vector3<f64>, a_n: &Vector3<f64>, yaw: f64) -> (f64, f64) {
    let (mut roll, mut pitch) = level(f);
    for _ in 0..60 {
        let c = UnitQuaternion::from_euler_angles(roll, pitch, yaw);
        let (r, p) = level(&(f - c.inverse() * a_n));
        let moved = (r - roll).abs().max((p - pitch).abs());
        (roll, pitch) = (r, p);
        if moved <= 1e-13 {
            break;
        }
    }
    (roll, pitch)
}

/// The gyro biases (rad/s) from the mean rate `w` of a vehicle at rest with
/// roll and pitch known: the mean minus the Earth rate's vertical part
/// (`ω_ie sin φ` about the local up axis, projected into the body). The
/// horizontal part of the Earth rate (`ω_ie cos φ` ≤ 0.004 °/s) needs the
/// heading, which a MEMS gyro cannot find; it is left in the estimate.
#[must_use]
pub fn gyro_bias_at_rest(w: &Vector3<f64>, roll: f64, pitch: f64, lat: f64) -> Vector3<f64> {
    let site = Site::new(lat, 0.0);
    // The down axis in body coordinates for this roll and pitch.
    let down_b = Vector3::new(
        -pitch.sin(),
        roll.sin() * pitch.cos(),
        roll.cos() * pitch.cos(),
    );
    let w_down = site.earth_rate().z;
    w - down_b * w_down
}

/// What [`gyro_bias_at_rest`] leaves in the gyro bias of a vehicle that
/// stood at `roll`, `pitch` and heading `yaw` (rad): the horizontal part of
/// the Earth rate in body axes (rad/s, `ω_ie cos φ` in magnitude). Once the
/// heading of the standing period is known (from the GNSS course, say),
/// subtracting it from that estimate leaves the gyro's own bias, as
/// gyrocompassing would have. (A filter that starts at heading 0 with the
/// whole Earth rate of heading 0 taken out instead holds `h(ψ) − h(0)`.)
///
/// ```
/// use nalgebra::{UnitQuaternion, Vector3};
/// use sins_earth::Site;
/// // A level IMU heading east at 40° N: its mean rate is the Earth's rate.
/// let (lat, yaw) = (40f64.to_radians(), 90f64.to_radians());
/// let c = UnitQuaternion::from_euler_angles(0.0, 0.0, yaw);
/// let w = c.inverse() * Site::new(lat, 0.0).earth_rate();
/// let left = sins_aided::init::gyro_bias_at_rest(&w, 0.0, 0.0, lat);
/// let h = sins_aided::init::horizontal_earth_rate(0.0, 0.0, yaw, lat);
/// assert!((left - h).norm() < 1e-18);
/// ```
#[must_use]
pub fn horizontal_earth_rate(roll: f64, pitch: f64, yaw: f64, lat: f64) -> Vector3<f64> {
    let w_ie = Site::new(lat, 0.0).earth_rate();
    let c = UnitQuaternion::from_euler_angles(roll, pitch, yaw);
    // The Earth rate seen in the body, less the vertical part that
    // gyro_bias_at_rest removes.
    gyro_bias_at_rest(&(c.inverse() * w_ie), roll, pitch, lat)
}

/// Gyrocompassing: the heading (rad) of a vehicle at rest from the mean
/// rate `w` (body axes, rad/s) with its roll and pitch known. The rate
/// levelled into the heading-free frame `ω_l = R_y(pitch) R_x(roll) ω` sees
/// the Earth's rate `[Ω cos φ cos ψ, −Ω cos φ sin ψ, −Ω sin φ]`, so
/// `ψ = atan2(−ω_l,y, ω_l,x)`. A horizontal gyro bias `b` turns it by about
/// `b / (Ω cos φ)`: see [`gyrocompass_sigma`].
///
/// ```
/// use nalgebra::{UnitQuaternion, Vector3};
/// use sins_earth::Site;
/// // A level IMU heading 30° east of north at 45° N.
/// let c = UnitQuaternion::from_euler_angles(0.0, 0.0, 30f64.to_radians());
/// let w_body = c.inverse() * Site::new(0.785, 0.0).earth_rate();
/// let yaw = sins_aided::init::gyrocompass(&w_body, 0.0, 0.0);
/// assert!((yaw - 30f64.to_radians()).abs() < 1e-12);
/// ```
#[must_use]
pub fn gyrocompass(w: &Vector3<f64>, roll: f64, pitch: f64) -> f64 {
    let wl = UnitQuaternion::from_euler_angles(roll, pitch, 0.0) * w;
    (-wl.y).atan2(wl.x)
}

/// The predicted 1σ (rad) of [`gyrocompass`]'s heading at latitude `lat`:
/// `σ_ψ² = (σ_ω / (Ω cos φ))² + (tan φ · σ_level)²`, with `σ_ω` the 1σ of
/// the mean horizontal rate (the gyro bias and the noise over the window,
/// `√(σ_b² + N²/T)`) and `σ_level` that of the levelling (a tilt puts
/// `Ω sin φ` of the vertical rate into the horizontal). Infinite at the
/// poles.
#[must_use]
pub fn gyrocompass_sigma(rate_sigma: f64, level_sigma: f64, lat: f64) -> f64 {
    let wh = OMEGA_IE * lat.cos().abs();
    if wh <= 0.0 {
        return f64::INFINITY;
    }
    (rate_sigma / wh).hypot(lat.tan() * level_sigma)
}

/// The heading (rad) of a vehicle moving at `v` (NED) without sideslip, and
/// its 1σ from the velocity's 1σ `sigma_v` per axis: `σ_ψ = σ_v / |v_h|`.
#[must_use]
pub fn yaw_from_course(v: &Vector3<f64>, sigma_v: f64) -> (f64, f64) {
    let speed = v.x.hypot(v.y);
    (v.y.atan2(v.x), sigma_v / speed.max(1e-9))
}

/// What a static alignment found: the attitude's roll and pitch, and the
/// sensor errors the standing period shows (body axes).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StaticAlignment {
    /// Roll, rad.
    pub roll: f64,
    /// Pitch, rad.
    pub pitch: f64,
    /// The gyro biases: the mean rate less the Earth rate's vertical part.
    pub gyro_bias: Vector3<f64>,
    /// The accelerometer bias along the vertical: the mean specific force's
    /// norm less normal gravity, on the body's up axis (the horizontal part
    /// of the bias cannot be told from a tilt at rest and is left in the
    /// levelled roll and pitch).
    pub accel_bias: Vector3<f64>,
}

/// The static alignment from the mean specific force `f` and rate `w`
/// (body axes) of a vehicle standing at latitude `lat`, height `h`.
///
/// ```
/// use nalgebra::Vector3;
/// use sins_earth::Site;
/// let g = Site::new(0.7, 100.0).gravity;
/// // Level, with a 10 mg error on the vertical accelerometer.
/// let a = sins_aided::init::static_alignment(
///     &Vector3::new(0.0, 0.0, -(g + 0.098)), &Vector3::zeros(), 0.7, 100.0);
/// assert!((a.accel_bias.z + 0.098).abs() < 1e-12);
/// ```
#[must_use]
pub fn static_alignment(f: &Vector3<f64>, w: &Vector3<f64>, lat: f64, h: f64) -> StaticAlignment {
    let (roll, pitch) = level(f);
    let g = Site::new(lat, h).gravity;
    // The body's down axis; at rest f = −g·down + b.
    let down = -f / f.norm();
    StaticAlignment {
        roll,
        pitch,
        gyro_bias: gyro_bias_at_rest(w, roll, pitch, lat),
        accel_bias: -down * (f.norm() - g),
    }
}

/// The 1σ of an alignment's results, what the initial covariance is made
/// of.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AlignmentSigma {
    /// Position per NED axis, m.
    pub position: Vector3<f64>,
    /// Velocity per NED axis, m/s.
    pub velocity: Vector3<f64>,
    /// Roll and pitch beyond what the horizontal accelerometer bias
    /// explains (averaging noise, misalignment), rad.
    pub level: f64,
    /// Heading, rad.
    pub yaw: f64,
    /// Gyro bias per body axis after the alignment, rad/s.
    pub gyro_bias: Vector3<f64>,
    /// Horizontal accelerometer bias per body axis (the turn-on spread), m/s².
    pub accel_bias: Vector3<f64>,
    /// The accelerometer bias along the vertical after the alignment, m/s².
    pub accel_bias_vertical: f64,
    /// Scale factors (21 states).
    pub gyro_scale: Vector3<f64>,
    /// Scale factors (21 states).
    pub accel_scale: Vector3<f64>,
}

/// The initial error-state covariance after a static alignment of the
/// attitude `att` (`C_b^n`, its heading arbitrary when `sigma.yaw` is
/// large).
///
/// Levelling makes the predicted horizontal specific force zero at rest, so
/// its tilt error and the horizontal accelerometer bias `δb` are tied:
/// `[(C f)×] ψ + C δb = 0` with `C f = [0, 0, −g]` gives
/// `ψ_N = (C δb)_E / g`, `ψ_E = −(C δb)_N / g`, i.e. `ψ_h = J δb`. The
/// covariance carries that: `P_bb = Σ_b`, `P_ψb = J Σ_b`,
/// `P_ψψ = J Σ_b Jᵀ + σ_level² I₂` (horizontal), with `Σ_b` the bias
/// spread across the vertical (`sigma.accel_bias`) plus `σ_v²` along it.
#[must_use]
pub fn aligned_covariance<const D: usize>(
    att: &UnitQuaternion<f64>,
    g: f64,
    sigma: &AlignmentSigma,
) -> sins_ukf::Cov<D> {
    use crate::state::idx;
    use nalgebra::Matrix3;
    let c = att.to_rotation_matrix().into_inner();
    // The body's down axis.
    let down = c.transpose() * Vector3::z();
    let across = Matrix3::identity() - down * down.transpose();
    let sb = Matrix3::from_diagonal(&sigma.accel_bias.component_mul(&sigma.accel_bias));
    let sigma_b =
        across * sb * across + down * down.transpose() * sigma.accel_bias_vertical.powi(2);
    let mut j = Matrix3::zeros();
    for k in 0..3 {
        j[(0, k)] = c[(1, k)] / g;
        j[(1, k)] = -c[(0, k)] / g;
    }
    let mut p = sins_ukf::Cov::<D>::zeros();
    let sq = |v: &Vector3<f64>| Matrix3::from_diagonal(&v.component_mul(v));
    p.fixed_view_mut::<3, 3>(idx::R, idx::R)
        .copy_from(&sq(&sigma.position));
    p.fixed_view_mut::<3, 3>(idx::V, idx::V)
        .copy_from(&sq(&sigma.velocity));
    let mut ppsi = j * sigma_b * j.transpose();
    ppsi[(0, 0)] += sigma.level.powi(2);
    ppsi[(1, 1)] += sigma.level.powi(2);
    ppsi[(2, 2)] = sigma.yaw.powi(2);
    p.fixed_view_mut::<3, 3>(idx::PSI, idx::PSI)
        .copy_from(&ppsi);
    let pb = j * sigma_b;
    p.fixed_view_mut::<3, 3>(idx::PSI, idx::BA).copy_from(&pb);
    p.fixed_view_mut::<3, 3>(idx::BA, idx::PSI)
        .copy_from(&pb.transpose());
    p.fixed_view_mut::<3, 3>(idx::BA, idx::BA)
        .copy_from(&sigma_b);
    p.fixed_view_mut::<3, 3>(idx::BG, idx::BG)
        .copy_from(&sq(&sigma.gyro_bias));
    if D > idx::SA {
        p.fixed_view_mut::<3, 3>(idx::SG, idx::SG)
            .copy_from(&sq(&sigma.gyro_scale));
        p.fixed_view_mut::<3, 3>(idx::SA, idx::SA)
            .copy_from(&sq(&sigma.accel_scale));
    }
    p
}

/// Sets the heading of a filter's state to `yaw` (rad) with 1σ `sigma`:
/// the attitude turns about the nav frame's down axis by
/// `δ = yaw − yaw_est`, the attitude error's horizontal part turns with it
/// (`ψ' = R_z(δ) ψ`, the same rotation of its rows and columns in `P`), and
/// the heading error gets variance `σ²` and no correlation with the rest.
/// Returns the new state and covariance and `δ`.
#[must_use]
pub fn reset_heading<const D: usize>(
    x: &crate::InsState,
    p: &sins_ukf::Cov<D>,
    yaw: f64,
    sigma: f64,
) -> (crate::InsState, sins_ukf::Cov<D>, f64) {
    use crate::state::idx;
    use nalgebra::{Matrix3, UnitQuaternion};
    let e = x.nav.euler();
    let d = (yaw - e.yaw + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
        - std::f64::consts::PI;
    let r = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), d);
    let mut y = *x;
    y.nav.att = r * x.nav.att;
    let rm: Matrix3<f64> = r.to_rotation_matrix().into_inner();
    let mut t = sins_ukf::Cov::<D>::identity();
    t.fixed_view_mut::<3, 3>(idx::PSI, idx::PSI).copy_from(&rm);
    let mut q = t * p * t.transpose();
    let k = idx::PSI + 2;
    for i in 0..D {
        q[(i, k)] = 0.0;
        q[(k, i)] = 0.0;
    }
    q[(k, k)] = sigma * sigma;
    (y, q, d)
}
