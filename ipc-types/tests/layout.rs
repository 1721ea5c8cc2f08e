//! Pins the sample layouts: a change to any field breaks these on purpose, so
//! it cannot slip through without a layout version bump.

use std::mem::{align_of, offset_of, size_of};

use iceoryx2::prelude::ZeroCopySend;
use ipc_types::*;

#[test]
fn ship_state_layout() {
    assert_eq!(size_of::<ShipState>(), 200);
    assert_eq!(align_of::<ShipState>(), 8);
    assert_eq!(offset_of!(ShipState, sequence), 8);
    assert_eq!(offset_of!(ShipState, late_command_latency_ns), 56);
    assert_eq!(offset_of!(ShipState, refused_commands), 64);
    assert_eq!(offset_of!(ShipState, last_refusal), 72);
    assert_eq!(offset_of!(ShipState, t_s), 80);
    assert_eq!(offset_of!(ShipState, u_ground_mps), 112);
    assert_eq!(offset_of!(ShipState, v_ground_mps), 120);
    assert_eq!(offset_of!(ShipState, rudder_rad), 144);
    assert_eq!(offset_of!(ShipState, v_water_mps), 160);
    assert_eq!(offset_of!(ShipState, refused_sensor_samples), 168);
    assert_eq!(offset_of!(ShipState, last_sensor_refusal), 176);
    assert_eq!(offset_of!(ShipState, orders_sent), 184);
    assert_eq!(offset_of!(ShipState, orders_failed), 192);
}

#[test]
fn rudder_command_layout() {
    assert_eq!(size_of::<RudderCommand>(), 256);
    assert_eq!(align_of::<RudderCommand>(), 8);
    assert_eq!(offset_of!(RudderCommand, state_sequence), 8);
    assert_eq!(offset_of!(RudderCommand, command_rad), 56);
    assert_eq!(offset_of!(RudderCommand, along_m), 160);
    assert_eq!(offset_of!(RudderCommand, h_hat_next), 168);
    assert_eq!(offset_of!(RudderCommand, refused_states), 176);
    assert_eq!(offset_of!(RudderCommand, heading_desired_rad), 200);
    assert_eq!(offset_of!(RudderCommand, pilot_mode), 208);
    assert_eq!(offset_of!(RudderCommand, alarms_unacknowledged), 216);
    assert_eq!(offset_of!(RudderCommand, set_heading_rad), 224);
    assert_eq!(offset_of!(RudderCommand, pilot_events), 232);
    assert_eq!(offset_of!(RudderCommand, route), 248);
}

#[test]
fn pilot_layouts() {
    assert_eq!(size_of::<PilotCommand>(), 48);
    assert_eq!(offset_of!(PilotCommand, route), 40);
    assert_eq!(offset_of!(PilotCommand, set_heading_deg), 24);
    assert_eq!(offset_of!(PilotCommand, origin), 36);
    assert_eq!(size_of::<PilotEvent>(), 88);
    assert_eq!(offset_of!(PilotEvent, route), 80);
    assert_eq!(size_of::<RouteOffer>(), 24 + 512 + 32);
    assert_eq!(offset_of!(RouteOffer, waypoints_m), 24);
    assert_eq!(offset_of!(PilotEvent, t_s), 32);
    assert_eq!(offset_of!(PilotEvent, codes), 40);
    assert_eq!(offset_of!(PilotEvent, values), 64);
}

#[test]
fn observer_and_heartbeat_layout() {
    assert_eq!(size_of::<ObserverEstimate>(), 72);
    assert_eq!(offset_of!(ObserverEstimate, delta_hat), 40);
    assert_eq!(offset_of!(ObserverEstimate, manifold), 48);
    assert_eq!(offset_of!(ObserverEstimate, surface_error_rad), 56);
    assert_eq!(offset_of!(ObserverEstimate, twisting_integral), 64);
    assert_eq!(size_of::<Heartbeat>(), 48);
    assert_eq!(offset_of!(Heartbeat, last_wake_lateness_ns), 32);
    assert_eq!(offset_of!(Heartbeat, rt_flags), 44);
    assert_eq!(size_of::<SupervisorRequest>(), 24);
}

#[test]
#[allow(unsafe_code)] // ZeroCopySend::type_name is an unsafe fn; reading it is harmless.
fn type_names_are_pinned_and_versioned() {
    let names = unsafe {
        [
            ShipState::type_name(),
            RudderCommand::type_name(),
            ObserverEstimate::type_name(),
            Heartbeat::type_name(),
            SupervisorRequest::type_name(),
            PilotCommand::type_name(),
            PilotEvent::type_name(),
            RouteOffer::type_name(),
        ]
    };
    for n in names {
        assert!(
            n.starts_with("helmsman::") && n.ends_with(&format!("::v{LAYOUT_VERSION}")),
            "{n}"
        );
    }
}
