#![allow(clippy::expect_used, clippy::unwrap_used)] // tests may panic on broken fixtures
//! Helpers shared by the plant's integration tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use plant_proc::{Environment, EnvironmentConfig, IntegrationSettings, MmgModel, Plant, Ship};

pub(crate) fn ship_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../scenarios/ships")
        .join(name)
}

pub(crate) fn kvlcc2() -> Ship {
    Ship::load(&ship_path("kvlcc2.toml"), &[], None).expect("kvlcc2.toml must load")
}

pub(crate) fn settings() -> IntegrationSettings {
    IntegrationSettings {
        step_s: 0.5,
        speed_floor_mps: 0.1,
    }
}

pub(crate) fn environment(ship: &Ship, toml_text: &str) -> Environment {
    let cfg: EnvironmentConfig = toml::from_str(toml_text).expect("test environment parses");
    Environment::new(&cfg, ship, Path::new("<test>")).expect("test environment is valid")
}

pub(crate) fn plant(ship: &Ship, env: Environment) -> Plant {
    let speed = ship.design_speed_mps();
    Plant::at_equilibrium(
        MmgModel::new(ship.clone(), 0.1),
        env,
        settings(),
        speed,
        0.0,
    )
}

/// Runs `steps` steps at a constant rudder command.
pub(crate) fn run(plant: &mut Plant, steps: usize, command_rad: f64) {
    for _ in 0..steps {
        plant.step(command_rad);
    }
}
