//! Scenarios and the Monte Carlo runner on small cases.

use std::path::Path;

use sins_experiment::{RunOptions, Scenario, ScenarioError, Silent, run};

fn scenario(text: &str) -> Scenario {
    Scenario::from_text(text, Path::new("test.toml")).unwrap_or_else(|e| panic!("{e}"))
}

fn problems(text: &str) -> Vec<String> {
    match Scenario::from_text(text, Path::new("test.toml")) {
        Err(ScenarioError::Invalid { problems, .. }) => {
            problems.iter().map(ToString::to_string).collect()
        }
        Err(e) => vec![e.to_string()],
        Ok(_) => vec![],
    }
}

const SMALL: &str = r#"
name = "small"
duration_s = 2.0
runs = 12
[sensor]
errors = "real"
[sensor.gyro]
bias_sigma_dps = 0.015
"#;

#[test]
fn results_are_bit_identical_for_any_thread_count() {
    let sc = scenario(SMALL);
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
    assert_eq!(one.threads, 1);
    assert_eq!(two.threads, 2);
    assert_eq!(one.rows, two.rows);
    // A different seed gives different numbers.
    let other = run(
        &sc,
        RunOptions {
            seed: Some(99),
            threads: Some(2),
            ..RunOptions::default()
        },
        &Silent,
    )
    .unwrap();
    assert_ne!(one.rows.last(), other.rows.last());
}

#[test]
fn rms_csv_is_the_same_text_whatever_the_thread_count() {
    // 12 501 rows: formatted in blocks on 2 or 3 threads (at least 4 096
    // rows each), in one piece on 1.
    let sc = scenario(
        r#"
name = "long"
dt_s = 0.001
duration_s = 12.5
runs = 2
[filter]
kind = "none"
"#,
    );
    let mut mc = run(&sc, RunOptions::default(), &Silent).unwrap();
    assert_eq!(mc.rows.len(), 12_501);
    let texts: Vec<String> = [1, 2, 3]
        .into_iter()
        .map(|t| {
            mc.threads = t;
            sins_experiment::output::rms_csv(&mc)
        })
        .collect();
    assert_eq!(texts[0], texts[1]);
    assert_eq!(texts[0], texts[2]);
    assert_eq!(texts[0].lines().count(), 12_502);
    assert!(texts[0].ends_with('\n'));
}

#[test]
fn every_filter_kind_and_state_size_runs() {
    for (kind, states) in [
        ("ukf", 16),
        ("ukf", 28),
        ("srukf", 16),
        ("srukf", 28),
        ("ekf", 16),
        ("ekf", 28),
        ("none", 16),
    ] {
        let sc = scenario(&format!(
            "{SMALL}\n[filter]\nkind = \"{kind}\"\nstates = {states}\n"
        ));
        let mc = run(
            &sc,
            RunOptions {
                runs: Some(3),
                ..RunOptions::default()
            },
            &Silent,
        )
        .unwrap();
        let last = mc.rows.last().unwrap();
        assert_eq!(mc.rows.len(), 201);
        assert!(mc.diverged.is_empty(), "{kind}/{states}: {:?}", mc.diverged);
        assert!(
            last.rms_pos.is_finite() && last.rms_pos > 0.0,
            "{kind}/{states}"
        );
        assert_eq!(last.nees_pos.is_nan(), kind == "none");
    }
}

