//! The whole real drive `data/drive_0708` (549 s, 100 Hz IMU, 4 Hz GNSS)
//! through `sins navigate`'s aided run — reading the logs, alignment,
//! filtering, scoring — for each filter of the report, forward and with
//! the Rauch–Tung–Striebel smoother (`--smooth`).
//!
//! ```sh
//! cargo bench -p sins-experiment --bench drive
//! ```

use std::path::PathBuf;

use criterion::{Criterion, criterion_group, criterion_main};
use sins_experiment::realdata::aided::{AidedOptions, navigate_aided};
use sins_experiment::{Overrides, Scenario};

fn drive(c: &mut Criterion) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../configs/real/drive_0708.toml");
    let mut g = c.benchmark_group("drive_0708");
    g.sample_size(10);
    for (name, kind, states, smooth) in [
        ("ekf-15", "ekf", 15, false),
        ("ekf-15-smoothed", "ekf", 15, true),
        ("ekf-21", "ekf", 21, false),
        ("ukf-15", "ukf", 15, false),
        ("ukf-15-smoothed", "ukf", 15, true),
        ("srukf-15", "srukf", 15, false),
    ] {
        let o = Overrides::none()
            .set("filter.kind", kind)
            .set("filter.states", i64::from(states));
        let sc = Scenario::from_file_with(&path, &o).unwrap();
        g.bench_function(name, |b| {
            let opts = AidedOptions {
                rate_imu: false,
                smooth,
            };
            b.iter(|| navigate_aided(&sc, opts).unwrap());
        });
    }
    g.finish();
}

criterion_group!(benches, drive);
criterion_main!(benches);
