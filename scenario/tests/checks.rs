#![allow(clippy::unwrap_used)] // tests may panic on broken fixtures
//! A scenario is refused with the file, the key and the expectation named.

use std::path::{Path, PathBuf};

use scenario::Scenario;

fn retuned() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/paper-retuned.toml")
}

#[test]
fn a_negative_surface_gain_is_refused_naming_the_key() {
    for key in ["control.surface.lambda1_per_m", "control.surface.lambda2"] {
        let e = Scenario::load_with(&retuned(), &[format!("{key} = -1.0")]).unwrap_err();
        let text = e.to_string();
        assert!(text.contains(key) && text.contains("expected"), "{text}");
        assert!(text.contains("paper-retuned.toml"), "{text}");
    }
}

#[test]
fn the_shipped_scenarios_pass_their_own_checks() {
    for name in ["paper.toml", "paper-retuned.toml"] {
        let p = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../scenarios")
            .join(name);
        Scenario::load(&p).unwrap_or_else(|e| panic!("{e}"));
    }
}

/// The hardware-in-the-loop scenario judges samples by what its VLCC can do: a
/// fix 60 m off one second after the last, plausible for a fast ferry within the
/// defaults' allowance, is refused; the ship's own track at 7 m/s is taken.
#[test]
fn the_hil_scenario_narrows_plausibility_to_its_ship() {
    use sensor_bridge::gate::{Gate, PositionRule, Verdict};
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/paper-hil.toml");
    let hil = Scenario::load(&p).unwrap().bridge.unwrap();
    let defaults = sensor_bridge::BridgeConfig::defaults();
    // 7 m/s north: 1 s of latitude at 7 m/s.
    let step_deg = 7.0 / 111_195.0;
    let judge = |cfg: &sensor_bridge::BridgeConfig, jump_m: f64| {
        let mut g = Gate::default();
        let rule = PositionRule(&cfg.plausibility);
        let acquire = cfg.plausibility.acquire_samples;
        for k in 0..5 {
            let fix = (52.0 + f64::from(k) * step_deg, 3.7);
            g.judge(f64::from(k), fix, cfg.position_stale_s, &rule, acquire);
        }
        let off = (52.0 + 5.0 * step_deg + jump_m / 111_195.0, 3.7);
        g.judge(5.0, off, cfg.position_stale_s, &rule, acquire)
    };
    assert_eq!(judge(&hil, 0.0), Verdict::Accept);
    assert_eq!(judge(&hil, 60.0), Verdict::Reject);
    assert_eq!(judge(&defaults, 60.0), Verdict::Accept);
}
