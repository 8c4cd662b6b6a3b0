//! The readers on the real drive of `data/drive_0708`.

use std::path::PathBuf;

use sins_logs::rtklib::{self, Quality};
use sins_logs::timetag;

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/drive_0708")
        .join(name)
}

#[test]
fn the_rtklib_solution_of_the_drive() {
    let v = rtklib::read(&data("gnss_1934_sf.pos")).unwrap();
    assert_eq!(v.len(), 2197);
    assert_eq!(v.iter().filter(|r| r.quality == Quality::Fix).count(), 2189);
    assert_eq!(v.iter().filter(|r| r.quality == Quality::Float).count(), 8);
    // 2025-07-08 19:34:18.499 GPST = week 2374, 243258.499 s of week.
    assert!((v[0].t - (2374.0 * 604_800.0 + 243_258.499)).abs() < 1e-6);
    assert!((v[0].pos.lat_deg() - 40.096_626_8).abs() < 1e-12);
    assert!((v[0].pos.h - 1601.474).abs() < 1e-9);
    // North-east-up velocity becomes NED.
    let (vel, cov) = v[0].vel.unwrap();
    assert_eq!((vel.x, vel.y, vel.z), (0.01, -0.002, -0.009));
    assert!((cov[(0, 0)] - 0.058_689_9f64.powi(2)).abs() < 1e-15);
    assert!((v[0].pos_cov[(2, 2)] - 1e-4).abs() < 1e-15);
    assert!(v.windows(2).all(|w| (w[1].t - w[0].t - 0.25).abs() < 1e-6));
}

#[test]
fn the_imu_log_with_its_timetag() {
    let (r, tag, repeated) = timetag::read(
        &data("imu_1934.csv"),
        &data("imu_1934.csv.tag"),
        timetag::Repeats::Keep,
    )
    .unwrap();
    // 1138 rows repeat the previous one exactly (a logger polling at
    // 100 Hz an IMU that makes 97.9 samples per second).
    assert_eq!(repeated, 1138);
    let (u, _, dropped) = timetag::read(
        &data("imu_1934.csv"),
        &data("imu_1934.csv.tag"),
        timetag::Repeats::Respace,
    )
    .unwrap();
    assert_eq!((u.len(), dropped), (54_858 - 1138, 1138));
    let steps: Vec<f64> = u.windows(2).map(|w| w[1].t - w[0].t).collect();
    let (lo, hi) = steps
        .iter()
        .fold((f64::MAX, 0.0_f64), |(a, b), s| (a.min(*s), b.max(*s)));
    assert!(
        hi - lo < 1e-9 && (lo - 548.731 / 53_719.0).abs() < 1e-9,
        "{lo} {hi}"
    );
    assert_eq!(r.len(), 54_858, "the first and last lines are skipped");
    assert!((tag.start_gps_s - (2374.0 * 604_800.0 + 243_261.854)).abs() < 1e-6);
    assert_eq!(tag.duration_s, 548.731);
    assert_eq!(r[0].t, 0.0);
    assert!((r.last().unwrap().t - tag.duration_s).abs() < 1e-12);
    // The first kept line: 0.116,0.031,0.985,-0.359,0.946,0.168,261916 (g, °/s).
    assert!((r[0].accel.z - 0.985 * 9.806_65).abs() < 1e-12);
    assert!((r[0].gyro.x - (-0.359f64).to_radians()).abs() < 1e-15);
    // At rest for the first 30 s: the mean specific force is about 1.013 g.
    let n = r.iter().take_while(|x| x.t < 30.0).count();
    let mean = r[..n].iter().map(|x| x.accel.norm()).sum::<f64>() / n as f64;
    assert!(
        (mean / 9.806_65 - 1.013).abs() < 1e-3,
        "{}",
        mean / 9.806_65
    );
    // A TIMETAG whose last record's tick is 0 covers no time.
    let mut bytes = std::fs::read(data("imu_1934.csv.tag")).unwrap();
    let n = bytes.len();
    bytes[n - 8..n - 4].copy_from_slice(&0u32.to_le_bytes());
    let bad = std::env::temp_dir().join(format!("sins-tick0-{}.tag", std::process::id()));
    std::fs::write(&bad, &bytes).unwrap();
    let e = timetag::read_tag(&bad).unwrap_err().to_string();
    let _ = std::fs::remove_file(&bad);
    assert!(e.contains("tick is 0"), "{e}");
}

