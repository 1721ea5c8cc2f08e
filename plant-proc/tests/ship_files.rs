#![allow(clippy::expect_used, clippy::unwrap_used)] // tests may panic on broken fixtures
//! Ship files: the shipped ones load; bad ones are refused with the file, the key
//! and what was expected.

mod common;

use std::path::PathBuf;

use common::ship_path;
use plant_proc::Ship;

/// Writes `text` to a unique temporary ship file.
fn temp_ship(tag: &str, text: &str) -> PathBuf {
    let path = std::env::temp_dir().join(format!("helmsman-{}-{tag}.toml", std::process::id()));
    std::fs::write(&path, text).expect("temp dir is writable");
    path
}

fn kvlcc2_text() -> String {
    std::fs::read_to_string(ship_path("kvlcc2.toml")).expect("kvlcc2.toml exists")
}

fn load_err(tag: &str, text: &str) -> String {
    let path = temp_ship(tag, text);
    let err = Ship::load(&path, &[], None)
        .expect_err("must be refused")
        .to_string();
    let _ = std::fs::remove_file(&path);
    assert!(
        err.contains(&*path.to_string_lossy()),
        "error does not name the file: {err}"
    );
    err
}

#[test]
fn shipped_ships_and_variants_load() {
    for (file, variant) in [
        ("kvlcc2.toml", None),
        ("tianjin.toml", None),
        ("tianjin.toml", Some("paper")),
    ] {
        let ship = Ship::load(&ship_path(file), &[], variant).unwrap_or_else(|e| panic!("{e}"));
        assert!(ship.mass_kg > 1e8);
        assert!(ship.eta_prop_over_span <= 1.0);
    }
}

#[test]
fn negative_mass_is_refused_with_key_and_range() {
    let text = kvlcc2_text().replace("displacement_volume_m3 = 312600.0", "mass_kg = -5.0");
    let err = load_err("negmass", &text);
    assert!(err.contains("principal.mass_kg = -5"), "{err}");
    assert!(err.contains("expected a finite number in (0,"), "{err}");
}

#[test]
fn nan_is_refused() {
    let text = kvlcc2_text().replace("y_v = -0.315", "y_v = nan");
    let err = load_err("nan", &text);
    assert!(err.contains("hull.y_v = NaN"), "{err}");
    assert!(err.contains("expected"), "{err}");
}

#[test]
fn unknown_key_is_refused_and_named() {
    let text = kvlcc2_text().replace("x_vv = -0.040", "x_vv = -0.040\nx_vvv = 0.1");
    let err = load_err("unknown", &text);
    assert!(err.contains("unknown field `x_vvv`"), "{err}");
}

#[test]
fn missing_key_is_named() {
    let text = kvlcc2_text().replace("n_rrr = -0.013\n", "");
    let err = load_err("missing", &text);
    assert!(err.contains("missing field `n_rrr`"), "{err}");
}

#[test]
fn rudder_narrower_than_the_propeller_is_refused() {
    let text = kvlcc2_text().replace("span_m = 15.80", "span_m = 9.0");
    let err = load_err("span", &text);
    assert!(err.contains("rudder.span_m = 9"), "{err}");
}

#[test]
fn unknown_rudder_variant_lists_the_choices() {
    let err = Ship::load(&ship_path("tianjin.toml"), &[], Some("nope"))
        .expect_err("refused")
        .to_string();
    assert!(err.contains("nope") && err.contains("paper"), "{err}");
}

#[test]
fn overrides_apply_and_bad_overrides_are_named() {
    let ship = Ship::load(
        &ship_path("kvlcc2.toml"),
        &["propeller.x_p_over_lpp=-0.69".into()],
        None,
    )
    .expect("loads");
    assert_eq!(ship.file.propeller.x_p_over_lpp, -0.69);
    let err = Ship::load(
        &ship_path("kvlcc2.toml"),
        &["propeller.nothing=1".into()],
        None,
    )
    .expect_err("refused")
    .to_string();
    assert!(err.contains("propeller.nothing"), "{err}");
}

#[test]
fn missing_file_is_named() {
    let err = Ship::load(&ship_path("no-such-ship.toml"), &[], None)
        .expect_err("refused")
        .to_string();
    assert!(
        err.contains("no-such-ship.toml") && err.contains("cannot read"),
        "{err}"
    );
}
