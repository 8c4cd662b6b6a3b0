//! A loosely coupled GNSS/INS on a simulated two-minute drive: the
//! error-state EKF with 15 states through [`Navigator`], an IMU at 100 Hz
//! with constant biases, GNSS position and velocity at 1 Hz through a lever
//! arm, and a 20 s outage from 80 s — the drift at its last withheld epoch
//! (99 s) against the filter's own 3σ, and the gyro bias the filter learnt.
//! The IMU and the fixes carry no noise (only the biases), so the example
//! is deterministic; the filter still assumes a MEMS IMU's noise.
//!
//! ```sh
//! cargo run --release -p sins-aided --example gnss_outage
//! ```

use nalgebra::{Matrix3, Vector3};
use sins_aided::{ImuNoise, InsState, Navigator, TriadNoise, initial_covariance};
use sins_earth::Geodetic;
use sins_strapdown::mechanization::wgs84::{Increment, Mechanization};
use sins_strapdown::trajectory::earth::{EarthTruth, MotionStart, Profile, ProfileSegment};
use sins_ukf::Ekf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let profile = drive()?;
    let start = MotionStart {
        pos: Geodetic::from_degrees(40.0, -105.0, 1600.0),
        velocity_body: Vector3::new(5.0, 0.0, 0.0),
        roll_pitch_yaw: Vector3::new(0.0, 0.0, 0.5),
    };
    let mut truth = EarthTruth::new(&profile, &start);
    let noise = mems_noise();
    // The IMU's true biases (constant, for a deterministic example).
    let (bg, ba) = (
        Vector3::new(5e-5, -3e-5, 8e-5),
        Vector3::new(0.01, -0.02, 0.015),
    );
    let lever = Vector3::new(0.0, -0.05, -0.65);
    let dt = 0.01;
    let t0 = truth.sample();
    let p0 = initial_covariance::<15>(
        &Vector3::repeat(0.5),
        &Vector3::repeat(0.1),
        &Vector3::repeat(0.01),
        &noise,
    );
    let mut x0 = InsState::new(t0.nav);
    x0.nav.pos = x0.nav.pos.offset_ned(&Vector3::new(0.3, -0.2, 0.1));
    let mut nav = Navigator::new(
        Ekf::new(x0, p0)?,
        Mechanization::default(),
        noise,
        lever,
        0.0,
        dt,
    );
    let outage = 80.0..100.0;
    let pos_cov = Matrix3::from_diagonal(&Vector3::new(4e-4, 4e-4, 1.6e-3));
    let vel_cov = Matrix3::identity() * 9e-4;
    for k in 1..=12_000 {
        let t = f64::from(k) * dt;
        let inc = truth.advance_to(t);
        nav.propagate(&Increment {
            dtheta: inc.dtheta + bg * dt,
            dv: inc.dv + ba * dt,
            dt,
        })?;
        if k % 100 != 0 {
            continue;
        }
        let now = truth.sample();
        let s = InsState::new(now.nav);
        let error = now.nav.pos.ned_to(&nav.state().nav.pos);
        if outage.contains(&t) {
            if t + 1.0 >= outage.end {
                let p = nav.covariance();
                let sigma_h = (p[(0, 0)] + p[(1, 1)]).sqrt();
                println!(
                    "end of a {} s outage: horizontal error {:.2} m (the filter's 3σ {:.2} m)",
                    outage.end - outage.start,
                    error.xy().norm(),
                    3.0 * sigma_h
                );
            }
            continue;
        }
        let fix = sins_aided::gnss::antenna_position(&s, &lever);
        let vel = sins_aided::gnss::antenna_velocity(&s, &lever, &now.w_ib);
        nav.position(&fix, &pos_cov, f64::INFINITY)?;
        nav.velocity(&vel, &vel_cov, f64::INFINITY, 0.0)?;
    }
    let c = nav.counts();
    println!(
        "{} position and {} velocity updates; gyro bias estimated {:.2e} rad/s of {:.2e} \
         (error {:.1e})",
        c.position_used,
        c.velocity_used,
        nav.state().bg.norm(),
        bg.norm(),
        (nav.state().bg - bg).norm()
    );
    Ok(())
}

/// Straight runs and turns, 12 segments of 10 s.
fn drive() -> Result<Profile, Box<dyn std::error::Error>> {
    let segs = (0..12)
        .map(|i| ProfileSegment {
            duration: 10.0,
            accel_body: Vector3::new(if i % 4 == 0 { 0.8 } else { 0.0 }, 0.0, 0.0),
            euler_rate: Vector3::new(0.0, 0.0, if i % 4 == 2 { 0.15 } else { 0.0 }),
            oscillation: None,
        })
        .collect();
    Ok(Profile::new(segs)?)
}

/// What the filter assumes of the IMU (a MEMS grade): white noise per
/// √Hz, a first-order Markov bias, turn-on spreads.
fn mems_noise() -> ImuNoise {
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
