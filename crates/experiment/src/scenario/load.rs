//! Reading scenario files: the `base` chain, the defaults, overrides, and
//! keys that were renamed.

use std::path::{Path, PathBuf};

use serde::Deserialize;

pub use super::overrides::Overrides;
use super::raw::{RENAMED_PROCESS_NOISE, ScenarioSpec};
use crate::error::{Problem, ScenarioError};

/// The defaults of every scenario (`defaults.toml` of this crate).
pub const DEFAULTS: &str = include_str!("defaults.toml");

/// Tables replaced whole by a file that gives them (their keys depend on
/// one another), instead of being merged key by key.
const WHOLE_TABLES: [&str; 1] = ["filter.sigma_points"];

/// Lays `top` over `base`: tables merge key by key (except
/// [`WHOLE_TABLES`]), anything else is replaced.
fn merge(base: &mut toml::Table, top: toml::Table, prefix: &str) {
    for (k, v) in top {
        let path = super::dotted(prefix, &k);
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(t))
                if !WHOLE_TABLES.contains(&path.as_str()) =>
            {
                merge(b, t, &path);
            }
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}

/// The largest scenario file read, bytes (a scenario is a few kilobytes).
pub const MAX_SCENARIO_BYTES: u64 = 1 << 20;

/// Reads a text file of at most [`MAX_SCENARIO_BYTES`] (a scenario or a
/// sensor file); the message says what is wrong.
pub(super) fn read_small_text(path: &Path) -> Result<String, String> {
    use std::io::Read as _;
    let f = std::fs::File::open(path).map_err(|e| e.to_string())?;
    let mut bytes = Vec::new();
    f.take(MAX_SCENARIO_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| e.to_string())?;
    if bytes.len() as u64 > MAX_SCENARIO_BYTES {
        return Err(format!("larger than {MAX_SCENARIO_BYTES} bytes"));
    }
    String::from_utf8(bytes).map_err(|_| "not text (invalid UTF-8)".to_owned())
}

fn read_table(path: &Path) -> Result<toml::Table, ScenarioError> {
    use std::io::Read as _;
    let io = |message: String| ScenarioError::Io {
        path: path.to_owned(),
        message,
    };
    let f = std::fs::File::open(path).map_err(|e| io(e.to_string()))?;
    let mut bytes = Vec::new();
    f.take(MAX_SCENARIO_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| io(e.to_string()))?;
    if bytes.len() as u64 > MAX_SCENARIO_BYTES {
        return Err(io(format!(
            "larger than {MAX_SCENARIO_BYTES} bytes: not a scenario file"
        )));
    }
    let text = String::from_utf8(bytes)
        .map_err(|_| io("not text (invalid UTF-8): not a scenario file".into()))?;
    parse_table(&text, path)
}

fn parse_table(text: &str, path: &Path) -> Result<toml::Table, ScenarioError> {
    text.parse::<toml::Table>()
        .map_err(|e| ScenarioError::Parse {
            path: path.to_owned(),
            message: e.to_string(),
        })
}

fn defaults() -> toml::Table {
    DEFAULTS.parse().expect("the built-in defaults parse")
}

/// Keys of an earlier schema, each reported with the key that replaced it.
fn renamed(t: &toml::Table) -> Vec<Problem> {
    let pn = t
        .get("filter")
        .and_then(|f| f.get("process_noise"))
        .and_then(toml::Value::as_table);
    let mut p = Vec::new();
    if t.get("gnss")
        .and_then(|g| g.get("outages"))
        .is_some_and(toml::Value::is_array)
    {
        p.push(Problem::new(
            "gnss.outages",
            "is a table now: write `[gnss.outages]` with `list = [[t0, t1], …]` (the same \
             intervals), or start_s, length_s, period_s, end_margin_s for periodic outages",
        ));
    }
    if let Some(pn) = pn {
        for (old, new) in RENAMED_PROCESS_NOISE {
            if pn.contains_key(old) {
                p.push(Problem::new(
                    &format!("filter.process_noise.{old}"),
                    &format!("renamed `filter.process_noise.{new}` (same value, same unit; the key now names it)"),
                ));
            }
        }
    }
    p
}

/// The keys of `[log]` that name files.
pub const LOG_PATHS: [&str; 4] = ["imu", "imu_timetag", "gnss", "truth"];

