//! The readers on good and bad input: every problem named with its file
//! and line.

use std::io::Cursor;
use std::path::Path;

use sins_logs::imu::{self, ImuFormat, ImuKind, ImuReader};
use sins_logs::truth::{TruthFormat, TruthReader};

fn imu_all(text: &str) -> Result<(ImuFormat, Vec<imu::ImuRecord>), String> {
    let r = ImuReader::new(Cursor::new(text.as_bytes().to_vec()), Path::new("imu.csv"))
        .map_err(|e| e.to_string())?;
    let f = r.format();
    let v = r
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| e.to_string())?;
    Ok((f, v))
}

#[test]
fn rates_and_increments_csv_with_columns_in_any_order() {
    let (f, v) =
        imu_all("t,fx,fy,fz,wx,wy,wz\n0.01,1,2,-9.8,0.1,0.2,0.3\n0.02,1,2,-9.8,0.1,0.2,0.3\n")
            .unwrap();
    assert_eq!(f, ImuFormat::Csv(ImuKind::Rates));
    assert_eq!((v[0].accel.z, v[0].gyro.x), (-9.8, 0.1));
    // Increments, reordered, with an extra column and CRLF line ends.
    let (f, v) =
        imu_all("extra,dvx,dvy,dvz,t,dthx,dthy,dthz\r\n7,0.1,0.2,0.3,5.0,1e-3,2e-3,3e-3\r\n")
            .unwrap();
    assert_eq!(f, ImuFormat::Csv(ImuKind::Increments));
    assert_eq!((v[0].t, v[0].accel.y, v[0].gyro.z), (5.0, 0.2, 3e-3));
}

#[test]
fn kf_gins_text_is_recognised_by_content() {
    let (f, v) = imu_all("# a comment\n456300.005 1e-5 2e-5 3e-5 0.001 0.002 -0.049\n456300.010 1e-5 2e-5 3e-5 0.001 0.002 -0.049\n").unwrap();
    assert_eq!(f, ImuFormat::KfGins);
    assert_eq!(f.kind(), ImuKind::Increments);
    assert_eq!(
        (v[1].t, v[1].gyro.x, v[1].accel.z),
        (456300.010, 1e-5, -0.049)
    );
}

#[test]
fn bad_imu_input_is_named_by_file_and_line() {
    let head = "t,fx,fy,fz,wx,wy,wz\n";
    let row = |t: &str| format!("{t},0,0,-9.8,0,0,0\n");
    let e = imu_all(&format!("{head}{}{}", row("1.0"), row("1.0"))).unwrap_err();
    assert!(
        e.contains("imu.csv, line 3") && e.contains("repeats"),
        "{e}"
    );
    let e = imu_all(&format!("{head}{}{}", row("1.0"), row("0.9"))).unwrap_err();
    assert!(e.contains("line 3") && e.contains("goes back"), "{e}");
    let e = imu_all(&format!("{head}1.0,0,NaN,-9.8,0,0,0\n")).unwrap_err();
    assert!(
        e.contains("line 2") && e.contains("`fy`") && e.contains("not finite"),
        "{e}"
    );
    let e = imu_all(&format!("{head}1.0,0,x,-9.8,0,0,0\n")).unwrap_err();
    assert!(e.contains("`x` is not a number"), "{e}");
    // A file cut in the middle of its last number.
    let e = imu_all(&format!("{head}{}2.0,0,0,-9.8,0,0,0.0", row("1.0"))).unwrap_err();
    assert!(e.contains("line 3") && e.contains("cut short"), "{e}");
    let e = imu_all(&format!("{head}1.0,0,0\n")).unwrap_err();
    assert!(e.contains("3 values, 7 expected"), "{e}");
    let e = imu_all("t,ax,ay,az,gx,gy,gz\n").unwrap_err();
    assert!(e.contains("not an IMU header"), "{e}");
    let e = imu_all("").unwrap_err();
    assert!(e.contains("empty"), "{e}");
    let e = imu_all("1 2 3\n").unwrap_err();
    assert!(e.contains("not an IMU log"), "{e}");
    let e = imu_all(&format!("{}\n", "9".repeat(70_000))).unwrap_err();
    assert!(e.contains("longer than"), "{e}");
    // A column named twice, or both sets of columns: which one holds the
    // data is not guessed.
    let e = imu_all("fx,t,fx,fy,fz,wx,wy,wz\n0,1.0,0,0,-9.8,0,0,0\n").unwrap_err();
    assert!(
        e.contains("line 1") && e.contains("`fx` twice (columns 1 and 3)"),
        "{e}"
    );
    let e = imu_all("t,fx,fy,fz,wx,wy,wz,dthx,dthy,dthz,dvx,dvy,dvz\n").unwrap_err();
    assert!(e.contains("both the rate columns"), "{e}");
    let table = sins_logs::table::Table::parse("t,x,x\n1,2,3\n", Path::new("a.csv")).unwrap_err();
    assert!(table.to_string().contains("`x` twice"), "{table}");
    // A file without a header line (a KF-GINS text, a raw logger CSV).
    for text in [
        "1.0 2 3\n1.1 2 3\n",
        "0.1,0.2,9.8,1,2,3,10\n0.1,0.2,9.8,1,2,3,20\n",
    ] {
        let e = sins_logs::table::Table::parse(text, Path::new("a.csv")).unwrap_err();
        assert!(e.to_string().contains("not a header"), "{e}");
    }
}

