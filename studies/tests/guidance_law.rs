#![allow(clippy::expect_used, clippy::unwrap_used)] // tests may panic on broken fixtures
//! The guidance law of the paper's three (`guidance.law`): the integral LOS takes
//! up the steady cross-current offset the paper's surface and the FTDO leave, and
//! the law's integral resumes from the command sample like helm's.

mod common;

use common::{load, mean_abs_e_y_after, run, CROSS_CURRENT};
use control_proc::ControllerKind;

fn with_law(law: &str) -> Vec<String> {
    // The common leg is 2,000 s; the integral needs a longer tail to settle.
    CROSS_CURRENT
        .iter()
        .map(|s| s.to_string())
        .chain([
            "duration_s = 3000.0".to_string(),
            format!("guidance.law = \"{law}\""),
        ])
        .collect()
}

#[test]
fn the_integral_los_removes_the_offset_the_cross_track_surface_keeps() {
    let offset = |law: &str| {
        let set = with_law(law);
        let set: Vec<&str> = set.iter().map(String::as_str).collect();
        let s = load("paper-retuned.toml", &set);
        mean_abs_e_y_after(&run(&s, ControllerKind::AfsmcFtdo), 2500.0)
    };
    let (cross, los, ilos) = (offset("cross-track"), offset("los"), offset("ilos"));
    eprintln!("mean |e_y| over the last 500 s: cross-track {cross:.2} m, los {los:.2} m, ilos {ilos:.2} m");
    // The plain laws hold a drift offset; the integral one removes it.
    assert!(cross > 20.0 && los > 20.0, "cross-track {cross}, los {los}");
    assert!(ilos < 2.0, "ilos {ilos}");
}

#[test]
fn the_cross_track_law_given_explicitly_is_the_default_bit_for_bit() {
    let s0 = load("paper-retuned.toml", &["duration_s = 200.0"]);
    let s1 = load(
        "paper-retuned.toml",
        &["duration_s = 200.0", "guidance.law = \"cross-track\""],
    );
    let (a, b) = (
        run(&s0, ControllerKind::Afsmc),
        run(&s1, ControllerKind::Afsmc),
    );
    assert_eq!(a.len(), b.len());
    assert!(a
        .iter()
        .zip(&b)
        .all(|(x, y)| x.x_m.to_bits() == y.x_m.to_bits()
            && x.delta_true_radps.to_bits() == y.delta_true_radps.to_bits()));
}

#[test]
fn the_integral_los_resumes_from_the_command_sample() {
    let s = load("sharp-turns.toml", &["guidance.law = \"ilos\""]);
    common::assert_rebuilt_state_is_the_controllers(&s, ControllerKind::AfsmcFtdo);
    // The drifting ship of the check moves the integral: it is not a check of zeros.
    let mut ctl = s
        .controller_config(ControllerKind::AfsmcFtdo, 0)
        .build()
        .unwrap();
    let state = ipc_types::ShipState {
        x_m: 200.0,
        y_m: 30.0,
        u_ground_mps: 7.0,
        ..ipc_types::ShipState::default()
    };
    let out = ctl.step(&control_proc::process::input_from(&state, 0.0), 0.1);
    assert!(out.integral_m != 0.0 && ctl.state().integral_m == out.integral_m);
}

#[test]
fn at_a_switch_the_integral_keeps_the_part_across_the_new_leg() {
    // Legs north, then 60 deg to starboard: the integral built on the first leg
    // goes on at cos 60 deg = 0.5 of itself.
    let east = 2000.0 * 60f64.to_radians().sin();
    let north = 3000.0 + 2000.0 * 60f64.to_radians().cos();
    let set = format!("guidance.waypoints_m = [[0.0, 0.0], [3000.0, 0.0], [{north}, {east}]]");
    let s = load("paper-retuned.toml", &[&set, "guidance.law = \"ilos\""]);
    let mut ctl = s
        .controller_config(ControllerKind::Afsmc, 0)
        .build()
        .unwrap();
    let at = |x_m: f64, y_m: f64| control_proc::ControlInput {
        x_m,
        y_m,
        u_mps: 7.0,
        ..control_proc::ControlInput::default()
    };
    for k in 0..100 {
        ctl.step(&at(1000.0 + 0.7 * k as f64, 20.0), 0.1);
    }
    let before = ctl.state().integral_m;
    assert!(before.abs() > 1.0, "{before}");
    // Past the along-track switching point (400 m before the waypoint), about on
    // the new leg, so this step adds next to nothing of its own.
    let out = ctl.step(&at(2800.0, -350.0), 0.1);
    assert_eq!(ctl.state().segment, 1);
    let ratio = out.integral_m / before;
    assert!((ratio - 0.5).abs() < 0.05, "kept {ratio} of the integral");
}
