//! The real-data report: its tables and the template filled.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use anyhow::{Context, Result};
use sins_experiment::realdata::aided::{AidedRun, AidedSummary};
use sins_experiment::realdata::calibrate::{Judge, Scan};

use crate::paper::report::fill;

use super::{
    Done, GENERATED, Manifest, Publisher, TEMPLATE, Timings, median, outage_rows, smoothed_variant,
};

fn n(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.2}")
    } else {
        "–".into()
    }
}

fn pct(v: f64) -> String {
    if v.is_finite() {
        format!("{:.1} %", 100.0 * v)
    } else {
        "–".into()
    }
}

fn summary_table(m: &Manifest, done: &[Done], schedule: usize) -> String {
    let mut w = String::new();
    let _ = writeln!(
        w,
        "| filter | outage-end H median, m | mean, m | max, m | max inside, m | RMS over withheld, m | end V max, m | inside 3σ | position NIS mean | run time, s |"
    );
    let _ = writeln!(w, "|---|---|---|---|---|---|---|---|---|---|");
    for d in done.iter().filter(|d| d.schedule == schedule) {
        let s = &d.run.summary;
        match &s.scores {
            Some(x) => {
                let _ = writeln!(
                    w,
                    "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.3} |",
                    m.variant[d.variant].label,
                    n(x.end_h_median_m),
                    n(x.end_h_mean_m),
                    n(x.end_h_max_m),
                    n(x.max_h_m),
                    n(x.rms_h_m),
                    n(x.end_v_max_m),
                    pct(x.inside_3sigma),
                    n(s.nis.position_mean),
                    s.wall_s
                );
            }
            None => {
                let _ = writeln!(w, "| {} | (no truth) |", m.variant[d.variant].label);
            }
        }
    }
    w
}

fn per_outage_table(run: &AidedRun) -> String {
    let mut w = String::new();
    let _ = writeln!(
        w,
        "| outage | window, s after the first epoch | end H, m | end V, m | max H inside, m | RMS H, m | inside 3σ |"
    );
    let _ = writeln!(w, "|---|---|---|---|---|---|---|");
    for r in outage_rows(&run.outages) {
        let g = |k: &str| r[k].as_f64().unwrap_or(f64::NAN);
        let _ = writeln!(
            w,
            "| {} | {:.1}–{:.1} | {} | {} | {} | {} | {} |",
            g("outage"),
            g("start_s"),
            g("end_s"),
            n(g("end_h_m")),
            n(g("end_v_m")),
            n(g("max_h_m")),
            n(g("rms_h_m")),
            pct(g("inside_3sigma"))
        );
    }
    w
}

/// The largest horizontal error inside each outage of a run (m), in order.
fn max_inside(run: &AidedRun) -> Vec<f64> {
    outage_rows(&run.outages)
        .iter()
        .filter_map(|r| r["max_h_m"].as_f64())
        .collect()
}

/// The scans by innovations: per scan a table of the mean NIS at each
/// value (the best in bold), the best and the parabola's minimum, and the
/// scenario's own value.
fn calibration_text(m: &Manifest, scans: &[Scan]) -> String {
    let mut w = String::new();
    for (plan, s) in m.calibration.iter().zip(scans) {
        let own = s
            .current
            .map_or_else(|| "no number there".to_owned(), |v| format!("{v}"));
        let _ = writeln!(
            w,
            "`sins calibrate configs/real/{} --key {} --values={}{}` (every GNSS epoch, one run \
             per value): the smallest mean {} NIS at **{}**{}; the scenario has {own}.\n",
            m.scenario,
            s.key,
            plan.values,
            if s.judge == Judge::Velocity {
                " --by velocity"
            } else {
                ""
            },
            s.judge.name(),
            s.best
                .map_or_else(|| "–".to_owned(), |i| format!("{}", s.points[i].value)),
            s.refined.map_or_else(String::new, |r| format!(
                " (the parabola through its neighbours: {r:.3})"
            )),
        );
        let _ = writeln!(
            w,
            "| {} | position NIS mean | velocity NIS mean | position / velocity updates rejected |",
            s.key
        );
        let _ = writeln!(w, "|---:|---:|---:|---:|");
        for (i, p) in s.points.iter().enumerate() {
            let bold = |t: String| {
                if Some(i) == s.best {
                    format!("**{t}**")
                } else {
                    t
                }
            };
            match &p.outcome {
                Ok(x) => {
                    let _ = writeln!(
                        w,
                        "| {} | {} | {} | {} / {} |",
                        bold(format!("{}", p.value)),
                        n(x.position_nis_mean),
                        n(x.velocity_nis_mean),
                        x.position_rejected,
                        x.velocity_rejected
                    );
                }
                Err(e) => {
                    let _ = writeln!(w, "| {} | failed: {e} | | |", p.value);
                }
            }
        }
        w.push('\n');
    }
    w.truncate(w.trim_end().len());
    w
}

