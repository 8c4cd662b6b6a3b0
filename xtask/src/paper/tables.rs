//! The report's tables and verdicts, each a block of Markdown rows made
//! from the runs of the plan (the template's slots).

use std::fmt::Write as _;

use serde_json::Value;

use super::plan::{Exp, Manifest, Runs};

use super::report::f3;

pub(super) fn side_by_side(m: &Manifest, runs: &Runs, results: &Value, threads: usize) -> String {
    let p = &m.paper;
    let mut w = String::new();
    let mr = results["mismatch_ratio"].as_f64().unwrap_or(f64::NAN);
    let sd = results["slowdown_28_vs_16"].as_f64().unwrap_or(f64::NAN);
    let _ = writeln!(
        w,
        "| accuracy loss from model mismatch (RMS at 60 s, mismatch / Fig. 1) | {} | {mr:.2} | {:.2} |",
        p.mismatch_ratio,
        mr / p.mismatch_ratio
    );
    let _ = writeln!(
        w,
        "| slow-down 28 vs 16 states (run time fig2 / fig1, median of five paired timings of 10 realisations on one thread) | {} | {sd:.2} | {:.2} |",
        p.slowdown_28_vs_16,
        sd / p.slowdown_28_vs_16
    );
    for row in &runs.table {
        let [dt, prms, ptime] = p.table[row.index];
        let (a, s) = (row.get("analytic"), row.get("same_discretisation"));
        let _ = writeln!(
            w,
            "| RMS at 60 s, dt = {dt} s: analytic truth / same-discretisation truth, m (95 % band) | {prms} | {} ({}–{}) / {} ({}–{}) | {:.1} / {:.1} |",
            f3(a.final_rms()),
            f3(band(a).0),
            f3(band(a).1),
            f3(s.final_rms()),
            f3(band(s).0),
            f3(band(s).1),
            a.final_rms() / prms,
            s.final_rms() / prms
        );
        let _ = writeln!(
            w,
            "| run time of {} realisations, dt = {dt} s (ours: {threads} threads, analytic truth), s | {ptime} (50 runs) | {:.3} | {:.4} (per realisation) |",
            a.mc.runs,
            a.mc.filter_wall_s,
            (a.mc.filter_wall_s / a.mc.runs as f64) / (ptime / 50.0)
        );
    }
    w
}

pub(super) fn finals(runs: &Runs) -> String {
    let mut w = String::new();
    for (name, id) in [
        ("fig1", "fig1"),
        ("mismatch", "mismatch"),
        ("fig2 (prior mean)", "fig2"),
        ("fig2 (calibrated)", "fig2-calibrated"),
        ("fig1 with the EKF", "fig1-ekf"),
    ] {
        let e = runs.get(id);
        let l = e.mc.rows.last().expect("rows");
        let errors = toml_name(&e.sc.spec().sensor.errors);
        let _ = writeln!(
            w,
            "| {name} | {} | {errors} | {} ({}–{}) | {} | {} | {} | {:.2} ({:.2}–{:.2}) | {:.2} |",
            e.sc.states().dim(),
            f3(l.rms_pos),
            f3(l.rms_pos_ci95.0),
            f3(l.rms_pos_ci95.1),
            f3(l.sigma_pos),
            f3(l.rms_vel),
            f3(l.rms_att_deg),
            l.nees_pos,
            e.mc.nees_pos_bounds.0,
            e.mc.nees_pos_bounds.1,
            e.mc.filter_wall_s
        );
    }
    w
}

/// The 95 % band of an experiment's final RMS position.
pub(super) fn band(e: &Exp) -> (f64, f64) {
    e.mc.rows
        .last()
        .map_or((f64::NAN, f64::NAN), |l| l.rms_pos_ci95)
}

/// An experiment's final RMS position with its 95 % band, `v (lo–hi)`.
fn with_band(e: &Exp) -> String {
    let (lo, hi) = band(e);
    format!("{} ({}–{})", f3(e.final_rms()), f3(lo), f3(hi))
}

/// The table's columns in the report's table, in order.
const RATE_COLUMNS: [&str; 4] = ["analytic", "analytic_500", "common", "common_500"];

pub(super) fn rate_rows(m: &Manifest, runs: &Runs) -> String {
    let mut w = String::new();
    for row in &runs.table {
        let [dt, prms, _] = m.paper.table[row.index];
        let cells: Vec<String> = RATE_COLUMNS
            .iter()
            .map(|id| with_band(row.get(id)))
            .collect();
        let _ = writeln!(w, "| {dt} | {prms} | {} |", cells.join(" | "));
    }
    w
}