/// Makes a `sensor.preset` that names a sensor file (`….toml`) relative to
/// `dir`, the directory of the scenario file that names it.
fn resolve_preset_path(t: &mut toml::Table, dir: &Path) {
    if let Some(toml::Value::String(v)) = t
        .get_mut("sensor")
        .and_then(toml::Value::as_table_mut)
        .and_then(|s| s.get_mut("preset"))
        && v.ends_with(".toml")
        && Path::new(v.as_str()).is_relative()
    {
        *v = dir.join(v.as_str()).to_string_lossy().into_owned();
    }
}

/// Makes the file names of `[log]` in `t` relative to `dir` (the directory
/// of the scenario file that names them), so that a scenario inheriting
/// them with `base` from elsewhere still finds them.
fn resolve_log_paths(t: &mut toml::Table, dir: &Path) {
    let Some(log) = t.get_mut("log").and_then(toml::Value::as_table_mut) else {
        return;
    };
    for k in LOG_PATHS {
        if let Some(toml::Value::String(v)) = log.get_mut(k)
            && !v.is_empty()
            && Path::new(v.as_str()).is_relative()
        {
            *v = dir.join(v.as_str()).to_string_lossy().into_owned();
        }
    }
}

/// Reads a scenario file with its `base` chain (relative to each file's
/// directory), laid over [`DEFAULTS`], then `overrides`. Fails on a missing
/// file, a TOML error, a `base` cycle, a renamed key, or a key or type the
/// schema does not know (reported against the file that holds it).
pub fn load(path: &Path, overrides: &Overrides) -> Result<ScenarioSpec, ScenarioError> {
    load_explained(path, overrides).map(|(spec, _)| spec)
}

/// Where each value of a resolved scenario was set: dotted key → the file
/// (as the chain named it), `"default"` or `"override"`. A value set as a
/// whole (an array such as `trajectory.segments`) has one entry.
pub type Origins = std::collections::BTreeMap<String, String>;

fn trace(t: &toml::Table, prefix: &str, origin: &str, out: &mut Origins) {
    for (k, v) in t {
        let key = super::dotted(prefix, k);
        match v {
            toml::Value::Table(sub) => {
                if WHOLE_TABLES.contains(&key.as_str()) {
                    let inner = format!("{key}.");
                    out.retain(|k, _| !k.starts_with(&inner));
                }
                trace(sub, &key, origin, out);
            }
            _ => {
                let inner = format!("{key}.");
                out.retain(|k, _| !k.starts_with(&inner));
                out.insert(key, origin.to_owned());
            }
        }
    }
}

/// Records that `by` named a new preset, dropping the inherited overlays.
fn dropped(origins: &mut Origins, by: &str) {
    origins.retain(|k, _| !k.starts_with("sensor.accel.") && !k.starts_with("sensor.gyro."));
    for k in ["sensor.accel", "sensor.gyro"] {
        origins.insert(
            k.to_owned(),
            format!("{by} (a new sensor.preset: inherited figures dropped)"),
        );
    }
}

/// [`load`], and where each value came from ([`Origins`]).
pub fn load_explained(
    path: &Path,
    overrides: &Overrides,
) -> Result<(ScenarioSpec, Origins), ScenarioError> {
    load_chain(path, None, overrides)
}

/// The top-level table of a scenario file (size-limited, as every
/// scenario read).
pub(crate) fn top_table(path: &Path) -> Result<toml::Table, ScenarioError> {
    read_table(path)
}

/// [`load_explained`] with the top file's table given (already read, e.g.
/// a sweep's file without its `[sweep]`).
pub(crate) fn load_chain(
    path: &Path,
    first: Option<toml::Table>,
    overrides: &Overrides,
) -> Result<(ScenarioSpec, Origins), ScenarioError> {
    let chain = read_chain(path, first)?;
    // Check each file on its own first, so that a renamed or unknown key or
    // a wrong type is reported against the file that holds it.
    for (p, t) in &chain {
        let old = renamed(t);
        if !old.is_empty() {
            return Err(ScenarioError::Invalid {
                path: p.clone(),
                problems: old,
            });
        }
        let mut alone = defaults();
        merge(&mut alone, t.clone(), "");
        from_table(alone, p)?;
    }
    let mut merged = defaults();
    let mut origins = Origins::new();
    trace(&merged, "", "default", &mut origins);
    for (file, t) in chain.into_iter().rev() {
        let preset = sensor_preset(&t).map(str::to_owned);
        if let Some(p) = preset
            && reset_overlays_on_new_preset(&mut merged, &p)
        {
            dropped(&mut origins, &file.display().to_string());
        }
        trace(&t, "", &file.display().to_string(), &mut origins);
        merge(&mut merged, t, "");
    }
    for key in overrides.keys() {
        if key == "sensor.preset" && sensor_preset(&merged) != overrides.value_str(key) {
            dropped(&mut origins, "override");
        }
        origins.insert(key.to_owned(), "override".to_owned());
    }
    finish(merged, overrides, path).map(|spec| (spec, origins))
}

