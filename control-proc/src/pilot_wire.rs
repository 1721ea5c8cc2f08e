//! The track-control system's types as fixed-layout samples and back: an
//! operator's command from a [`PilotCommand`], each [`pilot::Event`] as a
//! [`PilotEvent`], and the mode as a code. The supervisor reads events back with
//! [`decode`], so one file says what every code means.

use ipc_types::{
    pilot_command as cmd, pilot_event as ev, pilot_mode, PilotCommand, PilotEvent, LAYOUT_VERSION,
};
use pilot::alarm::AlarmId;
use pilot::{AlarmChange, Command, Event, Mode, Refusal};

/// A mode's code and set heading (rad; NaN outside heading control).
pub fn mode_code(m: Mode) -> (u32, f64) {
    match m {
        Mode::Standby => (pilot_mode::STANDBY, f64::NAN),
        Mode::Heading { set_rad } => (pilot_mode::HEADING, set_rad),
        Mode::Track => (pilot_mode::TRACK, f64::NAN),
    }
}

/// The mode of a code and set heading; `None` for [`pilot_mode::NONE`] or an
/// unknown code.
pub fn mode_of(code: u32, set_rad: f64) -> Option<Mode> {
    match code {
        pilot_mode::STANDBY => Some(Mode::Standby),
        pilot_mode::HEADING => Some(Mode::Heading { set_rad }),
        pilot_mode::TRACK => Some(Mode::Track),
        _ => None,
    }
}

fn alarm_number(a: AlarmId) -> u32 {
    u32::from(a.alr().0)
}

fn alarm_of(n: u32) -> Option<AlarmId> {
    u16::try_from(n).ok().and_then(AlarmId::from_alr)
}

/// The command a sample carries; `None` for another layout, an unknown code or
/// an alarm number this system does not have.
pub fn command_of(c: &PilotCommand) -> Option<Command> {
    if c.layout_version != LAYOUT_VERSION {
        return None;
    }
    match c.command {
        cmd::STANDBY => Some(Command::Standby),
        cmd::HEADING => Some(Command::Heading {
            set_deg: c.set_heading_deg,
        }),
        cmd::TRACK => Some(Command::Track),
        cmd::ACK => alarm_of(c.alarm).map(|alarm| Command::Ack { alarm }),
        cmd::ACK_ALL => Some(Command::AckAll),
        cmd::ACCEPT_ROUTE => Some(Command::AcceptRoute { route: c.route }),
        _ => None,
    }
}

/// The sample for `command`, numbered `id`, from `origin`; the stamp is the
/// sender's.
pub fn command_sample(command: Command, id: u64, origin: u32) -> PilotCommand {
    let (code, set_heading_deg, alarm) = command_codes(command);
    PilotCommand {
        layout_version: LAYOUT_VERSION,
        command: code,
        id,
        stamp_ns: 0,
        set_heading_deg,
        alarm,
        origin,
        route: route_of(command),
    }
}

fn route_of(c: Command) -> u64 {
    match c {
        Command::AcceptRoute { route } => route,
        _ => 0,
    }
}

fn command_codes(c: Command) -> (u32, f64, u32) {
    match c {
        Command::Standby => (cmd::STANDBY, 0.0, 0),
        Command::Heading { set_deg } => (cmd::HEADING, set_deg, 0),
        Command::Track => (cmd::TRACK, 0.0, 0),
        Command::Ack { alarm } => (cmd::ACK, 0.0, alarm_number(alarm)),
        Command::AckAll => (cmd::ACK_ALL, 0.0, 0),
        Command::AcceptRoute { .. } => (cmd::ACCEPT_ROUTE, 0.0, 0),
    }
}

fn reason_codes(r: Refusal) -> (u32, u32, f64) {
    match r {
        Refusal::SensorInvalid { sensor } => {
            (ev::reason::SENSOR_INVALID, alarm_number(sensor), 0.0)
        }
        Refusal::OffTrack { cross_track_m } => (ev::reason::OFF_TRACK, 0, cross_track_m),
        Refusal::CourseDifference { difference_deg } => {
            (ev::reason::COURSE_DIFFERENCE, 0, difference_deg)
        }
        Refusal::NoHeading => (ev::reason::NO_HEADING, 0, 0.0),
        Refusal::BadHeading => (ev::reason::BAD_HEADING, 0, 0.0),
        Refusal::NothingToAcknowledge => (ev::reason::NOTHING_TO_ACKNOWLEDGE, 0, 0.0),
        Refusal::NoSuchRoute => (ev::reason::NO_SUCH_ROUTE, 0, 0.0),
        Refusal::TurnTooTight {
            waypoint,
            rudder_share,
        } => (ev::reason::TURN_TOO_TIGHT, waypoint, rudder_share),
    }
}

