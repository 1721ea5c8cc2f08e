#![allow(dead_code, clippy::expect_used, clippy::unwrap_used)] // shared by several test files
//! Loading a shipped scenario with overrides, and sailing it offline.

use std::path::{Path, PathBuf};

use control_proc::ControllerKind;
use plant_proc::Environment;
use scenario::closed_loop;
use scenario::Scenario;

pub(crate) fn scenario_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../scenarios")
        .join(name)
}

pub(crate) fn load(name: &str, overrides: &[&str]) -> Scenario {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Scenario::load_with(&scenario_path(name), &o).unwrap_or_else(|e| panic!("{e}"))
}

pub(crate) fn env(s: &Scenario) -> Environment {
    Environment::new(&s.file.environment, &s.ship, &s.path).unwrap_or_else(|e| panic!("{e}"))
}

pub(crate) fn run(s: &Scenario, kind: ControllerKind) -> Vec<scenario::Row> {
    closed_loop::simulate(s, kind, env(s), Default::default(), |_| {})
        .unwrap_or_else(|e| panic!("{e}"))
}

/// A straight leg north in calm water with a 1 m/s current setting east, across
/// it; the ship starts on the leg.
pub(crate) const CROSS_CURRENT: &[&str] = &[
    "environment = { current = { speed_mps = 1.0, direction_to_deg = 90.0 } }",
    "guidance.waypoints_m = [[0.0, 0.0], [30000.0, 0.0]]",
    "initial.x_m = 0.0",
    "initial.y_m = 0.0",
    "initial.heading_deg = 0.0",
    "initial.u_mps = 7.033",
    "duration_s = 2000.0",
];

pub(crate) fn mean_abs_e_y_after(rows: &[scenario::Row], t_s: f64) -> f64 {
    let tail: Vec<f64> = rows
        .iter()
        .filter(|r| r.t_s >= t_s)
        .map(|r| r.e_y_m.abs())
        .collect();
    tail.iter().sum::<f64>() / tail.len() as f64
}

/// Steps `kind`'s controller on a drifting ship and checks, every step, that the
/// state a restarted controller process rebuilds from the last state sample and
/// the command that answered it is the controller's own, bit for bit.
pub(crate) fn assert_rebuilt_state_is_the_controllers(s: &Scenario, kind: ControllerKind) {
    use control_proc::process::{command_sample, input_from, ControllerProcessConfig};
    let cfg = s.controller_config(kind, 0);
    let mut ctl = cfg.build().unwrap();
    let mut state = ipc_types::ShipState {
        x_m: 200.0,
        y_m: 100.0,
        u_ground_mps: 7.0,
        ..ipc_types::ShipState::default()
    };
    for k in 0..400u64 {
        state.sequence = k;
        state.y_m = 100.0 + 0.3 * k as f64;
        state.heading_rad = 0.01 * (k as f64 * 0.05).sin();
        let out = ctl.step(&input_from(&state, 0.0), 0.1);
        let c = command_sample(&out, &state, 0.0);
        let rebuilt = ControllerProcessConfig::state_after(&state, &c);
        assert_eq!(rebuilt, ctl.state(), "step {k}");
    }
}
