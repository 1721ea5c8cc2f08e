#![allow(dead_code, clippy::expect_used, clippy::unwrap_used)] // shared by several test files
//! Loading a shipped scenario with overrides, and sailing it offline.

use std::path::{Path, PathBuf};

use control_proc::ControllerKind;
use plant_proc::Environment;
use scenario::closed_loop;
use scenario::Scenario;

pub fn scenario_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../scenarios")
        .join(name)
}

pub fn load(name: &str, overrides: &[&str]) -> Scenario {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Scenario::load_with(&scenario_path(name), &o).unwrap_or_else(|e| panic!("{e}"))
}

pub fn env(s: &Scenario) -> Environment {
    Environment::new(&s.file.environment, &s.ship, &s.path).unwrap_or_else(|e| panic!("{e}"))
}

pub fn run(s: &Scenario, kind: ControllerKind) -> Vec<scenario::Row> {
    closed_loop::simulate(s, kind, env(s), |_| {}).unwrap_or_else(|e| panic!("{e}"))
}
