//! The track-control system's samples: operator commands in, and what it did
//! out (a mode changed, a command accepted or refused, an alarm changed), each
//! a fixed-layout sample whose fields mean what its kind says.

#[cfg(feature = "zero-copy")]
use iceoryx2::prelude::ZeroCopySend;

/// Values of [`crate::RudderCommand::pilot_mode`] and of the modes in a
/// [`PilotEvent`].
pub mod pilot_mode {
    /// No track-control system: the loop steers the route from the start.
    pub const NONE: u32 = 0;
    /// Standby: no rudder order leaves the loop.
    pub const STANDBY: u32 = 1;
    /// Heading control on a set heading.
    pub const HEADING: u32 = 2;
    /// Track control.
    pub const TRACK: u32 = 3;
}

/// Values of [`PilotCommand::command`].
pub mod pilot_command {
    /// Standby.
    pub const STANDBY: u32 = 1;
    /// Heading control on [`super::PilotCommand::set_heading_deg`].
    pub const HEADING: u32 = 2;
    /// Track control.
    pub const TRACK: u32 = 3;
    /// Acknowledge the alarm of `ALR` number [`super::PilotCommand::alarm`].
    pub const ACK: u32 = 4;
    /// Acknowledge every alarm shown.
    pub const ACK_ALL: u32 = 5;
    /// Accept the route offered as [`super::PilotCommand::route`].
    pub const ACCEPT_ROUTE: u32 = 6;
}

/// An operator's command, from `supervisor pilot`, an `ACK` sentence, or any
/// local client.
#[derive(Debug, Clone, Copy, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
#[cfg_attr(
    feature = "zero-copy",
    derive(ZeroCopySend),
    type_name("helmsman::PilotCommand::v10")
)]
#[repr(C)]
pub struct PilotCommand {
    /// Always [`crate::LAYOUT_VERSION`].
    pub layout_version: u32,
    /// A [`pilot_command`] code.
    pub command: u32,
    /// The sender's number for it, echoed in the reply event.
    pub id: u64,
    /// Monotonic clock at publication (ns).
    pub stamp_ns: u64,
    /// For [`pilot_command::HEADING`]: the set heading (deg).
    pub set_heading_deg: f64,
    /// For [`pilot_command::ACK`]: the alarm's `ALR` number.
    pub alarm: u32,
    /// Who sent it, for the record: a [`pilot_event::origin`] code.
    pub origin: u32,
    /// For [`pilot_command::ACCEPT_ROUTE`]: the route's number
    /// ([`RouteOffer::id`]).
    pub route: u64,
}

/// What the track-control system did, one sample per event.
///
/// By [`PilotEvent::kind`]:
/// - [`pilot_event::MODE_CHANGED`]: `codes` = [from mode, to mode, by the
///   operator (1) or as the rules prescribe (0)], `values` = [from set heading,
///   to set heading] (rad, NaN outside heading control);
/// - [`pilot_event::ACCEPTED`], [`pilot_event::REFUSED`]: `codes` = [command,
///   its alarm number, origin, refusal reason, the reason's alarm number],
///   `values` = [its set heading (deg), the reason's value];
/// - [`pilot_event::ALARM`]: `codes` = [alarm number, change];
/// - [`pilot_event::ROUTE_OFFERED`]: `codes` = [its waypoints], `route` its
///   number.
///
/// A reply to [`pilot_command::ACCEPT_ROUTE`] has the route's number in `route`.
#[derive(Debug, Clone, Copy, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
#[cfg_attr(
    feature = "zero-copy",
    derive(ZeroCopySend),
    type_name("helmsman::PilotEvent::v10")
)]
#[repr(C)]
pub struct PilotEvent {
    /// Always [`crate::LAYOUT_VERSION`].
    pub layout_version: u32,
    /// A [`pilot_event`] kind.
    pub kind: u32,
    /// Events published so far, this one included: a gap is events lost.
    pub sequence: u64,
    /// The state sequence of the step it happened in.
    pub state_sequence: u64,
    /// For a reply: the command's [`PilotCommand::id`] (0: scripted).
    pub command_id: u64,
    /// Ship time (s).
    pub t_s: f64,
    /// Codes, by kind.
    pub codes: [u32; 6],
    /// Values, by kind.
    pub values: [f64; 2],
    /// The route an event is about (0: none).
    pub route: u64,
}