/// The files of `path`'s `base` chain, `path` first (its table `first` when
/// given), each with its log and preset paths resolved against its own
/// directory and its `base` key removed: a file that cannot be read, a
/// loop, a sweep or a `base` that is not a string is an error.
fn read_chain(
    path: &Path,
    mut first: Option<toml::Table>,
) -> Result<Vec<(PathBuf, toml::Table)>, ScenarioError> {
    let mut chain: Vec<(PathBuf, toml::Table)> = Vec::new();
    let mut seen: Vec<PathBuf> = Vec::new();
    let mut next = Some(path.to_owned());
    let mut referrer: Option<PathBuf> = None;
    while let Some(p) = next.take() {
        let canonical = p.canonicalize().map_err(|e| match &referrer {
            None => ScenarioError::Io {
                path: p.clone(),
                message: e.to_string(),
            },
            Some(r) => ScenarioError::Invalid {
                path: r.clone(),
                problems: vec![Problem::new(
                    "base",
                    &format!("cannot read `{}`: {e}", p.display()),
                )],
            },
        })?;
        if seen.contains(&canonical) {
            return Err(ScenarioError::Invalid {
                path: path.to_owned(),
                problems: vec![Problem::new(
                    "base",
                    &format!(
                        "`{}` inherits from itself (through the base chain)",
                        p.display()
                    ),
                )],
            });
        }
        let mut table = match first.take() {
            Some(t) => t,
            None => read_table(&p)?,
        };
        if table.contains_key("sweep") {
            return Err(ScenarioError::Invalid {
                path: p,
                problems: vec![Problem::new(
                    "sweep",
                    "this file is a sweep (a grid of scenarios): expand it with `sins sweep \
                     plan FILE` and run its tasks with `sins sweep run FILE --task I` (a base \
                     file may not hold a [sweep])",
                )],
            });
        }
        resolve_log_paths(&mut table, p.parent().unwrap_or(Path::new(".")));
        resolve_preset_path(&mut table, p.parent().unwrap_or(Path::new(".")));
        if let Some(b) = table.remove("base") {
            let toml::Value::String(b) = b else {
                return Err(ScenarioError::Invalid {
                    path: p,
                    problems: vec![Problem::new("base", "must be a file name (a string)")],
                });
            };
            let dir = p.parent().unwrap_or(Path::new("."));
            next = Some(dir.join(b));
            referrer = Some(p.clone());
        }
        chain.push((p.clone(), table));
        seen.push(canonical);
    }
    Ok(chain)
}

/// The `sensor.preset` a table sets, if it sets one.
fn sensor_preset(t: &toml::Table) -> Option<&str> {
    t.get("sensor")?.as_table()?.get("preset")?.as_str()
}

/// The sensor figures a file lays over its preset (`[sensor.accel]`,
/// `[sensor.gyro]`) belong to that preset: a file or override naming a
/// *different* preset starts from the new preset's own figures, so the
/// overlays inherited so far are dropped. (Naming the same preset again
/// keeps them.)
/// Whether it dropped them.
pub(super) fn reset_overlays_on_new_preset(merged: &mut toml::Table, preset: &str) -> bool {
    let Some(sensor) = merged.get_mut("sensor").and_then(toml::Value::as_table_mut) else {
        return false;
    };
    if sensor.get("preset").and_then(toml::Value::as_str) == Some(preset) {
        return false;
    }
    for k in ["accel", "gyro"] {
        sensor.insert(k.to_owned(), toml::Value::Table(toml::Table::new()));
    }
    true
}

