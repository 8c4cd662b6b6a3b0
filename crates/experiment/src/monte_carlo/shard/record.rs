//! The records of `groups.bin`: one group's sums, bit for bit, with a
//! checksum (the layout is in `docs/cluster.md`).

use std::io::Read;
use std::path::{Path, PathBuf};

use super::shard_err;
use crate::error::RunError;
use crate::monte_carlo::{Divergence, GROUP, GroupSums, Metrics};

const MAGIC: &[u8; 4] = b"SGRP";
/// Numbers per row: the fields of `Metrics`, in their order.
const FIELDS: usize = Metrics::FIELDS;
/// The longest divergence reason a record holds (bytes).
const MAX_REASON: u64 = 1 << 16;

/// 64-bit FNV-1a.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// One group's record of `groups.bin`.
pub(super) fn encode(g: u64, s: &GroupSums, out: &mut Vec<u8>) {
    out.clear();
    out.extend_from_slice(MAGIC);
    for v in [g, s.kept, s.diverged.len() as u64] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    for d in &s.diverged {
        out.extend_from_slice(&d.index.to_le_bytes());
        out.extend_from_slice(&d.step.to_le_bytes());
        let r = &d.reason.as_bytes()[..d.reason.len().min(MAX_REASON as usize)];
        out.extend_from_slice(&(r.len() as u64).to_le_bytes());
        out.extend_from_slice(r);
    }
    out.extend_from_slice(&(s.sums.len() as u64).to_le_bytes());
    for m in &s.sums {
        let v = m.to_array();
        for x in v {
            out.extend_from_slice(&x.to_bits().to_le_bytes());
        }
    }
    // The kept realisations' final squared errors (horizontal, 3-D).
    for x in s.finals.iter().flatten() {
        out.extend_from_slice(&x.to_bits().to_le_bytes());
    }
    let sum = fnv1a(out);
    out.extend_from_slice(&sum.to_le_bytes());
}

/// Reads records back, checking each against what it must be.
pub(super) struct Records<R> {
    pub(super) r: R,
    pub(super) path: PathBuf,
    pub(super) buf: Vec<u8>,
}

impl<R: Read> Records<R> {
    fn take(&mut self, n: usize) -> Result<&[u8], RunError> {
        let start = self.buf.len();
        self.buf.resize(start + n, 0);
        self.r.read_exact(&mut self.buf[start..]).map_err(|_| {
            shard_err(
                &self.path,
                "ends inside a group (the file is shorter than its checkpoint says)",
            )
        })?;
        Ok(&self.buf[start..])
    }

    fn u64(&mut self) -> Result<u64, RunError> {
        let b = self.take(8)?;
        Ok(u64::from_le_bytes(b.try_into().expect("8 bytes")))
    }

