//! What `supervisor watch` knows about a running loop, built only from the
//! samples it taps: pure, so the view can be tested without a loop.

use std::collections::VecDeque;

use hdrhistogram::Histogram;
use ipc_types::{RudderCommand, ShipState};

/// Seconds of ship time the time-series panels show.
pub const WINDOW_S: f64 = 300.0;

/// Track points kept (decimated to one per second of ship time beyond the window).
const TRACK_POINTS: usize = 20_000;

/// What the run is, when its command line could be read.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RunFacts {
    /// Scenario name and controller.
    pub title: String,
    /// Waypoints [north, east] (m).
    pub waypoints: Vec<[f64; 2]>,
    /// Ship time of the whole run (s).
    pub duration_s: f64,
    /// Deadline of a period (us).
    pub period_us: f64,
}

/// One point of the time series.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    /// Ship time (s).
    pub t_s: f64,
    /// Cross-track error (m).
    pub e_y_m: f64,
    /// Rudder commanded (deg).
    pub command_deg: f64,
    /// Rudder applied at the state (deg).
    pub rudder_deg: f64,
    /// Loop latency of the period before (us): state publish to command at the plant.
    pub latency_us: f64,
}

/// The live picture.
#[derive(Debug)]
pub struct Live {
    /// The run.
    pub facts: RunFacts,
    /// Last state.
    pub state: Option<ShipState>,
    /// Last command.
    pub command: Option<RudderCommand>,
    /// (east, north) of the ship.
    pub track: VecDeque<(f64, f64)>,
    /// The last [`WINDOW_S`] of ship time.
    pub series: VecDeque<Point>,
    /// Loop latency of every period seen (ns).
    pub latency: Histogram<u64>,
    /// States seen.
    pub states: u64,
    /// Commands seen.
    pub commands: u64,
    /// States the watcher's buffer dropped (gaps in the sequence it saw).
    pub missed_by_watch: u64,
    /// The answer to the last command sent from the view's keys.
    pub pilot_answer: Option<String>,
    /// How the samples reach a view of a ship far away (`watch --connect`).
    pub link_line: Option<String>,
}

impl Live {
    /// Nothing seen yet.
    pub fn new(facts: RunFacts) -> Live {
        Live {
            facts,
            state: None,
            command: None,
            track: VecDeque::new(),
            series: VecDeque::new(),
            latency: Histogram::new_with_bounds(1, 60_000_000_000, 3)
                .unwrap_or_else(|_| Histogram::new(3).unwrap_or_else(|_| unreachable!())),
            states: 0,
            commands: 0,
            missed_by_watch: 0,
            pilot_answer: None,
            link_line: None,
        }
    }

    /// Takes a state in.
    pub fn on_state(&mut self, s: ShipState) {
        if let Some(last) = self.state {
            self.missed_by_watch += s.sequence.saturating_sub(last.sequence + 1);
        }
        self.states += 1;
        // As the supervisor's loop histogram: on-time commands at their latency, a
        // late one at its late arrival (reported with a later state).
        for ns in [s.command_latency_ns, s.late_command_latency_ns] {
            if ns > 0 {
                let _ = self.latency.record(ns);
            }
        }
        if self
            .track
            .back()
            .is_none_or(|_| self.states.is_multiple_of(decimation(self.states)))
        {
            self.track.push_back((s.y_m, s.x_m));
            if self.track.len() > TRACK_POINTS {
                self.track.pop_front();
            }
        }
        let c = self.command.filter(|c| c.state_sequence + 1 >= s.sequence);
        self.series.push_back(Point {
            t_s: s.t_s,
            e_y_m: c.map_or(f64::NAN, |c| c.e_y_m),
            command_deg: c.map_or(f64::NAN, |c| c.command_rad.to_degrees()),
            rudder_deg: s.rudder_rad.to_degrees(),
            // 0: the period's command was late; it is in the histogram at its arrival.
            latency_us: if s.command_latency_ns > 0 {
                s.command_latency_ns as f64 / 1e3
            } else {
                f64::NAN
            },
        });
        while self
            .series
            .front()
            .is_some_and(|p| p.t_s < s.t_s - WINDOW_S)
        {
            self.series.pop_front();
        }
        self.state = Some(s);
    }

    /// Takes a command in.
    pub fn on_command(&mut self, c: RudderCommand) {
        self.commands += 1;
        // The command answers the newest state: give that point its errors.
        if let Some(p) = self.series.back_mut() {
            if self.state.is_some_and(|s| s.sequence == c.state_sequence) {
                p.e_y_m = c.e_y_m;
                p.command_deg = c.command_rad.to_degrees();
            }
        }
        self.command = Some(c);
    }

    /// The status line, also the plain mode's output.
    pub fn status(&self) -> String {
        let Some(s) = self.state else {
            return "waiting for the first state".to_string();
        };
        let q = |p: f64| self.latency.value_at_quantile(p) as f64 / 1e3;
        let progress = if self.facts.duration_s > 0.0 {
            format!(
                " / {:.0} s ({:.1} %)",
                self.facts.duration_s,
                100.0 * s.t_s / self.facts.duration_s
            )
        } else {
            String::new()
        };
        let e_y = self.command.map_or(f64::NAN, |c| c.e_y_m);
        let cmd = self
            .command
            .map_or(f64::NAN, |c| c.command_rad.to_degrees());
        format!(
            "t {:.1} s{progress}  e_y {e_y:+.1} m  rudder {cmd:+.1} / {:+.1} deg  misses {}  refused cmds {}  latency p50 {:.0} p99 {:.0} max {:.0} us",
            s.t_s,
            s.rudder_rad.to_degrees(),
            s.deadline_misses,
            s.refused_commands,
            q(0.5),
            q(0.99),
            self.latency.max() as f64 / 1e3,
        )
    }
}