#[test]
fn whole_log_checks_find_g_units_and_gaps() {
    let mut text = String::from("t,fx,fy,fz,wx,wy,wz\n");
    for k in 1..=300 {
        let t = if k > 150 {
            k as f64 * 0.01 + 0.5
        } else {
            k as f64 * 0.01
        };
        text.push_str(&format!("{t},0.01,0.0,-1.0,0,0,0\n"));
    }
    let (f, v) = imu_all(&text).unwrap();
    let e = imu::check(&v, f.kind(), Path::new("imu.csv"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("look like g") && e.contains("9.80665"), "{e}");
    let si = text.replace(",-1.0,", ",-9.80665,");
    let (f, v) = imu_all(&si).unwrap();
    let c = imu::check(&v, f.kind(), Path::new("imu.csv")).unwrap();
    assert!((c.dt - 0.01).abs() < 1e-12);
    assert_eq!(c.gaps.len(), 1);
    assert_eq!(c.gaps[0].0, 150);
    assert!(c.warnings[0].contains("1 gap"), "{:?}", c.warnings);
}

fn truth_all(text: &str) -> Result<(TruthFormat, Vec<sins_logs::truth::TruthRecord>), String> {
    let r = TruthReader::new(
        Cursor::new(text.as_bytes().to_vec()),
        Path::new("truth.txt"),
    )
    .map_err(|e| e.to_string())?;
    let f = r.format();
    let v = r
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| e.to_string())?;
    Ok((f, v))
}

#[test]
fn truth_csv_and_kf_gins_truth() {
    let h = "t,lat_deg,lon_deg,h_m,vn_mps,ve_mps,vd_mps,roll_deg,pitch_deg,yaw_deg\n";
    let (f, v) = truth_all(&format!("{h}0,45,7,100,1,2,3,10,20,30\n")).unwrap();
    assert_eq!(f, TruthFormat::Csv);
    assert_eq!(v[0].t_gps_s, None);
    assert!(
        (v[0].pos.lat_deg() - 45.0).abs() < 1e-13
            && (v[0].roll_pitch_yaw.z.to_degrees() - 30.0).abs() < 1e-12
    );
    let (_, v) = truth_all("t,t_gps_s,lat_deg,lon_deg,h_m,vn_mps,ve_mps,vd_mps,roll_deg,pitch_deg,yaw_deg\n1,1.4e9,45,7,100,1,2,3,10,20,30\n").unwrap();
    assert_eq!(v[0].t_gps_s, Some(1.4e9));
    let (f, v) = truth_all("2017 456300.0 30.4 114.3 20.0 0.1 0.2 0.0 1.0 2.0 3.0\n").unwrap();
    assert_eq!(f, TruthFormat::KfGins);
    assert_eq!(v[0].t, 456300.0);
    assert_eq!(v[0].t_gps_s, Some(2017.0 * 604_800.0 + 456300.0));
    let e = truth_all("t,lat_deg,lon_deg\n").unwrap_err();
    assert!(e.contains("missing") && e.contains("h_m"), "{e}");
    let e = truth_all(&format!("{h}0,145,7,100,1,2,3,10,20,30\n")).unwrap_err();
    assert!(e.contains("line 2") && e.contains("latitude"), "{e}");
}