    /// The next record, which must be group `g` of `size` realisations
    /// with `rows` rows.
    pub(super) fn next(&mut self, g: u64, rows: usize, size: u64) -> Result<GroupSums, RunError> {
        self.buf.clear();
        let bad = |path: &Path, what: &str| {
            shard_err(
                path,
                format!(
                    "group {g}: {what} — the file is damaged; rerun that shard's command in an empty directory"
                ),
            )
        };
        if self.take(4)? != MAGIC {
            return Err(bad(&self.path, "not a group record"));
        }
        let (found, kept, ndiv) = (self.u64()?, self.u64()?, self.u64()?);
        if found != g {
            return Err(bad(&self.path, &format!("the record holds group {found}")));
        }
        if kept.checked_add(ndiv) != Some(size) {
            return Err(bad(
                &self.path,
                &format!("{kept} kept and {ndiv} diverged of a group of {size}"),
            ));
        }
        let mut diverged = Vec::new();
        for _ in 0..ndiv {
            let (index, step, len) = (self.u64()?, self.u64()?, self.u64()?);
            if len > MAX_REASON {
                return Err(bad(&self.path, "a divergence reason too long"));
            }
            if !(g * GROUP..g * GROUP + size).contains(&index) {
                return Err(bad(
                    &self.path,
                    &format!("realisation {index} is not in this group"),
                ));
            }
            let reason = String::from_utf8_lossy(self.take(len as usize)?).into_owned();
            diverged.push(Divergence {
                index,
                step,
                reason,
            });
        }
        if self.u64()? != rows as u64 {
            return Err(bad(&self.path, "a different number of rows"));
        }
        let mut sums = Vec::with_capacity(rows);
        for _ in 0..rows {
            let b = self.take(8 * FIELDS)?;
            let f = |i: usize| {
                f64::from_bits(u64::from_le_bytes(
                    b[8 * i..8 * i + 8].try_into().expect("8 bytes"),
                ))
            };
            sums.push(Metrics::from_array(std::array::from_fn(f)));
        }
        let mut finals = Vec::with_capacity(kept as usize);
        for _ in 0..kept {
            let b = self.take(16)?;
            let f = |i: usize| {
                f64::from_bits(u64::from_le_bytes(
                    b[8 * i..8 * i + 8].try_into().expect("8 bytes"),
                ))
            };
            finals.push([f(0), f(1)]);
        }
        let expected = fnv1a(&self.buf);
        if self.u64()? != expected {
            return Err(bad(&self.path, "its checksum does not match"));
        }
        Ok(GroupSums {
            sums,
            kept,
            diverged,
            finals,
            hist: crate::monte_carlo::FinalHistogram::default(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_record_reads_back_bit_for_bit_with_its_divergences_and_nan() {
        let sums = (0..5)
            .map(|i| Metrics {
                pos_err_sq: [f64::from(i), 1e-300, f64::MAX],
                vel_err_sq: -0.0,
                att_err_deg_sq: f64::INFINITY,
                nees_pos: f64::NAN,
                nees_pos_vel: f64::from_bits(0x7ff8_0000_dead_beef),
                pos_err_sq_sq: 1e300,
                pos_var: f64::NEG_INFINITY,
                vel_err_sq_axis: [1.5, -2.5, f64::MIN_POSITIVE],
                euler_err_deg_sq: [f64::EPSILON, 3.0, f64::from(i) * 0.1],
                pos_var_axis: [f64::NAN, 0.0, 1e-12],
                vel_var_axis: [7.0, f64::from(-i), 2e200],
                att_var_deg_sq: -f64::from(i),
            })
            .collect();
        let g = GroupSums {
            sums,
            kept: 6,
            diverged: vec![
                Divergence {
                    index: 17,
                    step: 3,
                    reason: "P is not positive definite — ünïcode".into(),
                },
                Divergence {
                    index: 19,
                    step: 0,
                    reason: String::new(),
                },
            ],
            finals: (0..6)
                .map(|i| [f64::from(i) * 0.5, if i == 3 { f64::NAN } else { 1e-200 }])
                .collect(),
            hist: crate::monte_carlo::FinalHistogram::default(),
        };
        let mut buf = Vec::new();
        encode(2, &g, &mut buf);
        let mut r = Records {
            r: &buf[..],
            path: PathBuf::from("groups.bin"),
            buf: Vec::new(),
        };
        let back = r.next(2, 5, 8).unwrap();
        assert_eq!(back.kept, g.kept);
        assert_eq!(back.diverged, g.diverged);
        for (a, b) in back.sums.iter().zip(&g.sums) {
            let bits = |m: &Metrics| m.to_array().map(f64::to_bits);
            assert_eq!(bits(a), bits(b));
        }
        // Another group expected, another row count, a flipped byte, a cut:
        // each refused.
        let err = |bytes: &[u8], g: u64, rows: usize| {
            Records {
                r: bytes,
                path: PathBuf::from("groups.bin"),
                buf: Vec::new(),
            }
            .next(g, rows, 8)
            .unwrap_err()
            .to_string()
        };
        assert!(err(&buf, 3, 5).contains("holds group 2"));
        assert!(err(&buf, 2, 4).contains("rows"));
        let mut flipped = buf.clone();
        flipped[60] ^= 1;
        assert!(err(&flipped, 2, 5).contains("damaged"));
        assert!(err(&buf[..buf.len() - 3], 2, 5).contains("ends inside a group"));
    }
}
