//! The sums a reduction group contributes (rows and final errors), the
//! histogram of final errors, and the in-order reduction of groups.

use std::collections::BTreeMap;

use super::metrics::{Metrics, Observer};
use super::{Divergence, group_range};
use crate::error::RunError;

/// One group's sums, its count of kept realisations and its divergences.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct GroupSums {
    pub(crate) sums: Vec<Metrics>,
    pub(crate) kept: u64,
    pub(crate) diverged: Vec<Divergence>,
    /// The kept realisations' squared final position errors (horizontal,
    /// 3-D), m², in index order (a group's own, at most one per lane).
    pub(crate) finals: Vec<[f64; 2]>,
    /// The histogram of every absorbed group's finals (a total's; fixed
    /// size, so memory does not grow with the realisations).
    pub(crate) hist: FinalHistogram,
}

/// Histograms of the final horizontal and 3-D position errors on
/// logarithmic bins of ratio [`FinalHistogram::RATIO`] from
/// [`FinalHistogram::LOW`] m (smaller errors in the first bin, larger than
/// the last edge in the last): integer counts, so that they add up the same
/// in any order and a merge of shards gives the unsplit run's.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct FinalHistogram {
    /// `2 × BINS` counts (horizontal, then 3-D), empty until the first add.
    counts: Vec<u64>,
    /// Finals that were not finite.
    non_finite: u64,
}

impl FinalHistogram {
    /// The first bin's upper edge, m.
    pub(crate) const LOW: f64 = 1e-6;
    /// The ratio of consecutive edges: a percentile is read to 0.1 %.
    pub(crate) const RATIO: f64 = 1.001;
    /// Bins per histogram: edges from 1 µm to above 10⁹ m.
    const BINS: usize = 34_570;

    pub(super) fn bin(e: f64) -> usize {
        if e <= Self::LOW {
            0
        } else {
            ((e / Self::LOW).ln() / Self::RATIO.ln())
                .ceil()
                .min((Self::BINS - 1) as f64) as usize
        }
    }

    /// The upper edge of bin `b`, m.
    pub(super) fn edge(b: usize) -> f64 {
        Self::LOW * Self::RATIO.powi(b as i32)
    }

    pub(crate) fn add_all(&mut self, finals: &[[f64; 2]]) {
        if self.counts.is_empty() && !finals.is_empty() {
            self.counts = vec![0; 2 * Self::BINS];
        }
        for f in finals {
            if !(f[0].is_finite() && f[1].is_finite()) {
                self.non_finite += 1;
                continue;
            }
            self.counts[Self::bin(f[0].sqrt())] += 1;
            self.counts[Self::BINS + Self::bin(f[1].sqrt())] += 1;
        }
    }

    /// The upper edge of the bin holding the order statistic of rank
    /// ⌈p·M⌉ of histogram `k` (0 horizontal, 1 3-D); NaN when empty or when
    /// a final was not finite.
    pub(super) fn percentile(&self, k: usize, p: f64) -> f64 {
        let counts = match self.counts.get(k * Self::BINS..(k + 1) * Self::BINS) {
            Some(c) if self.non_finite == 0 => c,
            _ => return f64::NAN,
        };
        let m: u64 = counts.iter().sum();
        if m == 0 {
            return f64::NAN;
        }
        let rank = ((p * m as f64).ceil() as u64).clamp(1, m);
        let mut seen = 0;
        for (b, &c) in counts.iter().enumerate() {
            seen += c;
            if seen >= rank {
                return Self::edge(b);
            }
        }
        f64::NAN
    }
}

impl GroupSums {
    /// Nothing yet: `rows` zero sums.
    pub(crate) fn zero(rows: usize) -> Self {
        Self {
            sums: vec![Metrics::default(); rows],
            kept: 0,
            diverged: Vec::new(),
            finals: Vec::new(),
            hist: FinalHistogram::default(),
        }
    }

    /// Shows the observer the final errors of group `g`'s kept
    /// realisations (of a run of `runs`), in index order: those of its
    /// range that did not diverge.
    pub(crate) fn show_finals(&self, g: u64, runs: u64, observer: &dyn Observer) {
        let kept = group_range(g, runs).filter(|i| !self.diverged.iter().any(|d| d.index == *i));
        for (i, f) in kept.zip(&self.finals) {
            observer.final_error(i, f[0].sqrt(), f[1].sqrt());
        }
    }

    /// Adds the next group (the reduction's one arithmetic: the groups are
    /// added in group order, whether in one run or in a merge of shards).
    pub(crate) fn absorb(&mut self, s: GroupSums) {
        for (a, b) in self.sums.iter_mut().zip(&s.sums) {
            a.add(b);
        }
        self.kept += s.kept;
        self.diverged.extend(s.diverged);
        self.hist.add_all(&s.finals);
    }
}

