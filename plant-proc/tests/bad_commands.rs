#![allow(clippy::expect_used, clippy::unwrap_used)] // tests may panic on broken fixtures
//! The plant applies only a command that is one: finite, within a right angle,
//! of this layout.

use ipc_types::{RudderCommand, LAYOUT_VERSION};
use plant_proc::process::{command_acceptable, MAX_RUDDER_COMMAND_RAD};
use proptest::prelude::*;

fn command(rad: f64) -> RudderCommand {
    RudderCommand {
        layout_version: LAYOUT_VERSION,
        command_rad: rad,
        ..RudderCommand::default()
    }
}

proptest! {
    #[test]
    fn commands_are_accepted_exactly_within_a_right_angle(rad in -10.0..10.0f64) {
        prop_assert_eq!(command_acceptable(&command(rad)), rad.abs() <= MAX_RUDDER_COMMAND_RAD);
    }

    #[test]
    fn a_foreign_layout_is_refused_whatever_it_says(rad in -1.5..1.5f64, version in 0u32..1000) {
        let c = RudderCommand { layout_version: version, ..command(rad) };
        prop_assert_eq!(command_acceptable(&c), version == LAYOUT_VERSION);
    }
}

#[test]
fn what_is_not_a_number_is_refused() {
    for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e9] {
        assert!(!command_acceptable(&command(v)), "{v}");
    }
}
