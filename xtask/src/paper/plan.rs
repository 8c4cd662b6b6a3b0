//! The reproduction's plan, read from `configs/paper/manifest.toml`, and
//! running it.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use serde::Deserialize;
use sins_experiment::{MonteCarlo, Overrides, RunOptions, Scenario, Silent, run};

/// `configs/paper/manifest.toml`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    pub paper: PaperNumbers,
    pub quick: Quick,
    pub warm_up: Variant,
    pub run: Vec<RunEntry>,
    pub table: TableSweep,
    pub slowdown: Slowdown,
}

/// The paper's own numbers.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PaperNumbers {
    pub mismatch_ratio: f64,
    pub slowdown_28_vs_16: f64,
    /// `[dt s, RMS m, run time s]` per row.
    pub table: Vec<[f64; 3]>,
}

/// What `--quick` reduces.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Quick {
    pub runs: u64,
    pub table_rates: Vec<String>,
}

/// A scenario file with overrides.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Variant {
    pub file: String,
    #[serde(default)]
    pub runs: Option<u64>,
    /// Realisations under `--quick` when `runs` is given (default: the
    /// quick run's count, or `runs` if smaller).
    #[serde(default)]
    pub quick_runs: Option<u64>,
    /// A table variant's key that takes the rate's value (a number; e.g.
    /// `dt_s` for a file that is not one of the per-rate files).
    #[serde(default)]
    pub rate_key: Option<String>,
    #[serde(default)]
    pub set: BTreeMap<String, toml::Value>,
    #[serde(default)]
    pub scale: BTreeMap<String, f64>,
}

/// One run of the plan.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunEntry {
    pub id: String,
    #[serde(flatten)]
    pub variant: Variant,
    /// The sensitivity factor this variant applies (for the report).
    #[serde(default)]
    pub factor: Option<f64>,
    /// Which figures and tables read it.
    pub feeds: Vec<String>,
}

/// The data-rate table: every rate in every variant.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableSweep {
    pub rates: Vec<String>,
    pub feeds: Vec<String>,
    pub variant: Vec<TableVariant>,
}

/// One column of the table.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableVariant {
    pub id: String,
    #[serde(flatten)]
    pub variant: Variant,
}

/// The paired timings of the slow-down.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Slowdown {
    pub numerator: String,
    pub denominator: String,
    pub runs: u64,
    pub threads: u64,
    pub pairs: usize,
}

impl Manifest {
    /// Reads and checks the manifest.
    pub fn load(path: &Path) -> Result<Self> {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        let m: Self =
            toml::from_str(&text).with_context(|| format!("parsing {}", path.display()))?;
        if m.paper.table.len() != m.table.rates.len() {
            bail!(
                "{}: {} rates but {} rows of the paper's table",
                path.display(),
                m.table.rates.len(),
                m.paper.table.len()
            );
        }
        const KNOWN: [&str; 9] = [
            "paper_fit",
            "fig1",
            "mismatch",
            "fig2",
            "table",
            "beyond",
            "finals",
            "sensitivity",
            "report",
        ];
        for f in m.run.iter().flat_map(|r| &r.feeds).chain(&m.table.feeds) {
            if !KNOWN.contains(&f.as_str()) {
                bail!(
                    "{}: `{f}` in feeds is not a figure or table of the report (those are {})",
                    path.display(),
                    KNOWN.join(", ")
                );
            }
        }
        for r in &m.quick.table_rates {
            if !m.table.rates.contains(r) {
                bail!(
                    "{}: quick.table_rates names `{r}`, not a rate of the table",
                    path.display()
                );
            }
        }
        Ok(m)
    }
}

/// One finished run.
pub struct Exp {
    pub sc: Scenario,
    pub mc: MonteCarlo,
}

impl Exp {
    /// 3-D position RMS at the last row.
    pub fn final_rms(&self) -> f64 {
        self.mc.rows.last().map_or(f64::NAN, |r| r.rms_pos)
    }

    /// `(t, f(row))` for every row.
    pub fn series(&self, f: impl Fn(&sins_experiment::Row) -> f64) -> Vec<(f64, f64)> {
        self.mc.rows.iter().map(|r| (r.t, f(r))).collect()
    }
}

/// One row of the data-rate table: its index in the paper's table and its
/// runs by variant id.
pub struct RateRow {
    pub index: usize,
    pub runs: BTreeMap<String, Exp>,
}

impl RateRow {
    /// The run of variant `id`.
    pub fn get(&self, id: &str) -> &Exp {
        &self.runs[id]
    }
}

/// Everything the plan ran.
pub struct Runs {
    pub by_id: BTreeMap<String, Exp>,
    pub table: Vec<RateRow>,
    pub slowdown: (f64, Vec<f64>),
    pub log: Vec<String>,
}

impl Runs {
    /// The run `id` of the manifest.
    pub fn get(&self, id: &str) -> &Exp {
        &self.by_id[id]
    }
}

/// Runs the plan.
pub struct Runner<'a> {
    pub dir: PathBuf,
    pub manifest: &'a Manifest,
    pub quick: bool,
    pub log: Vec<String>,
}

