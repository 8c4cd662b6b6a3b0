//! A GNSS velocity that refers to an earlier time, after a position update
//! that corrected the velocity: the latency shift must be the propagation's
//! alone, not that correction counted again.

use nalgebra::{Matrix3, Vector3};
use sins_aided::gnss::{antenna_position, antenna_velocity};
use sins_aided::{ImuNoise, InsState, Navigator, TriadNoise, initial_covariance};
use sins_earth::Geodetic;
use sins_strapdown::mechanization::wgs84::Mechanization;
use sins_strapdown::trajectory::earth::{EarthTruth, MotionStart, Profile, ProfileSegment};
use sins_ukf::Ekf;

/// What the filter assumes of the IMU: a MEMS grade.
fn mems() -> ImuNoise {
    let triad = |density: f64, bias: f64| TriadNoise {
        density: Vector3::repeat(density),
        bias_markov: Some((Vector3::repeat(bias), 300.0)),
        bias_walk: Vector3::zeros(),
        bias_sigma: Vector3::repeat(10.0 * bias),
        scale_sigma: Vector3::repeat(1e-3),
    };
    ImuNoise {
        gyro: triad(1e-4, 1e-5),
        accel: triad(1e-3, 1e-3),
    }
}

/// The EKF after 10 s of free inertial navigation from a 0.6 m/s velocity
/// error on a straight, steady drive, then one GNSS epoch: the exact
/// antenna position, then the exact antenna velocity given as referring to
/// `latency` s before the epoch. Returns the velocity the position update
/// left and the velocity at the end, both less the truth.
fn epoch_after_coasting(latency: f64) -> (Vector3<f64>, Vector3<f64>) {
    let profile = Profile::new(vec![ProfileSegment {
        duration: 30.0,
        accel_body: Vector3::zeros(),
        euler_rate: Vector3::zeros(),
        oscillation: None,
    }])
    .unwrap();
    let start = MotionStart {
        pos: Geodetic::from_degrees(40.0, -105.0, 1600.0),
        velocity_body: Vector3::new(10.0, 0.0, 0.0),
        roll_pitch_yaw: Vector3::new(0.0, 0.0, 0.7),
    };
    let mut truth = EarthTruth::new(&profile, &start);
    let noise = mems();
    let lever = Vector3::new(0.0, -0.05, -0.65);
    let dt = 0.01;
    let p0 = initial_covariance::<15>(
        &Vector3::repeat(0.1),
        &Vector3::repeat(1.0),
        &Vector3::repeat(0.01),
        &noise,
    );
    let mut x0 = InsState::new(truth.sample().nav);
    x0.nav.vel += Vector3::new(0.5, -0.3, 0.0);
    let mut nav = Navigator::new(
        Ekf::new(x0, p0).unwrap(),
        Mechanization::default(),
        noise,
        lever,
        0.0,
        dt,
    );
    for k in 1..=1000 {
        let inc = truth.advance_to(f64::from(k) * dt);
        nav.propagate(&inc).unwrap();
    }
    let now = truth.sample();
    let s = InsState::new(now.nav);
    let pos_cov = Matrix3::identity() * 1e-4;
    nav.position(&antenna_position(&s, &lever), &pos_cov, f64::INFINITY)
        .unwrap();
    let after_position = nav.state().nav.vel - now.nav.vel;
    // The truth moves steadily: its velocity `latency` s earlier is now's.
    let vel = antenna_velocity(&s, &lever, &now.w_ib);
    nav.velocity(&vel, &(Matrix3::identity() * 1e-4), f64::INFINITY, latency)
        .unwrap();
    (after_position, nav.filter().state().nav.vel - now.nav.vel)
}

#[test]
fn a_late_velocity_does_not_count_the_position_updates_correction_again() {
    let (moved, at_once) = epoch_after_coasting(0.0);
    let (moved_late, late) = epoch_after_coasting(0.125);
    assert_eq!(moved, moved_late);
    // The position update corrected the velocity by a good part of the
    // 0.6 m/s error: what the shift must not take in.
    let corrected = (Vector3::new(0.5, -0.3, 0.0) - moved).norm();
    assert!(
        corrected > 0.2,
        "the position update moved v by {corrected}"
    );
    // On a steady drive the estimated velocity barely changes over 0.125 s,
    // so the late velocity corrects as the immediate one does; counting the
    // correction again would leave about `corrected` in the difference.
    assert!(
        (late - at_once).norm() < 0.01,
        "late {late:?} against at once {at_once:?} (position update moved v by {corrected})"
    );
    assert!(late.norm() < 0.05, "{late:?}");
}

#[test]
fn a_late_velocity_right_after_the_start_refers_to_the_start() {
    let noise = mems();
    let x0 = InsState::new(sins_strapdown::mechanization::wgs84::EarthNav {
        pos: Geodetic::from_degrees(40.0, -105.0, 1600.0),
        vel: Vector3::new(3.0, 4.0, 0.0),
        att: nalgebra::UnitQuaternion::identity(),
    });
    let p0 = initial_covariance::<15>(
        &Vector3::repeat(0.1),
        &Vector3::repeat(1.0),
        &Vector3::repeat(0.01),
        &noise,
    );
    let nav = Navigator::new(
        Ekf::new(x0, p0).unwrap(),
        Mechanization::default(),
        noise,
        Vector3::zeros(),
        10.0,
        0.01,
    );
    // Nothing propagated yet: any earlier time is the start's velocity.
    assert_eq!(nav.velocity_at(9.875), Some(x0.nav.vel));
    assert_eq!(nav.velocity_at(10.0), Some(x0.nav.vel));
}
