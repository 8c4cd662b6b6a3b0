//! Collecting a sweep: every point's shards merged, and the table of
//! their results.

use std::path::{Path, PathBuf};

use super::Sweep;
use crate::error::RunError;
use crate::monte_carlo::shard::{Merged, body, merge_observed};

impl Sweep {
    /// Merges every point's shards under `out`, in point order. A shard
    /// that does not make its point's run — missing, unfinished, damaged,
    /// or of another scenario than the sweep file now gives that point
    /// (the file was edited after the tasks ran) — is an error; a point
    /// whose every realisation diverged is its own `Err` in the list.
    pub fn merge_all(&self, out: &Path) -> Result<Vec<Result<Merged, RunError>>, RunError> {
        let silent = vec![
            &crate::monte_carlo::Silent as &dyn crate::monte_carlo::Observer;
            self.points.len()
        ];
        self.merge_all_observed(out, &silent)
    }

    /// [`Sweep::merge_all`], showing `observers[p]` point `p`'s final
    /// errors ([`crate::merge_observed`]).
    pub fn merge_all_observed(
        &self,
        out: &Path,
        observers: &[&dyn crate::monte_carlo::Observer],
    ) -> Result<Vec<Result<Merged, RunError>>, RunError> {
        let mut all = Vec::with_capacity(self.points.len());
        for p in 0..self.points.len() {
            let dirs: Vec<PathBuf> = (0..self.shards)
                .map(|k| out.join(&self.points[p].name).join(format!("shard-{k}")))
                .collect();
            let want = self.scenario(p).map_err(|e| RunError::Shard {
                path: self.path.clone(),
                message: e.to_string(),
            })?;
            let observer = observers
                .get(p)
                .copied()
                .unwrap_or(&crate::monte_carlo::Silent);
            match merge_observed(&dirs, observer) {
                Ok(m) => {
                    if body(&m.scenario_toml) != want.resolved_toml() {
                        return Err(RunError::Shard {
                            path: dirs[0].clone(),
                            message: format!(
                                "its scenario is not point {}'s as {} now gives it (the sweep \
                                 file or a file it names changed after the tasks ran): rerun \
                                 the point's tasks into an empty directory",
                                self.points[p].name,
                                self.path.display()
                            ),
                        });
                    }
                    all.push(Ok(m));
                }
                Err(e @ RunError::AllDiverged { .. }) => all.push(Err(e)),
                Err(e) => return Err(e),
            }
        }
        Ok(all)
    }

    /// The collected table (`sweep.csv`): a row per point — its name, the
    /// swept values (as TOML; empty where an explicit point leaves a key
    /// alone), then the realisations, divergences and the final row's
    /// statistics.
    #[must_use]
    pub fn table_csv(&self, merged: &[Result<Merged, RunError>]) -> String {
        let mut s = String::from("point");
        for k in &self.keys {
            s.push(',');
            s.push_str(&csv_field(k));
        }
        s.push_str(
            ",runs,diverged,t_s,rms_pos_m,rms_vel_mps,rms_att_deg,nees_pos,nees_pos_vel,\
             rms_pos_lo95_m,rms_pos_hi95_m,sigma_pos_m\n",
        );
        let num = |v: f64| {
            if v.is_finite() {
                format!("{v:e}")
            } else {
                String::new()
            }
        };
        for (p, m) in self.points.iter().zip(merged) {
            s.push_str(&csv_field(&p.name));
            for k in &self.keys {
                s.push(',');
                if let Some((_, v)) = p.values.iter().find(|(pk, _)| pk == k) {
                    s.push_str(&csv_field(&value_text(v)));
                }
            }
            match m {
                Ok(m) => {
                    let last = m.mc.rows.last().expect("a result has rows");
                    s.push_str(&format!(
                        ",{},{},{},{},{},{},{},{},{},{},{}\n",
                        m.mc.runs,
                        m.mc.diverged.len(),
                        num(last.t),
                        num(last.rms_pos),
                        num(last.rms_vel),
                        num(last.rms_att_deg),
                        num(last.nees_pos),
                        num(last.nees_pos_vel),
                        num(last.rms_pos_ci95.0),
                        num(last.rms_pos_ci95.1),
                        num(last.sigma_pos)
                    ));
                }
                Err(RunError::AllDiverged { runs, .. }) => {
                    s.push_str(&format!(",{runs},{runs},,,,,,,,,\n"));
                }
                Err(_) => s.push_str(",,,,,,,,,,,\n"),
            }
        }
        s
    }
}

/// A value as text: a string bare, anything else as TOML.
#[must_use]
pub fn value_text(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        v => v.to_string(),
    }
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_owned()
    }
}