#[cfg(unix)]
#[test]
fn write_file_never_writes_through_a_planted_link_and_leaves_no_temporary() {
    use sins_logs::csv::write_file;
    let d = std::env::temp_dir().join(format!("sins-write-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let victim = d.join("victim.txt");
    std::fs::write(&victim, "precious").unwrap();
    // A link at the name the old writer used (`.<name>.tmp<pid>`).
    let planted = d.join(format!(".out.csv.tmp{}", std::process::id()));
    std::os::unix::fs::symlink(&victim, &planted).unwrap();
    let out = d.join("out.csv");
    write_file(&out, b"new\n").unwrap();
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "new\n");
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
    // A failed rename (the target is a directory) keeps what was there and
    // leaves no temporary.
    let blocked = d.join("blocked");
    std::fs::create_dir_all(blocked.join("inside")).unwrap();
    assert!(write_file(&blocked, b"x").is_err());
    assert!(blocked.join("inside").is_dir());
    let left: Vec<String> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn tables_stream_with_bounded_lines_and_refuse_a_cut_last_line() {
    use sins_logs::table::Table;
    let d = std::env::temp_dir().join(format!("sins-readers-{}-table", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    let p = d.join("t.csv");
    std::fs::write(&p, "# a comment\nt,a\n0,1\n1,2\n").unwrap();
    let t = Table::read(&p).unwrap();
    assert_eq!(t.columns(&["a"]).unwrap(), vec![vec![1.0], vec![2.0]]);
    // Cut in the middle of its last number ("2" of "25"): refused, not read as 2.
    std::fs::write(&p, "t,a\n0,1\n1,2").unwrap();
    let e = Table::read(&p).unwrap_err().to_string();
    assert!(e.contains("line 3") && e.contains("cut short"), "{e}");
    // One long line: refused after MAX_LINE bytes, not read whole.
    std::fs::write(&p, vec![b'1'; sins_logs::MAX_LINE + 10]).unwrap();
    let e = Table::read(&p).unwrap_err().to_string();
    assert!(e.contains("line 1") && e.contains("longer than"), "{e}");
    #[cfg(unix)]
    {
        let e = Table::read(Path::new("/dev/zero")).unwrap_err().to_string();
        assert!(e.contains("longer than"), "{e}");
    }
}

/// What spreadsheets and other tools write reads as the plain CSV does: a
/// byte-order mark, quoted names and numbers, `;` or tab delimiters,
/// comment lines — the same records, bit for bit.
#[test]
fn spreadsheet_csv_reads_like_the_plain_one() {
    let plain = "t,fx,fy,fz,wx,wy,wz\n0.01,1,2,-9.8,0.1,0.2,0.3\n0.02,1.5,2,-9.8,0.1,0.2,-0.3\n";
    let (f0, v0) = imu_all(plain).unwrap();
    for text in [
        format!("\u{feff}{plain}"),
        "\"t\",\"fx\",\"fy\",\"fz\",\"wx\",\"wy\",\"wz\"\n\"0.01\",1,2,-9.8,0.1,0.2,0.3\n# a comment\n0.02,\"1.5\",2,-9.8,0.1,0.2,-0.3\n".to_owned(),
        plain.replace(',', ";"),
        format!("\u{feff}{}", plain.replace(',', "\t")),
        "t ; fx ; fy ; fz ; wx ; wy ; wz\r\n0.01;1;2;-9.8;0.1;0.2;0.3\r\n% another comment\r\n0.02;1.5;2;-9.8;0.1;0.2;-0.3\r\n".to_owned(),
    ] {
        let (f, v) = imu_all(&text).unwrap_or_else(|e| panic!("{text:?}: {e}"));
        assert_eq!((f, &v), (f0, &v0), "{text:?}");
    }
    // A quoted field may hold the delimiter: it is one (non-numeric) field.
    let e = imu_all("t,fx,fy,fz,wx,wy,wz\n0.01,\"1,5\",2,-9.8,0.1,0.2,0.3\n").unwrap_err();
    assert!(
        e.contains("line 2") && e.contains("`fx`") && e.contains("`1,5`"),
        "{e}"
    );
    // A tab-separated line of numbers is KF-GINS text, not a CSV header,
    // and so is one with tabs and spaces mixed.
    for line in [
        "456300.005\t1e-5\t2e-5\t3e-5\t0.001\t0.002\t-0.049\n",
        "456300.005\t1e-5 2e-5\t3e-5  0.001\t0.002 -0.049\n",
    ] {
        let (f, _) = imu_all(line).unwrap_or_else(|e| panic!("{line:?}: {e}"));
        assert_eq!(f, ImuFormat::KfGins, "{line:?}");
    }
    // Quotes after spaces are still quotes; a field that is not a quoted
    // value as a whole (`"1.5"e3`), or a stray carriage return inside a
    // line, is refused, not read as something else.
    let (_, v) = imu_all(
        &plain
            .replace(',', ", ")
            .replacen("t, fx", "\"t\", \"fx\"", 1),
    )
    .unwrap();
    assert_eq!(v, v0);
    for (bad, what) in [
        ("0.01,\"1\"e3,2,-9.8,0.1,0.2,0.3\n", "`\"1\"e3`"),
        ("0.01,1,2\r5,-9.8,0.1,0.2,0.3\n", "`fy`"),
    ] {
        let e = imu_all(&format!("t,fx,fy,fz,wx,wy,wz\n{bad}")).unwrap_err();
        assert!(e.contains("line 2") && e.contains(what), "{bad:?}: {e}");
    }
    // Truth files too.
    let truth = "t,lat_deg,lon_deg,h_m,vn_mps,ve_mps,vd_mps,roll_deg,pitch_deg,yaw_deg\n0,30,114,20,1,2,3,0.5,-0.5,90\n";
    let read = |text: &str| {
        TruthReader::new(
            Cursor::new(text.as_bytes().to_vec()),
            Path::new("truth.csv"),
        )
        .unwrap()
        .collect::<Result<Vec<_>, _>>()
        .unwrap()
    };
    assert_eq!(
        read(truth),
        read(&format!("\u{feff}{}", truth.replace(',', ";")))
    );
}
