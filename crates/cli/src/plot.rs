//! `sins plot`: the figures of a result directory.

use std::process::ExitCode;

use sins_experiment::files::summary::RunSummary;
use sins_plot::{COLORS, Chart, Series};

/// `rms.csv` as columns by name (an empty field is NaN).
pub(crate) fn read_rms(path: &std::path::Path) -> Result<Vec<(String, Vec<f64>)>, String> {
    const MAX: u64 = 1 << 29;
    let len = std::fs::metadata(path)
        .map_err(|e| format!("{}: {e}", path.display()))?
        .len();
    if len > MAX {
        return Err(format!("{}: larger than {MAX} bytes", path.display()));
    }
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut lines = text.lines();
    let header = lines
        .next()
        .ok_or_else(|| format!("{}: empty", path.display()))?;
    let mut cols: Vec<(String, Vec<f64>)> = header
        .split(',')
        .map(|h| (h.trim().to_owned(), Vec::new()))
        .collect();
    for (i, l) in lines.enumerate() {
        let fields: Vec<&str> = l.split(',').collect();
        if fields.len() != cols.len() {
            return Err(format!(
                "{}, line {}: {} fields, the header has {}",
                path.display(),
                i + 2,
                fields.len(),
                cols.len()
            ));
        }
        for (c, f) in cols.iter_mut().zip(fields) {
            let f = f.trim();
            let v = if f.is_empty() {
                f64::NAN
            } else {
                f.parse::<f64>().map_err(|_| {
                    format!("{}, line {}: `{f}` is not a number", path.display(), i + 2)
                })?
            };
            c.1.push(v);
        }
    }
    Ok(cols)
}

pub(crate) fn plot_cmd(dir: &std::path::Path, out: &std::path::Path) -> Result<(), ExitCode> {
    let bad = |msg: String| {
        eprintln!("error: {msg}");
        ExitCode::from(2)
    };
    let path = dir.join("rms.csv");
    let cols = Columns {
        cols: read_rms(&path).map_err(bad)?,
        path,
    };
    // The summary gives the title and the NEES bounds; a directory without
    // a readable one (an older sins, a copied rms.csv) is still plotted.
    let summary = std::fs::read_to_string(dir.join("summary.json"))
        .ok()
        .and_then(|t| RunSummary::from_json(&t).ok());
    let name = summary
        .as_ref()
        .map_or_else(|| "run".to_owned(), |s| s.scenario.clone());
    let runs = summary.as_ref().map_or(0, |s| s.runs);
    let rms = rms_charts(&cols, &name, runs).map_err(bad)?;
    let nees = nees_chart(&cols, &name, summary.as_ref()).map_err(bad)?;
    sins_plot::register_font().map_err(|e| bad(e.to_string()))?;
    let fail = |e: sins_plot::PlotError| {
        eprintln!("error: {e}");
        ExitCode::FAILURE
    };
    sins_plot::save(&out.join("rms"), &rms).map_err(fail)?;
    let mut written = vec!["rms.png", "rms.svg"];
    if let Some(c) = nees {
        sins_plot::save(&out.join("nees"), &[c]).map_err(fail)?;
        written.extend(["nees.png", "nees.svg"]);
    }
    println!("{}: {}", out.display(), written.join(", "));
    Ok(())
}

/// The columns of an `rms.csv`, by name.
struct Columns {
    path: std::path::PathBuf,
    cols: Vec<(String, Vec<f64>)>,
}

impl Columns {
    /// Column `name`; its absence is an error naming the file.
    fn col(&self, name: &str) -> Result<&[f64], String> {
        self.cols
            .iter()
            .find(|(h, _)| h == name)
            .map(|(_, v)| v.as_slice())
            .ok_or_else(|| {
                format!(
                    "{}: no column `{name}` (not an rms.csv of `sins run`?)",
                    self.path.display()
                )
            })
    }

    /// Column `name` where the file has it with a finite value (an rms.csv
    /// of an older sins may not).
    fn optional(&self, name: &str) -> Option<&[f64]> {
        self.col(name)
            .ok()
            .filter(|v| v.iter().any(|x| x.is_finite()))
    }