impl Live {
    /// The pilot's mode and the alarms shown, if the run has a pilot.
    pub fn pilot_line(&self) -> Option<String> {
        let c = self.command?;
        let mode = super::pilot::mode_words(&c)?;
        let alarms = super::pilot::alarm_lines(&c);
        let offered = match c.route_offered {
            0 => String::new(),
            k => format!("; route {k} offered (r accepts)"),
        };
        Some(if alarms.is_empty() {
            format!("pilot: {mode}, no alarm{offered}")
        } else {
            format!("pilot: {mode}; alarms: {}{offered}", alarms.join("; "))
        })
    }

    /// What the key `key` of the view asks the pilot: `t` track control, `s`
    /// standby, `h` heading control on the present heading, `[` and `]` the
    /// set heading 5 deg to port and to starboard (from the present heading
    /// outside heading control), `a` acknowledge every alarm, `r` accept the
    /// route offered.
    pub fn key_command(&self, key: char) -> Option<pilot::Command> {
        let c = self.command?;
        let present = self.state.map(|s| s.heading_rad)?;
        let set = if c.pilot_mode == ipc_types::pilot_mode::HEADING {
            c.set_heading_rad
        } else {
            present
        };
        let deg = |rad: f64, by: f64| pilot::Command::Heading {
            set_deg: ((rad.to_degrees() + by).rem_euclid(360.0) * 10.0).round() / 10.0 % 360.0,
        };
        match key {
            't' => Some(pilot::Command::Track),
            's' => Some(pilot::Command::Standby),
            'a' => Some(pilot::Command::AckAll),
            'r' if c.route_offered != 0 => Some(pilot::Command::AcceptRoute {
                route: c.route_offered,
            }),
            'h' => Some(deg(present, 0.0)),
            '[' => Some(deg(set, -5.0)),
            ']' => Some(deg(set, 5.0)),
            _ => None,
        }
    }
}

/// Keep every state early on, then thin the track so it spans the whole run.
fn decimation(states: u64) -> u64 {
    (states / TRACK_POINTS as u64).max(1)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state(seq: u64, t: f64, lat_ns: u64) -> ShipState {
        ShipState {
            sequence: seq,
            t_s: t,
            x_m: t,
            y_m: 2.0 * t,
            command_latency_ns: lat_ns,
            ..ShipState::default()
        }
    }

    #[test]
    fn states_and_commands_make_the_series_and_the_histogram() {
        let mut live = Live::new(RunFacts::default());
        for k in 0..10u64 {
            live.on_state(state(k, k as f64 * 0.1, 100_000 + k * 1000));
            live.on_command(RudderCommand {
                state_sequence: k,
                e_y_m: k as f64,
                command_rad: 0.1,
                ..RudderCommand::default()
            });
        }
        assert_eq!(
            (live.states, live.commands, live.missed_by_watch),
            (10, 10, 0)
        );
        assert_eq!(live.series.len(), 10);
        assert_eq!(live.series[9].e_y_m, 9.0);
        assert!((live.series[3].command_deg - 0.1f64.to_degrees()).abs() < 1e-12);
        assert_eq!(live.latency.len(), 10);
        assert_eq!(live.track.back().copied(), Some((1.8, 0.9)));
        assert!(live.status().contains("e_y +9.0 m"), "{}", live.status());
    }

    #[test]
    fn the_pilot_line_and_the_keys_follow_the_last_command() {
        let mut live = Live::new(RunFacts::default());
        live.on_state(ShipState {
            heading_rad: 1.0,
            ..state(0, 0.0, 0)
        });
        live.on_command(RudderCommand::default());
        assert_eq!(live.pilot_line(), None);
        live.on_command(RudderCommand {
            pilot_mode: ipc_types::pilot_mode::HEADING,
            set_heading_rad: 358.0f64.to_radians(),
            alarms_active: pilot::alarm::AlarmId::OffTrack.bit(),
            alarms_unacknowledged: pilot::alarm::AlarmId::OffTrack.bit(),
            ..RudderCommand::default()
        });
        let line = live.pilot_line().unwrap_or_default();
        assert!(line.contains("heading control, set 358.0 deg"), "{line}");
        assert!(
            line.contains("103 OFF TRACK: active, unacknowledged"),
            "{line}"
        );
        // Starboard past north wraps; `h` takes the present heading.
        assert_eq!(
            live.key_command(']'),
            Some(pilot::Command::Heading { set_deg: 3.0 })
        );
        let present = (1.0f64.to_degrees() * 10.0).round() / 10.0;
        assert_eq!(
            live.key_command('h'),
            Some(pilot::Command::Heading { set_deg: present })
        );
        assert_eq!(live.key_command('x'), None);
    }

    #[test]
    fn a_gap_is_counted_and_old_points_leave_the_window() {
        let mut live = Live::new(RunFacts::default());
        live.on_state(state(0, 0.0, 0));
        live.on_state(state(5, WINDOW_S + 1.0, 0));
        assert_eq!(live.missed_by_watch, 4);
        assert_eq!(live.series.len(), 1);
        // A state without a latency (the first) is not a zero in the histogram.
        assert_eq!(live.latency.len(), 0);
    }
}
