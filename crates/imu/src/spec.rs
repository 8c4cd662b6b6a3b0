//! The raw, serialisable description of a sensor (datasheet figures in
//! datasheet units) and its validating conversion into an [`ImuModel`].

use std::collections::BTreeMap;

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::model::{GaussMarkov, ImuModel, TriadModel};
use crate::units::{Quantity, Triad, parse_key};

/// A figure's value: one number for all three axes, or `[x, y, z]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Figure {
    /// The same value on every axis.
    All(f64),
    /// One value per axis.
    Axes([f64; 3]),
}

impl Figure {
    fn to_vector(self) -> Vector3<f64> {
        match self {
            Self::All(v) => Vector3::repeat(v),
            Self::Axes(a) => Vector3::from(a),
        }
    }
}

/// A sensor as written in a sensor file or a scenario: datasheet figures,
/// each under a key `<figure>_<unit>` (see [`crate::units`]), and where each
/// figure came from.
///
/// ```toml
/// name = "example"
/// sample_rate_hz = 100.0
///
/// [gyro]
/// noise_density_dps_rthz = 0.05
/// bias_sigma_deg_h = [10.0, 10.0, 20.0]
///
/// [accel]
/// vrw_m_s_rth = 0.1
///
/// [sources]
/// "gyro.noise_density_dps_rthz" = "datasheet table 1"
/// ```
///
/// It is only a description: [`SensorSpec::to_model`] checks it and gives
/// the validated [`ImuModel`] in SI units.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorSpec {
    /// Short name (the preset name for presets).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// What the sensor is.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// The part's output data rate, Hz (informational).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sample_rate_hz: Option<f64>,
    /// Accelerometer figures.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub accel: BTreeMap<String, Figure>,
    /// Gyro figures.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub gyro: BTreeMap<String, Figure>,
    /// Where each figure comes from: `"gyro.noise_density_dps_rthz" = "…"`.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub sources: BTreeMap<String, String>,
}

/// One problem in a [`SensorSpec`], with the key it concerns.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{key}: {message}")]
pub struct SpecError {
    /// Key path relative to the sensor table, e.g. `gyro.noise_density_dps_rthz`.
    pub key: String,
    /// What is wrong.
    pub message: String,
}

fn err(key: impl Into<String>, message: impl Into<String>) -> SpecError {
    SpecError {
        key: key.into(),
        message: message.into(),
    }
}

/// The figures of one triad after unit conversion, by quantity.
struct Resolved {
    values: BTreeMap<Quantity, (String, Vector3<f64>)>,
}

fn resolve(
    triad: Triad,
    figures: &BTreeMap<String, Figure>,
    errors: &mut Vec<SpecError>,
) -> Resolved {
    let mut values: BTreeMap<Quantity, (String, Vector3<f64>)> = BTreeMap::new();
    for (key, fig) in figures {
        let path = format!("{triad}.{key}");
        let (q, unit) = match parse_key(triad, key) {
            Ok(x) => x,
            Err(e) => {
                errors.push(err(&path, e.reason()));
                continue;
            }
        };
        if !q.per_axis() && matches!(fig, Figure::Axes(_)) {
            errors.push(err(&path, "must be one number, not one per axis"));
            continue;
        }
        let raw = fig.to_vector();
        if let Some(bad) = raw.iter().find(|v| !v.is_finite()) {
            errors.push(err(&path, format!("must be finite, got {bad}")));
            continue;
        }
        if let Some((other, _)) = values.get(&q) {
            errors.push(err(
                &path,
                format!(
                    "gives {} a second time (also given as `{triad}.{other}`); give it once",
                    q.stem()
                ),
            ));
            continue;
        }
        values.insert(q, (key.clone(), raw.map(|v| unit.to_si(v))));
    }
    Resolved { values }
}

impl Resolved {
    fn get(&self, q: Quantity) -> Option<Vector3<f64>> {
        self.values.get(&q).map(|(_, v)| *v)
    }
    fn key(&self, triad: Triad, q: Quantity) -> String {
        self.values.get(&q).map_or_else(
            || format!("{triad}.{}", q.stem()),
            |(k, _)| format!("{triad}.{k}"),
        )
    }
}

