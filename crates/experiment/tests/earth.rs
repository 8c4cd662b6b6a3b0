//! Earth mode through the runner, `simulate` and `navigate`.

use std::path::Path;
use std::sync::Mutex;

use sins_experiment::files::earth::simulate;
use sins_experiment::{
    Observer, RunOptions, Scenario, ScenarioError, Silent, StepRecord, realdata, run,
};

fn scenario(text: &str) -> Scenario {
    Scenario::from_text(text, Path::new("earth.toml")).unwrap_or_else(|e| panic!("{e}"))
}

fn problems(text: &str) -> Vec<String> {
    match Scenario::from_text(text, Path::new("earth.toml")) {
        Err(ScenarioError::Invalid { problems, .. }) => {
            problems.iter().map(ToString::to_string).collect()
        }
        Err(e) => vec![e.to_string()],
        Ok(_) => vec![],
    }
}

const DRIVE: &str = r#"
name = "drive"
dt_s = 0.01
duration_s = 30.0
runs = 11
[earth]
model = "wgs84"
[motion]
lat_deg = 50.0
lon_deg = 8.0
h_m = 120.0
velocity_body_mps = [4.0, 0.0, 0.0]
yaw_deg = 40.0
segments = [
    { duration_s = 10.0, accel_body_mps2 = [1.0, 0.0, 0.0] },
    { duration_s = 10.0, euler_rate_dps = [0.0, 0.0, 9.0] },
    { duration_s = 10.0, accel_body_mps2 = [-0.5, 0.0, 0.0] },
]
[gnss]
rate_hz = 2.0
lever_arm_m = [0.5, 0.0, -1.2]
[sensor]
preset = "adis16488"
errors = "ideal"
[filter]
kind = "none"
"#;

#[test]
fn a_perfect_imu_on_the_earth_navigates_the_truth() {
    let sc = scenario(&DRIVE.replace("preset = \"adis16488\"", "preset = \"ideal\""));
    let mc = run(
        &sc,
        RunOptions {
            runs: Some(2),
            ..RunOptions::default()
        },
        &Silent,
    )
    .unwrap();
    let last = mc.rows.last().unwrap();
    assert_eq!(mc.implementation, "wgs84-free-inertial");
    assert!(last.rms_pos < 1e-3 && last.rms_vel < 1e-4, "{last:?}");
    assert!(last.nees_pos.is_nan());
}

#[test]
fn earth_runs_are_bit_identical_for_any_thread_count_and_grow_with_the_noise() {
    let sc = scenario(DRIVE);
    let one = run(
        &sc,
        RunOptions {
            threads: Some(1),
            ..RunOptions::default()
        },
        &Silent,
    )
    .unwrap();
    let two = run(
        &sc,
        RunOptions {
            threads: Some(2),
            ..RunOptions::default()
        },
        &Silent,
    )
    .unwrap();
    // Bit for bit (NaN, the NEES of a free navigator, compared by bits).
    let bits = |m: &sins_experiment::MonteCarlo| -> Vec<u64> {
        m.rows
            .iter()
            .flat_map(|r| [r.t, r.rms_pos, r.rms_vel, r.rms_att_deg, r.nees_pos])
            .map(f64::to_bits)
            .collect()
    };
    assert_eq!(bits(&one), bits(&two));
    let r = &one.rows;
    assert!(r[0].rms_pos == 0.0 && r.last().unwrap().rms_pos > r[r.len() / 2].rms_pos);
    assert!(r.last().unwrap().rms_pos > 0.01, "{:?}", r.last());
}

/// Realisation `k`'s per-step errors as `run` records them.
struct Record(Mutex<Vec<StepRecord>>, u64);
impl Observer for Record {
    fn wants_steps(&self) -> bool {
        true
    }
    fn step(&self, r: &StepRecord) {
        if r.index == self.1 {
            self.0.lock().unwrap().push(*r);
        }
    }
}

