#![allow(clippy::expect_used, clippy::unwrap_used)] // tests may panic on broken fixtures
//! helmsman's own controller, `helm`, on the MMG plant through the same library
//! code the processes run: no steady offset under a constant current, an
//! integral that stops while the rudder is at its limits, and a restart that
//! resumes bit for bit, from a saved state and from the samples.

mod common;

use common::{load, mean_abs_e_y_after, run, CROSS_CURRENT};
use control_proc::{ControlInput, ControllerKind};
use plant_proc::Environment;
use scenario::closed_loop::ClosedLoop;

#[test]
fn helm_leaves_no_steady_offset_under_a_constant_cross_current_in_calm_water() {
    let s = load("paper-retuned.toml", CROSS_CURRENT);
    let helm = mean_abs_e_y_after(&run(&s, ControllerKind::Helm), 1500.0);
    assert!(helm < 0.5, "helm: mean |e_y| {helm} m over the last 500 s");
    // The paper's best keeps the offset its surface cannot remove: the test
    // would not tell the difference if the current did nothing.
    let paper = mean_abs_e_y_after(&run(&s, ControllerKind::AfsmcFtdo), 1500.0);
    assert!(
        paper > 10.0 * helm.max(0.1),
        "afsmc-ftdo {paper} m against helm {helm} m"
    );
}

fn input(x_m: f64, y_m: f64, heading_deg: f64) -> ControlInput {
    ControlInput {
        x_m,
        y_m,
        heading_rad: heading_deg.to_radians(),
        u_mps: 7.0,
        v_mps: 0.0,
        r_radps: 0.0,
        delta_hat: 0.0,
    }
}

#[test]
fn the_integral_stops_while_the_rudder_is_at_its_limits_and_runs_otherwise() {
    let s = load(
        "paper-retuned.toml",
        &["guidance.waypoints_m = [[0.0, 0.0], [30000.0, 0.0]]"],
    );
    let mut ctl = s
        .controller_config(ControllerKind::Helm, 0)
        .build()
        .unwrap();
    // 50 m to starboard (inside the band where it integrates), heading 60 deg
    // further away: the demand is far beyond 35 deg, step after step.
    for _ in 0..200 {
        let out = ctl.step(&input(100.0, 50.0, 60.0), 0.1);
        assert!(out.saturated, "{out:?}");
        assert_eq!(ctl.state().integral_m, 0.0, "the integral wound up");
    }
    // Close to the path, heading along it: the command moves freely, and the
    // integral takes the 5 m offset in.
    let mut ctl = s
        .controller_config(ControllerKind::Helm, 0)
        .build()
        .unwrap();
    for _ in 0..50 {
        ctl.step(&input(100.0, 5.0, -0.4), 0.1);
    }
    assert!(ctl.state().integral_m > 0.0, "{:?}", ctl.state());
}

#[test]
fn the_command_respects_the_gear_s_rate() {
    let s = load("paper-retuned.toml", &[]);
    let cfg = s.controller_config(ControllerKind::Helm, 0);
    let mut ctl = cfg.build().unwrap();
    let step = cfg.ship.rudder_rate_limit_radps * 0.1;
    let mut last = ctl.step(&input(600.0, 500.0, 30.0), 0.1).command_rad;
    for k in 0..300 {
        let y = if k % 50 < 25 { 900.0 } else { 100.0 };
        let c = ctl.step(&input(600.0, y, 30.0), 0.1).command_rad;
        assert!((c - last).abs() <= step * (1.0 + 1e-12), "{c} after {last}");
        last = c;
    }
}

#[test]
fn helm_resumes_bit_for_bit_from_a_saved_state_and_from_its_samples() {
    let s = load("sharp-turns.toml", &[]);
    let env = || Environment::new(&s.file.environment, &s.ship, &s.path).unwrap();
    let mut a = ClosedLoop::new(&s, ControllerKind::Helm, env()).unwrap();
    for _ in 0..6000 {
        a.step();
    }
    let mut b = ClosedLoop::new(&s, ControllerKind::Helm, env()).unwrap();
    b.set_state(a.state());
    for _ in 0..3000 {
        let (ra, rb) = (a.step(), b.step());
        assert_eq!(ra.x_m.to_bits(), rb.x_m.to_bits());
        assert_eq!(ra.rudder_cmd_deg.to_bits(), rb.rudder_cmd_deg.to_bits());
    }
    // What a restarted controller process rebuilds from the last state and the
    // command that answered it is the controller's own state.
    common::assert_rebuilt_state_is_the_controllers(&s, ControllerKind::Helm);
}

#[test]
fn without_its_observer_a_loop_whose_controller_does_not_use_it_sails_the_same_track() {
    let s = load("sharp-turns.toml", &[]);
    let env = || Environment::new(&s.file.environment, &s.ship, &s.path).unwrap();
    for kind in [ControllerKind::Smc, ControllerKind::Helm] {
        let mut a = ClosedLoop::new(&s, kind, env()).unwrap();
        let mut b = ClosedLoop::new(&s, kind, env()).unwrap().without_observer();
        for _ in 0..5000 {
            let (ra, rb) = (a.step(), b.step());
            assert_eq!(ra.x_m.to_bits(), rb.x_m.to_bits(), "{}", kind.name());
            assert_eq!(ra.rudder_deg.to_bits(), rb.rudder_deg.to_bits());
        }
    }
}