#[test]
fn bad_pos_files_are_named() {
    use std::io::Cursor;
    use std::path::Path;
    let read = |t: &str| -> Result<Vec<rtklib::GnssRecord>, String> {
        rtklib::PosReader::new(Cursor::new(t.as_bytes().to_vec()), Path::new("x.pos"))
            .map_err(|e| e.to_string())?
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| e.to_string())
    };
    let head = "%  GPST  latitude(deg) longitude(deg) height(m) Q ns sdn(m) sde(m) sdu(m) sdne(m) sdeu(m) sdun(m) age(s) ratio\n";
    let row =
        |t: &str| format!("2025/07/08 {t} 40.0 -105.0 1600.0 1 20 0.01 0.01 0.02 0 0 0 0 0\n");
    let v = read(&format!("{head}{}{}", row("10:00:00.0"), row("10:00:01.0"))).unwrap();
    assert_eq!(v.len(), 2);
    assert!(v[0].vel.is_none());
    let e = read(&format!("{head}{}{}", row("10:00:01.0"), row("10:00:00.0"))).unwrap_err();
    assert!(
        e.contains("x.pos, line 3") && e.contains("goes back"),
        "{e}"
    );
    let e = read(&head.replace("GPST", "UTC")).unwrap_err();
    assert!(e.contains("GPST"), "{e}");
    let e = read("2025/07/08 10:00:00 1 2 3\n").unwrap_err();
    assert!(e.contains("not a .pos"), "{e}");
    let e = read(&format!(
        "{head}2025/07/08 10:00:00.0 40.0 -105.0 1600.0 9 20 0.01 0.01 0.02 0 0 0 0 0\n"
    ))
    .unwrap_err();
    assert!(e.contains("Q = 9"), "{e}");
    // Week and seconds instead of a date.
    let v = read(&format!(
        "{head}2374 243258.499 40.0 -105.0 1600.0 2 20 0.01 0.01 0.02 0 0 0 0 0\n"
    ))
    .unwrap();
    assert!((v[0].t - (2374.0 * 604_800.0 + 243_258.499)).abs() < 1e-6);
    assert_eq!(v[0].quality, Quality::Float);
    let e = read(&format!(
        "{head}2374 604800.0 40.0 -105.0 1600.0 2 20 0.01 0.01 0.02 0 0 0 0 0\n"
    ))
    .unwrap_err();
    assert!(e.contains("line 2") && e.contains("seconds of week"), "{e}");
    // An impossible date or time is refused on its own line, not rolled
    // over into a later epoch.
    let ok = row("10:00:00.0");
    for (bad, what) in [
        ("2025/07/08 19:43:99.499", "19:43:99.499"),
        ("2025/07/08 19:99:18.499", "19:99:18.499"),
        ("2025/07/08 24:00:00.000", "24:00:00.000"),
        ("2025/13/08 10:00:01.000", "2025/13/08"),
        ("2025/02/29 10:00:01.000", "2025/02/29"),
        ("1979/12/31 10:00:01.000", "1979/12/31"),
    ] {
        let line = format!("{bad} 40.0 -105.0 1600.0 1 20 0.01 0.01 0.02 0 0 0 0 0\n");
        let e = read(&format!("{head}{ok}{line}")).unwrap_err();
        assert!(e.contains("line 3") && e.contains(what), "{bad}: {e}");
    }
    // A leap day is a day.
    let leap = row("10:00:00.0").replace("2025/07/08", "2024/02/29");
    assert!(read(&format!("{head}{leap}")).is_ok());
    // A negative standard deviation (RTKLIB's signed fields are the
    // covariances, `sdne` … `sdun`, which may be negative).
    let e = read(&format!(
        "{head}2025/07/08 10:00:00.0 40.0 -105.0 1600.0 1 20 -0.5 0.01 0.02 0 0 0 0 0\n"
    ))
    .unwrap_err();
    assert!(
        e.contains("line 2") && e.contains("sdn") && e.contains("negative"),
        "{e}"
    );
    assert!(read(&format!(
        "{head}2025/07/08 10:00:00.0 40.0 -105.0 1600.0 1 20 0.5 0.01 0.02 -0.003 0.001 -0.002 0 0\n"
    ))
    .is_ok());
    let vhead = head.replace(
        "ratio\n",
        "ratio vn(m/s) ve(m/s) vu(m/s) sdvn sdve sdvu sdvne sdveu sdvun\n",
    );
    let vrow = |sdvn: &str| {
        format!(
            "2025/07/08 10:00:00.0 40.0 -105.0 1600.0 1 20 0.01 0.01 0.02 0 0 0 0 0 1 2 0 {sdvn} 0.01 0.01 0 0 0\n"
        )
    };
    assert!(
        read(&format!("{vhead}{}", vrow("0.01"))).unwrap()[0]
            .vel
            .is_some()
    );
    let e = read(&format!("{vhead}{}", vrow("-0.01"))).unwrap_err();
    assert!(e.contains("sdvn") && e.contains("negative"), "{e}");
    // A header that does not describe its data: velocities it does not
    // name would be dropped unseen, a column it leaves out shifts the rest.
    let e = read(&format!("{head}{}", vrow("0.01"))).unwrap_err();
    assert!(
        e.contains("line 2") && e.contains("24 fields") && e.contains("header (line 1) names 15"),
        "{e}"
    );
    let e = read(&format!(
        "{}{}",
        head.replace(" height(m)", ""),
        row("10:00:00.0")
    ))
    .unwrap_err();
    assert!(e.contains("15 fields") && e.contains("names 14"), "{e}");
}

