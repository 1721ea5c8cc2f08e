//! What the track-control system did during a run, as the supervisor hears it
//! from the controller's pilot events: each one for `events.jsonl`, and the
//! tally for the summary. A fall-back to a safe mode because a sensor failed
//! is remembered, so that a run which ended in it does not pass for a success.

use std::collections::BTreeMap;

use control_proc::pilot_wire;
use ipc_types::{pilot_event, pilot_mode, PilotEvent, RudderCommand};
use pilot::alarm::AlarmId;
use pilot::{AlarmChange, Event, Mode};
use serde::Serialize;

/// The pilot's record of a run (`summary.json`'s `pilot`).
#[derive(Debug, Clone, Default, Serialize)]
pub struct PilotSummary {
    /// The mode at the end.
    pub final_mode: Option<Mode>,
    /// Mode changes the operator commanded.
    pub mode_changes_by_operator: u64,
    /// Mode changes the rules prescribed (a failed sensor, the end of the route).
    pub mode_changes_prescribed: u64,
    /// Ship time of the first fall-back to a safe mode after a sensor failed,
    /// if track control was not engaged again after it (s).
    pub fell_back_s: Option<f64>,
    /// Alarms raised, by name.
    pub alarms_raised: BTreeMap<String, u64>,
    /// Times the back-up navigator was called.
    pub backup_navigator_calls: u64,
    /// Commands accepted.
    pub commands_accepted: u64,
    /// Commands refused.
    pub commands_refused: u64,
    /// Alarms still shown unacknowledged at the end.
    pub unacknowledged_at_end: Vec<String>,
    /// Events the supervisor never received: gaps in their numbering.
    pub events_lost: u64,
    /// Routes offered while the loop ran.
    pub routes_offered: u64,
    /// Routes the operator accepted.
    pub routes_accepted: u64,
}

/// The supervisor's tally of pilot events.
#[derive(Debug, Default)]
pub struct PilotLog {
    summary: PilotSummary,
    last_sequence: u64,
    /// Sensor-failure alarms whose condition holds now.
    failing: u32,
    /// A pilot event has been seen, or a command said there is a pilot.
    pub present: bool,
}

fn alarm_name(a: AlarmId) -> String {
    serde_json::to_value(a)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default()
}

const SENSORS: [AlarmId; 3] = [
    AlarmId::PositionFailure,
    AlarmId::HeadingFailure,
    AlarmId::SpeedFailure,
];

impl PilotLog {
    /// Takes one event sample: its words for `events.jsonl` and, where it is one
    /// of the pilot's, the event itself.
    pub fn take(&mut self, s: &PilotEvent) -> (String, Option<Event>) {
        self.present = true;
        let s_ = &mut self.summary;
        s_.events_lost += s.sequence.saturating_sub(self.last_sequence + 1);
        self.last_sequence = self.last_sequence.max(s.sequence);
        match pilot_wire::decode(s) {
            Ok(e) => {
                self.tally(&e);
                let reply = matches!(s.kind, pilot_event::ACCEPTED | pilot_event::REFUSED);
                let words = if reply {
                    format!("{}, from {}", describe(&e), origin_words(s.codes[2]))
                } else {
                    describe(&e)
                };
                (words, Some(e))
            }
            Err(reason) => {
                s_.commands_refused += 1;
                let why = match reason {
                    pilot_event::reason::NO_PILOT => {
                        "this scenario has no track-control system ([pilot])"
                    }
                    pilot_event::reason::UNKNOWN_COMMAND => "not a command it knows",
                    _ => "an event of unknown kind",
                };
                let from = origin_words(s.codes[2]);
                (
                    format!("command {} from {from} refused: {why}", s.command_id),
                    None,
                )
            }
        }
    }

    fn tally(&mut self, e: &Event) {
        let s = &mut self.summary;
        match *e {
            Event::ModeChanged {
                t_s,
                to,
                by_operator,
                ..
            } => {
                if by_operator {
                    s.mode_changes_by_operator += 1;
                    if to == Mode::Track {
                        s.fell_back_s = None;
                    }
                } else {
                    s.mode_changes_prescribed += 1;
                    if self.failing != 0 && s.fell_back_s.is_none() {
                        s.fell_back_s = Some(t_s);
                    }
                }
                s.final_mode = Some(to);
            }
            Event::RouteOffered { .. } => s.routes_offered += 1,
            Event::Accepted { command, .. } => {
                s.commands_accepted += 1;
                if matches!(command, pilot::Command::AcceptRoute { .. }) {
                    s.routes_accepted += 1;
                }
            }
            Event::Refused { .. } => s.commands_refused += 1,
            Event::Alarm { alarm, change, .. } => {
                let sensor = SENSORS.contains(&alarm);
                match change {
                    AlarmChange::Raised => {
                        *s.alarms_raised.entry(alarm_name(alarm)).or_default() += 1;
                        if sensor {
                            self.failing |= alarm.bit();
                        }
                    }
                    AlarmChange::Rectified => self.failing &= !alarm.bit(),
                    AlarmChange::BackupNavigator => s.backup_navigator_calls += 1,
                    AlarmChange::Acknowledged => {}
                }
            }
        }
    }

