//! Changes laid over a resolved scenario: values set at dotted keys and
//! numbers scaled (the reproduction's variants, `--set`).

use super::load::reset_overlays_on_new_preset;
use crate::error::Problem;

/// Changes laid over a scenario after its `base` chain: values set at
/// dotted keys (`filter.integrator = "heun"`) and numbers scaled
/// (`sensor.gyro.bias_sigma_dps × 3`). What the reproduction's manifest
/// and the command line's `--set` use to make variants.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Overrides {
    set: Vec<(String, toml::Value)>,
    scale: Vec<(String, f64)>,
}

impl Overrides {
    /// No changes.
    #[must_use]
    pub fn none() -> Self {
        Self::default()
    }

    /// Sets `key` (dotted, e.g. `filter.integrator`) to `value`.
    #[must_use]
    pub fn set(mut self, key: &str, value: impl Into<toml::Value>) -> Self {
        self.set.push((key.to_owned(), value.into()));
        self
    }

    /// Multiplies the number (or every number of the array) at `key` by `k`.
    #[must_use]
    pub fn scale(mut self, key: &str, k: f64) -> Self {
        self.scale.push((key.to_owned(), k));
        self
    }

    /// Parses `key=value` (the value as TOML: `0.1`, `"heun"`, `[1, 2, 3]`;
    /// a bare word is taken as a string).
    pub fn parse_assignment(self, text: &str) -> Result<Self, String> {
        let (key, value) = text
            .split_once('=')
            .ok_or_else(|| format!("`{text}`: expected key=value"))?;
        let (key, value) = (key.trim(), value.trim());
        if key.is_empty() {
            return Err(format!("`{text}`: the key is empty"));
        }
        let parsed = format!("v = {value}")
            .parse::<toml::Table>()
            .ok()
            .and_then(|mut t| t.remove("v"))
            .unwrap_or_else(|| toml::Value::String(value.to_owned()));
        Ok(self.set(key, parsed))
    }

    /// The keys set or scaled, in order.
    /// Each value set, as `key=value` and as overrides of its own.
    pub(super) fn singles(&self) -> impl Iterator<Item = (String, Overrides)> + '_ {
        self.set
            .iter()
            .map(|(k, v)| (format!("{k}={v}"), Overrides::none().set(k, v.clone())))
    }

    /// Whether there is nothing to change.
    pub(super) fn is_empty(&self) -> bool {
        self.set.is_empty() && self.scale.is_empty()
    }

    pub(super) fn keys(&self) -> impl Iterator<Item = &str> {
        self.set
            .iter()
            .map(|(k, _)| k.as_str())
            .chain(self.scale.iter().map(|(k, _)| k.as_str()))
    }

    /// The string a key is set to, if it is set to one.
    pub(super) fn value_str(&self, key: &str) -> Option<&str> {
        self.set
            .iter()
            .rev()
            .find(|(k, _)| k == key)
            .and_then(|(_, v)| v.as_str())
    }

    pub(super) fn apply(&self, t: &mut toml::Table) -> Vec<Problem> {
        let mut problems = Vec::new();
        for (key, v) in &self.set {
            if key == "sensor.preset"
                && let Some(p) = v.as_str()
            {
                reset_overlays_on_new_preset(t, p);
            }
            let (parent, last) = split_key(key);
            match table_at(t, parent, true) {
                Some(tab) => {
                    tab.insert(last.to_owned(), v.clone());
                }
                None => problems.push(Problem::new(key, "cannot be set: a parent is not a table")),
            }
        }
        for (key, k) in &self.scale {
            let (parent, last) = split_key(key);
            let ok = table_at(t, parent, false)
                .and_then(|tab| tab.get_mut(last))
                .is_some_and(|v| scale_value(v, *k));
            if !ok {
                problems.push(Problem::new(
                    key,
                    "cannot be scaled: it is not a number in the resolved scenario",
                ));
            }
        }
        problems
    }
}

/// `v ← k v` for a number or an array of numbers; `false` for anything else.
fn scale_value(v: &mut toml::Value, k: f64) -> bool {
    match v {
        toml::Value::Float(x) => {
            *x *= k;
            true
        }
        toml::Value::Integer(i) => {
            *v = toml::Value::Float(*i as f64 * k);
            true
        }
        toml::Value::Array(a) => a.iter_mut().all(|x| scale_value(x, k)),
        _ => false,
    }
}

fn split_key(key: &str) -> (Vec<&str>, &str) {
    let mut parts: Vec<&str> = key.split('.').collect();
    let last = parts.pop().unwrap_or_default();
    (parts, last)
}

fn table_at<'a>(
    t: &'a mut toml::Table,
    path: Vec<&str>,
    create: bool,
) -> Option<&'a mut toml::Table> {
    let mut cur = t;
    for p in path {
        if create && !cur.contains_key(p) {
            cur.insert(p.to_owned(), toml::Value::Table(toml::Table::new()));
        }
        cur = cur.get_mut(p)?.as_table_mut()?;
    }
    Some(cur)
}
