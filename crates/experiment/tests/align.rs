//! Static alignment (`sins align`) on the Earth simulator and on the real
//! drive: levelling error ≈ accelerometer bias / g, gyrocompass heading
//! error ≈ gyro bias / (Ω cos φ), both within the predicted σ over a Monte
//! Carlo of turn-on biases; a MEMS heading refused with its reason.

use std::io::Cursor;
use std::path::{Path, PathBuf};

use sins_experiment::Scenario;
use sins_experiment::files::earth::simulate;
use sins_experiment::realdata::align::{
    AlignRequest, align, align_records, mount_from_rpy_deg, preset,
};
use sins_logs::imu::ImuReader;

/// A standing IMU at 40° N, tilted and heading 30°; a sensor that can
/// gyrocompass: turn-on gyro bias 0.0002 °/s (0.7 °/h), accelerometer bias
/// 0.5 mg, little noise.
const STATIC: &str = r#"
name = "static"
dt_s = 0.01
duration_s = 60.0
seed = 11
[earth]
model = "wgs84"
[motion]
lat_deg = 40.0
lon_deg = 10.0
h_m = 100.0
roll_deg = 2.0
pitch_deg = -1.0
yaw_deg = 30.0
start_gps_s = 1436038458.5
segments = [{ duration_s = 60.0 }]
[sensor]
preset = "ideal"
errors = "all"
gyro = { noise_density_dps_rthz = 0.0001, bias_sigma_dps = 0.0002 }
accel = { noise_density_mg_rthz = 0.02, bias_sigma_mg = 0.5 }
[filter]
kind = "none"
"#;

/// One column of the first data row of a CSV text.
fn first(text: &str, name: &str) -> f64 {
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let row: Vec<&str> = lines.next().unwrap().split(',').collect();
    let k = head
        .iter()
        .position(|h| *h == name)
        .unwrap_or_else(|| panic!("{name}"));
    row[k].parse().unwrap()
}

fn wrap(a: f64) -> f64 {
    (a + 180.0).rem_euclid(360.0) - 180.0
}

#[test]
fn levelling_and_gyrocompass_errors_follow_the_biases_within_their_sigma() {
    let sc = Scenario::from_text(STATIC, Path::new("static.toml")).unwrap();
    let earth = sc.earth().unwrap();
    let model = sc.sensor().clone();
    let (lat, g) = (
        40f64.to_radians(),
        sins_earth::Site::new(40f64.to_radians(), 100.0).gravity,
    );
    let omega_h = sins_earth::wgs84::OMEGA_IE * lat.cos();
    let req = AlignRequest {
        imu: Path::new("imu.csv"),
        timetag: None,
        lat,
        lon: 10f64.to_radians(),
        h: 100.0,
        from: None,
        to: None,
        mount: mount_from_rpy_deg([0.0; 3]),
        sensor: &model,
        sensor_name: "static's sensor",
        max_yaw_sigma: 5f64.to_radians(),
    };
    let n = 60;
    let (mut yaw_err, mut roll_err) = (Vec::new(), Vec::new());
    let mut sigma = (0.0, 0.0);
    for k in 0..n {
        let files = simulate(&sc, earth, 11, k);
        let records: Vec<_> =
            ImuReader::new(Cursor::new(files.imu.as_bytes()), Path::new("imu.csv"))
                .unwrap()
                .collect::<Result<_, _>>()
                .unwrap();
        let a = align_records(&records, sins_logs::imu::ImuKind::Rates, &req).unwrap();
        assert_eq!(a.method, "levelling + gyrocompass", "{a:?}");
        sigma = (a.roll_sigma_deg, a.yaw_sigma_deg);
        let t = &files.truth;
        let (bax, bay) = (first(t, "bax"), first(t, "bay"));
        let (bwx, bwy, bwz) = (first(t, "bwx"), first(t, "bwy"), first(t, "bwz"));
        // Levelling: δroll ≈ −b_ay / g, δpitch ≈ b_ax / g when level; at this
        // tilt the first-order terms of roll = atan2(−f_y, −f_z) and pitch =
        // atan2(f_x, √(f_y² + f_z²)) in the bias b, with f = C_n^b [0, 0, −g].
        let (roll0, pitch0) = (
            first(t, "roll_deg").to_radians(),
            first(t, "pitch_deg").to_radians(),
        );
        let f = nalgebra::Vector3::new(
            g * pitch0.sin(),
            -g * roll0.sin() * pitch0.cos(),
            -g * roll0.cos() * pitch0.cos(),
        );
        let b = nalgebra::Vector3::new(bax, bay, first(t, "baz"));
        let rho = f.y.hypot(f.z);
        let p_roll = ((f.z * b.y - f.y * b.z) / (rho * rho)).to_degrees();
        let d_rho = (f.y * b.y + f.z * b.z) / rho;
        let p_pitch = ((rho * b.x - f.x * d_rho) / (f.x * f.x + rho * rho)).to_degrees();
        let d_roll = a.roll_deg - first(t, "roll_deg");
        let d_pitch = a.pitch_deg - first(t, "pitch_deg");
        if k == 0 {
            eprintln!(
                "level ≈ bias/g: {:.5}° vs −b_ay/g {:.5}°",
                d_roll,
                (-bay / g).to_degrees()
            );
        }
        // What is left is the noise averaged over 60 s: 0.02 mg/√Hz / √60 s
        // is a tilt of 1.5e-4° (1σ); 4σ, and 2 % for the second-order terms.
        let noise = 4.0 * (0.02e-3 / 60f64.sqrt()).to_degrees();
        assert!(
            (d_roll - p_roll).abs() < 0.02 * p_roll.abs() + noise,
            "{k}: {d_roll} vs {p_roll}"
        );
        assert!(
            (d_pitch - p_pitch).abs() < 0.02 * p_pitch.abs() + noise,
            "{k}: {d_pitch} vs {p_pitch}"
        );
        // Gyrocompass: δψ ≈ −(b_y cos ψ + b_x sin ψ) / (Ω cos φ), with the
        // bias levelled (the tilt is 2°: taken as level here).
        let psi = first(t, "yaw_deg").to_radians();
        let p_yaw = (-(bwy * psi.cos() + bwx * psi.sin()) / omega_h).to_degrees();
        let d_yaw = wrap(a.yaw_deg.unwrap() - first(t, "yaw_deg"));
        let _ = bwz;
        // The noise over 60 s (0.0001 °/s/√Hz → 0.2°) and the tilt's share.
        assert!(
            (d_yaw - p_yaw).abs() < 0.1 * p_yaw.abs() + 0.8,
            "{k}: {d_yaw} vs {p_yaw}"
        );
        yaw_err.push(d_yaw);
        roll_err.push(d_roll);
    }
    // Over the Monte Carlo, the errors spread as the predicted σ says: the
    // sample σ of n draws is within ±3.5/√(2n) (relative) of the true σ.
    let sd = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
    let tol = 3.5 / (2.0 * n as f64).sqrt();
    let (r, y) = (sd(&roll_err) / sigma.0, sd(&yaw_err) / sigma.1);
    eprintln!(
        "{n} realisations: roll error rms {:.4}° (predicted σ {:.4}°), heading error rms {:.3}° \
         (predicted σ {:.3}°)",
        sd(&roll_err),
        sigma.0,
        sd(&yaw_err),
        sigma.1
    );
    assert!((1.0 - tol..1.0 + tol).contains(&r), "roll: {r}");
    assert!((1.0 - tol..1.0 + tol).contains(&y), "heading: {y}");
}

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/drive_0708")
        .join(name)
}

