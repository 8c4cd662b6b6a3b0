//! The report's figures, drawn from the runs of the plan.

use std::path::Path;

use anyhow::Result;

use super::plan::{Exp, PaperNumbers, RateRow, Runs};
use sins_plot::{COLORS, Chart, Legend, RGBColor, Series, save};

/// An experiment's 3-D position RMS over time and, shaded, its 95 % band.
fn rms_with_band(label: &str, e: &Exp, color: RGBColor) -> [Series; 2] {
    [
        Series::area(
            "",
            e.series(|r| r.rms_pos_ci95.0),
            e.series(|r| r.rms_pos_ci95.1),
            color,
        ),
        Series::line(label, e.series(|r| r.rms_pos), color),
    ]
}

/// Draws every figure of the report into `out` (PNG and SVG).
pub fn figures(out: &Path, runs: &Runs, paper: &PaperNumbers) -> Result<()> {
    time_figures(out, runs)?;
    let paper_rms: Vec<(f64, f64)> = paper.table.iter().map(|r| (r[0], r[1])).collect();
    let paper_time: Vec<(f64, f64)> = paper.table.iter().map(|r| (r[0], r[2])).collect();
    let pick = |f: &dyn Fn(&RateRow) -> f64| -> Vec<(f64, f64)> {
        runs.table
            .iter()
            .map(|r| (paper.table[r.index][0], f(r)))
            .collect()
    };
    table_figure(out, &pick, &paper_rms, paper_time)?;
    paper_fit(out, runs, &pick, &paper_rms)?;
    beyond_figure(out, runs, &pick, paper_rms)
}

/// Figs. 1 and 2 and the mismatch: the position RMS over time.
fn time_figures(out: &Path, runs: &Runs) -> Result<()> {
    let c = COLORS;
    let fig1 = runs.get("fig1");
    let mismatch = runs.get("mismatch");
    let fig2 = runs.get("fig2");
    let fig2cal = runs.get("fig2-calibrated");
    save(
        &out.join("fig1"),
        &[Chart::new(
            "Fig. 1: 16 states, ideal sensor model",
            "time, s",
            "position RMS over realisations, m",
            vec![
                Series::area(
                    "3-D, 95 % band",
                    fig1.series(|r| r.rms_pos_ci95.0),
                    fig1.series(|r| r.rms_pos_ci95.1),
                    c[0],
                ),
                Series::line("3-D", fig1.series(|r| r.rms_pos), c[0]),
                Series::line("filter's σ", fig1.series(|r| r.sigma_pos), c[4]),
                Series::line("north (x)", fig1.series(|r| r.rms_pos_axis[0]), c[1]).dashed(),
                Series::line("east (y)", fig1.series(|r| r.rms_pos_axis[1]), c[2]).dashed(),
                Series::line("down (z)", fig1.series(|r| r.rms_pos_axis[2]), c[3]).dashed(),
            ],
        )],
    )?;
    save(
        &out.join("mismatch"),
        &[Chart::new(
            "Model mismatch: 16-state filter on eq. (7) data",
            "time, s",
            "3-D position RMS, m",
            [
                rms_with_band("Fig. 1 (ideal sensor)", fig1, c[0]),
                rms_with_band("mismatch (real sensor, ideal model)", mismatch, c[1]),
            ]
            .into_iter()
            .flatten()
            .collect(),
        )],
    )?;
    save(
        &out.join("fig2"),
        &[Chart::new(
            "Fig. 2: 28 states on the real sensor",
            "time, s",
            "3-D position RMS, m",
            [
                rms_with_band("Fig. 1 (16 states, ideal sensor)", fig1, c[0]),
                rms_with_band("mismatch (16 states, real sensor)", mismatch, c[1]),
                rms_with_band("28 states, from the prior mean", fig2, c[4]),
            ]
            .into_iter()
            .flatten()
            .chain([Series::line(
                "28 states, calibrated start (band as Fig. 1's)",
                fig2cal.series(|r| r.rms_pos),
                c[2],
            )
            .dashed()])
            .collect(),
        )],
    )?;
    Ok(())
}

/// The data-rate table as figures: the final RMS and the run time against
/// the discretisation time, beside the paper's.
fn table_figure(
    out: &Path,
    pick: &Pick<'_>,
    paper_rms: &[(f64, f64)],
    paper_time: Vec<(f64, f64)>,
) -> Result<()> {
    let c = COLORS;
    save(
        &out.join("table"),
        &[
            Chart::new(
                "Position RMS at 60 s vs discretisation time",
                "discretisation time, s",
                "3-D position RMS at 60 s, m",
                vec![
                    final_band(pick, "analytic", c[0]),
                    Series::line(
                        "ours, per step, truth analytic (95 % band shaded)",
                        pick(&|r| r.get("analytic").final_rms()),
                        c[0],
                    ),
                    Series::line(
                        "ours, per step, truth same discretisation",
                        pick(&|r| r.get("same_discretisation").final_rms()),
                        c[1],
                    )
                    .dashed(),
                    final_band(pick, "common", c[2]),
                    Series::line(
                        "ours, common noise path (819.2 Hz), truth analytic",
                        pick(&|r| r.get("common").final_rms()),
                        c[2],
                    ),
                    Series::line("paper (MATLAB)", paper_rms.to_vec(), c[5]).markers(),
                ],
            )
            .log_x()
            .log_y()
            .legend(Legend::Lower),
            Chart::new(
                "Run time of the Monte Carlo vs discretisation time",
                "discretisation time, s",
                "wall time of the Monte Carlo, s",
                vec![
                    Series::line(
                        "ours, truth analytic",
                        pick(&|r| r.get("analytic").mc.filter_wall_s),
                        c[0],
                    ),
                    Series::line(
                        "ours, truth same discretisation",
                        pick(&|r| r.get("same_discretisation").mc.filter_wall_s),
                        c[1],
                    )
                    .dashed(),
                    Series::line("paper (MATLAB, 2010 laptop, 50 runs)", paper_time, c[5])
                        .markers(),
                ],
            )
            .log_x()
            .log_y()
            .legend(Legend::Lower),
        ],
    )?;
    Ok(())
}

