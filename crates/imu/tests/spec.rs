//! Units, sensor descriptions, validation messages and presets.

use std::f64::consts::PI;

use approx::assert_relative_eq;
use nalgebra::Vector3;
use proptest::prelude::*;
use sins_imu::units::{Dimension, G0, Quantity, Triad, parse_key, units};
use sins_imu::{GaussMarkov, ImuError, SensorSpec, TriadModel, presets};

fn spec(text: &str) -> SensorSpec {
    toml::from_str(text).unwrap_or_else(|e| panic!("{e}"))
}

fn si(triad: Triad, key: &str, value: f64) -> f64 {
    let (_, unit) = parse_key(triad, key).unwrap();
    unit.to_si(value)
}

#[test]
fn datasheet_units_convert_to_si() {
    let deg = PI / 180.0;
    assert_relative_eq!(si(Triad::Gyro, "range_dps", 300.0), 300.0 * deg);
    assert_relative_eq!(si(Triad::Gyro, "bias_sigma_deg_h", 3600.0), deg);
    assert_relative_eq!(
        si(Triad::Gyro, "noise_density_dps_rthz", 0.05),
        8.726_646_259_971_648e-4
    );
    // 4.2 °/√h = 4.2/60 °/s/√Hz (√(1 h) = √3600 s = 60 √s)
    // ≈ 1.22e-3 rad/s/√Hz.
    assert_relative_eq!(
        si(Triad::Gyro, "noise_density_deg_rth", 4.2),
        4.2 / 60.0 * deg
    );
    assert_relative_eq!(si(Triad::Gyro, "arw_deg_rth", 60.0), deg);
    assert_relative_eq!(
        si(Triad::Gyro, "random_walk_deg_h_rth", 1.0),
        deg / 3600.0 / 60.0
    );
    assert_relative_eq!(si(Triad::Accel, "range_g", 1.7), 1.7 * 9.806_65);
    assert_relative_eq!(
        si(Triad::Accel, "noise_density_mg_rthz", 0.26),
        0.26e-3 * 9.806_65
    );
    assert_relative_eq!(
        si(Triad::Accel, "noise_density_ug_rthz", 400.0),
        400e-6 * 9.806_65
    );
    // 1 mg/√Hz = 9.80665e-3 m/s²/√Hz = 9.80665e-3 × 60 m/s/√h
    // = 0.5884 m/s/√h.
    assert_relative_eq!(
        si(Triad::Accel, "noise_density_mg_rthz", 1.0) * 60.0,
        0.588_399,
        max_relative = 1e-6
    );
    assert_relative_eq!(si(Triad::Accel, "vrw_m_s_rth", 0.6), 0.01);
    assert_relative_eq!(si(Triad::Accel, "bias_ug", 100.0), 100e-6 * G0);
    assert_eq!(si(Triad::Accel, "scale_factor_ppm", 250.0), 250e-6);
    assert_eq!(si(Triad::Gyro, "scale_factor_sigma_pct", 1.0), 0.01);
    assert_eq!(si(Triad::Gyro, "scale_factor", 0.002), 0.002);
    assert_eq!(si(Triad::Gyro, "bias_instability_tau_s", 100.0), 100.0);
    assert_eq!(G0, 9.80665);
}

#[test]
fn every_listed_key_parses_back_to_its_quantity() {
    for triad in [Triad::Accel, Triad::Gyro] {
        for q in Quantity::ALL {
            for key in q.keys(triad) {
                let (back, _) = parse_key(triad, &key).unwrap();
                assert_eq!(back, q, "{triad}.{key}");
            }
        }
        // Every dimension has an SI unit of factor one.
        for d in [
            Dimension::Signal,
            Dimension::Density,
            Dimension::RandomWalk,
            Dimension::Ratio,
        ] {
            assert!(units(triad, d).iter().any(|u| u.factor == 1.0));
        }
    }
}

#[test]
fn unknown_keys_are_named_with_what_is_accepted() {
    let e = parse_key(Triad::Gyro, "noise_density_dps")
        .unwrap_err()
        .to_string();
    assert!(e.contains("gyro.noise_density_dps"), "{e}");
    assert!(e.contains("noise_density_dps_rthz"), "{e}");
    let e = parse_key(Triad::Accel, "offset_mg")
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("unknown figure `accel.offset_mg`"), "{e}");
    assert!(e.contains("bias_sigma"), "{e}");
    // A gyro unit on the accelerometer.
    assert!(parse_key(Triad::Accel, "range_dps").is_err());
    assert!(parse_key(Triad::Gyro, "range_g").is_err());
}

