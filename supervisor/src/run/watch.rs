//! What the supervisor learns while the loop runs: the samples (assembled into
//! trajectory rows), the latencies, each process's health, and the faults found
//! in the samples, waiting for a decision.

use std::collections::BTreeMap;
use std::time::Instant;

use helm_math::{NomotoModel, SlidingSurface};
use ipc_types::{
    command_flags, heartbeat_state, state_flags, Heartbeat, ObserverEstimate, RudderCommand,
    ShipState,
};
use rt_shell::ipc::Receiver;
use scenario::{assemble_row, Row};

use crate::run::faults::{Action, Event, EventKind, Fault};
use crate::run::latency::Latencies;
use crate::run::process::{PerProcess, Process};

/// Samples kept behind the last assembled row, for restarts.
const KEEP_BEHIND_ROWS: u64 = 256;

/// The receiving ends the supervisor drains.
pub struct Inputs {
    /// Ship states.
    pub states: Receiver<ShipState>,
    /// Rudder commands.
    pub commands: Receiver<RudderCommand>,
    /// Observer estimates.
    pub estimates: Receiver<ObserverEstimate>,
    /// Heartbeats of every process.
    pub heartbeats: Receiver<Heartbeat>,
}

/// What the watch needs to know of the scenario and the options.
#[derive(Debug, Clone, Copy)]
pub struct Rules {
    /// Control period in ship time (s).
    pub control_period_s: f64,
    /// Rudder demand beyond the limit for longer than this is a fault (ship s).
    pub saturation_fault_s: f64,
    /// The sliding surface, for the rows' true Delta.
    pub surface: SlidingSurface,
    /// The design model, for the rows' true Delta.
    pub design: NomotoModel,
}

/// The samples of the run, and the rows made of them.
#[derive(Debug, Default)]
pub struct Samples {
    /// States by sequence: those not yet in a row, and the last `KEEP_BEHIND_ROWS`
    /// before them (a restart resumes from them).
    pub states: BTreeMap<u64, ShipState>,
    /// Commands by the state sequence they answer, kept like `states`.
    pub commands: BTreeMap<u64, RudderCommand>,
    /// The rows assembled so far.
    pub rows: Vec<Row>,
    /// The next row to assemble.
    pub next_row: u64,
    /// The command in force at the last row.
    pub in_force: Option<RudderCommand>,
    /// The last observer estimate.
    pub last_estimate: Option<ObserverEstimate>,
}

/// A process's health as its heartbeats tell it.
#[derive(Debug, Clone, Copy, Default)]
pub struct Health {
    /// When its last heartbeat arrived.
    pub last_beat: Option<Instant>,
    /// It reported the end of its run.
    pub finished: bool,
    /// Real-time privileges in force ([`ipc_types::rt_flags`]).
    pub rt_flags: u32,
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
}

/// The state of a run while it is watched.
pub struct Watch {
    /// When the watch began.
    pub started: Instant,
    /// Every event so far.
    pub events: Vec<Event>,
    /// Samples and rows.
    pub samples: Samples,
    /// Latency recorders.
    pub latency: Latencies,
    /// Health per process.
    pub health: PerProcess<Health>,
    /// Deadline misses the plant has reported.
    pub misses: u64,
    /// Faults found in the samples since the last decision.
    pub found: Vec<Found>,
    rules: Rules,
    saturated_since_s: Option<f64>,
    saturation_reported: bool,
    last_interval_s: f64,
}

impl Watch {
    /// An empty watch for a run of `periods` periods.
    pub fn new(rules: Rules, periods: u64) -> Self {
        Watch {
            started: Instant::now(),
            events: Vec::new(),
            samples: Samples {
                rows: Vec::with_capacity(periods.min(10_000_000) as usize),
                ..Samples::default()
            },
            latency: Latencies::new(),
            health: PerProcess::default(),
            misses: 0,
            found: Vec::new(),
            rules,
            saturated_since_s: None,
            saturation_reported: false,
            last_interval_s: 0.0,
        }
    }

    /// Seconds since the watch began.
    pub fn wall_s(&self) -> f64 {
        self.started.elapsed().as_secs_f64()
    }

    /// The ship time of the latest state, if any.
    pub fn ship_s(&self) -> Option<f64> {
        self.samples.states.values().next_back().map(|s| s.t_s)
    }

    /// Records an event stamped now.
    pub fn event(
        &mut self,
        kind: EventKind,
        process: Option<Process>,
        detail: String,
        action: Action,
    ) {
        self.events.push(Event {
            wall_s: self.wall_s(),
            ship_s: self.ship_s(),
            kind,
            process,
            detail,
            action,
        });
    }

    /// Closes the latency interval if a second has passed, or always if `last`.
    pub fn close_interval(&mut self, last: bool) {
        let now_s = self.wall_s();
        if last || now_s - self.last_interval_s >= 1.0 {
            self.latency.close_intervals(self.last_interval_s, now_s);
            self.last_interval_s = now_s;
        }
    }

