//! Criterion's macros generate undocumented items.
#![allow(missing_docs)]
//! The whole offline paper scenario (retuned gains, Beaufort 6 wind and waves,
//! current; 1500 s of ship time at a 0.1 s step) for all three controllers, without
//! file output: the issue-3 target is >= 10,000 x real time on one core.

use std::hint::black_box;
use std::path::Path;

use control_proc::ControllerKind;
use criterion::{criterion_group, criterion_main, Criterion};
use plant_proc::Environment;
use scenario::closed_loop;
use scenario::Scenario;

fn bench(c: &mut Criterion) {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/paper-retuned.toml");
    let s = Scenario::load(&p).unwrap_or_else(|e| panic!("{e}"));
    let env =
        Environment::new(&s.file.environment, &s.ship, &s.path).unwrap_or_else(|e| panic!("{e}"));
    let mut group = c.benchmark_group("closed_loop");
    group.sample_size(10);
    group.bench_function("paper_retuned_all_three_1500s", |b| {
        b.iter(|| {
            for kind in ControllerKind::ALL {
                black_box(
                    closed_loop::simulate(&s, kind, env.clone(), Default::default(), |_| {})
                        .unwrap_or_else(|e| panic!("{e}")),
                );
            }
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