#[test]
fn every_problem_is_reported_at_once_with_its_key() {
    let s = spec(
        r#"
        sample_rate_hz = -5.0
        [gyro]
        noise_density_dps_rthz = -0.05
        noise_density_rad_s_rthz = 1e-3
        range_dps = [1.0, 2.0, 3.0]
        bias_instability_dps = 0.01
        [accel]
        scale_factor_pct = -150.0
        quantum_mg = 0.0
        bias_sigma_mg = nan
        [sources]
        "gyro.nothing" = "a source for a figure that is not there"
        "#,
    );
    let errors = spec_errors(&s);
    let expect = [
        "accel.bias_sigma_mg: must be finite, got NaN",
        "accel.scale_factor_pct: must be above -100 % (the gain 1 + s must stay positive), got -150",
        "accel.quantum_mg: must be > 0, got 0",
        "gyro.noise_density_rad_s_rthz: gives noise_density a second time (also given as `gyro.noise_density_dps_rthz`); give it once",
        "gyro.range_dps: must be one number, not one per axis",
        "gyro.bias_instability_dps: needs its correlation time `gyro.bias_instability_tau_s` as well",
        "gyro.noise_density_dps_rthz: must be ≥ 0, got -0.05",
        "sample_rate_hz: must be finite and > 0, got -5",
        "sources.\"gyro.nothing\": names no figure of this sensor (expected `accel.<figure>` or `gyro.<figure>` as written above)",
    ];
    assert_eq!(errors, expect);
}

fn spec_errors(s: &SensorSpec) -> Vec<String> {
    s.to_model()
        .unwrap_err()
        .iter()
        .map(ToString::to_string)
        .collect()
}

#[test]
fn constraints_apply_to_si_values_not_to_the_number_as_written() {
    // −50 % is a valid scale-factor error (gain 0.5) although −50 < −1.
    let m = spec("[gyro]\nscale_factor_pct = -50.0").to_model().unwrap();
    assert_eq!(m.gyro().scale_factor().x, -0.5);
}

#[test]
fn tau_without_instability_is_an_error() {
    let s = spec("[accel]\nbias_instability_tau_s = 100.0");
    assert_eq!(
        spec_errors(&s),
        ["accel.bias_instability_tau_s: is given without `accel.bias_instability_…`"]
    );
    let s = spec("[accel]\nbias_instability_tau_s = 0.0\nbias_instability_ug = 10");
    assert_eq!(
        spec_errors(&s),
        ["accel.bias_instability_tau_s: must be > 0, got 0"]
    );
}

#[test]
fn wrong_shapes_are_parse_errors() {
    assert!(toml::from_str::<SensorSpec>("[gyro]\nrange_dps = [1.0, 2.0]").is_err());
    assert!(toml::from_str::<SensorSpec>("[gyro]\nrange_dps = \"300\"").is_err());
    let e = toml::from_str::<SensorSpec>("[gyros]\nrange_dps = 300").unwrap_err();
    assert!(e.to_string().contains("gyros"), "{e}");
    // Integers are numbers.
    let s = spec("[gyro]\nrange_dps = 300\nbias_sigma_dps = [1, 2, 3]");
    let m = s.to_model().unwrap();
    assert_relative_eq!(m.gyro().range().unwrap(), 300f64.to_radians());
    assert_relative_eq!(m.gyro().bias_sigma().z, 3f64.to_radians());
}

#[test]
fn overlay_replaces_by_quantity_and_carries_sources() {
    let base = spec(
        r#"
        name = "base"
        [gyro]
        noise_density_dps_rthz = 0.05
        range_dps = 300
        [sources]
        "gyro.noise_density_dps_rthz" = "datasheet"
        "gyro.range_dps" = "datasheet"
        "#,
    );
    let top = spec(
        r#"
        [gyro]
        arw_deg_rth = 3.0
        [accel]
        bias_sigma_mg = 1.0
        "#,
    );
    let both = base.overlay(&top).unwrap();
    assert_eq!(both.name.as_deref(), Some("base"));
    assert_eq!(
        both.gyro.keys().collect::<Vec<_>>(),
        ["arw_deg_rth", "range_dps"]
    );
    assert_eq!(both.sources.len(), 1);
    assert_eq!(
        both.unsourced(),
        ["accel.bias_sigma_mg", "gyro.arw_deg_rth"]
    );
    let m = both.to_model().unwrap();
    assert_relative_eq!(m.gyro().noise_density().x, 3.0 / 60.0 * PI / 180.0);
    assert_relative_eq!(m.accel().bias_sigma().y, 1e-3 * G0);
    // A bad key in the overlay is reported.
    let bad = spec("[gyro]\nnoise_dps = 1.0");
    assert_eq!(base.overlay(&bad).unwrap_err()[0].key, "gyro.noise_dps");
}

