//! The real-data report's figures.

use std::path::Path;

use anyhow::Result;
use sins_experiment::realdata::aided::EpochError;

use sins_plot::{COLORS, Chart, Legend, Series, register_font, save};

use super::{Done, Manifest, outage_rows, smoothed_variant};

fn windows(epochs: &[EpochError]) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::new();
    let mut cur: Option<(usize, f64, f64)> = None;
    for e in epochs {
        match (e.outage, cur) {
            (Some(k), Some((c, a, _))) if k == c => cur = Some((c, a, e.t)),
            (Some(k), _) => {
                if let Some((_, a, b)) = cur {
                    out.push((a, b));
                }
                cur = Some((k, e.t, e.t));
            }
            (None, Some((_, a, b))) => {
                out.push((a, b));
                cur = None;
            }
            (None, None) => {}
        }
    }
    if let Some((_, a, b)) = cur {
        out.push((a, b));
    }
    out
}

/// The report's figures, each as PNG and SVG in `out`.
pub(super) fn figures(out: &Path, m: &Manifest, done: &[Done]) -> Result<()> {
    register_font()?;
    figure_track(out, m, done)?;
    figure_errors(out, m, done)?;
    figure_outage_ends(out, m, done)?;
    figure_still(out, m, done)?;
    figure_smoothed(out, m, done)?;
    figure_nis(out, m, done)
}

/// The RTK track with the withheld epochs and the estimate inside the outages.
fn figure_track(out: &Path, m: &Manifest, done: &[Done]) -> Result<()> {
    let main = &done[0].run;
    let ep = &main.epochs;
    let c = COLORS;
    let track: Vec<(f64, f64)> = ep
        .iter()
        .filter_map(|e| e.truth_ne.map(|p| (p[1], p[0])))
        .collect();
    let withheld: Vec<(f64, f64)> = ep
        .iter()
        .filter(|e| e.outage.is_some())
        .filter_map(|e| e.truth_ne.map(|p| (p[1], p[0])))
        .collect();
    let estimate: Vec<(f64, f64)> = ep
        .iter()
        .filter(|e| e.outage.is_some())
        .filter_map(|e| match (e.truth_ne, e.error_ned) {
            (Some(p), Some(d)) => Some((p[1] + d[1], p[0] + d[0])),
            _ => None,
        })
        .collect();
    save(
        &out.join("track"),
        &[Chart::new(
            "drive_0708: the RTK track, outages of the data's protocol",
            "east, m",
            "north, m",
            vec![
                Series::line("RTK-fixed track", track, c[5]),
                Series::line("withheld (outage) epochs", withheld, c[1]).markers(),
                Series::line(
                    format!("{} inside the outages", m.variant[0].label),
                    estimate,
                    c[0],
                )
                .markers(),
            ],
        )],
    )?;
    Ok(())
}

/// The main run's horizontal error with its 3σ, and the vertical error.
fn figure_errors(out: &Path, m: &Manifest, done: &[Done]) -> Result<()> {
    let main = &done[0].run;
    let ep = &main.epochs;
    let c = COLORS;
    let spans = windows(ep);
    let h: Vec<(f64, f64)> = ep
        .iter()
        .filter_map(|e| e.error_ned.map(|d| (e.t, d[0].hypot(d[1]))))
        .collect();
    let s3: Vec<(f64, f64)> = ep.iter().map(|e| (e.t, 3.0 * e.sigma_h)).collect();
    let v: Vec<(f64, f64)> = ep
        .iter()
        .filter_map(|e| e.error_ned.map(|d| (e.t, d[2].abs())))
        .collect();
    save(
        &out.join("errors"),
        &[
            Chart::new(
                format!("{}: horizontal error at the antenna", m.variant[0].label),
                "time after the first GNSS epoch, s",
                "m",
                vec![
                    Series::line("horizontal error", h, c[0]),
                    Series::line("3σ (largest axis)", s3, c[1]).dashed(),
                ],
            )
            .vbands(spans.clone(), "GNSS outage"),
            Chart::new(
                "vertical error at the antenna",
                "time after the first GNSS epoch, s",
                "m",
                vec![Series::line("|vertical error|", v, c[2])],
            )
            .vbands(spans.clone(), "GNSS outage"),
        ],
    )?;
    Ok(())
}

