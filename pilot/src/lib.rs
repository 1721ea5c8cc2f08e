//! # pilot
//!
//! What a bridge officer meets in a track-control system, as a pure state
//! machine (the performance standard is IMO MSC.74(69) Annex 2): the modes
//! (standby, heading control, track control) that only the operator changes, the
//! conditions under which track control may be engaged, and the alarms with their
//! acknowledgement and the back-up navigator call ([`alarm`]). Two changes of
//! mode are not the operator's, because the standard asks for them: a failed
//! position, heading or speed sensor drops track control to the configured safe
//! mode, and the end of the route hands over to heading control.
//!
//! No clock, no I/O, no allocation: the caller passes the time and what the
//! sensors and the track say, and receives each [`Event`] through a callback.
//! The design is in `docs/design/track-control.md`.

pub mod alarm;
pub mod alr;

use alarm::{AlarmId, AlarmState, Change, ALL};
use serde::{Deserialize, Serialize};

/// Who steers.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "mode", rename_all = "kebab-case")]
pub enum Mode {
    /// The loop runs; no rudder order leaves it: the operator steers.
    Standby,
    /// Hold a set heading.
    Heading {
        /// The set heading (rad, clockwise from North).
        set_rad: f64,
    },
    /// Follow the route.
    Track,
}

/// Where a failed sensor leaves the ship.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "kebab-case")]
pub enum Fallback {
    /// Heading control on the last valid heading.
    #[default]
    LastHeading,
    /// Standby with the rudder ordered midships.
    Midships,
}

/// The limits of the track-control system (`[pilot]` of a scenario).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PilotConfig {
    /// Track control engages only this close to the track (m).
    pub engage_max_cross_track_m: f64,
    /// ... and with heading and track course at most this far apart (deg).
    pub engage_max_course_difference_deg: f64,
    /// Off-track alarm beyond this cross-track error (m).
    pub off_track_m: f64,
    /// Course-difference alarm beyond this (deg).
    pub course_difference_deg: f64,
    /// Low-speed alarm below this (m/s).
    pub low_speed_mps: f64,
    /// The early course-change indication this long before the wheel-over point
    /// (s; the standard asks at least 60).
    pub early_course_change_s: f64,
    /// End-of-route approaching this long before the last waypoint (s).
    pub end_of_route_warning_s: f64,
    /// The back-up navigator is called when an alarm that calls it stays
    /// unacknowledged this long (s; the standard: 30).
    pub backup_navigator_after_s: f64,
    /// Where a failed sensor leaves the ship.
    pub fallback: Fallback,
}

/// An operator's action a scenario scripts, taken at the first step at or after
/// its time (`[[pilot.actions]]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Action {
    /// When (s of ship time).
    pub at_s: f64,
    /// What.
    #[serde(flatten)]
    pub command: Command,
}

/// A route a scenario offers at a stated time, as a chart plotter would offer
/// one while the loop runs (`pilot.routes`): numbered 1, 2, ... in time order,
/// and steered only once the operator accepts it (an `accept-route` action).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ScriptedRoute {
    /// When it is offered (s of ship time).
    pub at_s: f64,
    /// Its name, as a plotter's `RTE` names it (at most 31 bytes are kept).
    #[serde(default)]
    pub name: String,
    /// Its waypoints [north, east] in the scenario's frame (m), 2 to 32.
    pub waypoints_m: Vec<[f64; 2]>,
}

/// The `[pilot]` table of a scenario: the limits and the scripted actions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct PilotSetup {
    /// The limits.
    #[serde(flatten)]
    pub limits: PilotConfig,
    /// The operator's actions, in time order.
    #[serde(default)]
    pub actions: Vec<Action>,
    /// Routes offered at stated times (simulated runs: a bridge's routes come
    /// from its plotter).
    #[serde(default)]
    pub routes: Vec<ScriptedRoute>,
}

/// What the pilot is told at each step: the sensors' validity and the track.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Seen {
    /// Time (s).
    pub t_s: f64,
    /// A valid position is in hand.
    pub position_valid: bool,
    /// A valid heading is in hand.
    pub heading_valid: bool,
    /// A valid speed is in hand.
    pub speed_valid: bool,
    /// Heading (rad).
    pub heading_rad: f64,
    /// Speed over ground (m/s).
    pub speed_mps: f64,
    /// Cross-track error to the track (m).
    pub cross_track_m: f64,
    /// Heading less the track's course where the ship is (rad, wrapped).
    pub course_difference_rad: f64,
    /// Time to the next wheel-over point (s), if a turn is ahead.
    pub to_wheel_over_s: Option<f64>,
    /// Time to the last waypoint (s).
    pub to_end_s: f64,
    /// The ship has passed the last waypoint.
    pub end_reached: bool,
}

