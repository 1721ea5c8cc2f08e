//! The transitions: operator commands, and each step's alarms and prescribed
//! changes of mode.

use crate::alarm::{AlarmId, AlarmState, ALL};
use crate::{Command, Event, Fallback, Mode, Pilot, PilotConfig, Refusal, Seen};

impl Pilot {
    /// A pilot in standby, no alarm shown.
    pub fn new(cfg: PilotConfig) -> Pilot {
        Pilot {
            cfg,
            mode: Mode::Standby,
            alarms: [AlarmState::default(); ALL.len()],
            last_heading_rad: None,
            offered: None,
        }
    }

    /// Resumes in `mode` after a restart of the process it runs in: no event,
    /// since the mode was announced when it was entered.
    pub fn resume(&mut self, mode: Mode) {
        self.mode = mode;
    }

    /// A route offered under number `route`: it waits for the operator's
    /// acceptance, in place of any other waiting.
    pub fn offer(&mut self, route: u64, waypoints: u32, t_s: f64, emit: &mut dyn FnMut(Event)) {
        self.offered = Some(route);
        emit(Event::RouteOffered {
            t_s,
            route,
            waypoints,
        });
    }

    /// The route waiting for the operator, if one is.
    pub fn offered(&self) -> Option<u64> {
        self.offered
    }

    /// Who steers now.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// One alarm's state.
    pub fn alarm(&self, id: AlarmId) -> AlarmState {
        self.alarms[id.index()]
    }

    /// The masks of the alarms active and shown unacknowledged now
    /// ([`AlarmId::bit`]).
    pub fn masks(&self) -> (u32, u32) {
        ALL.iter().fold((0, 0), |(active, unack), a| {
            let s = self.alarm(*a);
            (
                active | if s.active { a.bit() } else { 0 },
                unack | if s.unacknowledged { a.bit() } else { 0 },
            )
        })
    }

