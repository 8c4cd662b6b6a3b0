//! The backward pass: which filters record their forward pass for the
//! Rauch–Tung–Striebel smoother, and the outputs rewritten from the
//! smoothed estimates.

use std::time::Instant;

use sins_aided::navigator::antenna_of;
use sins_aided::{GnssPosition, GnssVelocity, InsProcess, InsState};
use sins_logs::csv::CsvText;
use sins_logs::nav::COLUMNS;
use sins_ukf::rts::Rts;
use sins_ukf::{Cov, Ekf, Filter, FilterError, Manifold, Measurement, Process, SquareRootUkf, Ukf};

use super::input;
use super::output::STATE_COLUMNS;
use super::report::EpochResult;
use super::runner::Runner;
use crate::realdata::LogRunError;
use crate::scenario::EarthSettings;

/// A filter that may record its forward pass for the smoother: the plain
/// filters do not, [`Rts`] does.
pub(super) trait Smoothing<const D: usize> {
    /// A node at the filter's current time, when recording.
    fn mark(&mut self) -> Option<usize> {
        None
    }
    /// The smoothed estimates at the nodes, when recording.
    fn smoothed(&self) -> Option<Result<Vec<(InsState, Cov<D>)>, FilterError>> {
        None
    }
    /// The nodes recorded, when recording.
    fn nodes(&self) -> Option<usize> {
        None
    }
}
impl<const D: usize> Smoothing<D> for Ekf<InsState, D> {}
impl<const D: usize> Smoothing<D> for Ukf<InsState, D> {}
impl<const D: usize> Smoothing<D> for SquareRootUkf<InsState, D> {}
impl<F: Filter<InsState, D>, const D: usize> Smoothing<D> for Rts<F, InsState, D>
where
    InsState: Manifold<D>,
{
    fn mark(&mut self) -> Option<usize> {
        Some(Rts::mark(self))
    }
    fn smoothed(&self) -> Option<Result<Vec<(InsState, Cov<D>)>, FilterError>> {
        Some(self.smooth())
    }
    fn nodes(&self) -> Option<usize> {
        Some(Rts::nodes(self).len())
    }
}

/// What the smoother leaves of the forward run: its `nav.csv`, its scored
/// epochs, and the backward pass's wall time (s).
pub(super) type Forward = (String, Vec<EpochResult>, f64);

/// With a smoother: the backward pass, `nav.csv`, `states.csv` and the
/// scored epochs replaced by the smoothed ones; returns the forward
/// `nav.csv` and the forward epochs.
pub(super) fn smooth_outputs<F, const D: usize>(
    r: &mut Runner<'_, F, D>,
    earth: &EarthSettings,
) -> Result<Option<Forward>, LogRunError>
where
    InsState: Manifold<D>,
    F: Filter<InsState, D> + Smoothing<D>,
    for<'b> InsProcess<'b>: Process<InsState, D>,
    GnssPosition: Measurement<InsState, D, 3>,
    GnssVelocity: Measurement<InsState, D, 3>,
{
    let clock = Instant::now();
    let Some(sm) = r.nav.filter().smoothed() else {
        return Ok(None);
    };
    let backward_s = clock.elapsed().as_secs_f64();
    let t_end = r.nav.time();
    let sm = sm.map_err(|e| {
        input(format!(
            "the smoother failed (the log ends at {t_end:.3} s): {e}"
        ))
    })?;
    let lever = earth.lever_arm;
    let mut nav = CsvText::new(&COLUMNS);
    std::mem::swap(&mut nav, &mut r.out.nav);
    let mut states = CsvText::new(&STATE_COLUMNS);
    std::mem::swap(&mut states, &mut r.out.states);
    for &(t, used, n) in &r.marks.nav {
        let (x, p) = &sm[n];
        let (ant, _) = antenna_of(x, p, &lever);
        r.out.row(t, x, p, &ant, used);
    }
    for &(t, n) in &r.marks.states {
        let (x, p) = &sm[n];
        r.out.state(t, x, p);
    }
    let forward = r.results.clone();
    for (res, &n) in r.results.iter_mut().zip(&r.marks.results) {
        let (x, p) = &sm[n];
        let (ant, pa) = antenna_of(x, p, &lever);
        res.ant = ant;
        res.p_h = pa.fixed_view::<2, 2>(0, 0).into_owned();
    }
    Ok(Some((nav.into_string(), forward, backward_s)))
}