/// The outage-end errors of every variant on the first schedule.
fn figure_outage_ends(out: &Path, m: &Manifest, done: &[Done]) -> Result<()> {
    let main = &done[0].run;
    let mut series = Vec::new();
    for (i, d) in done
        .iter()
        .filter(|d| d.schedule == 0 && m.variant[d.variant].figure)
        .enumerate()
    {
        let pts: Vec<(f64, f64)> = outage_rows(&d.run.outages)
            .iter()
            .map(|r| {
                (
                    r["outage"].as_f64().unwrap_or(f64::NAN) + 0.06 * i as f64,
                    r["end_h_m"].as_f64().unwrap_or(f64::NAN),
                )
            })
            .collect();
        series.push(
            Series::line(
                m.variant[d.variant].label.clone(),
                pts,
                COLORS[i % COLORS.len()],
            )
            .markers(),
        );
    }
    let k = outage_rows(&main.outages).len().max(1) as f64;
    series.push(
        Series::line(
            "the publisher's median (6.79 m)",
            vec![
                (0.0, m.publisher.end_h_median_m),
                (k - 0.5, m.publisher.end_h_median_m),
            ],
            COLORS[5],
        )
        .dashed(),
    );
    save(
        &out.join("outage_ends"),
        &[Chart::new(
            "outage-end horizontal error, the data's protocol",
            "outage",
            "m",
            series,
        )
        .log_y()],
    )?;
    Ok(())
}

/// The stationarity detector's standing periods over the GNSS speed.
fn figure_still(out: &Path, m: &Manifest, done: &[Done]) -> Result<()> {
    let main = &done[0].run;
    let c = COLORS;
    if let Some(st) = &main.summary.still {
        let speed: Vec<(f64, f64)> = main.gnss_speed.clone();
        let periods: Vec<(f64, f64)> = st.periods_s.iter().map(|[a, b]| (*a, *b)).collect();
        save(
            &out.join("still"),
            &[Chart::new(
                format!(
                    "{}: standing periods found by the detector (from the filter's start)",
                    m.variant[0].label
                ),
                "time after the first GNSS epoch, s",
                "GNSS horizontal speed, m/s",
                vec![Series::line(
                    "GNSS speed (every epoch, withheld too)",
                    speed,
                    c[0],
                )],
            )
            .vbands(periods, "detector: standing (ZUPT, ZARU)")],
        )?;
    }
    Ok(())
}

/// The horizontal error inside the outages: forward against smoothed.
fn figure_smoothed(out: &Path, m: &Manifest, done: &[Done]) -> Result<()> {
    let main = &done[0].run;
    let ep = &main.epochs;
    let c = COLORS;
    let spans = windows(ep);
    if let Some(sv) = smoothed_variant(m)
        && let Some(sd) = done.iter().find(|d| d.schedule == 0 && d.variant == sv)
    {
        let h = |ep: &[EpochError]| -> Vec<(f64, f64)> {
            ep.iter()
                .filter(|e| e.outage.is_some())
                .filter_map(|e| e.error_ned.map(|d| (e.t, d[0].hypot(d[1]).max(1e-3))))
                .collect()
        };
        save(
            &out.join("smoothed"),
            &[Chart::new(
                "horizontal error inside the outages: forward and smoothed",
                "time after the first GNSS epoch, s",
                "m",
                vec![
                    Series::line(m.variant[0].label.clone(), h(ep), c[0]).markers(),
                    Series::line(m.variant[sv].label.clone(), h(&sd.run.epochs), c[2]).markers(),
                ],
            )
            .log_y()
            .vbands(spans.clone(), "GNSS outage")
            .legend(Legend::Lower)],
        )?;
    }
    Ok(())
}

/// The main run's GNSS position NIS with its 95 % interval.
fn figure_nis(out: &Path, m: &Manifest, done: &[Done]) -> Result<()> {
    let main = &done[0].run;
    let c = COLORS;
    let (lo, hi) = (main.summary.nis.bounds_95[0], main.summary.nis.bounds_95[1]);
    let mut nis = Vec::new();
    for l in main.updates.lines().skip(1) {
        let f: Vec<f64> = l
            .split(',')
            .map(|x| x.parse().unwrap_or(f64::NAN))
            .collect();
        if f.len() > 2 && f[2].is_finite() {
            nis.push((f[1], f[2]));
        }
    }
    save(
        &out.join("nis"),
        &[Chart::new(
            format!("{}: GNSS position NIS", m.variant[0].label),
            "time after the first GNSS epoch, s",
            "NIS (3 dof)",
            vec![Series::line("position NIS", nis, c[0]).markers()],
        )
        .log_y()
        .band(lo, hi, "95 % χ²(3) interval")
        .legend(Legend::Lower)],
    )?;
    Ok(())
}