    /// Takes every sample that arrived, finds faults in them, and assembles rows.
    pub fn drain(&mut self, inputs: &Inputs) {
        inputs.states.drain(|s| self.take_state(s));
        inputs.commands.drain(|c| self.take_command(c));
        inputs.estimates.drain(|e| self.take_estimate(e));
        inputs.heartbeats.drain(|b| self.take_heartbeat(b));
        self.assemble(false);
    }

    fn take_state(&mut self, s: ShipState) {
        if s.sequence > 0 {
            if s.flags & state_flags::COMMAND_HELD == 0 {
                self.latency.loop_latency.record(s.command_latency_ns);
            }
            self.latency.lateness[Process::Plant].record(s.wake_lateness_ns);
        }
        if s.deadline_misses > self.misses {
            let d = s.deadline_misses - self.misses;
            self.misses = s.deadline_misses;
            self.found.push(Found {
                fault: Fault::DeadlineMiss,
                ship_s: Some(s.t_s),
                detail: format!(
                    "{d} command(s) missing at tick {}; last command held",
                    s.sequence
                ),
            });
        }
        self.samples.states.insert(s.sequence, s);
    }

    fn take_command(&mut self, c: RudderCommand) {
        self.latency
            .hop_state
            .record(c.state_received_ns.saturating_sub(c.state_stamp_ns));
        self.latency.compute[Process::Controller].record(c.compute_ns);
        if c.flags & command_flags::SATURATED != 0 {
            let t = c.state_sequence as f64 * self.rules.control_period_s;
            let since = *self.saturated_since_s.get_or_insert(t);
            if t - since > self.rules.saturation_fault_s && !self.saturation_reported {
                self.saturation_reported = true;
                self.found.push(Found {
                    fault: Fault::Saturation,
                    ship_s: Some(t),
                    detail: format!(
                        "rudder demand beyond the limit for {:.1} s (limit {} s)",
                        t - since,
                        self.rules.saturation_fault_s
                    ),
                });
            }
        } else {
            self.saturated_since_s = None;
            self.saturation_reported = false;
        }
        self.samples.commands.insert(c.state_sequence, c);
    }

    fn take_estimate(&mut self, e: ObserverEstimate) {
        self.samples.last_estimate = Some(e);
        if let Some(c) = self.samples.commands.get(&e.command_sequence) {
            self.latency
                .hop_command
                .record(e.command_received_ns.saturating_sub(c.publish_stamp_ns));
        }
        self.latency.compute[Process::Observer].record(e.compute_ns);
    }

    fn take_heartbeat(&mut self, b: Heartbeat) {
        // A heartbeat with an id no process has is not ours to count.
        let Some(p) = Process::from_heartbeat_id(b.process) else {
            return;
        };
        let h = &mut self.health[p];
        h.last_beat = Some(Instant::now());
        h.rt_flags = b.rt_flags;
        if b.state == heartbeat_state::FINISHED {
            h.finished = true;
        }
        let stepped = b.state != heartbeat_state::WAITING;
        match p {
            Process::Plant if b.sequence > 0 && stepped => {
                self.latency.compute[p].record(b.last_compute_ns);
            }
            Process::Controller | Process::Observer if stepped && b.last_wake_lateness_ns > 0 => {
                self.latency.lateness[p].record(b.last_wake_lateness_ns);
            }
            _ => {}
        }
    }

    /// Turns received samples into rows. Row k needs state k, the command that
    /// answered it and state k+1 (for the period's rate limit). A step without its
    /// own command (a deadline miss, or a step the time schedule skipped) gets the
    /// command that was in force, once a later command or the end of the run
    /// (`finished`) shows it will not come.
    pub fn assemble(&mut self, finished: bool) {
        let s = &mut self.samples;
        loop {
            let k = s.next_row;
            let (Some(state), Some(next)) = (s.states.get(&k), s.states.get(&(k + 1))) else {
                break;
            };
            let command = match s.commands.get(&k) {
                Some(c) => *c,
                None => {
                    let later = s.commands.range(k + 1..).next().is_some();
                    match s.in_force {
                        Some(c) if later || finished => c,
                        _ => break,
                    }
                }
            };
            let rate_limited = next.flags & state_flags::RUDDER_RATE_LIMITED != 0;
            let row = assemble_row(
                state,
                &command,
                rate_limited,
                &self.rules.surface,
                &self.rules.design,
            );
            s.rows.push(row);
            s.in_force = Some(command);
            s.next_row += 1;
        }
        // Samples behind the rows stay for a while: a restart resumes from them.
        let keep_from = s.next_row.saturating_sub(KEEP_BEHIND_ROWS);
        s.states = s.states.split_off(&keep_from);
        s.commands = s.commands.split_off(&keep_from);
    }
}