    /// The alarms shown now (active, or rectified and not yet acknowledged).
    pub fn shown(&self) -> impl Iterator<Item = (AlarmId, AlarmState)> + '_ {
        ALL.iter()
            .map(|a| (*a, self.alarm(*a)))
            .filter(|(_, s)| s.shown())
    }

    fn set_mode(&mut self, to: Mode, t_s: f64, by_operator: bool, emit: &mut dyn FnMut(Event)) {
        if to != self.mode {
            let from = self.mode;
            self.mode = to;
            emit(Event::ModeChanged {
                t_s,
                from,
                to,
                by_operator,
            });
        }
    }

    /// Why track control cannot be engaged now, if it cannot.
    pub fn track_refusal(&self, seen: &Seen) -> Option<Refusal> {
        let c = &self.cfg;
        let missing = [
            (seen.position_valid, AlarmId::PositionFailure),
            (seen.heading_valid, AlarmId::HeadingFailure),
            (seen.speed_valid, AlarmId::SpeedFailure),
        ];
        if let Some((_, sensor)) = missing.iter().find(|(ok, _)| !ok) {
            return Some(Refusal::SensorInvalid { sensor: *sensor });
        }
        // Within, not "not beyond": a NaN error refuses.
        let within = |v: f64, limit: f64| v.abs() <= limit;
        if !within(seen.cross_track_m, c.engage_max_cross_track_m) {
            return Some(Refusal::OffTrack {
                cross_track_m: seen.cross_track_m,
            });
        }
        let difference_deg = seen.course_difference_rad.to_degrees();
        if !within(difference_deg, c.engage_max_course_difference_deg) {
            return Some(Refusal::CourseDifference { difference_deg });
        }
        None
    }

    /// An operator's command, judged against what is seen now.
    pub fn command(&mut self, command: Command, seen: &Seen, emit: &mut dyn FnMut(Event)) {
        let t_s = seen.t_s;
        let outcome = match command {
            Command::Standby => Ok(Some(Mode::Standby)),
            Command::Heading { set_deg }
                if !(set_deg.is_finite() && (0.0..360.0).contains(&set_deg)) =>
            {
                Err(Refusal::BadHeading)
            }
            Command::Heading { .. } if !seen.heading_valid => Err(Refusal::NoHeading),
            Command::Heading { set_deg } => Ok(Some(Mode::Heading {
                set_rad: set_deg.to_radians(),
            })),
            Command::Track => self.track_refusal(seen).map_or(Ok(Some(Mode::Track)), Err),
            Command::Ack { alarm } => self.alarms[alarm.index()]
                .acknowledge()
                .map(|c| {
                    emit(Event::Alarm {
                        t_s,
                        alarm,
                        change: c.into(),
                    });
                    None
                })
                .ok_or(Refusal::NothingToAcknowledge),
            Command::AcceptRoute { route } if self.offered == Some(route) => {
                self.offered = None;
                Ok(None)
            }
            Command::AcceptRoute { .. } => Err(Refusal::NoSuchRoute),
            Command::AckAll => {
                let mut any = false;
                for (k, alarm) in ALL.iter().enumerate() {
                    if let Some(c) = self.alarms[k].acknowledge() {
                        any = true;
                        emit(Event::Alarm {
                            t_s,
                            alarm: *alarm,
                            change: c.into(),
                        });
                    }
                }
                if any {
                    Ok(None)
                } else {
                    Err(Refusal::NothingToAcknowledge)
                }
            }
        };
        match outcome {
            Ok(mode) => {
                emit(Event::Accepted { t_s, command });
                if let Some(m) = mode {
                    self.set_mode(m, t_s, true, emit);
                }
            }
            Err(reason) => emit(Event::Refused {
                t_s,
                command,
                reason,
            }),
        }
    }

    /// The conditions of every alarm now.
    fn conditions(&self, seen: &Seen) -> [bool; ALL.len()] {
        let c = &self.cfg;
        let track = self.mode == Mode::Track;
        let steering = self.mode != Mode::Standby;
        let wop = seen.to_wheel_over_s;
        let mut on = [false; ALL.len()];
        let mut set = |id: AlarmId, v: bool| on[id.index()] = v;
        set(
            AlarmId::EarlyCourseChange,
            track && wop.is_some_and(|t| t > 0.0 && t <= c.early_course_change_s),
        );
        set(
            AlarmId::CourseChange,
            track && wop.is_some_and(|t| t <= 0.0),
        );
        set(
            AlarmId::OffTrack,
            track && seen.cross_track_m.abs() > c.off_track_m,
        );
        set(
            AlarmId::CourseDifference,
            track && seen.course_difference_rad.to_degrees().abs() > c.course_difference_deg,
        );
        set(
            AlarmId::LowSpeed,
            track && seen.speed_valid && seen.speed_mps < c.low_speed_mps,
        );
        set(AlarmId::PositionFailure, track && !seen.position_valid);
        set(AlarmId::HeadingFailure, steering && !seen.heading_valid);
        set(AlarmId::SpeedFailure, track && !seen.speed_valid);
        set(
            AlarmId::EndOfRouteApproaching,
            track && !seen.end_reached && seen.to_end_s <= c.end_of_route_warning_s,
        );
        set(AlarmId::EndOfRouteReached, track && seen.end_reached);
        on
    }

    /// One step: the alarms updated, then the changes of mode the standard
    /// prescribes (a failed sensor: the safe mode; the end of the route: heading
    /// control on the heading then).
    pub fn step(&mut self, seen: &Seen, emit: &mut dyn FnMut(Event)) {
        let t_s = seen.t_s;
        if seen.heading_valid {
            self.last_heading_rad = Some(seen.heading_rad);
        }
        let on = self.conditions(seen);
        for (k, id) in ALL.iter().enumerate() {
            if let Some(change) =
                self.alarms[k].update(*id, on[k], t_s, self.cfg.backup_navigator_after_s)
            {
                emit(Event::Alarm {
                    t_s,
                    alarm: *id,
                    change: change.into(),
                });
            }
        }
        let failed = |ids: &[AlarmId]| ids.iter().any(|a| on[a.index()]);
        let safe = match (self.cfg.fallback, self.last_heading_rad) {
            (Fallback::LastHeading, Some(h)) if seen.heading_valid => Mode::Heading { set_rad: h },
            _ => Mode::Standby,
        };
        let to = match self.mode {
            Mode::Track
                if failed(&[
                    AlarmId::PositionFailure,
                    AlarmId::HeadingFailure,
                    AlarmId::SpeedFailure,
                ]) =>
            {
                safe
            }
            Mode::Track if seen.end_reached => Mode::Heading {
                set_rad: seen.heading_rad,
            },
            Mode::Heading { .. } if failed(&[AlarmId::HeadingFailure]) => Mode::Standby,
            m => m,
        };
        self.set_mode(to, t_s, false, emit);
    }
}