/// `(dt, final RMS)` of the rows with dt ≤ 10 ms (the paper's smooth
/// range), from `value`.
pub(super) fn small_rows(
    m: &Manifest,
    runs: &Runs,
    value: impl Fn(&super::plan::RateRow) -> f64,
) -> Vec<(f64, f64)> {
    runs.table
        .iter()
        .map(|r| (m.paper.table[r.index][0], value(r)))
        .filter(|(dt, _)| *dt <= 0.01 + 1e-12)
        .collect()
}

/// `(max − min) / min` of the values, %.
pub(super) fn spread_pct(points: &[(f64, f64)]) -> f64 {
    let lo = points.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
    let hi = points.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
    100.0 * (hi - lo) / lo
}

/// The least-squares fit RMS² = A² + (B·dt)² (dt in ms): `(A m, B m/ms)`,
/// B `None` where the fitted slope is negative (no rise).
fn fit(points: &[(f64, f64)]) -> (f64, Option<f64>) {
    let n = points.len() as f64;
    let xs: Vec<f64> = points.iter().map(|p| (p.0 * 1e3).powi(2)).collect();
    let ys: Vec<f64> = points.iter().map(|p| p.1 * p.1).collect();
    let (mx, my) = (xs.iter().sum::<f64>() / n, ys.iter().sum::<f64>() / n);
    let sxx: f64 = xs.iter().map(|x| (x - mx).powi(2)).sum();
    let sxy: f64 = xs.iter().zip(&ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    let slope = sxy / sxx;
    let a2 = my - slope * mx;
    (a2.max(0.0).sqrt(), (slope >= 0.0).then(|| slope.sqrt()))
}

pub(super) fn fit_text(label: &str, points: &[(f64, f64)]) -> String {
    match fit(points) {
        (a, Some(b)) => format!("{label} A = {}, B = {b:.3} m/ms", f3(a)),
        (a, None) => format!(
            "{label} A = {}, no rise (the fitted slope is negative)",
            f3(a)
        ),
    }
}

/// "yes, inside the band" / "in size" / "no", for an RMS against the
/// paper's value.
fn verdict_rms(e: &Exp, paper: f64) -> String {
    let (lo, hi) = band(e);
    let r = e.final_rms() / paper;
    if (lo..=hi).contains(&paper) {
        "yes: the paper's value is inside the 95 % band".to_owned()
    } else if (0.5..=2.0).contains(&r) {
        format!("in size only: ours / paper = {r:.2}, outside the band")
    } else {
        format!("no: ours / paper = {r:.2}")
    }
}

fn verdict_ratio(ours: f64, paper: f64) -> String {
    let r = ours / paper;
    if (r - 1.0).abs() <= 0.2 {
        format!("close: ours / paper = {r:.2}")
    } else {
        format!("no: ours / paper = {r:.2}")
    }
}

/// The inferred reading's table: the paper's numbers against it.
pub(super) fn paper_fit_rows(m: &Manifest, runs: &Runs) -> String {
    let mut w = String::new();
    let (f1, mm, f2) = (
        runs.get("paper-fit"),
        runs.get("paper-fit-mismatch"),
        runs.get("paper-fit-fig2"),
    );
    let p10 = paper_row(m, 0.01).map_or(f64::NAN, |r| r[1]);
    let _ = writeln!(
        w,
        "| Fig. 1: RMS at 60 s, dt = 10 ms, m | {p10} | {} | {} |",
        with_band(f1),
        verdict_rms(f1, p10)
    );
    let ratio = mm.final_rms() / f1.final_rms();
    let _ = writeln!(
        w,
        "| mismatch ratio (mismatch / Fig. 1 at 60 s) | {} | {ratio:.2} ({} m / {} m) | {} |",
        m.paper.mismatch_ratio,
        f3(mm.final_rms()),
        f3(f1.final_rms()),
        verdict_ratio(ratio, m.paper.mismatch_ratio)
    );
    let r2 = f2.final_rms() / f1.final_rms();
    let _ = writeln!(
        w,
        "| Fig. 2: 28 states (prior mean) approach the ideal model | approaches Fig. 1 | {} m, {r2:.2} × Fig. 1 | {} |",
        with_band(f2),
        if r2 <= 1.2 {
            "yes".to_owned()
        } else {
            format!("no: {r2:.1} × Fig. 1")
        }
    );
    for row in &runs.table {
        let [dt, prms, _] = m.paper.table[row.index];
        let (a, c) = (row.get("paper_fit"), row.get("paper_fit_common"));
        let _ = writeln!(
            w,
            "| table, dt = {dt} s: RMS at 60 s, m (per step / common path) | {prms} | {} / {} | {} / {} |",
            with_band(a),
            with_band(c),
            verdict_rms(a, prms),
            verdict_rms(c, prms)
        );
    }
    let pts = small_rows(m, runs, |r| r.get("paper_fit_common").final_rms());
    let paper: Vec<(f64, f64)> = paper_small(m, runs);
    let _ = writeln!(
        w,
        "| table: spread of the rows with dt ≤ 10 ms, % (common path) | {:.2} | {:.2} | {} |",
        spread_pct(&paper),
        spread_pct(&pts),
        if spread_pct(&pts) <= 2.0 * spread_pct(&paper) {
            "yes"
        } else {
            "no"
        }
    );
    w
}

/// The paper's row for `dt`.
pub(super) fn paper_row(m: &Manifest, dt: f64) -> Option<[f64; 3]> {
    m.paper
        .table
        .iter()
        .copied()
        .find(|r| (r[0] - dt).abs() < 1e-12)
}

/// The paper's `(dt, RMS)` for dt ≤ 10 ms, on the rows this run ran (so
/// that spreads and fits compare like with like in `--quick`).
pub(super) fn paper_small(m: &Manifest, runs: &Runs) -> Vec<(f64, f64)> {
    small_rows(m, runs, |r| m.paper.table[r.index][1])
}

/// The name a choice has in the scenario file.
fn toml_name<T: serde::Serialize>(v: &T) -> String {
    serde_json::to_value(v)
        .ok()
        .and_then(|v| v.as_str().map(str::to_owned))
        .unwrap_or_default()
}

/// The NEES peak with analytic truth against the same configuration with
/// same-discretisation truth (the dt = 0.01 s row), when that row ran.
pub(super) fn consistency(m: &Manifest, runs: &Runs) -> String {
    let peak = |e: &Exp| {
        e.mc.rows
            .iter()
            .filter(|r| r.nees_pos.is_finite())
            .fold((0.0f64, 0.0f64), |(m, t), r| {
                if r.nees_pos > m {
                    (r.nees_pos, r.t)
                } else {
                    (m, t)
                }
            })
    };
    let fig1 = runs.get("fig1");
    let (pk, pt) = peak(fig1);
    let (blo, bhi) = fig1.mc.nees_pos_bounds;
    let last_nees = fig1.mc.rows.last().map_or(f64::NAN, |r| r.nees_pos);
    let Some(row) = runs
        .table
        .iter()
        .find(|r| m.paper.table[r.index][0] == 0.01)
    else {
        return String::new();
    };
    let same = row.get("same_discretisation");
    let (sk, _) = peak(same);
    let same_last = same.mc.rows.last().map_or(f64::NAN, |r| r.nees_pos);
    format!(
        "**Consistency.** The UKF's average position NEES (3 dof, {} realisations; 95 % bounds {blo:.2}–{bhi:.2}) \
         peaks at {pk:.1} at t = {pt:.1} s with analytic truth and ends at {last_nees:.2}. The early excess is the paper \
         integrator's position bias (−½·a·t·dt, 0.1 m per second of flight at dt = 0.01 s), which the filter does not \
         model and which dominates while the noise-driven error is still small: with the truth made by the same \
         discretisation the NEES never exceeds {sk:.2} and ends at {same_last:.2}{}.\n\n",
        fig1.mc.runs,
        if last_nees < blo {
            "; at the end it is below the lower bound: the filter is pessimistic there"
        } else if last_nees > bhi {
            "; at the end it is above the upper bound: the filter is optimistic there"
        } else {
            "; at the end it is inside the bounds"
        }
    )
}

pub(super) fn choices(runs: &Runs) -> String {
    let sc = &runs.get("fig1").sc;
    let is = sc.initial_sigma();
    let pn = sc.process_noise();
    let sg = sc.sensor().gyro();
    let sa = sc.sensor().accel();
    // The real sensor's spreads: the mismatch experiment's.
    let sgm = runs.get("mismatch").sc.sensor();
    let rows = [
        ("trajectory", "start at rest at the origin, level, heading north; 20 m/s² north for 60 s; no rotation".to_owned()),
        ("frames, gravity", "flat non-rotating NED frame, g = [0, 0, 9.80665] m/s²".to_owned()),
        ("noise figures", format!("the ADIS16354 preset (crates/imu/presets/adis16354.toml): gyro {:.3} °/s/√Hz, confirmed against the ADIS16350/55 data sheet (shared gyro); accelerometer {:.2} mg/√Hz, the ADIS1635x-family value, unconfirmed", sg.noise_density().x.to_degrees(), sa.noise_density().x / 9.80665e-3)),
        ("biases and scale factors of the real sensor", format!("drawn per realisation: gyro scale factor N(0, {:.3} %) (the data sheet's ±1 % limit read as 3σ), accelerometer scale factor N(0, {:.3} %) (unconfirmed ±1 % as 1σ), gyro bias N(0, {:.3} °/s), accelerometer bias N(0, {:.2} mg) (in-run bias stability as the turn-on spread — the gyro's from the data sheet, the accelerometer's unconfirmed; the data sheet gives no initial-bias figure)", 100.0 * sgm.gyro().scale_factor_sigma().x, 100.0 * sgm.accel().scale_factor_sigma().x, sgm.gyro().bias_sigma().x.to_degrees(), sgm.accel().bias_sigma().x / 9.80665e-3)),
        ("noise path", "per step (one sample of variance N²/dt per filter step), as the paper's model; the table is also given on the common noise path (the sensor at its 819.2 Hz, averaged over each step)".to_owned()),
        ("process noise", format!("spectral densities q_a = {} (m/s²)²/s, q_ω = {} (rad/s)²/s, q_q = {}, zero for r, V and the sensor errors", pn.a, pn.w, pn.q)),
        ("P₀", format!("σ_r = {} m, σ_V = {} m/s, σ_q = {}, σ_a = {} m/s², σ_ω = {} rad/s; sensor errors: their drawn spreads (prior mean) or a calibration residual (calibrated)", is.position_m, is.velocity_mps, is.quaternion, is.specific_force_mps2, is.rate_rad_s)),
        ("initial estimate", "the truth plus an error drawn from N(0, P₀), quaternion normalised".to_owned()),
        ("α, β, κ", "1, 2, 0 (2n + 1 scaled sigma points, all covariance weights positive)".to_owned()),
        ("quaternion", "four additive state components, normalised after each update (P untouched)".to_owned()),
        ("truth mode", "both: analytic (default) and the same discretisation as the filter".to_owned()),
        ("table configuration", "Fig. 1's (16 states, ideal sensor)".to_owned()),
        ("where the RMS is read", "at the end, t = 60 s".to_owned()),
        ("run time", "wall time of the whole Monte Carlo loop (truth, sensor simulation and filter) of all realisations".to_owned()),
    ];
    let mut w = String::new();
    for (k, v) in rows {
        let _ = writeln!(w, "| {k} | {v} |");
    }
    w
}

pub(super) fn sensitivity(m: &Manifest, runs: &Runs) -> String {
    let base = runs.get("fig1").final_rms();
    let mut w = String::new();
    let mut row = |label: String, e: &Exp| {
        let _ = writeln!(
            w,
            "| {label} | {} | {:.2} |",
            with_band(e),
            e.final_rms() / base
        );
    };
    let factored = |prefix: &'static str| {
        m.run
            .iter()
            .filter(move |r| r.id.starts_with(prefix))
            .map(|r| (r.factor.unwrap_or(f64::NAN), runs.get(&r.id)))
    };
    row(
        "mismatch, biases and scale factors as above".into(),
        runs.get("mismatch"),
    );
    for (k, e) in factored("mismatch-errors-x") {
        row(format!("mismatch, biases and scale factors ×{k}"), e);
    }
    row("28 states from the prior mean".into(), runs.get("fig2"));
    row(
        "28 states calibrated, residual as configured".into(),
        runs.get("fig2-calibrated"),
    );
    for (k, e) in factored("fig2-calibrated-residual-x") {
        row(format!("28 states calibrated, residual ×{k}"), e);
    }
    row(
        "Fig. 1 with the EKF instead of the UKF".into(),
        runs.get("fig1-ekf"),
    );
    w
}
