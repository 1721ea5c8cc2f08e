#![allow(clippy::expect_used, clippy::unwrap_used)] // tests may panic on broken fixtures
//! The controller steers only on a whole state: any field that is not a number,
//! a foreign layout or a missing fresh flag makes the state one it will not steer
//! on, and nothing else does. A state that comes out of order (its sequence or
//! stamp behind the last one's, or its stamp in the future) is not taken in.

use control_proc::process::{state_in_order, steerable, LastSeen};
use ipc_types::{state_flags, ShipState, LAYOUT_VERSION};
use proptest::prelude::*;

fn good() -> ShipState {
    ShipState {
        layout_version: LAYOUT_VERSION,
        flags: state_flags::VALID | state_flags::ALL_FRESH,
        x_m: 600.0,
        y_m: 500.0,
        heading_rad: 0.5,
        u_ground_mps: 6.0,
        v_ground_mps: 0.1,
        r_radps: 0.001,
        ..ShipState::default()
    }
}

proptest! {
    #[test]
    fn one_bad_field_is_enough_to_refuse(
        field in 0usize..6,
        bad in prop::sample::select(vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY]),
    ) {
        prop_assert!(steerable(&good()));
        let mut s = good();
        *[&mut s.x_m, &mut s.y_m, &mut s.heading_rad, &mut s.u_ground_mps, &mut s.v_ground_mps, &mut s.r_radps][field] = bad;
        prop_assert!(!steerable(&s));
    }

    #[test]
    fn finite_values_of_a_whole_state_are_steered_on(
        x in -1e7..1e7f64, y in -1e7..1e7f64, h in -100.0..100.0f64,
        u in -20.0..20.0f64, v in -5.0..5.0f64, r in -1.0..1.0f64,
    ) {
        let s = ShipState { x_m: x, y_m: y, heading_rad: h, u_ground_mps: u, v_ground_mps: v, r_radps: r, ..good() };
        prop_assert!(steerable(&s));
        let foreign = ShipState { layout_version: LAYOUT_VERSION + 1, ..s };
        let no_heading = ShipState { flags: s.flags & !state_flags::HEADING_FRESH, ..s };
        prop_assert!(!steerable(&foreign));
        prop_assert!(!steerable(&no_heading));
    }
}

proptest! {
    /// A state is in order exactly when its sequence and stamp are not behind the
    /// last one's and its stamp is not ahead of the receiver's clock.
    #[test]
    fn states_out_of_order_are_refused(
        last_seq in 0u64..100, last_stamp in 0u64..1000,
        seq in 0u64..100, stamp in 0u64..1000, now in 0u64..1000,
    ) {
        let last = LastSeen { sequence: last_seq, stamp_ns: last_stamp };
        let s = ShipState { sequence: seq, publish_stamp_ns: stamp, ..good() };
        let expected = seq >= last_seq && stamp >= last_stamp && stamp <= now;
        prop_assert_eq!(state_in_order(&s, Some(last), now), expected);
        prop_assert_eq!(state_in_order(&s, None, now), stamp <= now);
    }
}
