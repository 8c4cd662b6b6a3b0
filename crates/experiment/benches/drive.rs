//! The whole real drive `data/drive_0708` (549 s, 100 Hz IMU, 4 Hz GNSS)
//! through `sins navigate`'s aided run — reading the logs, alignment,
//! filtering, scoring — for each filter of the report.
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
    for (name, kind, states) in [
        ("ekf-15", "ekf", 15),
        ("ekf-21", "ekf", 21),
        ("ukf-15", "ukf", 15),
        ("srukf-15", "srukf", 15),
    ] {
        let o = Overrides::none()
            .set("filter.kind", kind)
            .set("filter.states", i64::from(states));
        let sc = Scenario::from_file_with(&path, &o).unwrap();
        g.bench_function(name, |b| {
            b.iter(|| navigate_aided(&sc, AidedOptions::default()).unwrap());
        });
    }
    g.finish();
}

criterion_group!(benches, drive);
criterion_main!(benches);