#[test]
fn builder_messages_name_the_parameter_and_the_constraint() {
    let cases: Vec<(ImuError, &str)> = vec![
        (
            TriadModel::builder(Triad::Gyro)
                .noise_density(Vector3::new(1.0, -1.0, 1.0))
                .build()
                .unwrap_err(),
            "gyro.noise_density must be finite and ≥ 0, got -1",
        ),
        (
            TriadModel::builder(Triad::Accel)
                .scale_factor(Vector3::new(0.0, 0.0, -1.0))
                .build()
                .unwrap_err(),
            "accel.scale_factor must be finite and > -1, got -1",
        ),
        (
            TriadModel::builder(Triad::Accel)
                .bias(Vector3::new(f64::INFINITY, 0.0, 0.0))
                .build()
                .unwrap_err(),
            "accel.bias must be finite, got inf",
        ),
        (
            TriadModel::builder(Triad::Gyro)
                .bias_instability(Some(GaussMarkov {
                    sigma: Vector3::repeat(1e-4),
                    tau: -1.0,
                }))
                .build()
                .unwrap_err(),
            "gyro.bias_instability_tau must be finite and > 0, got -1",
        ),
        (
            TriadModel::builder(Triad::Gyro)
                .quantum(f64::NAN)
                .build()
                .unwrap_err(),
            "gyro.quantum must be finite and > 0, got NaN",
        ),
        (
            sins_imu::DiscreteImu::new(&sins_imu::ImuModel::ideal(), 0.0).unwrap_err(),
            "dt must be finite and > 0, got 0",
        ),
    ];
    for (e, msg) in cases {
        assert_eq!(e.to_string(), msg);
    }
}

#[test]
fn presets_parse_build_and_cite_every_figure() {
    let names: Vec<_> = presets::names().collect();
    assert_eq!(names, ["ideal", "adis16354", "mpu6050", "adis16488"]);
    for (name, text) in presets::PRESETS {
        let s = spec(text);
        assert_eq!(s.name.as_deref(), Some(*name));
        let m = s
            .to_model()
            .unwrap_or_else(|e| panic!("preset {name}: {e:?}"));
        assert!(s.unsourced().is_empty(), "{name}: {:?}", s.unsourced());
        assert_eq!(m.is_ideal(), *name == "ideal");
    }
}

#[test]
fn the_adis16354_preset_holds_the_issued_figures() {
    let m = spec(presets::source("adis16354").unwrap())
        .to_model()
        .unwrap();
    let deg = PI / 180.0;
    let g = m.gyro();
    assert_relative_eq!(g.range().unwrap(), 300.0 * deg);
    assert_relative_eq!(g.noise_density().x, 0.05 * deg);
    assert_relative_eq!(g.bias_instability().unwrap().sigma.y, 0.015 * deg);
    // The data sheet's ±1 % limit read as 3σ.
    assert_relative_eq!(g.scale_factor_sigma().z, 0.00333);
    let a = m.accel();
    assert_relative_eq!(a.range().unwrap(), 1.7 * G0);
    assert_relative_eq!(a.noise_density().x, 0.26e-3 * G0);
    assert_relative_eq!(a.bias_instability().unwrap().sigma.x, 0.5e-3 * G0);
    assert_relative_eq!(a.scale_factor_sigma().x, 0.01);
    let s = spec(presets::source("adis16354").unwrap());
    assert_eq!(s.sample_rate_hz, Some(819.2));
    // The gyro is confirmed, the accelerometer still flagged, in the
    // description and in the sources.
    assert!(
        s.description
            .unwrap()
            .contains("accelerometer figures unconfirmed")
    );
    let src = |k: &str| s.sources.get(k).cloned().unwrap_or_default();
    assert!(src("gyro.noise_density_dps_rthz").contains("confirmed"));
    assert!(src("accel.noise_density_mg_rthz").contains("to be checked"));
}

proptest! {
    #[test]
    fn spec_round_trips_through_toml(
        nd in 1e-6f64..1.0, bs in prop::array::uniform3(0.0f64..1.0), r in 1.0f64..1e3
    ) {
        let mut s = SensorSpec::default();
        s.gyro.insert("noise_density_dps_rthz".into(), sins_imu::Figure::All(nd));
        s.gyro.insert("bias_sigma_deg_h".into(), sins_imu::Figure::Axes(bs));
        s.accel.insert("range_g".into(), sins_imu::Figure::All(r));
        let text = toml::to_string(&s).unwrap();
        let back: SensorSpec = toml::from_str(&text).unwrap();
        prop_assert_eq!(&back, &s);
        prop_assert_eq!(back.to_model().unwrap(), s.to_model().unwrap());
    }

    #[test]
    fn conversion_is_linear(v in -1e6f64..1e6) {
        for triad in [Triad::Accel, Triad::Gyro] {
            for q in Quantity::ALL {
                for key in q.keys(triad) {
                    let (_, unit) = parse_key(triad, &key).unwrap();
                    prop_assert_eq!(unit.to_si(v), v * unit.factor);
                }
            }
        }
    }
}