fn change_code(c: AlarmChange) -> u32 {
    match c {
        AlarmChange::Raised => ev::change::RAISED,
        AlarmChange::Rectified => ev::change::RECTIFIED,
        AlarmChange::Acknowledged => ev::change::ACKNOWLEDGED,
        AlarmChange::BackupNavigator => ev::change::BACKUP_NAVIGATOR,
    }
}

/// Where a reply's command came from, for [`encode`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Origin {
    /// The command's id (0: scripted).
    pub id: u64,
    /// A [`ev::origin`] code.
    pub origin: u32,
}

impl Origin {
    /// No command: the pilot's own events (alarms, prescribed changes, offers).
    pub const NONE: Origin = Origin { id: 0, origin: 0 };
}

/// A sink for the pilot's events that numbers each one on from `*events` and
/// hands it to `emit` as a sample of state `state_sequence`.
pub fn numbered<'a>(
    events: &'a mut u64,
    state_sequence: u64,
    from: Origin,
    emit: &'a mut dyn FnMut(PilotEvent),
) -> impl FnMut(Event) + 'a {
    move |e: Event| {
        *events += 1;
        emit(encode(&e, *events, state_sequence, from));
    }
}

/// Event `e` as a sample: number `sequence`, at state `state_sequence`; `from`
/// names the command a reply answers.
pub fn encode(e: &Event, sequence: u64, state_sequence: u64, from: Origin) -> PilotEvent {
    let mut s = PilotEvent {
        layout_version: LAYOUT_VERSION,
        sequence,
        state_sequence,
        ..PilotEvent::default()
    };
    match *e {
        Event::ModeChanged {
            t_s,
            from: a,
            to: b,
            by_operator,
        } => {
            let ((fa, va), (fb, vb)) = (mode_code(a), mode_code(b));
            s.kind = ev::MODE_CHANGED;
            s.t_s = t_s;
            s.codes = [fa, fb, u32::from(by_operator), 0, 0, 0];
            s.values = [va, vb];
        }
        Event::Accepted { t_s, command } | Event::Refused { t_s, command, .. } => {
            let (code, set_deg, alarm) = command_codes(command);
            let (reason, reason_alarm, value) = match *e {
                Event::Refused { reason, .. } => reason_codes(reason),
                _ => (0, 0, 0.0),
            };
            s.kind = if reason == 0 {
                ev::ACCEPTED
            } else {
                ev::REFUSED
            };
            s.t_s = t_s;
            s.route = route_of(command);
            s.command_id = from.id;
            s.codes = [code, alarm, from.origin, reason, reason_alarm, 0];
            s.values = [set_deg, value];
        }
        Event::RouteOffered {
            t_s,
            route,
            waypoints,
        } => {
            s.kind = ev::ROUTE_OFFERED;
            s.t_s = t_s;
            s.route = route;
            s.codes[0] = waypoints;
        }
        Event::Alarm { t_s, alarm, change } => {
            s.kind = ev::ALARM;
            s.t_s = t_s;
            s.codes = [alarm_number(alarm), change_code(change), 0, 0, 0, 0];
        }
    }
    s
}

/// A refusal of a command sample this system cannot read (not a command, or
/// sent to a loop without a pilot), so that its sender hears why.
pub fn unreadable(c: &PilotCommand, reason: u32, t_s: f64, seq: (u64, u64)) -> PilotEvent {
    PilotEvent {
        layout_version: LAYOUT_VERSION,
        kind: ev::REFUSED,
        sequence: seq.0,
        state_sequence: seq.1,
        command_id: c.id,
        t_s,
        codes: [c.command, c.alarm, c.origin, reason, 0, 0],
        values: [c.set_heading_deg, 0.0],
        route: c.route,
    }
}

