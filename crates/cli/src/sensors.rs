//! `sins allan` (the Allan deviation of a standing IMU log) and `sins
//! sensors` (the built-in sensor presets).

use std::process::ExitCode;

use sins_experiment::{logs, output};

use crate::common::{commit, put, stage, table};

/// The Allan figures as a sensor-file fragment in datasheet units (the
/// form of `sins sensors NAME`): white noise, bias instability (as a
/// Gauss–Markov process with the minimum's τ, the median over the axes)
/// and random walk, each key only where all three axes have the figure.
pub(crate) fn allan_fragment(
    imu: &std::path::Path,
    figures: &[(String, sins_imu::allan::NoiseFigures)],
) -> String {
    use std::fmt::Write as _;
    const G0: f64 = 9.806_65;
    let deg = 180.0 / std::f64::consts::PI;
    let mut s = format!(
        "# Noise figures read off the overlapping Allan deviation of {} by `sins allan`\n\
         # (white noise at τ = 1 s, bias instability = min σ / 0.664 at the minimum's τ,\n\
         # random walk from the +½-slope line). A fragment of a sensor file: lay it over\n\
         # a preset's figures, or complete it into one (`sins sensors NAME` shows the form).\n\
         # The bias instability is written as a Gauss–Markov process with that σ and τ: an\n\
         # approximation of the flicker floor the Allan minimum measures.\n",
        imu.display()
    );
    let mut sources = Vec::new();
    for (triad, names, to_white, white_key, to_b, b_key, to_k, k_key) in [
        (
            "gyro",
            ["wx", "wy", "wz"],
            deg,
            "noise_density_dps_rthz",
            deg * 3600.0,
            "bias_instability_deg_h",
            deg * 3600.0 * 60.0,
            "random_walk_deg_h_rth",
        ),
        (
            "accel",
            ["fx", "fy", "fz"],
            1e6 / G0,
            "noise_density_ug_rthz",
            1e3 / G0,
            "bias_instability_mg",
            1e6 / G0 * 60.0,
            "random_walk_ug_rth",
        ),
    ] {
        let f: Vec<&sins_imu::allan::NoiseFigures> = names
            .iter()
            .filter_map(|n| figures.iter().find(|(c, _)| c == n).map(|(_, f)| f))
            .collect();
        if f.len() != 3 {
            continue;
        }
        let _ = writeln!(s, "\n[{triad}]");
        let arr = |v: Vec<Option<f64>>, k: f64| -> Option<String> {
            let v: Option<Vec<f64>> = v.into_iter().collect();
            v.map(|v| {
                format!(
                    "[{}]",
                    v.iter()
                        .map(|x| format!("{:.6e}", x * k))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            })
        };
        let mut put = |key: &str, value: Option<String>, what: &str| {
            if let Some(v) = value {
                let _ = writeln!(s, "{key} = {v}");
                sources.push(format!(
                    "\"{triad}.{key}\" = \"sins allan of {}: {what}\"",
                    imu.display()
                ));
            }
        };
        put(
            white_key,
            arr(f.iter().map(|x| x.white).collect(), to_white),
            "ADEV at τ = 1 s",
        );
        put(
            b_key,
            arr(f.iter().map(|x| Some(x.bias_instability)).collect(), to_b),
            "minimum ADEV / 0.664",
        );
        let mut taus: Vec<f64> = f.iter().map(|x| x.bias_instability_tau).collect();
        taus.sort_by(f64::total_cmp);
        put(
            "bias_instability_tau_s",
            Some(format!("{:.6e}", taus[1])),
            "τ of the minimum, median over the axes",
        );
        put(
            k_key,
            arr(f.iter().map(|x| x.random_walk).collect(), to_k),
            "+½-slope line at τ = 3 s",
        );
    }
    let _ = writeln!(s, "\n[sources]");
    for l in sources {
        let _ = writeln!(s, "{l}");
    }
    s
}

pub(crate) fn allan_cmd(imu: &std::path::Path, out: &std::path::Path) -> Result<(), ExitCode> {
    let t = table(imu)?;
    let (csv, figures) = logs::allan(&t).map_err(|e| {
        eprintln!("error: {}: {e}", imu.display());
        ExitCode::from(2)
    })?;
    let mut dir = stage(out, output::kind::ALLAN)?;
    put(&mut dir, "adev.csv", &csv)?;
    put(&mut dir, "sensor.toml", &allan_fragment(imu, &figures))?;
    commit(dir, out)?;
    let opt = |v: Option<f64>| v.map_or_else(|| "-".to_owned(), |x| format!("{x:.4e}"));
    println!(
        "axis  N (units/√Hz at τ = 1 s)  B (min σ / 0.664)  at τ (s)  K (units/√s at τ = 3 s)"
    );
    for (name, f) in figures {
        println!(
            "{name:<5} {:<27} {:<18.4e} {:<9.3} {}",
            opt(f.white),
            f.bias_instability,
            f.bias_instability_tau,
            opt(f.random_walk)
        );
    }
    Ok(())
}

pub(crate) fn sensors_cmd(name: Option<&str>) -> Result<(), ExitCode> {
    use sins_imu::presets;
    let bad = |msg: String| {
        eprintln!("error: {msg}");
        ExitCode::from(2)
    };
    let Some(name) = name else {
        for n in presets::names() {
            let spec: sins_imu::SensorSpec = toml::from_str(presets::source(n).unwrap_or(""))
                .map_err(|e| bad(format!("preset {n}: {e}")))?;
            println!("{n:<10} {}", spec.description.unwrap_or_default());
        }
        println!(
            "\n`sins sensors NAME` prints one; sensor.preset also takes a sensor file NAME.toml \
             of the same form (relative to the scenario)."
        );
        return Ok(());
    };
    let text = if name.ends_with(".toml") {
        let path = std::path::Path::new(name);
        let len = std::fs::metadata(path)
            .map_err(|e| bad(format!("{name}: {e}")))?
            .len();
        if len > 1 << 20 {
            return Err(bad(format!("{name}: larger than 1 MiB: not a sensor file")));
        }
        std::fs::read_to_string(path).map_err(|e| bad(format!("{name}: {e}")))?
    } else {
        presets::source(name)
            .ok_or_else(|| {
                bad(format!(
                    "unknown preset `{name}`; the presets are {}",
                    presets::names().collect::<Vec<_>>().join(", ")
                ))
            })?
            .to_owned()
    };
    let spec: sins_imu::SensorSpec =
        toml::from_str(&text).map_err(|e| bad(format!("{name}: {e}")))?;
    let model = spec.to_model().map_err(|errs| {
        bad(format!(
            "{name}: {}",
            errs.iter()
                .map(|e| format!("{}: {}", e.key, e.message))
                .collect::<Vec<_>>()
                .join("; ")
        ))
    })?;
    println!("# {name}, datasheet units\n{}", text.trim_end());
    println!("\n# {name}, SI units (per axis x, y, z), as simulated");
    let v = |x: nalgebra::Vector3<f64>| format!("[{:.6e}, {:.6e}, {:.6e}]", x.x, x.y, x.z);
    for (triad, unit, m) in [
        ("gyro", "rad/s", model.gyro()),
        ("accel", "m/s²", model.accel()),
    ] {
        println!("[{triad}]  # signal in {unit}");
        println!("noise_density = {}  # {unit}/√Hz", v(m.noise_density()));
        println!("bias_sigma = {}  # {unit}, 1σ turn-on", v(m.bias_sigma()));
        println!(
            "scale_factor_sigma = {}  # 1σ, fraction",
            v(m.scale_factor_sigma())
        );
        if let Some(gm) = m.bias_instability() {
            println!(
                "bias_instability = {{ sigma = {}, tau_s = {} }}  # {unit}, Gauss–Markov",
                v(gm.sigma),
                gm.tau
            );
        }
        println!("random_walk = {}  # {unit}/√s", v(m.random_walk()));
        if let Some(r) = m.range() {
            println!("range = {r:.6e}  # {unit}");
        }
        if let Some(q) = m.quantum() {
            println!("quantum = {q:.6e}  # {unit}");
        }
    }
    Ok(())
}
