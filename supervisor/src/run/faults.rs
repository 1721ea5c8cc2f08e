//! Faults and what the supervisor does about them: the event record, and the one
//! place where a fault becomes a decision (record, safe state, restart, stop).

use serde::Serialize;

use crate::run::options::{Policy, RunOptions};
use crate::run::process::Process;

/// What happened, as written to `events.jsonl`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    /// A command had not arrived by the plant's next tick.
    DeadlineMiss,
    /// The rudder demand stayed beyond the limit for too long.
    SaturationFault,
    /// The sensor bridge's state lost a fresh position, heading, velocity or yaw rate.
    SensorStale,
    /// The sensor bridge refused samples as implausible (a jump the ship cannot make).
    SensorRefused,
    /// Deadlines missed in a row up to the limit.
    ConsecutiveMisses,
    /// The bridge's rudder orders stopped reaching the steering system.
    OrderOutputFailed,
    /// The plant refused a command.
    BadCommand,
    /// A state out of order: its sequence went back or jumped, its stamp went
    /// back, or the controller refused it.
    BadState,
    /// A process stopped sending heartbeats.
    Hung,
    /// A process exited before finishing its run.
    Died,
    /// The supervisor received SIGINT or SIGTERM.
    Interrupted,
    /// A process was restarted.
    Restart,
    /// The plant was ordered into a safe state.
    SafeState,
    /// The stop ladder asked every process to stop.
    StopRequest,
    /// The stop ladder sent SIGTERM.
    Sigterm,
    /// The stop ladder sent SIGKILL.
    Sigkill,
    /// A process exited.
    Exit,
    /// The track-control system: a mode change, a command's reply, an alarm.
    Pilot,
}

impl EventKind {
    /// Every kind, for the table in docs/faults.md and its test.
    pub const ALL: [EventKind; 18] = [
        EventKind::DeadlineMiss,
        EventKind::SaturationFault,
        EventKind::SensorStale,
        EventKind::SensorRefused,
        EventKind::ConsecutiveMisses,
        EventKind::OrderOutputFailed,
        EventKind::BadCommand,
        EventKind::BadState,
        EventKind::Hung,
        EventKind::Died,
        EventKind::Interrupted,
        EventKind::Restart,
        EventKind::SafeState,
        EventKind::StopRequest,
        EventKind::Sigterm,
        EventKind::Sigkill,
        EventKind::Exit,
        EventKind::Pilot,
    ];

    /// The name in `events.jsonl`.
    pub fn name(self) -> String {
        serde_json::to_value(self)
            .ok()
            .and_then(|v| v.as_str().map(str::to_string))
            .unwrap_or_default()
    }
}

/// What the supervisor did, as written to `events.jsonl`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Action {
    /// Nothing.
    #[serde(rename = "none")]
    None,
    /// Recorded only.
    #[serde(rename = "record")]
    Record,
    /// Ordered the rudder midships.
    #[serde(rename = "safe-midships")]
    SafeMidships,
    /// Ordered the last command held.
    #[serde(rename = "safe-hold")]
    SafeHold,
    /// Decided to restart the process.
    #[serde(rename = "restart")]
    Restart,
    /// The process was started again.
    #[serde(rename = "restarted")]
    Restarted,
    /// Decided to stop the loop.
    #[serde(rename = "stop")]
    Stop,
    /// Sent a request to the processes.
    #[serde(rename = "request")]
    Request,
    /// Sent SIGTERM.
    #[serde(rename = "SIGTERM")]
    Sigterm,
    /// Sent SIGKILL.
    #[serde(rename = "SIGKILL")]
    Sigkill,
}

/// One fault or action, stamped.
#[derive(Debug, Clone, Serialize)]
pub struct Event {
    /// Wall time since the run began (s).
    pub wall_s: f64,
    /// Ship time (s), if known.
    pub ship_s: Option<f64>,
    /// What happened.
    pub kind: EventKind,
    /// Which process, if any.
    pub process: Option<Process>,
    /// Details.
    pub detail: String,
    /// How many of it this event stands for (commands refused, periods missed in
    /// one state's report), so that a flood makes one event per state, not one per
    /// sample.
    pub count: u64,
    /// What the supervisor did.
    pub action: Action,
    /// For [`EventKind::Pilot`]: the pilot's event as it is.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pilot: Option<pilot::Event>,
}