/// Beyond the paper: the integrators compared, and UKF against EKF with
/// the NEES.
fn beyond_figure(
    out: &Path,
    runs: &Runs,
    pick: &Pick<'_>,
    paper_rms: Vec<(f64, f64)>,
) -> Result<()> {
    let c = COLORS;
    let fig1 = runs.get("fig1");
    let ekf = runs.get("fig1-ekf");
    let (lo, hi) = fig1.mc.nees_pos_bounds;
    save(
        &out.join("beyond"),
        &[
            Chart::new(
                "Integrator: paper (Euler) vs Heun, truth analytic",
                "discretisation time, s",
                "3-D position RMS at 60 s, m",
                vec![
                    final_band(pick, "analytic", c[0]),
                    Series::line(
                        "paper integrator (95 % band shaded)",
                        pick(&|r| r.get("analytic").final_rms()),
                        c[0],
                    ),
                    final_band(pick, "analytic_heun", c[2]),
                    Series::line(
                        "Heun (trapezoidal)",
                        pick(&|r| r.get("analytic_heun").final_rms()),
                        c[2],
                    )
                    .dashed(),
                    Series::line("paper (MATLAB)", paper_rms, c[5]).markers(),
                ],
            )
            .log_x()
            .log_y()
            .legend(Legend::Middle),
            Chart::new(
                "Fig. 1 scenario: UKF vs EKF, and consistency",
                "time, s",
                "3-D position RMS, m  /  average NEES",
                vec![
                    Series::area(
                        "",
                        fig1.series(|r| r.rms_pos_ci95.0),
                        fig1.series(|r| r.rms_pos_ci95.1),
                        c[0],
                    ),
                    Series::line(
                        "UKF position RMS (95 % band shaded)",
                        fig1.series(|r| r.rms_pos),
                        c[0],
                    ),
                    Series::line("EKF position RMS", ekf.series(|r| r.rms_pos), c[1]).dashed(),
                    Series::line(
                        "UKF position NEES (3 dof)",
                        fig1.series(|r| r.nees_pos),
                        c[3],
                    ),
                ],
            )
            .log_y()
            .band(
                lo,
                hi,
                format!(
                    "95 % NEES bounds, {} runs",
                    fig1.mc.runs - fig1.mc.diverged.len() as u64
                ),
            )
            .legend(Legend::Lower),
        ],
    )?;
    Ok(())
}

type Pick<'a> = dyn Fn(&dyn Fn(&RateRow) -> f64) -> Vec<(f64, f64)> + 'a;

/// The shaded 95 % band of the final RMS of table variant `id`, rate by
/// rate.
fn final_band(pick: &Pick<'_>, id: &str, color: RGBColor) -> Series {
    let end = |r: &RateRow, hi: bool| {
        r.get(id).mc.rows.last().map_or(f64::NAN, |l| {
            if hi {
                l.rms_pos_ci95.1
            } else {
                l.rms_pos_ci95.0
            }
        })
    };
    Series::area("", pick(&|r| end(r, false)), pick(&|r| end(r, true)), color)
}

/// The inferred reading (`configs/paper/paper-fit.toml`): its Fig. 1,
/// mismatch and Fig. 2 over time, and its table against the paper's.
fn paper_fit(out: &Path, runs: &Runs, pick: &Pick<'_>, paper_rms: &[(f64, f64)]) -> Result<()> {
    let c = COLORS;
    Ok(save(
        &out.join("paper-fit"),
        &[
            Chart::new(
                "Inferred reading (not the paper's settings): RMS vs time",
                "time, s",
                "3-D position RMS, m",
                [
                    rms_with_band(
                        "Fig. 1 (16 states, ideal sensor)",
                        runs.get("paper-fit"),
                        c[0],
                    ),
                    rms_with_band(
                        "mismatch (16 states, real sensor)",
                        runs.get("paper-fit-mismatch"),
                        c[1],
                    ),
                    rms_with_band(
                        "Fig. 2 (28 states, prior mean)",
                        runs.get("paper-fit-fig2"),
                        c[4],
                    ),
                ]
                .into_iter()
                .flatten()
                .collect(),
            ),
            Chart::new(
                "Inferred reading: RMS at 60 s vs discretisation time",
                "discretisation time, s",
                "3-D position RMS at 60 s, m",
                vec![
                    final_band(pick, "paper_fit", c[0]),
                    Series::line(
                        "inferred reading, per step (95 % band shaded)",
                        pick(&|r| r.get("paper_fit").final_rms()),
                        c[0],
                    ),
                    final_band(pick, "paper_fit_common", c[2]),
                    Series::line(
                        "inferred reading, common noise path",
                        pick(&|r| r.get("paper_fit_common").final_rms()),
                        c[2],
                    )
                    .dashed(),
                    Series::line("paper (MATLAB)", paper_rms.to_vec(), c[5]).markers(),
                ],
            )
            .log_x()
            .log_y(),
        ],
    )?)
}
