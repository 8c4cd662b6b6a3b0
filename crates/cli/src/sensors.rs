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
    let gyro = TriadKeys {
        triad: "gyro",
        names: ["wx", "wy", "wz"],
        white: (deg, "noise_density_dps_rthz"),
        bias: (deg * 3600.0, "bias_instability_deg_h"),
        walk: (deg * 3600.0 * 60.0, "random_walk_deg_h_rth"),
    };
    let accel = TriadKeys {
        triad: "accel",
        names: ["fx", "fy", "fz"],
        white: (1e6 / G0, "noise_density_ug_rthz"),
        bias: (1e3 / G0, "bias_instability_mg"),
        walk: (1e6 / G0 * 60.0, "random_walk_ug_rth"),
    };
    for keys in [gyro, accel] {
        let f: Vec<&sins_imu::allan::NoiseFigures> = keys
            .names
            .iter()
            .filter_map(|n| figures.iter().find(|(c, _)| c == n).map(|(_, f)| f))
            .collect();
        if let Ok(f) = <[_; 3]>::try_from(f) {
            triad_fragment(&mut s, &mut sources, imu, &keys, f);
        }
    }
    let _ = writeln!(s, "\n[sources]");
    for l in sources {
        let _ = writeln!(s, "{l}");
    }
    s
}

/// A triad's sensor-file keys and the factors from SI to their units.
struct TriadKeys {
    triad: &'static str,
    /// The `sins allan` columns of its axes.
    names: [&'static str; 3],
    white: (f64, &'static str),
    bias: (f64, &'static str),
    walk: (f64, &'static str),
}

/// One triad's section of [`allan_fragment`] into `s`, and its `[sources]`
/// lines into `sources`.
fn triad_fragment(
    s: &mut String,
    sources: &mut Vec<String>,
    imu: &std::path::Path,
    keys: &TriadKeys,
    f: [&sins_imu::allan::NoiseFigures; 3],
) {
    use std::fmt::Write as _;
    let triad = keys.triad;
    let _ = writeln!(s, "\n[{triad}]");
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
        keys.white.1,
        axes(f.map(|x| x.white), keys.white.0),
        "ADEV at τ = 1 s",
    );
    put(
        keys.bias.1,
        axes(f.map(|x| Some(x.bias_instability)), keys.bias.0),
        "minimum ADEV / 0.664",
    );
    let mut taus = f.map(|x| x.bias_instability_tau);
    taus.sort_by(f64::total_cmp);
    put(
        "bias_instability_tau_s",
        Some(format!("{:.6e}", taus[1])),
        "τ of the minimum, median over the axes",
    );
    put(
        keys.walk.1,
        axes(f.map(|x| x.random_walk), keys.walk.0),
        "+½-slope line at τ = 3 s",
    );
}

/// `[a, b, c]` of the three axes' figures times `k`, where all three have
/// one.
fn axes(v: [Option<f64>; 3], k: f64) -> Option<String> {
    let [a, b, c] = v;
    Some(format!("[{:.6e}, {:.6e}, {:.6e}]", a? * k, b? * k, c? * k))
}

pub(crate) fn allan_cmd(imu: &std::path::Path, out: &std::path::Path) -> Result<(), ExitCode> {
    let t = table(imu)?;
    let (csv, figures) = logs::allan(&t).map_err(|e| {
        // The table's own errors name the file already.
        let (msg, name) = (e.to_string(), imu.display().to_string());
        if msg.starts_with(&name) {
            eprintln!("error: {msg}");
        } else {
            eprintln!("error: {name}: {msg}");
        }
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