/// The safe states the plant can be ordered into.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum SafeState {
    /// Rudder midships, commands ignored.
    Midships,
    /// The last command held, new ones ignored.
    HoldLast,
}

impl SafeState {
    /// The request sample's value.
    pub fn request(self) -> u32 {
        match self {
            SafeState::Midships => ipc_types::request::SAFE_MIDSHIPS,
            SafeState::HoldLast => ipc_types::request::SAFE_HOLD,
        }
    }

    /// The order in words.
    pub fn describe(self) -> &'static str {
        match self {
            SafeState::Midships => "rudder midships",
            SafeState::HoldLast => "hold the last command",
        }
    }
}

/// A fault the supervisor must decide about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Fault {
    /// Commands missing at the plant's tick.
    DeadlineMiss,
    /// Rudder demand beyond the limit for too long.
    Saturation,
    /// A steering input from the sensors went stale.
    SensorStale,
    /// Sensor samples refused as implausible by the bridge.
    SensorRefused,
    /// `--consecutive-miss-limit` misses in a row.
    ConsecutiveMisses,
    /// Rudder orders the bridge could not send to the steering system.
    OrderOutputFailed,
    /// A command the plant refused.
    BadCommand,
    /// A state out of order, or refused by the controller.
    BadState,
    /// A process exited before its end.
    Died(Process),
    /// A process fell silent.
    Hung(Process),
}

impl Fault {
    /// The fault in words, for messages and the summary.
    pub fn describe(self) -> String {
        match self {
            Fault::DeadlineMiss => "a deadline miss".into(),
            Fault::Saturation => "a saturation fault".into(),
            Fault::SensorStale => "stale sensor data".into(),
            Fault::SensorRefused => "implausible sensor data".into(),
            Fault::ConsecutiveMisses => "deadlines missed in a row".into(),
            Fault::OrderOutputFailed => "rudder orders not reaching the steering system".into(),
            Fault::BadCommand => "a refused command".into(),
            Fault::BadState => "a state out of order".into(),
            Fault::Died(p) => format!("the {} died", p.name()),
            Fault::Hung(p) => format!("the {} hung", p.name()),
        }
    }

    /// The event that records it.
    pub fn event_kind(self) -> EventKind {
        match self {
            Fault::DeadlineMiss => EventKind::DeadlineMiss,
            Fault::Saturation => EventKind::SaturationFault,
            Fault::SensorStale => EventKind::SensorStale,
            Fault::SensorRefused => EventKind::SensorRefused,
            Fault::ConsecutiveMisses => EventKind::ConsecutiveMisses,
            Fault::OrderOutputFailed => EventKind::OrderOutputFailed,
            Fault::BadCommand => EventKind::BadCommand,
            Fault::BadState => EventKind::BadState,
            Fault::Died(_) => EventKind::Died,
            Fault::Hung(_) => EventKind::Hung,
        }
    }
}

/// A fault found in the samples, waiting for its decision.
#[derive(Debug, Clone)]
pub struct Found {
    /// The fault.
    pub fault: Fault,
    /// Ship time of the fault, if known.
    pub ship_s: Option<f64>,
    /// Details for the event.
    pub detail: String,
    /// How many of it (see [`Event::count`]).
    pub count: u64,
}

