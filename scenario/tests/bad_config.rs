#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic on broken fixtures
//! Random values for every number of the shipped scenario and its ship file:
//! each is either refused with one clear error (the file, the key and what was
//! expected) or sails: the closed loop runs and the ship's state stays finite.
//! A value that is accepted and then breaks the run is the bug this looks for.

use std::path::{Path, PathBuf};

use control_proc::ControllerKind;
use plant_proc::{Environment, Ship};
use proptest::prelude::*;
use scenario::closed_loop::ClosedLoop;
use scenario::Scenario;

fn scenario_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/paper-retuned.toml")
}

fn ship_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/ships/tianjin.toml")
}

/// Dotted keys of every number in the TOML file at `path` (not inside arrays).
fn numeric_keys(path: &Path) -> Vec<String> {
    fn walk(prefix: &str, v: &toml::Value, out: &mut Vec<String>) {
        match v {
            toml::Value::Table(t) => {
                for (k, v) in t {
                    let key = if prefix.is_empty() {
                        k.clone()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    walk(&key, v, out);
                }
            }
            toml::Value::Integer(_) | toml::Value::Float(_) => out.push(prefix.to_string()),
            _ => {}
        }
    }
    let text = std::fs::read_to_string(path).unwrap();
    let mut keys = Vec::new();
    walk("", &text.parse::<toml::Value>().unwrap(), &mut keys);
    assert!(keys.len() > 20, "{keys:?}");
    keys
}

/// Values a careless or hostile edit could leave.
const VALUES: [&str; 12] = [
    "-1e12", "-1.0", "-0.0", "0", "1e-12", "0.5", "3", "1e6", "1e12", "nan", "inf", "-inf",
];

/// The error names the file and a key with its value (`key = value`), and says
/// what was expected. The key is the one changed, or, when a bound depends on
/// another key, the one now out of it (a draft of 1e-12 m names the propeller
/// diameter that no longer fits under it).
fn clear(text: &str, file: &str, key: &str) -> bool {
    text.contains(file) && (text.contains(key) || text.contains(" = ")) && text.contains("expected")
}

/// Sails `s` for 60 control periods; the state must stay finite.
fn sails(s: &Scenario) -> Result<(), String> {
    let env = Environment::new(&s.file.environment, &s.ship, &s.path).map_err(|e| e.to_string())?;
    let mut lp = ClosedLoop::new(s, ControllerKind::AfsmcFtdo, env).map_err(|e| e.to_string())?;
    for _ in 0..60 {
        let r = lp.step();
        if !(r.x_m.is_finite() && r.y_m.is_finite() && r.psi_deg.is_finite()) {
            return Err(format!("the state is not finite at t = {} s: {r:?}", r.t_s));
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    #[test]
    fn a_scenario_value_is_refused_clearly_or_sails(i in any::<prop::sample::Index>(), v in prop::sample::select(&VALUES[..])) {
        let keys = numeric_keys(&scenario_path());
        let key = &keys[i.index(keys.len())];
        match Scenario::load_with(&scenario_path(), &[format!("{key} = {v}")]) {
            Err(e) => {
                let text = e.to_string();
                prop_assert!(clear(&text, "paper-retuned.toml", key), "{key} = {v}: {text}");
            }
            Ok(s) => {
                if let Err(e) = sails(&s) {
                    // Accepted, and it must then sail: an error here is a check missing.
                    prop_assert!(false, "{key} = {v} was accepted but: {e}");
                }
            }
        }
    }

    #[test]
    fn a_ship_value_is_refused_clearly_or_sails(i in any::<prop::sample::Index>(), v in prop::sample::select(&VALUES[..])) {
        let keys = numeric_keys(&ship_path());
        let key = &keys[i.index(keys.len())];
        let mut s = Scenario::load(&scenario_path()).unwrap();
        match Ship::load(&ship_path(), &[format!("{key} = {v}")], s.file.rudder_variant.as_deref()) {
            Err(e) => {
                let text = e.to_string();
                prop_assert!(clear(&text, "tianjin.toml", key), "{key} = {v}: {text}");
            }
            Ok(ship) => {
                s.ship = ship;
                if let Err(e) = sails(&s) {
                    prop_assert!(false, "{key} = {v} was accepted but: {e}");
                }
            }
        }
    }
}
