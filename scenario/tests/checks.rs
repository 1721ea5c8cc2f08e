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