    /// `(t, y)` points against the `t` column.
    fn pts(&self, y: &[f64]) -> Result<Vec<(f64, f64)>, String> {
        Ok(self
            .col("t")?
            .iter()
            .copied()
            .zip(y.iter().copied())
            .collect())
    }

    /// `(t, y)` points of column `name`.
    fn line(&self, name: &str) -> Result<Vec<(f64, f64)>, String> {
        self.pts(self.col(name)?)
    }
}

/// The position, velocity and attitude RMS charts, with the 3-D RMS's 95 %
/// band and the filter's mean σ where the file has them.
fn rms_charts(cols: &Columns, name: &str, runs: u64) -> Result<[Chart; 3], String> {
    cols.col("t")?;
    let mut position = vec![
        Series::line("3-D", cols.line("rms_pos")?, COLORS[5]),
        Series::line("x (north)", cols.line("rms_pos_x")?, COLORS[0]),
        Series::line("y (east)", cols.line("rms_pos_y")?, COLORS[1]),
        Series::line("z (down)", cols.line("rms_pos_z")?, COLORS[2]),
    ];
    if let (Some(lo), Some(hi)) = (cols.optional("rms_pos_lo95"), cols.optional("rms_pos_hi95")) {
        position.push(Series::line("3-D, 95 % band", cols.pts(lo)?, COLORS[5]).dashed());
        position.push(Series::line("", cols.pts(hi)?, COLORS[5]).dashed());
    }
    let mut velocity = vec![Series::line("3-D", cols.line("rms_vel")?, COLORS[0])];
    let mut attitude = vec![Series::line("angle", cols.line("rms_att_deg")?, COLORS[3])];
    for (series, sigma, label) in [
        (&mut position, "sigma_pos", "3-D, the filter's σ"),
        (&mut velocity, "sigma_vel", "3-D, the filter's σ"),
        (&mut attitude, "sigma_att_deg", "the filter's σ"),
    ] {
        if let Some(s) = cols.optional(sigma) {
            series.push(Series::line(label, cols.pts(s)?, COLORS[4]));
        }
    }
    let chart = |title: String, y_label: &str, series| Chart::new(title, "t, s", y_label, series);
    Ok([
        chart(
            format!("{name}: position RMS over {runs} realisations"),
            "m",
            position,
        ),
        chart("velocity RMS".into(), "m/s", velocity),
        chart("attitude-error RMS".into(), "deg", attitude),
    ])
}

/// The average position NEES with the summary's 95 % bounds and 99.9 %
/// band, on a log scale when it spans more than a factor 100; `None` when
/// the run has no NEES (no filter).
fn nees_chart(
    cols: &Columns,
    name: &str,
    summary: Option<&RunSummary>,
) -> Result<Option<Chart>, String> {
    let nees = cols.col("nees_pos")?;
    if !nees.iter().any(|v| v.is_finite()) {
        return Ok(None);
    }
    let t = cols.col("t")?;
    let finite = |[a, b]: [f64; 2]| (a.is_finite() && b.is_finite()).then_some((a, b));
    let b95 = summary.and_then(|s| finite(s.last.nees_position_bounds_95));
    let b999 = summary
        .and_then(|s| s.consistency.as_ref())
        .and_then(|c| finite(c.nees_position_band_999));
    let mut series = vec![Series::line(
        "average position NEES",
        cols.pts(nees)?,
        COLORS[0],
    )];
    if let Some((lo, hi)) = b95 {
        let flat = |v: f64| vec![(t[0], v), (t[t.len() - 1], v)];
        series.push(Series::line("95 % lower bound", flat(lo), COLORS[2]).dashed());
        series.push(Series::line("95 % upper bound", flat(hi), COLORS[4]).dashed());
    }
    let (lo, hi) = nees
        .iter()
        .filter(|v| v.is_finite() && **v > 0.0)
        .fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(*v), b.max(*v)));
    let mut c = Chart::new(
        format!("{name}: average position NEES (3 dof)"),
        "t, s",
        "NEES",
        series,
    );
    c.log_y = hi > 100.0 * lo;
    c.band = b999.map(|(a, b)| (a, b, "99.9 % band".to_owned()));
    Ok(Some(c))
}
