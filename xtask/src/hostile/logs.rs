//! Family 3: paper-mode, Earth-mode and the real drive's logs with
//! structured mutations, and valid variants that must be accepted.

use anyhow::Result;

use super::lab::Lab;
use super::mutate::{Rng, mutate};
use super::{Expect, Product, Setup, Trial, file, p};

pub(super) fn logs(lab: &mut Lab, cx: &Setup) -> Result<()> {
    let mut rng = Rng(2026);
    let per = if cx.quick { 20 } else { 120 };
    simulated(lab, cx, &mut rng, per)?;
    valid_variants(lab, cx)?;
    drive(lab, cx, &mut rng, per)?;
    Ok(())
}

/// `per` mutations of each simulated log (IMU and truth, both modes).
fn simulated(lab: &mut Lab, cx: &Setup, rng: &mut Rng, per: usize) -> Result<()> {
    let Setup {
        scratch,
        paper,
        earth,
        paper_logs,
        earth_logs,
        ..
    } = cx;
    let o = |n: &str| scratch.join(n);
    let paper_imu = std::fs::read(paper_logs.join("imu.csv"))?;
    let paper_truth = std::fs::read(paper_logs.join("truth.csv"))?;
    let earth_imu = std::fs::read(earth_logs.join("imu.csv"))?;
    let earth_truth = std::fs::read(earth_logs.join("truth.csv"))?;
    let free = file(
        scratch,
        "free.toml",
        format!("base = {:?}\n", earth.to_string_lossy()).as_bytes(),
    );
    type Case<'a> = (&'static str, &'a [u8], &'a [u8], bool);
    let cases: [Case; 4] = [
        ("paper imu", &paper_imu, &paper_truth, false),
        ("paper truth", &paper_truth, &paper_imu, true),
        ("earth imu", &earth_imu, &earth_truth, false),
        ("earth truth", &earth_truth, &earth_imu, true),
    ];
    for (name, target, other, is_truth) in cases {
        for i in 0..per {
            let (bytes, what) = mutate(target, rng);
            let (imu, truth) = if is_truth {
                (
                    file(scratch, "imu.csv", other),
                    file(scratch, "truth.csv", &bytes),
                )
            } else {
                (
                    file(scratch, "imu.csv", &bytes),
                    file(scratch, "truth.csv", other),
                )
            };
            let sc = if name.starts_with("paper") {
                paper
            } else {
                &free
            };
            let out = o("out");
            let mut t = Trial::new(
                "logs",
                format!("{name} #{i}: {what}"),
                vec![
                    "navigate".into(),
                    p(sc),
                    "--imu".into(),
                    p(&imu),
                    "--truth".into(),
                    p(&truth),
                    "--out".into(),
                    p(&out),
                ],
            );
            t.out = Some(out);
            t.product = Product::Nav;
            lab.trial(&t);
        }
    }
    Ok(())
}

/// Line ends, time stamps, separators and quoting a reader must accept.
fn valid_variants(lab: &mut Lab, cx: &Setup) -> Result<()> {
    let Setup {
        scratch,
        paper,
        paper_logs,
        ..
    } = cx;
    let o = |n: &str| scratch.join(n);
    let paper_imu = std::fs::read(paper_logs.join("imu.csv"))?;
    let text = String::from_utf8(paper_imu.clone())?;
    let crlf = text.replace('\n', "\r\n");
    let mut lines = text.lines();
    let head = lines.next().unwrap_or_default();
    let unix: String = std::iter::once(head.to_owned())
        .chain(lines.map(|l| {
            let (t, rest) = l.split_once(',').unwrap_or((l, ""));
            let t: f64 = t.parse().unwrap_or(0.0);
            format!("{},{rest}", t + 1.7e9)
        }))
        .map(|l| l + "\n")
        .collect();
    let semicolons = text.replace(',', ";");
    let quoted: String = text
        .lines()
        .map(|l| {
            let cells: Vec<String> = l.split(',').map(|c| format!("\"{c}\"")).collect();
            cells.join(",") + "\n"
        })
        .collect();
    for (label, bytes) in [
        ("CRLF line ends", crlf.into_bytes()),
        ("Unix-epoch stamps", unix.into_bytes()),
        (
            "a byte-order mark",
            [b"\xef\xbb\xbf".as_slice(), &paper_imu].concat(),
        ),
        ("semicolons", semicolons.into_bytes()),
        ("every field quoted", quoted.into_bytes()),
        (
            "a comment line",
            [b"# logged on a bench\n".as_slice(), &paper_imu].concat(),
        ),
    ] {
        let imu = file(scratch, "valid.csv", &bytes);
        let out = o("out");
        let mut t = Trial::new(
            "logs",
            format!("valid: {label}"),
            vec![
                "navigate".into(),
                p(paper),
                "--imu".into(),
                p(&imu),
                "--out".into(),
                p(&out),
            ],
        );
        t.out = Some(out);
        t.product = Product::Nav;
        t.expect = Expect::Success;
        lab.trial(&t);
    }
    Ok(())
}

/// The real drive's GNSS and IMU logs, mutated (`per / 4` of each).
fn drive(lab: &mut Lab, cx: &Setup, rng: &mut Rng, per: usize) -> Result<()> {
    let Setup {
        root,
        scratch,
        drive,
        ..
    } = cx;
    let o = |n: &str| scratch.join(n);
    let drive_dir = root.join("data/drive_0708");
    let gnss = std::fs::read(drive_dir.join("gnss_1934_sf.pos"))?;
    let imu = std::fs::read(drive_dir.join("imu_1934.csv"))?;
    for i in 0..per / 4 {
        let (bytes, what) = mutate(&gnss, rng);
        let g = file(scratch, "gnss.pos", &bytes);
        let sc = file(
            scratch,
            "drive.toml",
            format!(
                "base = {:?}\n[log]\ngnss = {:?}\nimu = {:?}\nimu_timetag = {:?}\n",
                drive.to_string_lossy(),
                g.to_string_lossy(),
                drive_dir.join("imu_1934.csv").to_string_lossy(),
                drive_dir.join("imu_1934.csv.tag").to_string_lossy()
            )
            .as_bytes(),
        );
        let out = o("out");
        let mut t = Trial::new(
            "logs",
            format!("drive gnss #{i}: {what}"),
            vec!["navigate".into(), p(&sc), "--out".into(), p(&out)],
        );
        t.out = Some(out);
        t.product = Product::Aided;
        lab.trial(&t);
        let (bytes, what) = mutate(&imu, rng);
        let m = file(scratch, "imu_raw.csv", &bytes);
        let out = o("out");
        let mut t = Trial::new(
            "logs",
            format!("drive imu #{i}: {what}"),
            vec![
                "navigate".into(),
                p(drive),
                "--imu".into(),
                p(&m),
                "--out".into(),
                p(&out),
            ],
        );
        t.out = Some(out);
        t.product = Product::Aided;
        lab.trial(&t);
    }
    Ok(())
}