pub(super) fn report(
    m: &Manifest,
    done: &[Done],
    timings: &Timings,
    scans: &[Scan],
) -> Result<String> {
    let main = &done[0].run;
    let s = &main.summary;
    let x = s.scores.as_ref().context("the main run has no scores")?;
    let mut v: Slots = BTreeMap::new();
    v.insert("generated", GENERATED.into());
    v.insert("main", m.variant[0].label.clone());
    v.insert("schedule0", m.schedule[0].label.clone());
    v.insert(
        "schedule1",
        m.schedule
            .get(1)
            .map_or_else(String::new, |s| s.label.clone()),
    );
    v.insert("table0", summary_table(m, done, 0));
    v.insert(
        "table1",
        if m.schedule.len() > 1 {
            summary_table(m, done, 1)
        } else {
            String::new()
        },
    );
    v.insert("per_outage", per_outage_table(main));
    v.insert("median", n(x.end_h_median_m));
    v.insert("mean", n(x.end_h_mean_m));
    v.insert("max", n(x.end_h_max_m));
    v.insert("inside", pct(x.inside_3sigma));
    v.insert("rms", n(x.rms_h_m));
    v.insert("run_time", format!("{:.3}", median(&timings.main)));
    v.insert("machine", crate::paper::report::machine());
    v.insert("timed_runs", timings.main.len().to_string());
    smoothed_slots(&mut v, m, done, timings)?;
    publisher_slots(&mut v, &m.publisher);
    run_slots(&mut v, s)?;
    motion_slots(&mut v, m, done)?;
    v.insert("calibration", calibration_text(m, scans));
    fill(TEMPLATE, &v)
}

/// The in-motion start (the variant with `aided.start = "motion"`) against
/// the main run, on the first schedule: when it starts and how long before
/// the first outage, both first outage-end errors, how close the others
/// end, and each run's worst outage.
fn motion_slots(v: &mut Slots, m: &Manifest, done: &[Done]) -> Result<()> {
    let mv = m
        .variant
        .iter()
        .position(|x| x.set.get("aided.start").and_then(toml::Value::as_str) == Some("motion"))
        .context("the manifest has no variant with aided.start = \"motion\"")?;
    let mo = &done
        .iter()
        .find(|d| d.schedule == 0 && d.variant == mv)
        .context("no in-motion run")?
        .run;
    let ends = |r: &AidedRun| -> Vec<(f64, f64)> {
        outage_rows(&r.outages)
            .iter()
            .map(|x| {
                let g = |k: &str| x[k].as_f64().unwrap_or(f64::NAN);
                (g("start_s"), g("end_h_m"))
            })
            .collect()
    };
    let (a, b) = (ends(&done[0].run), ends(mo));
    let (Some(fa), Some(fb)) = (a.first(), b.first()) else {
        anyhow::bail!("the in-motion comparison needs outages");
    };
    let t0 = mo.summary.start.t_s;
    v.insert("m_start", format!("{t0:.2}"));
    v.insert("m_lead", format!("{:.2}", fb.0 - t0));
    v.insert("m_first", n(fb.1));
    v.insert("f_first", n(fa.1));
    let within = a
        .iter()
        .zip(&b)
        .skip(1)
        .map(|(x, y)| (x.1 - y.1).abs())
        .fold(0.0, f64::max);
    v.insert("m_within", n(within));
    let worst = |e: &[(f64, f64)]| {
        e.iter()
            .enumerate()
            .max_by(|x, y| x.1.1.total_cmp(&y.1.1))
            .map_or(0, |x| x.0)
    };
    v.insert("m_worst", worst(&b).to_string());
    v.insert("f_worst", worst(&a).to_string());
    Ok(())
}

type Slots = BTreeMap<&'static str, String>;