fn build_triad(
    triad: Triad,
    figures: &BTreeMap<String, Figure>,
    errors: &mut Vec<SpecError>,
) -> Option<TriadModel> {
    let before = errors.len();
    let r = resolve(triad, figures, errors);
    let z = Vector3::zeros();
    let gm = match (
        r.get(Quantity::BiasInstability),
        r.get(Quantity::BiasInstabilityTau),
    ) {
        (Some(sigma), Some(tau)) => Some(GaussMarkov { sigma, tau: tau.x }),
        (None, None) => None,
        (Some(_), None) => {
            errors.push(err(
                r.key(triad, Quantity::BiasInstability),
                format!("needs its correlation time `{triad}.bias_instability_tau_s` as well"),
            ));
            None
        }
        (None, Some(_)) => {
            errors.push(err(
                r.key(triad, Quantity::BiasInstabilityTau),
                format!("is given without `{triad}.bias_instability_…`"),
            ));
            None
        }
    };
    let b = TriadModel::builder(triad)
        .noise_density(r.get(Quantity::NoiseDensity).unwrap_or(z))
        .bias(r.get(Quantity::Bias).unwrap_or(z))
        .bias_sigma(r.get(Quantity::BiasSigma).unwrap_or(z))
        .scale_factor(r.get(Quantity::ScaleFactor).unwrap_or(z))
        .scale_factor_sigma(r.get(Quantity::ScaleFactorSigma).unwrap_or(z))
        .bias_instability(gm)
        .random_walk(r.get(Quantity::RandomWalk).unwrap_or(z))
        .range(r.get(Quantity::Range).map(|v| v.x))
        .quantum(r.get(Quantity::Quantum).map(|v| v.x));
    // Check each constraint on the SI value and report it against the key
    // and the value as written, one error per key.
    type Check = (Quantity, fn(f64) -> bool, &'static str);
    let checks: [Check; 9] = [
        (Quantity::NoiseDensity, |x| x >= 0.0, "must be ≥ 0"),
        (Quantity::BiasSigma, |x| x >= 0.0, "must be ≥ 0"),
        (
            Quantity::ScaleFactor,
            |x| x > -1.0,
            "must be above -100 % (the gain 1 + s must stay positive)",
        ),
        (Quantity::ScaleFactorSigma, |x| x >= 0.0, "must be ≥ 0"),
        (Quantity::BiasInstability, |x| x >= 0.0, "must be ≥ 0"),
        (Quantity::BiasInstabilityTau, |x| x > 0.0, "must be > 0"),
        (Quantity::RandomWalk, |x| x >= 0.0, "must be ≥ 0"),
        (Quantity::Range, |x| x > 0.0, "must be > 0"),
        (Quantity::Quantum, |x| x > 0.0, "must be > 0"),
    ];
    for (q, ok, msg) in checks {
        if let Some((key, v)) = r.values.get(&q)
            && let Some(i) = (0..3).find(|&i| !ok(v[i]))
        {
            let written = figures[key].to_vector()[i];
            errors.push(err(
                format!("{triad}.{key}"),
                format!("{msg}, got {written}"),
            ));
        }
    }
    if errors.len() > before {
        return None;
    }
    match b.build() {
        Ok(m) => Some(m),
        Err(e) => {
            errors.push(err(triad.key(), e.to_string()));
            None
        }
    }
}

impl SensorSpec {
    /// Checks every figure and converts the description into a validated
    /// model, reporting **every** problem at once with its key.
    ///
    /// ```
    /// use sins_imu::SensorSpec;
    /// let spec: SensorSpec = toml::from_str(r#"
    ///     [gyro]
    ///     noise_density_dps_rthz = 0.05
    ///     [accel]
    ///     noise_density_mg_rthz = -1.0
    ///     bias_sigma_furlongs = 2.0
    /// "#).unwrap();
    /// let errors = spec.to_model().unwrap_err();
    /// assert_eq!(errors.len(), 2);
    /// assert_eq!(
    ///     errors[0].to_string(),
    ///     "accel.bias_sigma_furlongs: unknown unit; bias_sigma is accepted as \
    ///      bias_sigma_m_s2, bias_sigma_g, bias_sigma_mg, bias_sigma_ug"
    /// );
    /// assert_eq!(errors[1].to_string(), "accel.noise_density_mg_rthz: must be ≥ 0, got -1");
    /// let ok: SensorSpec = toml::from_str("[gyro]\nnoise_density_dps_rthz = 0.05").unwrap();
    /// let g = ok.to_model().unwrap();
    /// assert!((g.gyro().noise_density().x - 0.05f64.to_radians()).abs() < 1e-18);
    /// ```
    pub fn to_model(&self) -> Result<ImuModel, Vec<SpecError>> {
        let mut errors = Vec::new();
        let accel = build_triad(Triad::Accel, &self.accel, &mut errors);
        let gyro = build_triad(Triad::Gyro, &self.gyro, &mut errors);
        if let Some(rate) = self.sample_rate_hz
            && !(rate.is_finite() && rate > 0.0)
        {
            errors.push(err(
                "sample_rate_hz",
                format!("must be finite and > 0, got {rate}"),
            ));
        }
        for key in self.sources.keys() {
            if !self.has_figure(key) {
                errors.push(err(
                    format!("sources.\"{key}\""),
                    "names no figure of this sensor (expected `accel.<figure>` or `gyro.<figure>` as written above)",
                ));
            }
        }
        match (accel, gyro) {
            (Some(a), Some(g)) if errors.is_empty() => {
                ImuModel::new(a, g).map_err(|e| vec![err("sensor", e.to_string())])
            }
            _ => Err(errors),
        }
    }

    fn has_figure(&self, path: &str) -> bool {
        match path.split_once('.') {
            Some(("accel", k)) => self.accel.contains_key(k),
            Some(("gyro", k)) => self.gyro.contains_key(k),
            _ => false,
        }
    }

    /// The figures whose key has no entry in [`SensorSpec::sources`].
    ///
    /// ```
    /// let s: sins_imu::SensorSpec = toml::from_str(
    ///     "[gyro]\nrange_dps = 300\nquantum_dps = 0.07\n[sources]\n\"gyro.range_dps\" = \"datasheet\"",
    /// ).unwrap();
    /// assert_eq!(s.unsourced(), ["gyro.quantum_dps"]);
    /// ```
    #[must_use]
    pub fn unsourced(&self) -> Vec<String> {
        let all = self
            .accel
            .keys()
            .map(|k| format!("accel.{k}"))
            .chain(self.gyro.keys().map(|k| format!("gyro.{k}")));
        all.filter(|k| !self.sources.contains_key(k)).collect()
    }

    /// This sensor with the figures of `top` laid over it.
    ///
    /// A figure in `top` replaces the same **quantity** in `self`, whatever
    /// unit either gives it in (`noise_density_rad_s_rthz` in `top` replaces
    /// `noise_density_dps_rthz` below it); the replaced figure's source goes
    /// with it. `name`, `description` and `sample_rate_hz` are taken from
    /// `top` when it has them. Keys that do not parse are reported.
    ///
    /// ```
    /// use sins_imu::SensorSpec;
    /// let base: SensorSpec = toml::from_str("[gyro]\nnoise_density_dps_rthz = 0.05\nrange_dps = 300").unwrap();
    /// let top: SensorSpec = toml::from_str("[gyro]\nnoise_density_rad_s_rthz = 1e-3").unwrap();
    /// let both = base.overlay(&top).unwrap();
    /// assert_eq!(both.gyro.len(), 2);
    /// assert_eq!(both.to_model().unwrap().gyro().noise_density().x, 1e-3);
    /// ```
    pub fn overlay(&self, top: &SensorSpec) -> Result<SensorSpec, Vec<SpecError>> {
        let mut errors = Vec::new();
        let mut out = self.clone();
        for (triad, top_figs) in [(Triad::Accel, &top.accel), (Triad::Gyro, &top.gyro)] {
            let base_figs = match triad {
                Triad::Accel => &mut out.accel,
                Triad::Gyro => &mut out.gyro,
            };
            for (key, fig) in top_figs {
                let q = match parse_key(triad, key) {
                    Ok((q, _)) => q,
                    Err(e) => {
                        errors.push(err(format!("{triad}.{key}"), e.reason()));
                        continue;
                    }
                };
                let replaced: Vec<String> = base_figs
                    .keys()
                    .filter(|k| parse_key(triad, k).is_ok_and(|(bq, _)| bq == q))
                    .cloned()
                    .collect();
                for k in replaced {
                    base_figs.remove(&k);
                    out.sources.remove(&format!("{triad}.{k}"));
                }
                base_figs.insert(key.clone(), *fig);
            }
        }
        out.sources
            .extend(top.sources.iter().map(|(k, v)| (k.clone(), v.clone())));
        if top.name.is_some() {
            out.name.clone_from(&top.name);
        }
        if top.description.is_some() {
            out.description.clone_from(&top.description);
        }
        if top.sample_rate_hz.is_some() {
            out.sample_rate_hz = top.sample_rate_hz;
        }
        if errors.is_empty() {
            Ok(out)
        } else {
            Err(errors)
        }
    }
}