/// The fast path (`filter.implementation = "auto"`) against the reference
/// UKF through the whole runner: 13 realisations make a full batch and a
/// padded one.
#[test]
fn the_fast_path_agrees_with_the_reference_filter() {
    for states in [16, 28] {
        let fast = scenario(&format!("{SMALL}\n[filter]\nstates = {states}\n"));
        let reference = scenario(&format!(
            "{SMALL}\n[filter]\nstates = {states}\nimplementation = \"reference\"\nlinear_shortcut = false\n"
        ));
        assert_eq!(
            sins_experiment::implementation(&reference, None),
            "reference"
        );
        assert!(sins_experiment::implementation(&fast, None).starts_with("fast-"));
        let opts = RunOptions {
            runs: Some(13),
            ..RunOptions::default()
        };
        let a = run(&fast, opts, &Silent).unwrap();
        let b = run(&reference, opts, &Silent).unwrap();
        assert!(
            a.implementation.starts_with("fast-"),
            "{}",
            a.implementation
        );
        assert_eq!(b.implementation, "reference");
        let rel = |x: f64, y: f64| (x - y).abs() / x.abs().max(1e-300);
        let mut worst = 0.0_f64;
        for (ra, rb) in a.rows.iter().zip(&b.rows) {
            for (x, y) in [
                (ra.rms_pos, rb.rms_pos),
                (ra.rms_vel, rb.rms_vel),
                (ra.rms_att_deg, rb.rms_att_deg),
                (ra.nees_pos, rb.nees_pos),
                (ra.nees_pos_vel, rb.nees_pos_vel),
            ] {
                worst = worst.max(rel(x, y));
            }
        }
        eprintln!("{states} states: worst relative difference {worst:.2e}");
        assert!(worst < 1e-9, "{states} states: {worst:e}");
    }
    // Not covered by the fast path: the reference runs.
    for extra in [
        "kind = \"srukf\"",
        "integrator = \"heun\"",
        "sigma_points = { scheme = \"simplex\" }",
    ] {
        let sc = scenario(&format!("{SMALL}\n[filter]\n{extra}\n"));
        assert_eq!(
            sins_experiment::implementation(&sc, None),
            "reference",
            "{extra}"
        );
    }
    let bad = problems(&format!("{SMALL}\n[filter]\nimplementation = \"turbo\"\n"));
    assert!(
        bad.iter()
            .any(|p| p.contains("filter.implementation: unknown variant `turbo`")),
        "{bad:?}"
    );
}

#[test]
fn ukf_and_square_root_ukf_agree_on_the_paper_model() {
    let a = scenario(SMALL);
    let b = scenario(&format!("{SMALL}\n[filter]\nkind = \"srukf\"\n"));
    let ma = run(&a, RunOptions::default(), &Silent).unwrap();
    let mb = run(&b, RunOptions::default(), &Silent).unwrap();
    for (ra, rb) in ma.rows.iter().zip(&mb.rows) {
        assert!(
            (ra.rms_pos - rb.rms_pos).abs() <= 1e-6 * (1e-3 + ra.rms_pos),
            "{ra:?} vs {rb:?}"
        );
    }
}

#[test]
fn plain_strapdown_on_an_ideal_imu_has_the_integrators_bias() {
    // filter = "none", perfect IMU, zero initial error: every realisation has
    // the position error −½ a t dt exactly (algorithm §7a).
    let sc = scenario(
        r#"
        duration_s = 3.0
        dt_s = 0.01
        runs = 2
        [sensor]
        preset = "ideal"
        [filter]
        kind = "none"
        initial_error = "zero"
        "#,
    );
    let mc = run(&sc, RunOptions::default(), &Silent).unwrap();
    for r in &mc.rows {
        let expect = 0.5 * 20.0 * r.t * 0.01;
        assert!(
            (r.rms_pos_axis[0] - expect).abs() < 1e-9 * (1.0 + r.t * r.t),
            "{r:?}"
        );
        assert!(r.rms_pos_axis[1] == 0.0 && r.rms_att_deg < 1e-12);
    }
    // With the truth made by the same discretisation, nothing is left.
    let same = scenario(
        r#"
        duration_s = 3.0
        runs = 2
        [trajectory]
        truth = "same_discretisation"
        [sensor]
        preset = "ideal"
        [filter]
        kind = "none"
        initial_error = "zero"
        "#,
    );
    let mc = run(&same, RunOptions::default(), &Silent).unwrap();
    assert!(mc.rows.iter().all(|r| r.rms_pos == 0.0 && r.rms_vel == 0.0));
}

