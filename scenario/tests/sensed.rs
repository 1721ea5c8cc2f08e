#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic on broken fixtures
//! The offline twin of the hardware-in-the-loop run: the loop sailed through the
//! NMEA ship's sensors and the bridge. (Its agreement with the real-time run is
//! tested with real processes in `supervisor/tests/hil.rs`.)

use std::path::{Path, PathBuf};

use control_proc::ControllerKind;
use plant_proc::Environment;
use scenario::closed_loop::{simulate, Sailing};
use scenario::{Row, Scenario};

fn hil() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/paper-hil.toml")
}

fn sail(extra: &[&str], kind: ControllerKind, sailing: Sailing) -> Vec<Row> {
    let mut o = vec!["duration_s=120".to_string()];
    o.extend(extra.iter().map(|s| s.to_string()));
    let s = Scenario::load_with(&hil(), &o).unwrap();
    let env = Environment::new(&s.file.environment, &s.ship, &s.path).unwrap();
    simulate(&s, kind, env, sailing, |_| {}).unwrap()
}

/// Perfect sensors: no noise, no latency, no loss, every sensor at 10 Hz.
const PERFECT: [&str; 11] = [
    "nmea_ship.sensors.position_noise_m=0.0",
    "nmea_ship.sensors.heading_noise_deg=0.0",
    "nmea_ship.sensors.rate_of_turn_noise_dps=0.0",
    "nmea_ship.sensors.speed_noise_mps=0.0",
    "nmea_ship.sensors.rudder_noise_deg=0.0",
    "nmea_ship.sensors.latency_ms=0.0",
    "nmea_ship.sensors.dropout_probability=0.0",
    "nmea_ship.sensors.position_hz=10.0",
    "nmea_ship.sensors.heading_hz=10.0",
    "nmea_ship.sensors.rate_of_turn_hz=10.0",
    "nmea_ship.sensors.rudder_hz=10.0",
];

#[test]
fn the_twin_is_the_same_run_every_time() {
    let a = sail(&[], ControllerKind::AfsmcFtdo, Sailing::ThroughSensors);
    let b = sail(&[], ControllerKind::AfsmcFtdo, Sailing::ThroughSensors);
    assert_eq!(a.len(), 1200);
    // Debug text, to the last digit: a row holds NaN where the bridge has no truth.
    let text = |rows: &[Row]| format!("{rows:?}");
    assert!(
        text(&a) == text(&b),
        "two twins of the same scenario differ"
    );
    // And it is not the exact run: the sensors' noise reaches the rudder.
    let exact = sail(&[], ControllerKind::AfsmcFtdo, Sailing::Exact);
    assert!(text(&a) != text(&exact));
}

/// Through perfect sensors the twin sails the exact run's track, a few periods
/// late (sentences are fused from the tick after they leave, the order reaches
/// the gear at the step after the tick that sent it) and to the sensors'
/// resolution (0.1 deg of heading, 0.1 deg/min of rate of turn).
#[test]
fn through_perfect_sensors_the_twin_sails_the_exact_track() {
    for kind in [ControllerKind::Helm, ControllerKind::Smc] {
        let twin = sail(&PERFECT, kind, Sailing::ThroughSensors);
        let exact = sail(&PERFECT, kind, Sailing::Exact);
        // Before the first fixes the loop holds the stale-input rudder: steps
        // without position are refused, as the controller process refuses them
        // (a field never received is 0 in the state, its fresh flag clear).
        assert_eq!(twin[0].rudder_cmd_deg, 0.0);
        assert_eq!((twin[0].x_m, twin[0].y_m), (0.0, 0.0));
        let worst = twin
            .iter()
            .zip(&exact)
            .skip(10)
            .map(|(t, e)| (t.x_m - e.x_m).hypot(t.y_m - e.y_m))
            .fold(0.0, f64::max);
        // Measured on this code: 1.2 m and 0.28 deg at worst.
        assert!(worst < 3.0, "{kind:?}: {worst} m apart");
        let dpsi = twin
            .iter()
            .zip(&exact)
            .skip(10)
            .map(|(t, e)| (t.psi_deg - e.psi_deg).abs())
            .fold(0.0, f64::max);
        assert!(dpsi < 0.5, "{kind:?}: heading {dpsi} deg apart");
    }
}

#[test]
fn a_scenario_without_sensors_says_what_the_twin_needs() {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/paper-retuned.toml");
    let s = Scenario::load(&p).unwrap();
    let env = Environment::new(&s.file.environment, &s.ship, &s.path).unwrap();
    let e = simulate(
        &s,
        ControllerKind::Helm,
        env,
        Sailing::ThroughSensors,
        |_| {},
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("paper-retuned.toml") && e.contains("[nmea_ship]") && e.contains("paper-hil"),
        "{e}"
    );
}
