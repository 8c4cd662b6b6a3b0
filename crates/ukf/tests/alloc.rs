//! `predict` and `update` allocate nothing once the filter is built.
#![allow(unsafe_code)] // a counting global allocator needs `unsafe impl GlobalAlloc`

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use nalgebra::{SMatrix, SVector};
use sins_ukf::{Cov, Measurement, MerweScaled, Options, Process, SigmaScheme, SquareRootUkf, Ukf};

struct Counting;

// Counted per thread, so that the test harness's own threads do not count.
thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn count() {
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

// SAFETY: forwards to the system allocator unchanged; only counts calls.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

const N: usize = 28;
struct Walk;
impl Process<SVector<f64, N>, N> for Walk {
    fn propagate(&self, x: &SVector<f64, N>, dt: f64) -> SVector<f64, N> {
        x.map(|v| v + (v * 0.1).sin() * dt)
    }
    fn noise(&self, _: &SVector<f64, N>, dt: f64) -> Cov<N> {
        Cov::identity() * (1e-3 * dt)
    }
}
struct Obs;
impl Measurement<SVector<f64, N>, N, 6> for Obs {
    fn predict(&self, x: &SVector<f64, N>) -> SVector<f64, 6> {
        SVector::<f64, 6>::from_fn(|i, _| x[i] + x[i + 6] * x[i + 12])
    }
    fn noise(&self, _: &SVector<f64, N>) -> SMatrix<f64, 6, 6> {
        SMatrix::identity() * 1e-2
    }
}
struct LinearObs;
impl Measurement<SVector<f64, N>, N, 6> for LinearObs {
    fn predict(&self, x: &SVector<f64, N>) -> SVector<f64, 6> {
        SVector::<f64, 6>::from_fn(|i, _| x[i])
    }
    fn noise(&self, _: &SVector<f64, N>) -> SMatrix<f64, 6, 6> {
        SMatrix::identity() * 1e-2
    }
    fn linear(&self) -> Option<SMatrix<f64, 6, N>> {
        Some(SMatrix::<f64, 6, N>::from_fn(|i, j| {
            f64::from(u8::from(i == j))
        }))
    }
}

#[test]
fn predict_and_update_do_not_allocate() {
    let set = MerweScaled::default().sigma_set::<N>().unwrap();
    let p0 = Cov::<N>::identity() * 0.1;
    let mut u = Ukf::new(SVector::<f64, N>::repeat(0.5), p0, set.clone()).unwrap();
    let mut v = Ukf::new(SVector::<f64, N>::repeat(0.5), p0, set.clone())
        .unwrap()
        .with_options(Options::default());
    let mut s = SquareRootUkf::new(SVector::<f64, N>::repeat(0.5), p0, set).unwrap();
    let z = SVector::<f64, 6>::repeat(0.7);
    // The first update of each measurement size sizes its scratch buffer.
    u.predict(&Walk, 0.01).unwrap();
    u.update(&Obs, &z).unwrap();
    v.predict(&Walk, 0.01).unwrap();
    v.update(&LinearObs, &z).unwrap();
    s.predict(&Walk, 0.01).unwrap();
    s.update(&Obs, &z).unwrap();
    let before = allocations();
    assert!(
        before > 0,
        "the counter counts (building the filters allocated)"
    );
    for _ in 0..50 {
        u.predict(&Walk, 0.01).unwrap();
        u.update(&Obs, &z).unwrap();
        v.predict(&Walk, 0.01).unwrap();
        v.update(&LinearObs, &z).unwrap();
        s.predict(&Walk, 0.01).unwrap();
        s.update(&Obs, &z).unwrap();
        s.update(&LinearObs, &z).unwrap();
    }
    let after = allocations();
    assert_eq!(
        after - before,
        0,
        "{} allocations in 50 steps",
        after - before
    );
}