/// An operator's command.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "command", rename_all = "kebab-case")]
pub enum Command {
    /// Stop steering: standby.
    Standby,
    /// Hold this heading (deg).
    Heading {
        /// The set heading (deg).
        set_deg: f64,
    },
    /// Engage track control.
    Track,
    /// Acknowledge an alarm.
    Ack {
        /// Which.
        alarm: AlarmId,
    },
    /// Acknowledge every alarm shown unacknowledged.
    AckAll,
    /// Accept the route offered under this number: it becomes the track.
    AcceptRoute {
        /// The offer's number.
        route: u64,
    },
}

/// Why a command was refused.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "reason", rename_all = "kebab-case")]
pub enum Refusal {
    /// A sensor track control needs is not valid.
    SensorInvalid {
        /// Which alarm names it.
        sensor: AlarmId,
    },
    /// Too far from the track (m).
    OffTrack {
        /// The cross-track error (m).
        cross_track_m: f64,
    },
    /// Heading too far from the track's course (deg).
    CourseDifference {
        /// The difference (deg).
        difference_deg: f64,
    },
    /// Heading control without a valid heading.
    NoHeading,
    /// A set heading that is not a number of degrees in [0, 360).
    BadHeading,
    /// Nothing to acknowledge.
    NothingToAcknowledge,
    /// No route of that number waits to be accepted.
    NoSuchRoute,
    /// The route waiting has a turn that fails the route check: the ship is
    /// unlikely to be held on its arc.
    TurnTooTight {
        /// The turn's waypoint (1-based, as a chart plotter numbers them).
        waypoint: u32,
        /// The share of the rudder limit it needs (1: the limit).
        rudder_share: f64,
    },
}

impl std::fmt::Display for Refusal {
    /// The reason in an officer's words.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Refusal::SensorInvalid { sensor } => {
                let name = match sensor {
                    AlarmId::PositionFailure => "position",
                    AlarmId::HeadingFailure => "heading",
                    AlarmId::SpeedFailure => "speed",
                    _ => sensor.alr().1,
                };
                write!(f, "the {name} sensor is not valid")
            }
            Refusal::OffTrack { cross_track_m } => {
                write!(f, "the ship is {cross_track_m:.0} m off the track")
            }
            Refusal::CourseDifference { difference_deg } => write!(
                f,
                "the heading is {difference_deg:.0} deg off the track's course"
            ),
            Refusal::NoHeading => f.write_str("no valid heading to hold"),
            Refusal::BadHeading => f.write_str("a set heading must be in [0, 360) deg"),
            Refusal::NothingToAcknowledge => f.write_str("nothing to acknowledge"),
            Refusal::NoSuchRoute => f.write_str("no route of that number waits"),
            Refusal::TurnTooTight {
                waypoint,
                rudder_share,
            } => write!(
                f,
                "the turn at WP{waypoint} needs {:.0} % of the rudder limit: the route check fails, the ship could not be held on its arc",
                100.0 * rudder_share
            ),
        }
    }
}

/// What happened, for `events.jsonl`, the live view and the `ALR` output.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "event", rename_all = "kebab-case")]
pub enum Event {
    /// The mode changed.
    ModeChanged {
        /// Time (s).
        t_s: f64,
        /// From.
        from: Mode,
        /// To.
        to: Mode,
        /// An operator's command, else what the standard prescribes.
        by_operator: bool,
    },
    /// A command was accepted.
    Accepted {
        /// Time (s).
        t_s: f64,
        /// The command.
        command: Command,
    },
    /// A command was refused.
    Refused {
        /// Time (s).
        t_s: f64,
        /// The command.
        command: Command,
        /// Why.
        reason: Refusal,
    },
    /// A route was offered; it waits for the operator.
    RouteOffered {
        /// Time (s).
        t_s: f64,
        /// Its number.
        route: u64,
        /// Its waypoints.
        waypoints: u32,
    },
    /// An alarm changed.
    Alarm {
        /// Time (s).
        t_s: f64,
        /// Which.
        alarm: AlarmId,
        /// How.
        change: AlarmChange,
    },
}

/// [`Change`] in a serialisable form.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum AlarmChange {
    /// Raised.
    Raised,
    /// Its condition went away.
    Rectified,
    /// Acknowledged.
    Acknowledged,
    /// The back-up navigator was called.
    BackupNavigator,
}

impl From<Change> for AlarmChange {
    fn from(c: Change) -> Self {
        match c {
            Change::Raised => AlarmChange::Raised,
            Change::Rectified => AlarmChange::Rectified,
            Change::Acknowledged => AlarmChange::Acknowledged,
            Change::Backup => AlarmChange::BackupNavigator,
        }
    }
}

/// The track-control system's state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pilot {
    cfg: PilotConfig,
    mode: Mode,
    alarms: [AlarmState; ALL.len()],
    last_heading_rad: Option<f64>,
    /// The route waiting for the operator, by number.
    offered: Option<u64>,
}

mod machine;

#[cfg(test)]
mod tests;