#[test]
fn ecef_solutions_become_geodetic_and_ned() {
    use std::io::Cursor;
    use std::path::Path;
    let g = sins_earth::Geodetic::from_degrees(40.0966268, -105.1474483, 1601.474);
    let p = g.to_ecef();
    // σ 1 cm in x, 2 cm in y, 3 cm in z, no correlation; velocity along x.
    let text = format!(
        "%  GPST                  x-ecef(m)      y-ecef(m)      z-ecef(m)   Q  ns   sdx(m)   sdy(m)   sdz(m)  sdxy(m)  sdyz(m)  sdzx(m) age(s)  ratio\n\
         2025/07/08 19:34:18.499 {:.4} {:.4} {:.4} 1 21 0.0100 0.0200 0.0300 0.0000 0.0000 0.0000 0.00 0.0\n",
        p.x, p.y, p.z
    );
    let v = rtklib::PosReader::new(Cursor::new(text.into_bytes()), Path::new("e.pos"))
        .unwrap()
        .collect::<Result<Vec<_>, _>>()
        .unwrap();
    let r = &v[0];
    // Back to the geodetic position within the file's 0.1 mm.
    assert!(
        g.ned_to(&r.pos).norm() < 1e-4,
        "{}",
        g.ned_to(&r.pos).norm()
    );
    // The covariance turned into NED keeps its trace (a rotation).
    let trace = r.pos_cov.trace();
    assert!((trace - (1e-4 + 4e-4 + 9e-4)).abs() < 1e-12, "{trace}");
    // The down axis of NED is minus the up of ECEF at this latitude:
    // var(down) = sum of var(axis) · (axis · down)².
    let c = g.ned_from_ecef();
    let down = c.row(2);
    let expected = 1e-4 * down[0].powi(2) + 4e-4 * down[1].powi(2) + 9e-4 * down[2].powi(2);
    assert!((r.pos_cov[(2, 2)] - expected).abs() < 1e-12);
}

#[test]
fn any_gnss_log_is_recognised_by_content() {
    use sins_logs::gnss::{self, GnssFormat, TimeBase};
    let dir = std::env::temp_dir().join(format!("sins-gnss-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let write = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    // The drive's own solution.
    let log = gnss::read(&data("gnss_1934_sf.pos")).unwrap();
    assert_eq!(
        (log.format, log.base, log.records.len()),
        (GnssFormat::Rtklib, TimeBase::Gps, 2197)
    );
    // The same behind a byte-order mark (a file saved by an editor).
    let bom = write(
        "bom.pos",
        &format!(
            "\u{feff}{}",
            std::fs::read_to_string(data("gnss_1934_sf.pos")).unwrap()
        ),
    );
    let again = gnss::read(&bom).unwrap();
    assert_eq!(again.format, GnssFormat::Rtklib);
    assert_eq!(again.records, log.records);
    // KF-GINS: seconds of week, lat, lon, h, σN σE σD (and optionally velocity).
    let kf = write(
        "gnss.txt",
        "356400.000 30.4447873 114.4718169 20.899 0.005 0.004 0.008\n356401.000 30.4447880 114.4718170 20.901 0.005 0.004 0.008\n",
    );
    let log = gnss::read(&kf).unwrap();
    assert_eq!(
        (log.format, log.base),
        (GnssFormat::KfGins, TimeBase::WeekSeconds)
    );
    assert!(log.records[0].vel.is_none());
    assert!((log.records[1].pos_cov[(2, 2)] - 6.4e-5).abs() < 1e-15);
    let kf13 = write(
        "gnss13.txt",
        "356400.0 30.4 114.4 20.9 0.005 0.004 0.008 1.0 2.0 -0.1 0.02 0.02 0.03\n",
    );
    let v = gnss::read(&kf13).unwrap().records[0].vel.unwrap();
    assert_eq!((v.0.x, v.0.y, v.0.z), (1.0, 2.0, -0.1));
    // The project's gnss.csv.
    let csv = write(
        "gnss.csv",
        "t,t_gps_s,lat_deg,lon_deg,h_m,vn_mps,ve_mps,vd_mps,sn_m,se_m,sd_m,svn_mps,sve_mps,svd_mps\n0,100,45,7,200,1,0,0,0.1,0.1,0.2,0.05,0.05,0.05\n",
    );
    let log = gnss::read(&csv).unwrap();
    assert_eq!((log.format, log.records[0].t), (GnssFormat::Csv, 100.0));
    // Bad input is named by file and line.
    let bad = write("bad.txt", "356400.0 30.4 114.4 20.9 -0.005 0.004 0.008\n");
    let e = gnss::read(&bad).unwrap_err().to_string();
    assert!(
        e.contains("bad.txt, line 1") && e.contains("negative"),
        "{e}"
    );
    let back = write(
        "back.txt",
        "356401.0 30.4 114.4 20.9 0.005 0.004 0.008\n356400.0 30.4 114.4 20.9 0.005 0.004 0.008\n",
    );
    let e = gnss::read(&back).unwrap_err().to_string();
    assert!(
        e.contains("back.txt, line 2") && e.contains("goes back"),
        "{e}"
    );
    let other = write("other.txt", "hello world\n");
    let e = gnss::read(&other).unwrap_err().to_string();
    assert!(e.contains("not a GNSS log"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}