/// Why a run stopped; each reason has its own exit code.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "reason")]
pub enum StopReason {
    /// Every process finished its run and every period has its row.
    Finished,
    /// A policy (`--on-deadline-miss stop`, `--on-saturation stop`) stopped it.
    Policy {
        /// The fault the policy answered.
        fault: Fault,
    },
    /// A process died or hung and no restart was left.
    ProcessFault {
        /// The fault.
        fault: Fault,
    },
    /// SIGINT or SIGTERM reached the supervisor.
    Interrupted,
    /// Every process ended, but not every period has a row.
    Incomplete,
    /// Every period ran, but the plant was in a safe state from ship time
    /// `since_s` on (NaN: ordered, but no state reported it): the rudder no longer
    /// followed the controller.
    SafeState {
        /// Ship time the plant first reported the safe state (s).
        since_s: f64,
    },
    /// Every period ran, but no state ever had a fresh position, heading,
    /// velocity and yaw rate together: the sensor bridge never had the data to
    /// steer on, and the controller ordered its stale-input rudder throughout.
    NoSensorData,
    /// Every period ran, but the bridge could not send a single rudder order to
    /// the steering system: the loop never steered the ship.
    NoOrdersSent,
    /// The loop finished, but the run's records could not all be written (a full
    /// disk): `trajectory.csv` and `events.jsonl` end at the last whole line.
    RecordsIncomplete,
    /// Every period ran, but a failed sensor dropped track control to a safe
    /// mode at ship time `since_s` and it was not engaged again: the route was
    /// not sailed.
    PilotFellBack {
        /// Ship time of the fall-back (s).
        since_s: f64,
    },
}

impl StopReason {
    /// The supervisor's exit code for this reason (docs/faults.md, "Exit codes").
    pub fn exit_code(self) -> i32 {
        match self {
            StopReason::Finished => 0,
            StopReason::Policy { .. } => 3,
            StopReason::ProcessFault { .. } => 4,
            StopReason::Incomplete => 5,
            StopReason::SafeState { .. } => 6,
            StopReason::NoSensorData => 7,
            StopReason::NoOrdersSent => 8,
            StopReason::RecordsIncomplete => 9,
            StopReason::PilotFellBack { .. } => 10,
            StopReason::Interrupted => 130,
        }
    }
}

/// What to do about a fault.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Decision {
    /// Write it down and carry on.
    Record,
    /// Order the plant into a safe state and carry on.
    SafeState(SafeState),
    /// Start the process again from the state in the samples.
    Restart(Process),
    /// Stop the loop.
    Stop(StopReason),
}

impl Decision {
    /// The action recorded with the fault's event.
    pub fn action(self) -> Action {
        match self {
            Decision::Record => Action::Record,
            Decision::SafeState(SafeState::Midships) => Action::SafeMidships,
            Decision::SafeState(SafeState::HoldLast) => Action::SafeHold,
            Decision::Restart(_) => Action::Restart,
            Decision::Stop(_) => Action::Stop,
        }
    }
}