    /// The summary, with the mode and the alarms unacknowledged of the last
    /// command; `None` when the loop had no pilot.
    pub fn summary(&self, last: Option<&RudderCommand>) -> Option<PilotSummary> {
        let with_pilot = last.is_some_and(|c| c.pilot_mode != pilot_mode::NONE);
        (self.present || with_pilot).then(|| {
            let mask = last.map_or(0, |c| c.alarms_unacknowledged);
            PilotSummary {
                final_mode: last
                    .and_then(|c| pilot_wire::mode_of(c.pilot_mode, c.set_heading_rad))
                    .or(self.summary.final_mode),
                unacknowledged_at_end: pilot::alarm::ALL
                    .iter()
                    .filter(|a| mask & a.bit() != 0)
                    .map(|a| alarm_name(*a))
                    .collect(),
                ..self.summary.clone()
            }
        })
    }

    /// Ship time of a fall-back the run ended in, if it did.
    pub fn fell_back_s(&self) -> Option<f64> {
        self.summary.fell_back_s
    }
}

/// Who sent a command, in words.
fn origin_words(origin: u32) -> &'static str {
    match origin {
        pilot_event::origin::SCRIPT => "the scenario's script",
        pilot_event::origin::LOCAL => "a local client",
        pilot_event::origin::NMEA => "an ACK sentence on the bridge",
        pilot_event::origin::REMOTE => "a shore client over the telemetry's link",
        _ => "an unknown sender",
    }
}

fn mode_words(m: Mode) -> String {
    match m {
        Mode::Standby => "standby".into(),
        Mode::Heading { set_rad } => format!(
            "heading control on {:.1} deg",
            set_rad.to_degrees().rem_euclid(360.0)
        ),
        Mode::Track => "track control".into(),
    }
}

/// An event in words, for `events.jsonl`'s `detail`.
pub fn describe(e: &Event) -> String {
    match *e {
        Event::ModeChanged {
            from,
            to,
            by_operator,
            ..
        } => format!(
            "{} -> {} ({})",
            mode_words(from),
            mode_words(to),
            if by_operator {
                "by the operator"
            } else {
                "as the rules prescribe"
            }
        ),
        Event::RouteOffered {
            route, waypoints, ..
        } => format!(
            "route {route} offered ({waypoints} waypoints): it waits for the operator's acceptance"
        ),
        Event::Accepted { command, .. } => format!("command {command:?} accepted"),
        Event::Refused {
            command, reason, ..
        } => format!("command {command:?} refused: {reason}"),
        Event::Alarm { alarm, change, .. } => {
            let (n, text) = alarm.alr();
            format!("alarm {n} {text}: {change:?}")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use control_proc::pilot_wire::{encode, Origin};

    /// Each event numbered after the last one taken.
    fn feed(log: &mut PilotLog, events: &[Event]) {
        for e in events {
            let from = Origin { id: 0, origin: 1 };
            log.take(&encode(e, log.last_sequence + 1, 0, from));
        }
    }

    #[test]
    fn a_fall_back_on_a_failed_sensor_is_remembered_until_track_control_is_engaged_again() {
        let track = Mode::Track;
        let hold = Mode::Heading { set_rad: 0.5 };
        let changed = |t_s, from, to, by_operator| Event::ModeChanged {
            t_s,
            from,
            to,
            by_operator,
        };
        let alarm = |t_s, change| Event::Alarm {
            t_s,
            alarm: AlarmId::PositionFailure,
            change,
        };
        let mut log = PilotLog::default();
        feed(
            &mut log,
            &[
                changed(0.0, Mode::Standby, track, true),
                alarm(10.0, AlarmChange::Raised),
                changed(10.0, track, hold, false),
            ],
        );
        assert_eq!(log.fell_back_s(), Some(10.0));
        // The end of the route is a prescribed change too, but no fall-back.
        let mut end = PilotLog::default();
        feed(
            &mut end,
            &[
                changed(0.0, Mode::Standby, track, true),
                changed(9.0, track, hold, false),
            ],
        );
        assert_eq!(end.fell_back_s(), None);
        // The officer engages again once the sensor is back: the run is a success.
        feed(
            &mut log,
            &[
                alarm(20.0, AlarmChange::Rectified),
                changed(30.0, hold, track, true),
            ],
        );
        assert_eq!(log.fell_back_s(), None);
        let s = log.summary(None).unwrap_or_default();
        assert_eq!(
            (s.mode_changes_by_operator, s.mode_changes_prescribed),
            (2, 1)
        );
        assert_eq!(s.alarms_raised.get("position-failure"), Some(&1));
        // A gap in the numbering is events lost: 5 taken, the next is 9.
        log.take(&encode(
            &changed(40.0, track, hold, true),
            9,
            0,
            Origin { id: 0, origin: 1 },
        ));
        assert_eq!(log.summary(None).unwrap_or_default().events_lost, 3);
    }
}