/// The smoothed run's slots: its worst and median largest error inside
/// the outages, its time, and the forward filter's worst for comparison.
fn smoothed_slots(v: &mut Slots, m: &Manifest, done: &[Done], timings: &Timings) -> Result<()> {
    let main = &done[0].run;
    let sv = smoothed_variant(m).context("the manifest has no smoothed variant")?;
    let sm = &done
        .iter()
        .find(|d| d.schedule == 0 && d.variant == sv)
        .context("no smoothed run")?
        .run;
    let mut per = max_inside(sm);
    per.sort_by(f64::total_cmp);
    v.insert("smoothed", m.variant[sv].label.clone());
    v.insert("s_worst", n(per.last().copied().unwrap_or(f64::NAN)));
    v.insert("s_median", n(median_of(&per)));
    v.insert("s_time", format!("{:.3}", median(&timings.smoothed)));
    let fw: Vec<f64> = max_inside(main);
    v.insert(
        "f_worst_inside",
        n(fw.iter().copied().fold(f64::NAN, f64::max)),
    );
    v.insert(
        "s_inside",
        pct(sm
            .summary
            .scores
            .as_ref()
            .map_or(f64::NAN, |x| x.inside_3sigma)),
    );
    Ok(())
}

/// The publisher's figures.
fn publisher_slots(v: &mut Slots, p: &Publisher) {
    v.insert("p_median", n(p.end_h_median_m));
    v.insert("p_mean", n(p.end_h_mean_m));
    v.insert("p_max", n(p.end_h_max_m));
    v.insert("p_median_next", n(p.end_h_median_next_sample_m));
    v.insert("p_mean_next", n(p.end_h_mean_next_sample_m));
    v.insert("p_max_next", n(p.end_h_max_next_sample_m));
    v.insert("p_rms", n(p.rms_h_m));
    v.insert(
        "p_time",
        format!("{:.0}–{:.0}", p.run_time_s[0], p.run_time_s[1]),
    );
    v.insert(
        "p_smoothed",
        format!("{} / {}", n(p.smoothed_max_m), n(p.smoothed_median_m)),
    );
}

/// The sentences on the main run: its start, updates, innovations and
/// standing periods.
fn run_slots(v: &mut Slots, s: &AidedSummary) -> Result<()> {
    let st = s
        .still
        .as_ref()
        .context("the main run has no stationarity detector")?;
    v.insert(
        "still",
        format!(
            "{} standing periods, {:.1} s in all ({}; vetoed by a GNSS speed above the threshold \
             for {:.1} s)",
            st.periods_s.len(),
            st.still_s,
            st.periods_s
                .iter()
                .map(|[a, b]| format!("{a:.1}–{b:.1} s"))
                .collect::<Vec<_>>()
                .join(", "),
            st.vetoed_s
        ),
    );
    v.insert(
        "start",
        format!(
            "standing {:.1} s (roll {:.2}°, pitch {:.2}°, gyro biases {:.3}, {:.3}, {:.3} °/s, \
             vertical accelerometer bias {:.1} mg), heading from the GNSS course at t = {} s \
             ({} m/s, σ {}°)",
            s.start.static_s,
            s.start.roll_deg,
            s.start.pitch_deg,
            s.start.gyro_bias_dps[0],
            s.start.gyro_bias_dps[1],
            s.start.gyro_bias_dps[2],
            s.start.accel_bias_mg[2],
            s.start.yaw_t_s.map_or_else(|| "–".into(), n),
            s.start.yaw_speed_mps.map_or_else(|| "–".into(), n),
            s.start.yaw_sigma_deg.map_or_else(|| "–".into(), n)
        ),
    );
    let c = &s.counts;
    v.insert(
        "counts",
        format!(
            "{} position and {} velocity updates used, {} and {} rejected by the χ² gate \
             (NIS > {:.2}), {} gate recoveries; {} epochs withheld; {} NHC updates used ({} of \
             them without the gate, coasting after 1 s of rejections), {} rejected, {} skipped \
             while turning; {} ZUPT and {} ZARU updates used, {} and {} rejected",
            c.position_used,
            c.velocity_used,
            c.position_rejected,
            c.velocity_rejected,
            c.gate_nis,
            c.gate_recoveries,
            c.withheld,
            c.nhc_used,
            c.nhc_recoveries,
            c.nhc_rejected,
            c.nhc_skipped,
            c.zupt_used,
            c.zaru_used,
            c.zupt_rejected,
            c.zaru_rejected
        ),
    );
    v.insert(
        "nis",
        format!(
            "position NIS mean {} ({} inside the 95 % interval [{:.2}, {:.2}]), velocity {} ({})",
            n(s.nis.position_mean),
            pct(s.nis.position_inside_95),
            s.nis.bounds_95[0],
            s.nis.bounds_95[1],
            n(s.nis.velocity_mean),
            pct(s.nis.velocity_inside_95)
        ),
    );
    Ok(())
}

fn median_of(sorted: &[f64]) -> f64 {
    match sorted.len() {
        0 => f64::NAN,
        k if k % 2 == 1 => sorted[k / 2],
        k => 0.5 * (sorted[k / 2 - 1] + sorted[k / 2]),
    }
}
