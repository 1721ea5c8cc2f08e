//! One alarm's state, as a bridge alert is kept: a condition that holds or not,
//! and an operator who has acknowledged it or not. An alarm whose condition has
//! gone but that nobody acknowledged stays until acknowledged ("rectified,
//! unacknowledged"), so nothing an officer was told disappears unseen. An alarm
//! left unacknowledged too long calls the back-up navigator, once.

use serde::{Deserialize, Serialize};

/// The alarms and indications of the track-control system.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum AlarmId {
    /// A course change is coming: the wheel-over point is near.
    EarlyCourseChange,
    /// The course change has begun (the wheel-over point is reached).
    CourseChange,
    /// The cross-track error is beyond its limit.
    OffTrack,
    /// Heading and track course are further apart than the limit.
    CourseDifference,
    /// The speed is below the least the track can be kept at.
    LowSpeed,
    /// No valid position.
    PositionFailure,
    /// No valid heading.
    HeadingFailure,
    /// No valid speed.
    SpeedFailure,
    /// The end of the route is near.
    EndOfRouteApproaching,
    /// The end of the route is reached.
    EndOfRouteReached,
}

/// Every alarm, in the order they are kept.
pub const ALL: [AlarmId; 10] = [
    AlarmId::EarlyCourseChange,
    AlarmId::CourseChange,
    AlarmId::OffTrack,
    AlarmId::CourseDifference,
    AlarmId::LowSpeed,
    AlarmId::PositionFailure,
    AlarmId::HeadingFailure,
    AlarmId::SpeedFailure,
    AlarmId::EndOfRouteApproaching,
    AlarmId::EndOfRouteReached,
];

impl AlarmId {
    /// Its place in [`ALL`].
    pub fn index(self) -> usize {
        ALL.iter().position(|a| *a == self).unwrap_or(0)
    }

    /// The number an IEC 61162-1 `ALR` sentence carries for it (three digits,
    /// local to this system) and its text.
    pub fn alr(self) -> (u16, &'static str) {
        match self {
            AlarmId::EarlyCourseChange => (101, "EARLY COURSE CHANGE"),
            AlarmId::CourseChange => (102, "COURSE CHANGE"),
            AlarmId::OffTrack => (103, "OFF TRACK"),
            AlarmId::CourseDifference => (104, "COURSE DIFFERENCE"),
            AlarmId::LowSpeed => (105, "LOW SPEED"),
            AlarmId::PositionFailure => (106, "POSITION SENSOR FAILURE"),
            AlarmId::HeadingFailure => (107, "HEADING SENSOR FAILURE"),
            AlarmId::SpeedFailure => (108, "SPEED SENSOR FAILURE"),
            AlarmId::EndOfRouteApproaching => (109, "END OF ROUTE APPROACHING"),
            AlarmId::EndOfRouteReached => (110, "END OF ROUTE"),
        }
    }

    /// The alarm an `ALR`/`ACK` number names, if any.
    pub fn from_alr(number: u16) -> Option<AlarmId> {
        ALL.into_iter().find(|a| a.alr().0 == number)
    }

    /// Its bit in a mask of alarms (bit [`AlarmId::index`]).
    pub fn bit(self) -> u32 {
        1 << self.index()
    }

    /// Whether it is active and whether acknowledged, in the masks of active
    /// and of unacknowledged alarms a command sample carries.
    pub fn state_in(self, active_mask: u32, unacknowledged_mask: u32) -> (bool, bool) {
        (
            active_mask & self.bit() != 0,
            unacknowledged_mask & self.bit() == 0,
        )
    }

    /// Whether it calls the back-up navigator when left unacknowledged: the
    /// course changes and the sensor failures.
    pub fn calls_backup(self) -> bool {
        matches!(
            self,
            AlarmId::EarlyCourseChange
                | AlarmId::CourseChange
                | AlarmId::PositionFailure
                | AlarmId::HeadingFailure
                | AlarmId::SpeedFailure
        )
    }
}

/// One alarm's state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AlarmState {
    /// The condition holds.
    pub active: bool,
    /// Shown and not yet acknowledged (active, or rectified unacknowledged).
    pub unacknowledged: bool,
    /// When it was last raised (s).
    pub raised_at_s: f64,
    /// The back-up navigator has been called for this raising.
    pub backup_called: bool,
}

/// What changed in one alarm.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Change {
    /// It was raised.
    Raised,
    /// Its condition went away; it stays until acknowledged if it was not.
    Rectified,
    /// Acknowledged.
    Acknowledged,
    /// Left unacknowledged too long: the back-up navigator is called.
    Backup,
}

impl AlarmState {
    /// Whether it is shown at all: active, or rectified but not acknowledged.
    pub fn shown(&self) -> bool {
        self.active || self.unacknowledged
    }

    /// The condition now, at `t_s`; `backup_after_s` for the back-up call.
    pub fn update(
        &mut self,
        id: AlarmId,
        condition: bool,
        t_s: f64,
        backup_after_s: f64,
    ) -> Option<Change> {
        match (self.active, condition) {
            (false, true) => {
                *self = AlarmState {
                    active: true,
                    unacknowledged: true,
                    raised_at_s: t_s,
                    backup_called: false,
                };
                Some(Change::Raised)
            }
            (true, false) => {
                self.active = false;
                Some(Change::Rectified)
            }
            _ if self.active
                && self.unacknowledged
                && !self.backup_called
                && id.calls_backup()
                && t_s - self.raised_at_s >= backup_after_s =>
            {
                self.backup_called = true;
                Some(Change::Backup)
            }
            _ => None,
        }
    }

    /// The operator acknowledged it; `None` if there was nothing to acknowledge.
    pub fn acknowledge(&mut self) -> Option<Change> {
        if !self.unacknowledged {
            return None;
        }
        self.unacknowledged = false;
        Some(Change::Acknowledged)
    }
}
