//! Criterion's macros generate undocumented items.
#![allow(missing_docs)]
//! One control step of each controller (guidance, surface, fuzzy inference,
//! adaptive law) and one FTDO update (10 sub-steps), with the retuned gains.

use std::hint::black_box;
use std::path::Path;

use control_proc::{ControlInput, Controller, ControllerKind};
use criterion::{criterion_group, criterion_main, Criterion};
use observer_proc::{Ftdo, ObserverInput};
use scenario::Scenario;

fn scenario() -> Scenario {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/paper-retuned.toml");
    Scenario::load(&p).unwrap_or_else(|e| panic!("{e}"))
}

fn bench(c: &mut Criterion) {
    let s = scenario();
    let path = helm_math::Path::new(&s.file.guidance.waypoints_m).unwrap_or_else(|e| panic!("{e}"));
    for kind in ControllerKind::ALL {
        let mut ctl = Controller::new(
            kind,
            s.control,
            path,
            s.file.guidance.switching,
            35f64.to_radians(),
            s.controller_config(kind, 0).ship,
        );
        let mut k = 0u32;
        c.bench_function(&format!("control_step/{}", kind.name()), |b| {
            b.iter(|| {
                k = k.wrapping_add(1);
                // A ship moving along segment 1 with small, varying errors.
                let t = f64::from(k % 1000);
                let input = ControlInput {
                    x_m: 600.0 + 6.6 * t,
                    y_m: 500.0 + 2.2 * t + 20.0 * (0.01 * t).sin(),
                    heading_rad: 0.35 + 0.05 * (0.02 * t).sin(),
                    u_mps: 7.0,
                    v_mps: -0.1,
                    r_radps: 0.001 * (0.02 * t).cos(),
                    delta_hat: 1e-3,
                };
                if k.is_multiple_of(1000) {
                    ctl.set_state(Default::default());
                }
                black_box(ctl.step(black_box(&input), 0.1))
            })
        });
    }
    let mut obs = Ftdo::new(s.file.observer);
    let mut k = 0u32;
    c.bench_function("ftdo_step/substeps-trapezoidal", |b| {
        b.iter(|| {
            k = k.wrapping_add(1);
            let t = f64::from(k % 1000);
            let input = ObserverInput {
                s_increment: 1e-4 * (0.01 * t).sin(),
                has_increment: true,
                a: 1e-3,
                a_previous: 1e-3,
                b: 0.0113,
                rudder_applied_rad: 0.05,
            };
            black_box(obs.step(black_box(&input), 0.1))
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