/// Parses a scenario given as text (no `base`), laid over [`DEFAULTS`].
pub fn parse(
    text: &str,
    origin: &Path,
    overrides: &Overrides,
) -> Result<ScenarioSpec, ScenarioError> {
    let mut top = parse_table(text, origin)?;
    resolve_log_paths(&mut top, origin.parent().unwrap_or(Path::new(".")));
    resolve_preset_path(&mut top, origin.parent().unwrap_or(Path::new(".")));
    if top.remove("base").is_some() {
        return Err(ScenarioError::Invalid {
            path: origin.to_owned(),
            problems: vec![Problem::new(
                "base",
                "only scenario files read from disk may inherit",
            )],
        });
    }
    let old = renamed(&top);
    if !old.is_empty() {
        return Err(ScenarioError::Invalid {
            path: origin.to_owned(),
            problems: old,
        });
    }
    let mut merged = defaults();
    merge(&mut merged, top, "");
    finish(merged, overrides, origin)
}

fn finish(
    mut merged: toml::Table,
    overrides: &Overrides,
    path: &Path,
) -> Result<ScenarioSpec, ScenarioError> {
    let before = (!overrides.is_empty()).then(|| merged.clone());
    let problems = overrides.apply(&mut merged);
    if !problems.is_empty() {
        return Err(ScenarioError::Invalid {
            path: path.to_owned(),
            problems,
        });
    }
    from_table(merged, path).map_err(|e| match (&e, before) {
        (ScenarioError::Parse { .. }, Some(before)) => blame_override(e, &before, overrides, path),
        _ => e,
    })
}

/// A parse error of the scenario with its overrides laid over `before`
/// (the files alone, which parse): the first `--set` assignment that fails
/// by itself takes the blame, else the error stands.
fn blame_override(
    e: ScenarioError,
    before: &toml::Table,
    overrides: &Overrides,
    path: &Path,
) -> ScenarioError {
    for (assignment, single) in overrides.singles() {
        let mut t = before.clone();
        if !single.apply(&mut t).is_empty() {
            continue;
        }
        if let Err(ScenarioError::Parse { message, .. }) = from_table(t, path) {
            return ScenarioError::Override {
                path: path.to_owned(),
                assignment,
                message: message.split_whitespace().collect::<Vec<_>>().join(" "),
            };
        }
    }
    e
}

fn from_table(t: toml::Table, path: &Path) -> Result<ScenarioSpec, ScenarioError> {
    ScenarioSpec::deserialize(toml::Value::Table(t)).map_err(|e| ScenarioError::Parse {
        path: path.to_owned(),
        message: did_you_mean(&e.to_string()),
    })
}

/// Adds "did you mean `…`?" to serde's "unknown field `x`, expected one of
/// `a`, `b`, …" when one of the expected names is close to `x` (a small
/// edit distance, or `x` a prefix of it).
fn did_you_mean(message: &str) -> String {
    let Some(rest) = message.strip_prefix("unknown field `") else {
        return message.to_owned();
    };
    let Some((given, rest)) = rest.split_once('`') else {
        return message.to_owned();
    };
    let Some(list) = rest.split_once("expected one of ").map(|(_, l)| l) else {
        return message.to_owned();
    };
    let line = list.lines().next().unwrap_or("");
    let best = line
        .split(", ")
        .map(|c| c.trim().trim_matches('`'))
        .filter(|c| !c.is_empty())
        .map(|c| (strsim::damerau_levenshtein(given, c), c))
        .filter(|(d, c)| *d <= (given.len() / 3).max(2) || c.starts_with(given))
        .min_by_key(|(d, _)| *d);
    match best {
        Some((_, c)) => {
            let (first, tail) = message.split_once('\n').unwrap_or((message, ""));
            let sep = if tail.is_empty() { "" } else { "\n" };
            format!("{first}; did you mean `{c}`?{sep}{tail}")
        }
        None => message.to_owned(),
    }
}

#[cfg(test)]
mod suggestions {
    use super::did_you_mean;

    #[test]
    fn a_misspelt_key_gets_the_closest_known_one() {
        let m = "unknown field `dt`, expected one of `name`, `dt_s`, `duration_s`\nin `x`";
        assert_eq!(
            did_you_mean(m),
            "unknown field `dt`, expected one of `name`, `dt_s`, `duration_s`; did you mean \
             `dt_s`?\nin `x`"
        );
        let m = "unknown field `knd`, expected one of `kind`, `states`";
        assert!(did_you_mean(m).ends_with("did you mean `kind`?"));
        // Nothing close: the message as it was.
        let m = "unknown field `zzzzzz`, expected one of `kind`, `states`";
        assert_eq!(did_you_mean(m), m);
        assert_eq!(did_you_mean("invalid type"), "invalid type");
    }
}