#[test]
fn bad_scenarios_name_every_problem_with_its_key() {
    let p = problems(
        r#"
        dt_s = 0.0
        runs = 0
        [trajectory]
        truth = "exact"
        initial_quaternion = [1.0, 0.0, 0.0, 0.5]
        [sensor]
        preset = "nope"
        errors = "some"
        [filter]
        kind = "kalman"
        states = 20
        integrator = "euler"
        [filter.process_noise]
        rate_rad2_per_s3 = -1.0
        [filter.initial_sigma]
        position_m = 0.0
        "#,
    );
    let keys: Vec<&str> = p.iter().map(|s| s.split(':').next().unwrap()).collect();
    for k in [
        "dt_s",
        "runs",
        "trajectory.truth",
        "trajectory.initial_quaternion",
        "sensor.errors",
        "sensor.preset",
        "filter.kind",
        "filter.states",
        "filter.integrator",
        "filter.process_noise.rate_rad2_per_s3",
        "filter.initial_sigma.position_m",
    ] {
        assert!(keys.contains(&k), "no problem reported for {k}: {p:#?}");
    }
    // Duration shorter than dt; non-finite numbers; zero assumed noise.
    assert_eq!(
        problems("dt_s = 0.1\nduration_s = 0.05"),
        ["duration_s: must be at least dt_s = 0.1, got 0.05"]
    );
    assert_eq!(problems("dt_s = nan"), ["dt_s: must be finite, got NaN"]);
    // Each problem once.
    assert_eq!(problems("runs = 0"), ["runs: must be ≥ 1"]);
    assert!(problems("[sensor]\npreset = \"ideal\"")[0].starts_with("filter.assumed_noise.accel"));
    assert!(problems("[sensor]\npreset = \"ideal\"\n[filter]\nkind = \"none\"").is_empty());
    assert!(
        problems("[sensor.gyro]\nnoise_density_dps_rthz = -1")[0]
            .starts_with("sensor.gyro.noise_density_dps_rthz")
    );
    // Unknown keys and wrong types are parse errors that name the key.
    let e = Scenario::from_text("[filter]\nstate = 16", Path::new("x.toml")).unwrap_err();
    assert!(e.to_string().contains("unknown field `state`"), "{e}");
    let e = Scenario::from_text("[filter]\nstates = \"16\"", Path::new("x.toml")).unwrap_err();
    assert!(e.to_string().contains("filter.states"), "{e}");
}