/// The one place a fault becomes a decision: the policies for misses and
/// saturation, restarts while `restarts_used < --max-restarts` for dead or hung
/// processes, a stop otherwise.
pub fn decide(fault: Fault, opts: &RunOptions, restarts_used: u32) -> Decision {
    let by_policy = |policy: Policy| match policy {
        Policy::Record => Decision::Record,
        Policy::SafeMidships => Decision::SafeState(SafeState::Midships),
        Policy::SafeHold => Decision::SafeState(SafeState::HoldLast),
        Policy::Stop => Decision::Stop(StopReason::Policy { fault }),
    };
    match fault {
        Fault::DeadlineMiss => by_policy(opts.on_deadline_miss),
        Fault::Saturation => by_policy(opts.on_saturation),
        Fault::SensorStale => by_policy(opts.on_sensor_stale),
        Fault::SensorRefused => by_policy(opts.on_sensor_refused),
        Fault::ConsecutiveMisses => by_policy(opts.on_consecutive_misses),
        // Nothing the loop can order helps when its orders do not arrive: the
        // event tells the operator, the exit code tells a script.
        Fault::OrderOutputFailed => Decision::Record,
        Fault::BadCommand => by_policy(opts.on_bad_command),
        Fault::BadState => by_policy(opts.on_bad_state),
        Fault::Died(p) | Fault::Hung(p) if restarts_used < opts.max_restarts => {
            Decision::Restart(p)
        }
        Fault::Died(_) | Fault::Hung(_) => Decision::Stop(StopReason::ProcessFault { fault }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        run: RunOptions,
    }

    fn opts(args: &[&str]) -> RunOptions {
        Cli::parse_from(std::iter::once("run").chain(args.iter().copied())).run
    }

    #[test]
    fn misses_follow_their_policy() {
        let o = opts(&["--on-deadline-miss", "safe-hold"]);
        assert_eq!(
            decide(Fault::DeadlineMiss, &o, 0),
            Decision::SafeState(SafeState::HoldLast)
        );
        assert_eq!(decide(Fault::Saturation, &o, 0), Decision::Record);
        let o = opts(&["--on-saturation", "stop"]);
        assert_eq!(
            decide(Fault::Saturation, &o, 0),
            Decision::Stop(StopReason::Policy {
                fault: Fault::Saturation
            })
        );
    }

    #[test]
    fn dead_processes_restart_until_the_limit_then_stop_the_loop() {
        let o = opts(&["--max-restarts", "1"]);
        let died = Fault::Died(Process::Controller);
        assert_eq!(decide(died, &o, 0), Decision::Restart(Process::Controller));
        assert_eq!(
            decide(died, &o, 1),
            Decision::Stop(StopReason::ProcessFault { fault: died })
        );
    }

    #[test]
    fn every_stop_reason_has_its_own_exit_code() {
        let f = Fault::Hung(Process::Plant);
        let codes = [
            StopReason::Finished,
            StopReason::Policy { fault: f },
            StopReason::ProcessFault { fault: f },
            StopReason::Interrupted,
            StopReason::Incomplete,
            StopReason::SafeState { since_s: 1.0 },
            StopReason::NoSensorData,
            StopReason::NoOrdersSent,
            StopReason::RecordsIncomplete,
            StopReason::PilotFellBack { since_s: 1.0 },
        ]
        .map(StopReason::exit_code);
        let mut unique = codes.to_vec();
        unique.sort_unstable();
        unique.dedup();
        assert_eq!(unique.len(), codes.len());
        assert_eq!(StopReason::Finished.exit_code(), 0);
    }

    /// The faults page's table of events names every kind `events.jsonl` can hold, and
    /// nothing else: a kind added without its row fails here.
    #[test]
    fn the_readme_table_names_every_event_kind() {
        let readme = include_str!("../../../docs/faults.md");
        let start = readme.find("## When things go wrong").expect("the section");
        let section = &readme[start..];
        let end = section[4..].find("\n## ").map_or(section.len(), |i| i + 4);
        let rows: Vec<&str> = section[..end]
            .lines()
            .filter_map(|l| l.strip_prefix("| `"))
            .filter_map(|l| l.split('`').next())
            .collect();
        // ALL is every kind: this match stops compiling when one is added.
        for (i, k) in EventKind::ALL.iter().enumerate() {
            let at = match k {
                EventKind::DeadlineMiss => 0,
                EventKind::SaturationFault => 1,
                EventKind::SensorStale => 2,
                EventKind::SensorRefused => 3,
                EventKind::ConsecutiveMisses => 4,
                EventKind::OrderOutputFailed => 5,
                EventKind::BadCommand => 6,
                EventKind::BadState => 7,
                EventKind::Hung => 8,
                EventKind::Died => 9,
                EventKind::Interrupted => 10,
                EventKind::Restart => 11,
                EventKind::SafeState => 12,
                EventKind::StopRequest => 13,
                EventKind::Sigterm => 14,
                EventKind::Sigkill => 15,
                EventKind::Exit => 16,
                EventKind::Pilot => 17,
            };
            assert_eq!(at, i);
        }
        let names: Vec<String> = EventKind::ALL.iter().map(|k| k.name()).collect();
        for n in &names {
            assert!(
                rows.contains(&n.as_str()),
                "docs/faults.md: no row for event `{n}`"
            );
        }
        for r in &rows {
            assert!(
                names.iter().any(|n| n == r),
                "docs/faults.md: `{r}` is not an event kind"
            );
        }
    }
}
