//! Criterion's macros generate undocumented items.
#![allow(missing_docs)]
//! One RK4 plant step with the full environment: Blendermann wind with 30 gust
//! components, 50 wave components with the oscillating part, and a current.

use std::hint::black_box;
use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};
use plant_proc::{Environment, EnvironmentConfig, IntegrationSettings, MmgModel, Plant, Ship};

const FULL_SEA: &str = r#"
seed = 1
beaufort = 6
[wind]
model = "blendermann"
direction_from_deg = 30.0
gusts = true
gust_components = 30
[waves]
spectrum = "jonswap"
direction_from_deg = 40.0
components = 50
oscillating = true
[current]
speed_mps = 0.5
direction_to_deg = 120.0
"#;

fn plant(env_text: &str) -> Plant {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/ships/tianjin.toml");
    let ship = Ship::load(&root, &[], None).unwrap_or_else(|e| panic!("{e}"));
    let cfg: EnvironmentConfig = toml::from_str(env_text).unwrap_or_else(|e| panic!("{e}"));
    let env = Environment::new(&cfg, &ship, Path::new("<bench>")).unwrap_or_else(|e| panic!("{e}"));
    let settings = IntegrationSettings {
        step_s: 0.1,
        speed_floor_mps: 0.1,
    };
    let speed = ship.design_speed_mps();
    Plant::at_equilibrium(MmgModel::new(ship, 0.1), env, settings, speed, 0.0)
}

fn bench(c: &mut Criterion) {
    for (name, env) in [
        ("plant_step/full_environment", FULL_SEA),
        ("plant_step/calm_water", ""),
    ] {
        let mut p = plant(env);
        let start = *p.state();
        let mut k = 0u32;
        c.bench_function(name, |b| {
            b.iter(|| {
                k = k.wrapping_add(1);
                // Restart every 10,000 steps so the ship stays in its normal envelope.
                if k.is_multiple_of(10_000) {
                    p.set_state(start);
                }
                black_box(p.step(black_box(0.05)))
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