/// What a sample says, as the pilot's event where it is one; a refusal of an
/// unreadable command has no [`Event`] and is given as `Err` with its reason code.
pub fn decode(s: &PilotEvent) -> Result<Event, u32> {
    let c = s.codes;
    let t_s = s.t_s;
    let command = || {
        let sample = PilotCommand {
            layout_version: LAYOUT_VERSION,
            command: c[0],
            set_heading_deg: s.values[0],
            alarm: c[1],
            route: s.route,
            ..PilotCommand::default()
        };
        command_of(&sample)
    };
    match s.kind {
        ev::MODE_CHANGED => match (mode_of(c[0], s.values[0]), mode_of(c[1], s.values[1])) {
            (Some(from), Some(to)) => Ok(Event::ModeChanged {
                t_s,
                from,
                to,
                by_operator: c[2] == 1,
            }),
            _ => Err(0),
        },
        ev::ACCEPTED => command()
            .map(|command| Event::Accepted { t_s, command })
            .ok_or(0),
        ev::REFUSED => {
            let reason = refusal_of(c[3], c[4], s.values[1]).ok_or(c[3])?;
            let command = command().ok_or(c[3])?;
            Ok(Event::Refused {
                t_s,
                command,
                reason,
            })
        }
        ev::ROUTE_OFFERED => Ok(Event::RouteOffered {
            t_s,
            route: s.route,
            waypoints: c[0],
        }),
        ev::ALARM => {
            let alarm = alarm_of(c[0]).ok_or(0u32)?;
            let change = match c[1] {
                ev::change::RAISED => AlarmChange::Raised,
                ev::change::RECTIFIED => AlarmChange::Rectified,
                ev::change::ACKNOWLEDGED => AlarmChange::Acknowledged,
                ev::change::BACKUP_NAVIGATOR => AlarmChange::BackupNavigator,
                _ => return Err(0),
            };
            Ok(Event::Alarm { t_s, alarm, change })
        }
        _ => Err(0),
    }
}

fn refusal_of(reason: u32, alarm: u32, value: f64) -> Option<Refusal> {
    Some(match reason {
        ev::reason::SENSOR_INVALID => Refusal::SensorInvalid {
            sensor: alarm_of(alarm)?,
        },
        ev::reason::OFF_TRACK => Refusal::OffTrack {
            cross_track_m: value,
        },
        ev::reason::COURSE_DIFFERENCE => Refusal::CourseDifference {
            difference_deg: value,
        },
        ev::reason::NO_HEADING => Refusal::NoHeading,
        ev::reason::BAD_HEADING => Refusal::BadHeading,
        ev::reason::NOTHING_TO_ACKNOWLEDGE => Refusal::NothingToAcknowledge,
        ev::reason::NO_SUCH_ROUTE => Refusal::NoSuchRoute,
        ev::reason::TURN_TOO_TIGHT => Refusal::TurnTooTight {
            waypoint: alarm,
            rudder_share: value,
        },
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_event_goes_through_a_sample_and_back() {
        let events = [
            Event::ModeChanged {
                t_s: 1.5,
                from: Mode::Track,
                to: Mode::Heading { set_rad: 0.3 },
                by_operator: false,
            },
            Event::Accepted {
                t_s: 2.0,
                command: Command::Heading { set_deg: 45.0 },
            },
            Event::Refused {
                t_s: 3.0,
                command: Command::Track,
                reason: Refusal::SensorInvalid {
                    sensor: AlarmId::SpeedFailure,
                },
            },
            Event::Refused {
                t_s: 3.0,
                command: Command::Ack {
                    alarm: AlarmId::OffTrack,
                },
                reason: Refusal::NothingToAcknowledge,
            },
            Event::Alarm {
                t_s: 4.0,
                alarm: AlarmId::EndOfRouteReached,
                change: AlarmChange::BackupNavigator,
            },
            Event::RouteOffered {
                t_s: 5.0,
                route: 3,
                waypoints: 4,
            },
            Event::Refused {
                t_s: 6.0,
                command: Command::AcceptRoute { route: 2 },
                reason: Refusal::NoSuchRoute,
            },
            Event::Accepted {
                t_s: 6.0,
                command: Command::AcceptRoute { route: 3 },
            },
            Event::Refused {
                t_s: 7.0,
                command: Command::AcceptRoute { route: 4 },
                reason: Refusal::TurnTooTight {
                    waypoint: 3,
                    rudder_share: 1.25,
                },
            },
        ];
        let from = Origin { id: 7, origin: 2 };
        for e in events {
            let s = encode(&e, 1, 2, from);
            assert_eq!(decode(&s), Ok(e), "{s:?}");
        }
        for c in [Command::AckAll, Command::Standby, Command::Track] {
            assert_eq!(command_of(&command_sample(c, 1, 2)), Some(c));
        }
    }

    #[test]
    fn an_unknown_command_or_alarm_number_is_not_a_command() {
        let mut c = command_sample(Command::AckAll, 1, 2);
        c.command = 99;
        assert_eq!(command_of(&c), None);
        let mut c = command_sample(
            Command::Ack {
                alarm: AlarmId::LowSpeed,
            },
            1,
            2,
        );
        c.alarm = 999;
        assert_eq!(command_of(&c), None);
        c.alarm = 105;
        c.layout_version += 1;
        assert_eq!(command_of(&c), None);
    }
}