#[test]
fn base_inheritance_and_its_errors() {
    let dir = std::env::temp_dir().join(format!("sins-base-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("base.toml"),
        "runs = 7\nduration_s = 1.0\n[filter]\nstates = 28\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("child.toml"),
        "base = \"base.toml\"\nname = \"child\"\n[filter]\nkind = \"srukf\"\n",
    )
    .unwrap();
    let sc = Scenario::from_file(&dir.join("child.toml")).unwrap();
    assert_eq!(
        (sc.runs(), sc.states().dim(), sc.kind().name()),
        (7, 28, "srukf")
    );
    std::fs::write(dir.join("loop.toml"), "base = \"loop.toml\"\n").unwrap();
    let e = Scenario::from_file(&dir.join("loop.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("inherits from itself"), "{e}");
    // A typo in a base file is reported against that file.
    std::fs::write(dir.join("typo.toml"), "dt = 0.1\n").unwrap();
    std::fs::write(dir.join("uses-typo.toml"), "base = \"typo.toml\"\n").unwrap();
    let e = Scenario::from_file(&dir.join("uses-typo.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("typo.toml: unknown field `dt`") && !e.contains("uses-typo"),
        "{e}"
    );
    std::fs::write(dir.join("orphan.toml"), "base = \"missing.toml\"\n").unwrap();
    let e = Scenario::from_file(&dir.join("orphan.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("missing.toml"), "{e}");
    // `check` output is accepted back and resolves to the same scenario.
    let text = sc.spec().to_toml();
    let back = Scenario::from_text(&text, Path::new("resolved.toml")).unwrap();
    assert_eq!(back.spec(), sc.spec());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_shipped_paper_scenarios_are_valid() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/paper");
    for f in [
        "base.toml",
        "fig1.toml",
        "mismatch.toml",
        "fig2.toml",
        "fig2-calibrated.toml",
    ] {
        let sc = Scenario::from_file(&dir.join(f)).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(sc.steps(), 6000, "{f}");
    }
}

#[test]
fn observers_see_every_recorded_step_and_every_realisation() {
    use sins_experiment::{Observer, StepRecord};
    use std::sync::Mutex;
    #[derive(Default)]
    struct Count {
        steps: Mutex<Vec<StepRecord>>,
        done: Mutex<u64>,
    }
    impl Observer for Count {
        fn realisation_done(&self, _: u64, _: u64, _: u64) {
            *self.done.lock().unwrap() += 1;
        }
        fn wants_steps(&self) -> bool {
            true
        }
        fn step(&self, r: &StepRecord) {
            self.steps.lock().unwrap().push(*r);
        }
    }
    let sc = scenario(&format!("{SMALL}\n[output]\ndecimation = 10\n"));
    let c = Count::default();
    let mc = run(
        &sc,
        RunOptions {
            runs: Some(3),
            ..RunOptions::default()
        },
        &c,
    )
    .unwrap();
    assert_eq!(*c.done.lock().unwrap(), 3);
    let steps = c.steps.lock().unwrap();
    assert_eq!(steps.len(), 3 * 21);
    // The rows are the RMS of what the observer saw.
    let last: Vec<_> = steps.iter().filter(|r| (r.t - 2.0).abs() < 1e-9).collect();
    let ms: f64 = last
        .iter()
        .map(|r| r.metrics.pos_err_sq.iter().sum::<f64>())
        .sum::<f64>()
        / 3.0;
    assert!((mc.rows.last().unwrap().rms_pos - ms.sqrt()).abs() < 1e-12);
}

/// `sensor.noise_path = "common"`: the sensor simulated once at its own
/// rate, so rows of a data-rate sweep share one noise. With the same seed
/// (and the truth made by the filter's own discretisation, which takes the
/// integrator's bias out) the final RMS of 10 realisations at dt = 5 ms
/// and 10 ms then differs by a fraction of a per cent, where independent
/// per-step draws differ by several per cent.
#[test]
fn the_common_noise_path_gives_every_rate_the_same_noise() {
    let at = |dt: f64, path: &str| {
        let sc = scenario(&format!(
            "runs = 10\nduration_s = 20.0\ndt_s = {dt}\n[trajectory]\ntruth = \"same_discretisation\"\n\
             [sensor]\nnoise_path = \"{path}\"\n"
        ));
        run(&sc, RunOptions::default(), &Silent)
            .unwrap()
            .rows
            .last()
            .unwrap()
            .rms_pos
    };
    let (c5, c10) = (at(0.005, "common"), at(0.01, "common"));
    assert!((c5 / c10 - 1.0).abs() < 0.01, "common: {c5} vs {c10}");
    let (p5, p10) = (at(0.005, "per_step"), at(0.01, "per_step"));
    assert!((p5 / p10 - 1.0).abs() > 0.02, "per step: {p5} vs {p10}");
    // The rate defaults to the sensor file's; it may be given; it must be
    // positive; a sensor without a rate needs one; Earth mode refuses it.
    let sc = scenario("[sensor]\nnoise_path = \"common\"\n");
    assert_eq!(
        sc.noise_path(),
        sins_experiment::NoisePath::Common { rate_hz: 819.2 }
    );
    let sc = scenario("[sensor]\nnoise_path = \"common\"\ncommon_rate_hz = 2000.0\n");
    assert_eq!(
        sc.noise_path(),
        sins_experiment::NoisePath::Common { rate_hz: 2000.0 }
    );
    assert_eq!(
        problems("[sensor]\nnoise_path = \"common\"\ncommon_rate_hz = 0.0\n"),
        ["sensor.common_rate_hz: must be finite and > 0 Hz, got 0"]
    );
    let p = problems(
        "[sensor]\npreset = \"ideal\"\nnoise_path = \"common\"\n[filter]\nkind = \"none\"\n",
    );
    assert!(
        p.len() == 1
            && p[0].starts_with("sensor.common_rate_hz: noise_path = \"common\" needs a rate"),
        "{p:?}"
    );
    let p = problems("[sensor]\nnoise_path = \"sometimes\"\n");
    assert!(p[0].starts_with("sensor.noise_path"), "{p:?}");
}

/// With an integrator whose error the filter's model covers (`rk4`: the
/// position NEES near 3), the attitude σ the filter claims from its
/// quaternion block is the attitude error it makes: 40 realisations of a
/// 3-dof angle estimate the RMS to about √(2/120) ≈ 13 % in the square,
/// 6.5 % in the RMS, so a ratio outside [0.77, 1.3] (about 3.5 standard
/// errors) would mean a wrong σ (the factor 4 or the norm direction
/// mistaken would give 2 or more). Fixed seed: the ratio is 0.94.
#[test]
fn the_attitude_sigma_matches_the_attitude_error_of_a_consistent_filter() {
    let sc = scenario(
        "name = \"att\"\nduration_s = 5.0\nruns = 40\nseed = 2012\n[filter]\nintegrator = \"rk4\"\n",
    );
    let mc = run(&sc, RunOptions::default(), &Silent).unwrap();
    let last = mc.rows.last().unwrap();
    let ratio = last.rms_att_deg / last.sigma_att_deg;
    assert!(
        (0.77..1.3).contains(&ratio),
        "attitude RMS {} deg against σ {} deg",
        last.rms_att_deg,
        last.sigma_att_deg
    );
    // And the position NEES says the filter is consistent at all.
    assert!(
        (1.5..6.0).contains(&last.nees_pos),
        "NEES {}",
        last.nees_pos
    );
}
