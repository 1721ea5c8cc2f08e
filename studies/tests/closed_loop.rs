#![allow(clippy::expect_used, clippy::unwrap_used)] // tests may panic on broken fixtures
//! Closed-loop tests of the three controllers and the observer on the MMG plant,
//! through the same library code the real-time processes run.

mod common;

use common::{env, load, run, scenario_path};
use control_proc::ControllerKind;
use scenario::closed_loop::ClosedLoop;
use scenario::Scenario;
use studies::paper::metrics;

/// Calm water, starting on a long straight segment at the equilibrium speed.
const STRAIGHT: &[&str] = &[
    "environment = {}",
    "guidance.waypoints_m = [[0.0, 0.0], [30000.0, 0.0]]",
    "initial.x_m = 0.0",
    "initial.y_m = 0.0",
    "initial.heading_deg = 0.0",
    "initial.u_mps = 7.033",
    "duration_s = 1200.0",
];

#[test]
fn each_controller_holds_a_straight_segment_in_calm_water() {
    let s = load("paper-retuned.toml", STRAIGHT);
    for kind in ControllerKind::ALL {
        let rows = run(&s, kind);
        let worst = rows.iter().map(|r| r.e_y_m.abs()).fold(0.0, f64::max);
        // The hull's own asymmetry (delta_0 ~ -0.9 deg) is the only disturbance.
        assert!(worst < 2.0, "{}: |e_y| reached {worst} m", kind.name());
        let last = rows.last().unwrap();
        assert!(
            last.e_y_m.abs() < 0.5 && last.e_psi_deg.abs() < 0.5,
            "{}: {last:?}",
            kind.name()
        );
    }
}

#[test]
fn retuned_scenario_all_three_reach_the_last_waypoint_inside_the_corridor() {
    let s = load("paper-retuned.toml", &[]);
    for kind in ControllerKind::ALL {
        let rows = run(&s, kind);
        let m = metrics::compute(&s, kind.name(), &rows);
        assert!(m.finite, "{}", kind.name());
        assert!(
            m.time_to_last_waypoint_s.is_some(),
            "{} never reached WP4",
            kind.name()
        );
        assert!(
            m.max_distance_from_path_m <= s.file.metrics.corridor_m,
            "{} left the {} m corridor: {} m",
            kind.name(),
            s.file.metrics.corridor_m,
            m.max_distance_from_path_m
        );
    }
}

#[test]
fn paper_scenario_completes_without_nan_whatever_the_ship_does() {
    let s = load("paper.toml", &[]);
    for kind in ControllerKind::ALL {
        let rows = run(&s, kind);
        let m = metrics::compute(&s, kind.name(), &rows);
        assert!(m.finite, "{} produced a non-finite value", kind.name());
        assert_eq!(rows.len(), 15000);
    }
    // The paper's design model as well.
    let s = load("paper.toml", &["design_model = \"paper\""]);
    let m = metrics::compute(&s, "afsmc-ftdo", &run(&s, ControllerKind::AfsmcFtdo));
    assert!(m.finite);
}

#[test]
fn h_hat_stays_inside_its_projection_bounds() {
    for name in ["paper.toml", "paper-retuned.toml"] {
        let s = load(name, &[]);
        let a = s.file.control.adaptive;
        for kind in [ControllerKind::Afsmc, ControllerKind::AfsmcFtdo] {
            for r in run(&s, kind) {
                assert!(
                    r.h_hat_radps >= a.h_min && r.h_hat_radps <= a.h_max,
                    "{name} {}: {}",
                    kind.name(),
                    r.h_hat_radps
                );
            }
        }
    }
}

#[test]
fn the_observer_tracks_the_true_uncertainty_in_the_retuned_run() {
    let s = load("paper-retuned.toml", &[]);
    let m = metrics::compute(&s, "afsmc-ftdo", &run(&s, ControllerKind::AfsmcFtdo));
    assert!(
        m.ftdo_rms_error_after_100s < 0.05 * m.delta_true_rms,
        "{} vs {}",
        m.ftdo_rms_error_after_100s,
        m.delta_true_rms
    );
}

/// docs/design/controller.md: one Euler step per control period makes the
/// observer-rudder loop chatter.
#[test]
fn plain_euler_observer_makes_the_rudder_chatter() {
    let sub = load("paper-retuned.toml", &[]);
    let euler = load(
        "paper-retuned.toml",
        &["observer.discretisation = \"euler\""],
    );
    let tv = |s: &Scenario| {
        metrics::compute(s, "x", &run(s, ControllerKind::AfsmcFtdo)).rudder_total_variation_deg
    };
    let (a, b) = (tv(&sub), tv(&euler));
    assert!(
        b > 3.0 * a,
        "total variation: sub-stepped {a} deg, Euler {b} deg"
    );
}

#[test]
fn a_saved_loop_state_resumes_bit_for_bit() {
    let s = load("paper-retuned.toml", &[]);
    let mut a = ClosedLoop::new(&s, ControllerKind::AfsmcFtdo, env(&s)).unwrap();
    for _ in 0..3000 {
        a.step();
    }
    let saved = a.state();
    let mut b = ClosedLoop::new(&s, ControllerKind::AfsmcFtdo, env(&s)).unwrap();
    b.set_state(saved);
    for _ in 0..3000 {
        let (ra, rb) = (a.step(), b.step());
        assert_eq!(ra.x_m.to_bits(), rb.x_m.to_bits());
        assert_eq!(ra.delta_hat_radps.to_bits(), rb.delta_hat_radps.to_bits());
        assert_eq!(ra.h_hat_radps.to_bits(), rb.h_hat_radps.to_bits());
    }
}

#[test]
fn bad_scenario_values_are_named() {
    let err = Scenario::load_with(
        &scenario_path("paper.toml"),
        &["timing.control_period_s = 0.15".into()],
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("timing.control_period_s") && err.contains("whole multiple"),
        "{err}"
    );
    let err = Scenario::load_with(
        &scenario_path("paper.toml"),
        &["design_model = \"nope\"".into()],
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("design_model") && err.contains("identified"),
        "{err}"
    );
    let err = Scenario::load_with(
        &scenario_path("paper.toml"),
        &["observer.gamma = 1.5".into()],
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("observer.gamma"), "{err}");
}
