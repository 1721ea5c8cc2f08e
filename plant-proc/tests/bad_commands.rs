#![allow(clippy::expect_used, clippy::unwrap_used)] // tests may panic on broken fixtures
//! The plant applies only a command that is one: finite, within a right angle,
//! of this layout, answering a state it published, with that state's stamp, and
//! only once.

use ipc_types::{refusal, RudderCommand, LAYOUT_VERSION};
use plant_proc::process::{command_acceptable, Published, MAX_RUDDER_COMMAND_RAD};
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

fn answer(k: u64, stamp: u64) -> RudderCommand {
    RudderCommand {
        state_sequence: k,
        state_stamp_ns: stamp,
        ..command(0.1)
    }
}

/// States 10..=20 published at stamps 1000 * k.
fn published() -> Published {
    let mut p = Published::resuming(Some(7));
    for k in 10..=20 {
        p.publish(k, 1000 * k);
    }
    p
}

#[test]
fn a_command_must_answer_a_state_that_was_published_with_its_stamp() {
    let mut p = published();
    assert_eq!(p.fault(&answer(20, 20_000)), None);
    assert_eq!(p.fault(&answer(21, 21_000)), Some(refusal::FUTURE_STATE));
    assert_eq!(p.fault(&answer(20, 19_000)), Some(refusal::WRONG_STAMP));
    // Late answers are checked too, while their stamps are kept.
    assert_eq!(p.fault(&answer(15, 15_000)), None);
    assert_eq!(p.fault(&answer(15, 15_001)), Some(refusal::WRONG_STAMP));
    // The first state's stamp before the restart is an answer too.
    assert_eq!(p.fault(&answer(10, 7)), None);
    p.answer();
    assert_eq!(p.fault(&answer(20, 20_000)), Some(refusal::DUPLICATE));
    assert_eq!(
        Published::default().fault(&answer(0, 0)),
        Some(refusal::FUTURE_STATE),
        "nothing is an answer before the first state"
    );
}

proptest! {
    #[test]
    fn only_true_answers_pass(k in 0u64..40, stamp in 0u64..40_000) {
        let p = published();
        let fault = p.fault(&answer(k, stamp));
        let true_answer = (10..=20).contains(&k) && (stamp == 1000 * k || (k == 10 && stamp == 7));
        let too_old = k < 10;
        prop_assert_eq!(fault.is_none(), true_answer || too_old, "{:?}", fault);
    }
}