fn overrides(v: &Variant, rate: Option<&str>) -> Result<Overrides> {
    let mut o = Overrides::none();
    if let (Some(key), Some(r)) = (&v.rate_key, rate) {
        let value: f64 = r
            .parse()
            .with_context(|| format!("the rate `{r}` is not a number (for `{key}`)"))?;
        o = o.set(key, value);
    }
    for (k, val) in &v.set {
        let val = match (val, rate) {
            (toml::Value::String(s), Some(r)) => toml::Value::String(s.replace("{rate}", r)),
            _ => val.clone(),
        };
        o = o.set(k, val);
    }
    for (k, f) in &v.scale {
        o = o.scale(k, *f);
    }
    Ok(o)
}

impl Runner<'_> {
    fn scenario(&self, v: &Variant, rate: Option<&str>) -> Result<Scenario> {
        let file = rate.map_or_else(|| v.file.clone(), |r| v.file.replace("{rate}", r));
        Ok(Scenario::from_file_with(
            &self.dir.join(file),
            &overrides(v, rate)?,
        )?)
    }

    fn run_one(&mut self, label: &str, v: &Variant, rate: Option<&str>) -> Result<Exp> {
        let sc = self.scenario(v, rate)?;
        let quick = self.manifest.quick.runs;
        let runs = match (v.runs, self.quick) {
            (Some(n), false) => Some(n),
            (Some(n), true) => Some(v.quick_runs.unwrap_or(quick.min(n))),
            (None, true) => Some(quick.min(sc.runs())),
            (None, false) => None,
        };
        let started = Instant::now();
        eprint!("  {label:<44} ");
        let mc = run(
            &sc,
            RunOptions {
                runs,
                ..RunOptions::default()
            },
            &Silent,
        )?;
        let line = format!(
            "{} runs × {} steps: RMS {:.3} m at {} s, {:.2} s",
            mc.runs,
            mc.steps,
            mc.rows.last().map_or(f64::NAN, |r| r.rms_pos),
            mc.rows.last().map_or(0.0, |r| r.t),
            started.elapsed().as_secs_f64()
        );
        eprintln!("{line}");
        self.log.push(format!("{label}: {line}"));
        if !mc.diverged.is_empty() {
            eprintln!(
                "    {} realisation(s) diverged; the first: {:?}",
                mc.diverged.len(),
                mc.diverged[0]
            );
        }
        Ok(Exp { sc, mc })
    }

    /// Warm-up, every run, the table, the slow-down.
    pub fn run_all(mut self) -> Result<Runs> {
        let m = self.manifest;
        let warm = self.scenario(&m.warm_up, None)?;
        run(
            &warm,
            RunOptions {
                runs: m.warm_up.runs,
                ..RunOptions::default()
            },
            &Silent,
        )?;
        let mut by_id = BTreeMap::new();
        for r in &m.run {
            let label = if r.variant.set.is_empty() && r.variant.scale.is_empty() {
                r.variant.file.clone()
            } else {
                format!("{} ({})", r.variant.file, r.id)
            };
            let e = self.run_one(&label, &r.variant, None)?;
            by_id.insert(r.id.clone(), e);
        }
        let mut table = Vec::new();
        for (index, rate) in m.table.rates.iter().enumerate() {
            if self.quick && !m.quick.table_rates.contains(rate) {
                continue;
            }
            let mut runs = BTreeMap::new();
            for v in &m.table.variant {
                let file = v.variant.file.replace("{rate}", rate);
                let label = match (&v.variant.rate_key, v.variant.set.is_empty()) {
                    (Some(key), _) => format!("{file} ({}, {key} = {rate})", v.id),
                    (None, true) => file,
                    (None, false) => format!("{file} ({})", v.id),
                };
                let e = self.run_one(&label, &v.variant, Some(rate))?;
                runs.insert(v.id.clone(), e);
            }
            table.push(RateRow { index, runs });
        }
        let slowdown = self.slowdown()?;
        Ok(Runs {
            by_id,
            table,
            slowdown,
            log: self.log,
        })
    }

    /// The median of paired run-time ratios, so that a noisy machine does
    /// not decide it.
    fn slowdown(&self) -> Result<(f64, Vec<f64>)> {
        let s = &self.manifest.slowdown;
        let num = |f: &str| Variant {
            file: f.to_owned(),
            ..Variant::default()
        };
        let b = self.scenario(&num(&s.numerator), None)?;
        let a = self.scenario(&num(&s.denominator), None)?;
        let opts = RunOptions {
            runs: Some(s.runs),
            threads: Some(s.threads),
            ..RunOptions::default()
        };
        let mut ratios = Vec::new();
        for _ in 0..s.pairs {
            let ta = run(&a, opts, &Silent)?.filter_wall_s;
            let tb = run(&b, opts, &Silent)?.filter_wall_s;
            ratios.push(tb / ta);
        }
        let mut sorted = ratios.clone();
        sorted.sort_by(f64::total_cmp);
        eprintln!(
            "  slow-down 28 vs 16 states ({} paired timings): {sorted:.2?}",
            s.pairs
        );
        Ok((sorted[sorted.len() / 2], ratios))
    }
}