/// Which groups a run does: positions `skip..count` of the sequence
/// `first, first + stride, …` (a whole run: `0, 1, 2, …`; shard K of N:
/// `K, K + N, …`, after the `skip` already done).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct GroupPlan {
    pub(crate) first: u64,
    pub(crate) stride: u64,
    pub(crate) skip: u64,
    pub(crate) count: u64,
}

impl GroupPlan {
    /// The group at position `p`.
    pub(crate) fn group(&self, p: u64) -> u64 {
        self.first + p * self.stride
    }
}

/// What receives each group's sums, in plan order.
pub(crate) type Consumer<'a> = dyn FnMut(u64, GroupSums) -> Result<(), RunError> + Send + 'a;

/// Hands the groups to the consumer in plan order as they arrive.
pub(super) struct Reduction<'a> {
    pub(super) next: u64,
    pub(super) pending: BTreeMap<u64, GroupSums>,
    pub(super) plan: GroupPlan,
    pub(super) consume: &'a mut Consumer<'a>,
}

impl Reduction<'_> {
    pub(super) fn push(&mut self, p: u64, sums: GroupSums) -> Result<(), RunError> {
        self.pending.insert(p, sums);
        while let Some(s) = self.pending.remove(&self.next) {
            (self.consume)(self.plan.group(self.next), s)?;
            self.next += 1;
        }
        Ok(())
    }
}

#[cfg(test)]
mod percentile_tests {
    use super::{Divergence, FinalHistogram, GroupSums, Observer};
    use crate::monte_carlo::FinalPercentiles;

    /// A group's kept realisations are its range without the diverged
    /// ones, shown in index order with the square roots of their finals.
    #[test]
    fn finals_are_shown_with_the_indices_of_the_kept_realisations() {
        struct Seen(std::sync::Mutex<Vec<(u64, f64, f64)>>);
        impl Observer for Seen {
            fn final_error(&self, i: u64, h: f64, p: f64) {
                self.0.lock().unwrap().push((i, h, p));
            }
        }
        let mut g = GroupSums::zero(1);
        g.diverged = [9, 14]
            .map(|index| Divergence {
                index,
                step: 3,
                reason: "x".into(),
            })
            .to_vec();
        // Group 1 of a run of 15: realisations 8 … 14, of which 9 and 14
        // diverged.
        g.finals = (0..5)
            .map(|k| [f64::from(k * k), f64::from(4 * k * k)])
            .collect();
        let seen = Seen(std::sync::Mutex::new(Vec::new()));
        g.show_finals(1, 15, &seen);
        assert_eq!(
            seen.0.into_inner().unwrap(),
            [
                (8, 0.0, 0.0),
                (10, 1.0, 2.0),
                (11, 2.0, 4.0),
                (12, 3.0, 6.0),
                (13, 4.0, 8.0)
            ]
        );
    }

    fn of(finals: &[[f64; 2]]) -> FinalPercentiles {
        let mut h = FinalHistogram::default();
        h.add_all(finals);
        FinalPercentiles::of(&h)
    }

    /// Ranks ⌈p·M⌉ of the errors (1 … 20 m: the 10th and 19th), each read
    /// at most 0.1 % high; the order of adding does not matter.
    #[test]
    fn percentiles_are_the_order_statistics_to_a_tenth_of_a_percent() {
        let finals: Vec<[f64; 2]> = (1..=20)
            .rev()
            .map(|i| {
                let e = f64::from(i);
                [e * e, 4.0 * e * e]
            })
            .collect();
        let p = of(&finals);
        let close = |got: f64, want: f64| got >= want * (1.0 - 1e-12) && got <= want * 1.001;
        assert!(close(p.cep50, 10.0) && close(p.cep95, 19.0), "{p:?}");
        assert!(close(p.sep50, 20.0) && close(p.sep95, 38.0), "{p:?}");
        let mut reversed = finals.clone();
        reversed.reverse();
        assert_eq!(of(&reversed), p);
        let mut split = FinalHistogram::default();
        split.add_all(&finals[..7]);
        split.add_all(&finals[7..]);
        assert_eq!(FinalPercentiles::of(&split), p);
        let one = of(&[[9.0, 16.0]]);
        assert!(close(one.cep50, 3.0) && close(one.cep95, 3.0) && close(one.sep95, 4.0));
        // Tiny and huge errors land in the end bins.
        let ends = of(&[[0.0, 1e-30], [1e30, 1e30]]);
        assert!(ends.cep50 <= 1e-6 && ends.cep95 > 1e9, "{ends:?}");
        assert!(of(&[[f64::NAN, 1.0]]).cep50.is_nan());
        assert!(of(&[]).sep50.is_nan());
    }
}
