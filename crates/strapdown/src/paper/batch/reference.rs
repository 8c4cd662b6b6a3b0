//! The reference filters and plain strapdown as [`PaperBatch`]es: one
//! independent filter (or integrator) per lane, stepped in turn.

use nalgebra::{SVector, Vector3};
use sins_ukf::{Cov, Filter, FilterError, Measurement, Process};

use super::{Estimate, PaperBatch, PaperFilter};
use crate::mechanization::{Integrator, NavState};
use crate::paper::initial::{LaneStart, initial_estimate};
use crate::paper::layout::{QUATERNION, State16, attitude_variance, imu_part, nav_state};
use crate::paper::measurement::ImuMeasurement;
use crate::paper::process::StrapdownProcess;

type Make<F, const N: usize> =
    Box<dyn Fn(SVector<f64, N>, Cov<N>) -> Result<F, FilterError> + Send>;

/// One reference filter `F` per lane.
pub(super) struct ReferenceBatch<F, const N: usize> {
    cfg: PaperFilter,
    make: Make<F, N>,
    filters: Vec<Option<F>>,
    failures: Vec<Option<FilterError>>,
}

impl<F, const N: usize> ReferenceBatch<F, N> {
    pub(super) fn new(
        cfg: &PaperFilter,
        lanes: usize,
        make: impl Fn(SVector<f64, N>, Cov<N>) -> Result<F, FilterError> + Send + 'static,
    ) -> Self {
        Self {
            cfg: *cfg,
            make: Box::new(make),
            filters: (0..lanes).map(|_| None).collect(),
            failures: vec![None; lanes],
        }
    }
}

impl<F, const N: usize> PaperBatch for ReferenceBatch<F, N>
where
    F: Filter<SVector<f64, N>, N> + Send,
    StrapdownProcess: Process<SVector<f64, N>, N>,
    ImuMeasurement: Measurement<SVector<f64, N>, N, 6>,
{
    fn lanes(&self) -> usize {
        self.filters.len()
    }

    fn start(&mut self, lane: usize, start: &LaneStart) {
        let (x0, p0) = initial_estimate::<N>(start, &self.cfg.initial);
        match (self.make)(x0, p0) {
            Ok(f) => {
                self.filters[lane] = Some(f);
                self.failures[lane] = None;
            }
            Err(e) => self.failures[lane] = Some(e),
        }
    }

    fn step(&mut self, z: &[[f64; 6]]) -> bool {
        let (p, m, dt) = (&self.cfg.process, &self.cfg.measurement, self.cfg.dt);
        let mut failed = false;
        for ((f, fail), zj) in self.filters.iter_mut().zip(&mut self.failures).zip(z) {
            let Some(f) = f.as_mut().filter(|_| fail.is_none()) else {
                continue;
            };
            let zj = SVector::<f64, 6>::from_column_slice(zj);
            if let Err(e) = f.predict(p, dt).and_then(|()| f.update(m, &zj).map(|_| ())) {
                *fail = Some(e);
                failed = true;
            }
        }
        failed
    }

    fn sensor_estimate(&self, lane: usize) -> Option<[f64; 12]> {
        let f = self.filters[lane].as_ref()?;
        let x = f.state();
        (N == 28).then(|| std::array::from_fn(|i| x[16 + i]))
    }

    fn estimate(&self, lane: usize) -> Estimate {
        match &self.filters[lane] {
            Some(f) => {
                let q = QUATERNION.start;
                Estimate {
                    nav: nav_state(f.state()),
                    cov: Some(f.covariance().fixed_view::<6, 6>(0, 0).into_owned()),
                    att_var: attitude_variance(
                        &f.state().fixed_rows::<4>(q).into_owned(),
                        &f.covariance().fixed_view::<4, 4>(q, q).into_owned(),
                    ),
                }
            }
            None => Estimate {
                nav: NavState::nan(),
                cov: None,
                att_var: f64::NAN,
            },
        }
    }

    fn failure(&self, lane: usize) -> Option<&FilterError> {
        self.failures[lane].as_ref()
    }
}

/// Plain strapdown per lane (algorithm §7a): the step `k → k+1` uses the
/// sample at `t_k`; the first step uses the IMU sample at `t₀` if the start
/// has one, else the initial state's `a, ω`. Never fails.
pub(super) struct StrapdownBatch {
    cfg: PaperFilter,
    /// Per lane: the state and the sample `(f, ω)` that drives its next step.
    lanes: Vec<(NavState, Sample)>,
}

type Sample = (Vector3<f64>, Vector3<f64>);

impl StrapdownBatch {
    pub(super) fn new(cfg: &PaperFilter, lanes: usize) -> Self {
        let zero = (NavState::nan(), (Vector3::zeros(), Vector3::zeros()));
        Self {
            cfg: *cfg,
            lanes: vec![zero; lanes],
        }
    }
}

impl PaperBatch for StrapdownBatch {
    fn lanes(&self) -> usize {
        self.lanes.len()
    }

    fn start(&mut self, lane: usize, start: &LaneStart) {
        // The navigation part of the 16- and 28-state estimates is the same.
        let (x0, _): (State16, _) = initial_estimate(start, &self.cfg.initial);
        let first = start.imu0.map_or_else(
            || imu_part(&x0),
            |z| {
                (
                    Vector3::new(z[0], z[1], z[2]),
                    Vector3::new(z[3], z[4], z[5]),
                )
            },
        );
        self.lanes[lane] = (nav_state(&x0), first);
    }

    fn step(&mut self, z: &[[f64; 6]]) -> bool {
        let (i, g, dt): (Integrator, _, _) = (
            self.cfg.process.integrator,
            self.cfg.process.gravity,
            self.cfg.dt,
        );
        for ((nav, used), zj) in self.lanes.iter_mut().zip(z) {
            *nav = i.step(nav, &used.0, &used.1, &g, dt);
            *used = (
                Vector3::new(zj[0], zj[1], zj[2]),
                Vector3::new(zj[3], zj[4], zj[5]),
            );
        }
        false
    }

    fn estimate(&self, lane: usize) -> Estimate {
        Estimate {
            nav: self.lanes[lane].0,
            cov: None,
            att_var: f64::NAN,
        }
    }

    fn failure(&self, _lane: usize) -> Option<&FilterError> {
        None
    }
}
