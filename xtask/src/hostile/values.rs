//! Family 1: every value of every mode's resolved scenario replaced by
//! extreme, non-finite and wrongly typed ones — `check`, then `run` or
//! `navigate` when `check` accepts it.

use std::process::Command;
use std::time::Duration;

use anyhow::Result;

use super::lab::Lab;
use super::mutate::{leaves, set, values};
use super::{Product, Setup, Trial, file, p};

pub(super) fn scenario_values(lab: &mut Lab, cx: &Setup) -> Result<()> {
    let Setup {
        root,
        bin,
        scratch,
        paper,
        earth,
        drive,
        step,
        ..
    } = cx;
    let o = |n: &str| scratch.join(n);
    for (mode, scenario, product) in [
        ("paper", &paper, Product::Run),
        ("earth", &earth, Product::Run),
        ("aided", &drive, Product::Aided),
    ] {
        let resolved = Command::new(bin)
            .arg("check")
            .arg(scenario)
            .current_dir(root)
            .output()?;
        let text = String::from_utf8(resolved.stdout)?;
        let mut table: toml::Value = toml::Value::Table(text.parse::<toml::Table>()?);
        if mode == "aided" {
            // Absolute log paths (`check` printed them relative to the
            // directory it ran in), so the mutated copy finds them.
            let dir = root;
            if let Some(toml::Value::Table(log)) = table.get_mut("log") {
                for (k, v) in log.iter_mut() {
                    if let toml::Value::String(s) = v
                        && ["imu", "imu_timetag", "gnss", "truth"].contains(&k.as_str())
                        && !s.is_empty()
                    {
                        *s = dir.join(&*s).to_string_lossy().into_owned();
                    }
                }
            }
        }
        let mut paths = Vec::new();
        leaves(&table, &mut Vec::new(), &mut paths);
        let mut n = 0usize;
        for path in &paths {
            for (vname, v) in values() {
                n += 1;
                if !n.is_multiple_of(*step) {
                    continue;
                }
                let mut t = table.clone();
                set(&mut t, path, v);
                let Ok(text) = toml::to_string(&t) else {
                    continue;
                };
                let sc = file(scratch, &format!("{mode}-value.toml"), text.as_bytes());
                let key = path.join(".");
                let mut check = Trial::new(
                    "scenario values",
                    format!("{mode}: {key} = {vname}: check"),
                    vec!["check".into(), p(&sc)],
                );
                check.timeout = Duration::from_secs(20);
                lab.trial(&check);
                let accepted = lab.records.last().is_some_and(|r| r.exit == "0");
                if accepted {
                    let out = o("out");
                    let args = match product {
                        Product::Run => vec![
                            "run".into(),
                            p(&sc),
                            "--quiet".into(),
                            "--runs".into(),
                            "2".into(),
                            "--threads".into(),
                            "1".into(),
                            "--out".into(),
                            p(&out),
                        ],
                        _ => vec!["navigate".into(), p(&sc), "--out".into(), p(&out)],
                    };
                    let mut run = Trial::new(
                        "scenario values",
                        format!("{mode}: {key} = {vname}: run"),
                        args,
                    );
                    run.out = Some(out);
                    run.product = product;
                    run.timeout = Duration::from_secs(120);
                    lab.trial(&run);
                }
            }
        }
    }
    Ok(())
}
