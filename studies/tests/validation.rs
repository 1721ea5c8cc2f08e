#![allow(clippy::expect_used, clippy::unwrap_used)] // tests may panic on broken fixtures
//! Validation of the KVLCC2 plant against the SIMMAN 2008 MARIN free-running tests
//! and the IMO MSC.137(76) criteria (docs/design/ship-model.md).

use std::path::Path;

use plant_proc::Ship;
use studies::ship::manoeuvre::{turning, zigzag, ManoeuvreSetup, Side};
use studies::ship::validation::Reference;

fn kvlcc2() -> (Ship, ManoeuvreSetup) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/ships/kvlcc2.toml");
    let ship = Ship::load(&path, &[], None).expect("kvlcc2.toml loads");
    let setup = ManoeuvreSetup::standard(&ship, 0.5);
    (ship, setup)
}

#[test]
fn turning_35_deg_both_sides_within_marin_band() {
    let (ship, setup) = kvlcc2();
    for side in [Side::Starboard, Side::Port] {
        let r = turning(&ship, &setup, 35.0, side).expect("turn completes");
        assert!(
            (2.9..=3.4).contains(&r.advance_l),
            "{side:?}: advance {}",
            r.advance_l
        );
        assert!(
            (2.9..=3.6).contains(&r.tactical_diameter_l),
            "{side:?}: tactical diameter {}",
            r.tactical_diameter_l
        );
        // Steady turn: MARIN 0.36 U0 and 0.42-0.43 deg/s.
        assert!(
            (0.3..0.45).contains(&r.speed_loss_ratio),
            "{side:?}: {}",
            r.speed_loss_ratio
        );
        assert!(
            (0.35..0.55).contains(&r.steady_yaw_rate_dps),
            "{side:?}: {}",
            r.steady_yaw_rate_dps
        );
    }
}

#[test]
fn zigzag_20_20_overshoots_within_3_deg_of_marin() {
    let (ship, setup) = kvlcc2();
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../scenarios/reference/simman2008-marin-kvlcc2.toml");
    let reference = Reference::load(&path).expect("reference loads");
    let cases: Vec<_> = reference
        .zigzag
        .iter()
        .filter(|z| z.rudder_deg == 20.0)
        .collect();
    assert_eq!(
        cases.len(),
        2,
        "both sides of the 20/20 are in the reference"
    );
    for z in cases {
        let r = zigzag(&ship, &setup, 20.0, 20.0, z.side).expect("zig-zag completes");
        let (first, second) = (r.first_overshoot_deg, r.second_overshoot_deg);
        assert!(
            (first - z.first_overshoot_deg).abs() <= 3.0,
            "{:?}: 1st {first}",
            z.side
        );
        assert!(
            (second - z.second_overshoot_deg).abs() <= 3.0,
            "{:?}: 2nd {second}",
            z.side
        );
    }
}

#[test]
fn zigzag_10_10_first_overshoot_in_the_expected_band() {
    let (ship, setup) = kvlcc2();
    // The standard coefficient set under-predicts it (docs/design/ship-model.md): 4-11 deg.
    for side in [Side::Starboard, Side::Port] {
        let r = zigzag(&ship, &setup, 10.0, 10.0, side).expect("zig-zag completes");
        assert!(
            (4.0..=11.0).contains(&r.first_overshoot_deg),
            "{side:?}: {}",
            r.first_overshoot_deg
        );
    }
}

#[test]
fn imo_msc_137_criteria_are_met() {
    let (ship, setup) = kvlcc2();
    let l_over_v = ship.length_m() / setup.approach_speed_mps;
    // Overshoot limits depend on L/V (MSC.137(76) 5.3.3).
    let first_limit = if l_over_v < 10.0 {
        10.0
    } else if l_over_v >= 30.0 {
        20.0
    } else {
        5.0 + 0.5 * l_over_v
    };
    let second_limit = if l_over_v < 10.0 {
        25.0
    } else if l_over_v >= 30.0 {
        40.0
    } else {
        17.5 + 0.75 * l_over_v
    };
    // What `validate` prints judges the same, on every criterion.
    let judged = studies::ship::imo::judge(&ship, &setup).expect("judge");
    assert_eq!(judged.len(), 12);
    assert!(judged.iter().all(|c| c.pass), "{judged:?}");
    assert!(judged
        .iter()
        .any(|c| c.criterion.starts_with("10/10") && c.limit == first_limit));
    assert!(judged
        .iter()
        .any(|c| c.criterion.starts_with("10/10") && c.limit == second_limit));
    for side in [Side::Starboard, Side::Port] {
        let t = turning(&ship, &setup, 35.0, side).expect("turn");
        assert!(t.advance_l <= 4.5 && t.tactical_diameter_l <= 5.0);
        let z10 = zigzag(&ship, &setup, 10.0, 10.0, side).expect("10/10");
        assert!(z10.first_overshoot_deg <= first_limit);
        assert!(z10.second_overshoot_deg <= second_limit);
        assert!(
            z10.initial_turning_distance_l <= 2.5,
            "initial turning {}",
            z10.initial_turning_distance_l
        );
        let z20 = zigzag(&ship, &setup, 20.0, 20.0, side).expect("20/20");
        assert!(z20.first_overshoot_deg <= 25.0);
    }
}

#[test]
fn halving_the_step_changes_little() {
    // docs/design/ship-model.md: dt = 0.5 s reproduces 0.1 s within 0.05 deg and 0.003 L.
    let (ship, coarse) = kvlcc2();
    let mut fine = coarse;
    fine.integration.step_s = 0.1;
    let a = turning(&ship, &coarse, 35.0, Side::Starboard).expect("turn");
    let b = turning(&ship, &fine, 35.0, Side::Starboard).expect("turn");
    assert!((a.tactical_diameter_l - b.tactical_diameter_l).abs() < 0.01);
    let a = zigzag(&ship, &coarse, 20.0, 20.0, Side::Starboard).expect("zz");
    let b = zigzag(&ship, &fine, 20.0, 20.0, Side::Starboard).expect("zz");
    assert!((a.first_overshoot_deg - b.first_overshoot_deg).abs() < 0.15);
    assert!((a.second_overshoot_deg - b.second_overshoot_deg).abs() < 0.15);
}