/// The most waypoints a route offered to a running loop has.
pub const MAX_ROUTE_WAYPOINTS: usize = 32;

/// A route offered to a running loop (a chart plotter's `WPL` + `RTE`, read by
/// the bridge), in the loop's local frame. It takes effect only when the
/// operator accepts it.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "zero-copy",
    derive(ZeroCopySend),
    type_name("helmsman::RouteOffer::v10")
)]
#[repr(C)]
pub struct RouteOffer {
    /// Always [`crate::LAYOUT_VERSION`].
    pub layout_version: u32,
    /// Waypoints used in `waypoints_m` (2 to [`MAX_ROUTE_WAYPOINTS`]).
    pub count: u32,
    /// The sender's number for it, at least 1: what the operator accepts.
    pub id: u64,
    /// Monotonic clock at publication (ns).
    pub stamp_ns: u64,
    /// Waypoints [north, east] in the loop's frame (m).
    pub waypoints_m: [[f64; 2]; MAX_ROUTE_WAYPOINTS],
    /// The route's name, UTF-8, zero-padded.
    pub name: [u8; 32],
}

impl Default for RouteOffer {
    fn default() -> Self {
        RouteOffer {
            layout_version: 0,
            count: 0,
            id: 0,
            stamp_ns: 0,
            waypoints_m: [[0.0; 2]; MAX_ROUTE_WAYPOINTS],
            name: [0; 32],
        }
    }
}

/// Values of [`PilotEvent::kind`] and the codes it carries.
pub mod pilot_event {
    /// The mode changed.
    pub const MODE_CHANGED: u32 = 1;
    /// A command was accepted.
    pub const ACCEPTED: u32 = 2;
    /// A command was refused.
    pub const REFUSED: u32 = 3;
    /// An alarm changed.
    pub const ALARM: u32 = 4;
    /// A route was offered and waits for the operator.
    pub const ROUTE_OFFERED: u32 = 5;

    /// Who sent a command.
    pub mod origin {
        /// The scenario's scripted actions.
        pub const SCRIPT: u32 = 1;
        /// A local client (`supervisor pilot`).
        pub const LOCAL: u32 = 2;
        /// An `ACK` sentence on the bridge.
        pub const NMEA: u32 = 3;
        /// A shore client over the telemetry's link, its key checked.
        pub const REMOTE: u32 = 4;
    }

    /// How an alarm changed.
    pub mod change {
        /// Raised.
        pub const RAISED: u32 = 1;
        /// Its condition went away.
        pub const RECTIFIED: u32 = 2;
        /// Acknowledged.
        pub const ACKNOWLEDGED: u32 = 3;
        /// The back-up navigator was called.
        pub const BACKUP_NAVIGATOR: u32 = 4;
    }

    /// Why a command was refused.
    pub mod reason {
        /// A sensor is not valid (its alarm number in the next code).
        pub const SENSOR_INVALID: u32 = 1;
        /// Too far off the track (the value: m).
        pub const OFF_TRACK: u32 = 2;
        /// Heading too far off the track's course (the value: deg).
        pub const COURSE_DIFFERENCE: u32 = 3;
        /// Heading control without a valid heading.
        pub const NO_HEADING: u32 = 4;
        /// A set heading not in [0, 360) deg.
        pub const BAD_HEADING: u32 = 5;
        /// Nothing to acknowledge.
        pub const NOTHING_TO_ACKNOWLEDGE: u32 = 6;
        /// Not a command this system knows (a bad code or alarm number).
        pub const UNKNOWN_COMMAND: u32 = 7;
        /// The scenario has no track-control system.
        pub const NO_PILOT: u32 = 8;
        /// No route with that number is waiting to be accepted.
        pub const NO_SUCH_ROUTE: u32 = 9;
        /// The route waiting has a turn that fails the route check (its
        /// waypoint in the next code, 1-based; the value: the share of the
        /// rudder limit it needs).
        pub const TURN_TOO_TIGHT: u32 = 10;
    }
}