#[test]
fn the_drives_mems_imu_levels_but_cannot_gyrocompass() {
    let model = preset("adis16488").unwrap();
    let (csv, tag) = (data("imu_1934.csv"), data("imu_1934.csv.tag"));
    let req = AlignRequest {
        imu: &csv,
        timetag: Some(&tag),
        lat: 40.0966f64.to_radians(),
        lon: (-105.1474f64).to_radians(),
        h: 1601.5,
        from: Some(0.0),
        to: Some(30.0),
        mount: mount_from_rpy_deg([-179.3639, 6.7603, -174.6124]),
        sensor: &model,
        sensor_name: "adis16488",
        max_yaw_sigma: 5f64.to_radians(),
    };
    let a = align(&req).unwrap();
    // The same levelling as the aided run's start (roll −1.17°, pitch ≈ 0).
    assert!((a.roll_deg + 1.17).abs() < 0.05, "{}", a.roll_deg);
    assert!(a.pitch_deg.abs() < 0.1, "{}", a.pitch_deg);
    assert!(a.yaw_deg.is_none());
    let why = a.heading_refused.as_deref().unwrap();
    assert!(
        why.contains("GNSS course") && why.contains("limit 5.0°"),
        "{why}"
    );
    assert!(a.warnings.is_empty(), "{:?}", a.warnings);
    // A window while driving is flagged as not static.
    let moving = align(&AlignRequest {
        from: Some(100.0),
        to: Some(130.0),
        ..req
    })
    .unwrap();
    assert!(
        moving
            .warnings
            .iter()
            .any(|w| w.contains("does not look static"))
    );
    // Bad windows are errors that say why.
    let e = align(&AlignRequest {
        from: Some(30.0),
        to: Some(10.0),
        ..req
    })
    .unwrap_err()
    .to_string();
    assert!(e.contains("is not before"), "{e}");
    let e = align(&AlignRequest {
        from: Some(1000.0),
        to: Some(1010.0),
        ..req
    })
    .unwrap_err()
    .to_string();
    assert!(e.contains("no sample inside the window"), "{e}");
    assert!(preset("nope").unwrap_err().contains("known:"));
}