#[test]
fn simulate_then_navigate_reproduces_the_runs_realisation() {
    // `simulate` writes what `run`'s realisation 3 saw; `navigate` over
    // those files must give that realisation's errors (to the round-off of
    // time stamps read back from text).
    let sc = scenario(DRIVE);
    let earth = sc.earth().unwrap();
    let files = simulate(&sc, earth, sc.seed(), 3);
    let dir = std::env::temp_dir().join(format!("sins-earth-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("imu.csv"), &files.imu).unwrap();
    std::fs::write(dir.join("truth.csv"), &files.truth).unwrap();
    let gnss = files.gnss.unwrap();
    assert_eq!(gnss.lines().count(), 1 + 61, "GNSS at 2 Hz over 30 s");
    let nav = realdata::navigate(earth, &dir.join("imu.csv"), &dir.join("truth.csv")).unwrap();
    let rec = Record(Mutex::new(Vec::new()), 3);
    run(&sc, RunOptions::default(), &rec).unwrap();
    let rec = rec.0.into_inner().unwrap();
    let errors: Vec<Vec<f64>> = nav
        .errors
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(errors.len(), rec.len());
    let mut worst = 0.0_f64;
    for (e, r) in errors.iter().zip(&rec) {
        assert!((e[0] - r.t).abs() < 1e-9);
        let d2 = e[1] * e[1] + e[2] * e[2] + e[3] * e[3];
        let m2: f64 = r.metrics.pos_err_sq.iter().sum();
        worst = worst.max((d2.sqrt() - m2.sqrt()).abs());
    }
    let last = rec
        .last()
        .unwrap()
        .metrics
        .pos_err_sq
        .iter()
        .sum::<f64>()
        .sqrt();
    eprintln!(
        "navigate vs run, realisation 3: worst |Δ error| {worst:.2e} m (final error {last:.3} m)"
    );
    assert!(worst < 1e-6 * last.max(1e-3), "{worst}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn earth_scenarios_are_validated() {
    let base = "[earth]\nmodel = \"wgs84\"\n[filter]\nkind = \"none\"\n";
    let with_duration = |d: f64| format!("duration_s = {d}\n{base}");
    let p = problems(&format!(
        "{base}[motion]\nlat_deg = 95.0\nsegments = [{{ duration_s = 60.0, euler_rate_dps = [0.0, 2.0, 0.0] }}]\n[gnss]\nrate_hz = 3.0\nlever_arm_m = [100.0, 0.0, 0.0]\n"
    ));
    let keys: Vec<&str> = p.iter().map(|s| s.split(':').next().unwrap()).collect();
    for k in [
        "motion.lat_deg",
        "motion.segments[0].euler_rate_dps",
        "gnss.rate_hz",
        "gnss.lever_arm_m",
    ] {
        assert!(keys.contains(&k), "no problem for {k}: {p:#?}");
    }
    // The aided filter has 15 or 21 error states, not the paper's 16.
    let p = problems("[earth]\nmodel = \"wgs84\"\n");
    assert!(
        p[0].starts_with("filter.states") && p[0].contains("15 error states"),
        "{p:?}"
    );
    assert!(problems("[earth]\nmodel = \"wgs84\"\n[filter]\nstates = 21\n").is_empty());
    // The common noise path is paper mode's.
    let p = problems(&format!("{base}[sensor]\nnoise_path = \"common\"\n"));
    assert!(
        p.len() == 1 && p[0].starts_with("sensor.noise_path") && p[0].contains("paper mode"),
        "{p:?}"
    );
    let p = problems(&format!("{base}[gnss]\noutages = [[1.0, 2.0]]\n"));
    assert!(
        p[0].starts_with("gnss.outages") && p[0].contains("table"),
        "{p:?}"
    );
    let p = problems(&format!(
        "{base}[gnss.outages]\nlength_s = 15.0\nperiod_s = 10.0\nlist = [[3.0, 2.0]]\n"
    ));
    let keys: Vec<&str> = p.iter().map(|s| s.split(':').next().unwrap()).collect();
    for k in [
        "gnss.outages.list[0]",
        "gnss.outages",
        "gnss.outages.period_s",
    ] {
        assert!(keys.contains(&k), "no problem for {k}: {p:#?}");
    }
    // Outages out of time order or overlapping would be scored twice.
    let p = problems(&format!(
        "{base}[gnss.outages]\nlist = [[100.0, 130.0], [120.0, 140.0]]\n"
    ));
    assert!(
        p.len() == 1
            && p[0].starts_with("gnss.outages.list[1]")
            && p[0].contains("without overlap"),
        "{p:?}"
    );
    let p = problems("[earth]\nmodel = \"round\"\n[filter]\nkind = \"none\"\n");
    assert!(
        p[0].starts_with("earth.model: unknown variant `round`"),
        "{p:?}"
    );
    let p = problems(&with_duration(100.0));
    assert!(p[0].contains("longer than the motion"), "{p:?}");
    assert!(problems(&with_duration(60.0)).is_empty());
}

#[test]
fn kf_gins_texts_navigate_like_the_csvs() {
    let sc = scenario(DRIVE);
    let earth = sc.earth().unwrap();
    let files = simulate(&sc, earth, sc.seed(), 0);
    let dir = std::env::temp_dir().join(format!("sins-kfgins-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("imu.csv"), &files.imu).unwrap();
    std::fs::write(dir.join("truth.csv"), &files.truth).unwrap();
    // The same data as KF-GINS texts: seconds of week 250000 + t.
    let sow = 250_000.0;
    let mut imu = String::from("# KF-GINS IMU: sow, dtheta xyz, dv xyz\n");
    for l in files.imu.lines().skip(1) {
        let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
        imu.push_str(&format!(
            "{} {} {} {} {} {} {}\n",
            sow + v[0],
            v[1],
            v[2],
            v[3],
            v[4],
            v[5],
            v[6]
        ));
    }
    let mut truth = String::new();
    for l in files.truth.lines().skip(1) {
        let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
        truth.push_str(&format!(
            "2374 {} {} {} {} {} {} {} {} {} {}\n",
            sow + v[0],
            v[2],
            v[3],
            v[4],
            v[5],
            v[6],
            v[7],
            v[8],
            v[9],
            v[10]
        ));
    }
    std::fs::write(dir.join("imu.txt"), imu).unwrap();
    std::fs::write(dir.join("truth.txt"), truth).unwrap();
    let a = realdata::navigate(earth, &dir.join("imu.csv"), &dir.join("truth.csv")).unwrap();
    let b = realdata::navigate(earth, &dir.join("imu.txt"), &dir.join("truth.txt")).unwrap();
    let parse = |t: &str| -> Vec<Vec<f64>> {
        t.lines()
            .skip(1)
            .map(|l| {
                l.split(',')
                    .map(|x| x.parse().unwrap_or(f64::NAN))
                    .collect()
            })
            .collect()
    };
    let (ea, eb) = (parse(&a.errors), parse(&b.errors));
    assert_eq!(ea.len(), eb.len());
    let worst = ea
        .iter()
        .zip(&eb)
        .map(|(x, y)| (1..4).map(|i| (x[i] - y[i]).abs()).fold(0.0, f64::max))
        .fold(0.0, f64::max);
    // Seconds of week carry fewer digits of the fraction than t: the
    // intervals differ at 1e-11 s.
    assert!(worst < 1e-6, "{worst}");
    let (na, nb) = (parse(&a.nav), parse(&b.nav));
    assert_eq!(
        nb[0][0],
        2374.0 * 604_800.0 + sow,
        "t_gps_s from the KF-GINS week and seconds"
    );
    assert!((na[5][1] - nb[5][1]).abs() < 1e-12);
    std::fs::remove_dir_all(&dir).unwrap();
}
