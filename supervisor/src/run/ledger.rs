//! What the supervisor learns while the loop runs: the samples (assembled into
//! trajectory rows), the latencies, each process's health, and the faults found
//! in the samples, waiting for a decision.

use std::collections::BTreeMap;
use std::time::Instant;

use helm_math::{GuidedSurface, NomotoModel};
use ipc_types::{
    command_flags, heartbeat_state, state_flags, Heartbeat, ObserverEstimate, PilotEvent,
    RudderCommand, ShipState, NO_LATE_COMMAND,
};
use rt_shell::ipc::Receiver;

pub use crate::run::faults::Found;
use crate::run::faults::{Action, Event, EventKind, Fault};
use crate::run::latency::Latencies;
use crate::run::pilot_log::PilotLog;
use crate::run::process::{PerProcess, Process};
pub use crate::run::rows::Samples;
use crate::run::sample_order::SampleOrder;
use crate::run::state_faults::StateFaults;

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
    /// What the track-control system did.
    pub pilot_events: Receiver<PilotEvent>,
    /// Routes offered while the loop runs.
    pub routes: Receiver<ipc_types::RouteOffer>,
}

impl Inputs {
    /// Opens every topic as a watcher, which never wakes or slows the loop.
    pub fn open(node: &rt_shell::ipc::IpcNode) -> Result<Inputs, rt_shell::ipc::IpcError> {
        use ipc_types::service;
        Ok(Inputs {
            states: Receiver::open_watcher(node, service::SHIP_STATE)?,
            commands: Receiver::open_watcher(node, service::RUDDER_COMMAND)?,
            estimates: Receiver::open_watcher(node, service::OBSERVER_ESTIMATE)?,
            heartbeats: Receiver::open_watcher(node, service::HEARTBEAT)?,
            pilot_events: Receiver::open(node, service::PILOT_EVENT)?,
            routes: Receiver::open(node, service::ROUTE_OFFER)?,
        })
    }
}

/// What the watch needs to know of the scenario and the options.
#[derive(Debug, Clone, Copy)]
pub struct Rules {
    /// Control period in ship time (s).
    pub control_period_s: f64,
    /// Rudder demand beyond the limit for longer than this is a fault (ship s).
    pub saturation_fault_s: f64,
    /// The sliding surface, for the rows' true Delta.
    pub surface: GuidedSurface,
    /// The design model, for the rows' true Delta.
    pub design: NomotoModel,
    /// Misses in a row that make a fault (0: never).
    pub consecutive_miss_limit: u32,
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

/// How the periods that missed their deadline entered the loop histogram.
#[derive(Debug, Clone, Copy, Default, serde::Serialize)]
pub struct MissedPeriods {
    /// At the late command's true arrival.
    pub late: u64,
    /// At the hold time: the command never came.
    pub never_arrived: u64,
}

/// The state of a run while it is watched.
pub struct Ledger {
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
    /// Faults found in the samples since the last decision.
    pub found: Vec<Found>,
    /// How the missed periods entered the loop histogram.
    pub missed: MissedPeriods,
    /// Missed periods not yet in the loop histogram: state sequence -> its
    /// publish stamp (ns).
    unresolved: BTreeMap<u64, u64>,
    rules: Rules,
    saturated_since_s: Option<f64>,
    saturation_reported: bool,
    /// What the states report on their own.
    state_faults: StateFaults,
    /// What the order of the samples tells.
    pub order: SampleOrder,
    /// What the track-control system did.
    pub pilot: PilotLog,
    last_interval_s: f64,
}

impl Ledger {
    /// An empty watch for a run of `periods` periods.
    pub fn new(rules: Rules, periods: u64) -> Self {
        Ledger {
            started: Instant::now(),
            events: Vec::new(),
            samples: Samples {
                rows: Vec::with_capacity(periods.min(10_000_000) as usize),
                ..Samples::default()
            },
            latency: Latencies::new(),
            health: PerProcess::default(),
            found: Vec::new(),
            missed: MissedPeriods::default(),
            unresolved: BTreeMap::new(),
            order: SampleOrder::default(),
            pilot: PilotLog::default(),
            state_faults: StateFaults::new(rules.consecutive_miss_limit, rules.control_period_s),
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
            count: 1,
            action,
            pilot: None,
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
        inputs.pilot_events.drain(|e| self.take_pilot_event(&e));
        // A plotter sends a route when asked: a handful in a run.
        inputs.routes.drain(|r| {
            self.samples.routes.insert(r.id, r);
        });
        self.assemble(false);
    }

    fn take_pilot_event(&mut self, s: &PilotEvent) {
        let (detail, pilot) = self.pilot.take(s);
        self.events.push(Event {
            wall_s: self.wall_s(),
            ship_s: Some(s.t_s),
            kind: EventKind::Pilot,
            process: Some(Process::Controller),
            detail,
            count: 1,
            action: Action::None,
            pilot,
        });
    }

    fn take_state(&mut self, s: ShipState) {
        if s.sequence > 0 {
            self.record_loop_latency(&s);
            self.latency.lateness[Process::Plant].record(s.wake_lateness_ns);
        }
        self.state_faults.check(&s, &mut self.found);
        self.order.check_state(&s, &mut self.found);
        self.samples.states.insert(s.sequence, s);
    }

    /// The plant was restarted: its miss counter starts again from 0, and the run's
    /// count goes on from here. Call after the old plant's last samples are drained.
    pub fn plant_restarted(&mut self) {
        self.state_faults.plant_restarted();
        self.order.plant_restarted();
    }

    /// The controller was restarted: its count of refused states starts from 0,
    /// and the next `grace_periods` held periods are its start-up, not misses in
    /// a row.
    pub fn controller_restarted(&mut self, grace_periods: u64) {
        self.order.controller_restarted();
        self.state_faults.grace(grace_periods);
    }

    /// Deadline misses the plant has reported, over all its restarts.
    pub fn misses(&self) -> u64 {
        self.state_faults.misses()
    }

    /// The first state that reported a safe state (sequence, ship time s).
    pub fn safe_since(&self) -> Option<(u64, f64)> {
        self.state_faults.safe_since()
    }

    /// Whether any state had every steering input fresh: a bridge that never had
    /// data has not steered the ship at all.
    pub fn steerable_seen(&self) -> bool {
        self.state_faults.steerable_seen()
    }

    /// Rudder orders the bridge sent and could not send.
    pub fn orders(&self) -> (u64, u64) {
        self.state_faults.orders()
    }

    /// Every period enters the loop histogram once: on time, at its command's
    /// arrival; a missed one when its late command arrives, or, if it never does,
    /// at its hold time (state k's publish to the tick from which the plant had a
    /// fresh command again). Leaving misses out would hide exactly the periods
    /// that broke the deadline.
    fn record_loop_latency(&mut self, s: &ShipState) {
        let previous = s.sequence - 1;
        let stamp_of = |states: &BTreeMap<u64, ShipState>, k: u64| {
            states
                .get(&k)
                .map_or(s.publish_stamp_ns, |x| x.publish_stamp_ns)
        };
        let fresh = s.flags & state_flags::COMMAND_HELD == 0;
        if fresh {
            self.latency.loop_latency.record(s.command_latency_ns);
        } else {
            let stamp = stamp_of(&self.samples.states, previous);
            self.unresolved.insert(previous, stamp);
        }
        if s.late_command_sequence != NO_LATE_COMMAND
            && self.unresolved.remove(&s.late_command_sequence).is_some()
        {
            self.latency.loop_latency.record(s.late_command_latency_ns);
            self.missed.late += 1;
        }
        if fresh {
            // A command later than any still missing has been applied: those never
            // came (commands arrive in order).
            let fresh_from = stamp_of(&self.samples.states, previous);
            let rest = self.unresolved.split_off(&previous);
            for (_, stamp) in std::mem::replace(&mut self.unresolved, rest) {
                self.latency
                    .loop_latency
                    .record(fresh_from.saturating_sub(stamp));
                self.missed.never_arrived += 1;
            }
        }
    }

    /// At the end: missed periods whose command never came are held to the end.
    pub fn resolve_missed_at_end(&mut self) {
        let Some(last) = self
            .samples
            .states
            .values()
            .next_back()
            .map(|s| s.publish_stamp_ns)
        else {
            return;
        };
        for (_, stamp) in std::mem::take(&mut self.unresolved) {
            self.latency.loop_latency.record(last.saturating_sub(stamp));
            self.missed.never_arrived += 1;
        }
    }

    fn take_command(&mut self, c: RudderCommand) {
        self.latency
            .hop_state
            .record(c.state_received_ns.saturating_sub(c.state_stamp_ns));
        self.latency.compute[Process::Controller].record(c.compute_ns);
        self.order.check_command(&c, &mut self.found);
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
                    count: 1,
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

    /// Turns received samples into rows ([`Samples::assemble`]).
    pub fn assemble(&mut self, finished: bool) {
        let r = &self.rules;
        self.samples.assemble(&r.surface, &r.design, finished);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PERIOD_NS: u64 = 2_000_000;

    fn ledger() -> Ledger {
        Ledger::new(
            Rules {
                control_period_s: 0.1,
                saturation_fault_s: 120.0,
                surface: GuidedSurface::cross_track(helm_math::SlidingSurface {
                    lambda1_per_m: 0.01,
                    lambda2: 1.0,
                    lambda3_s: 50.0,
                }),
                design: NomotoModel {
                    k_per_s: 0.03,
                    t_s: 60.0,
                },
                consecutive_miss_limit: 3,
            },
            16,
        )
    }

    /// State k published at k periods, answered in `latency_ns` unless `held`.
    fn state(k: u64, held: bool, latency_ns: u64) -> ShipState {
        ShipState {
            sequence: k,
            t_s: 0.1 * k as f64,
            publish_stamp_ns: 1_000_000_000 + k * PERIOD_NS,
            flags: if held { state_flags::COMMAND_HELD } else { 0 },
            command_latency_ns: if held { 0 } else { latency_ns },
            late_command_sequence: NO_LATE_COMMAND,
            ..ShipState::default()
        }
    }

    fn command(k: u64) -> RudderCommand {
        RudderCommand {
            state_sequence: k,
            ..RudderCommand::default()
        }
    }

    /// States 3 and 4 never reached the supervisor (its buffer overflowed): the
    /// rows go on after the gap instead of stopping at it for the rest of the run.
    #[test]
    fn rows_go_on_after_states_the_supervisor_lost() {
        let mut w = ledger();
        for k in [0, 1, 2, 5, 6, 7, 8] {
            w.take_state(state(k, false, 100_000));
            w.take_command(command(k));
        }
        w.assemble(false);
        let times: Vec<f64> = w
            .samples
            .rows
            .iter()
            .map(|r| (r.t_s * 10.0).round())
            .collect();
        assert_eq!(times, [0.0, 1.0, 2.0, 5.0, 6.0, 7.0]);
        assert_eq!(w.order.lost_states(), 2);
        assert!(w
            .found
            .iter()
            .any(|f| f.fault == Fault::BadState && f.detail.contains("2 state(s) never seen")));
        // The last state has no row of its own, at the end as before.
        w.assemble(true);
        assert_eq!(w.samples.rows.len(), 6);
    }

    #[test]
    fn a_late_command_enters_the_loop_histogram_at_its_true_latency() {
        let mut w = ledger();
        w.take_state(state(0, false, 0));
        w.take_state(state(1, true, 0));
        let mut s2 = state(2, false, 100_000);
        s2.late_command_sequence = 0;
        s2.late_command_latency_ns = 5_000_000;
        w.take_state(s2);
        let h = &w.latency.loop_latency.total;
        assert_eq!(h.len(), 2, "one value per period, the missed one included");
        assert!(h.max() >= 4_990_000, "max {}", h.max());
        assert_eq!((w.missed.late, w.missed.never_arrived), (1, 0));
    }

    #[test]
    fn a_command_that_never_came_enters_at_its_hold_time() {
        let mut w = ledger();
        w.take_state(state(0, false, 0));
        w.take_state(state(1, true, 0));
        w.take_state(state(2, true, 0));
        w.take_state(state(3, false, 100_000));
        let h = &w.latency.loop_latency.total;
        assert_eq!(h.len(), 3);
        assert_eq!((w.missed.late, w.missed.never_arrived), (0, 2));
        // Period 0 was held until tick 2, when the plant had a fresh command again.
        assert!(
            h.max() >= 2 * PERIOD_NS - PERIOD_NS / 100,
            "max {}",
            h.max()
        );
        // Period 1 was held for one period; period 2 was on time.
        assert_eq!(h.count_between(PERIOD_NS - PERIOD_NS / 100, u64::MAX), 2);
        assert!(h.min() < PERIOD_NS);
    }

    #[test]
    fn a_restarted_plant_adds_to_the_miss_count_instead_of_restarting_it() {
        let mut w = ledger();
        let mut s = state(0, false, 0);
        for (k, misses) in [0u64, 1, 2].iter().enumerate() {
            s.sequence = k as u64;
            s.deadline_misses = *misses;
            w.take_state(s);
        }
        w.plant_restarted();
        for (k, misses) in [0u64, 0, 1].iter().enumerate() {
            s.sequence = 2 + k as u64;
            s.deadline_misses = *misses;
            w.take_state(s);
        }
        assert_eq!(w.misses(), 3);
    }

    #[test]
    fn misses_in_a_row_escalate_once_per_run_of_misses() {
        let mut w = ledger();
        let held = [
            false, true, true, false, true, true, true, true, true, false, true,
        ];
        for (k, h) in held.iter().enumerate() {
            w.take_state(state(k as u64, *h, 50_000));
        }
        let runs: Vec<Option<f64>> = w
            .found
            .iter()
            .filter(|f| f.fault == Fault::ConsecutiveMisses)
            .map(|f| f.ship_s)
            .collect();
        // Two held, then fresh: no fault; five held: one, at the third.
        assert_eq!(runs.len(), 1, "{:?}", w.found);
        assert!((runs[0].unwrap() - 0.6).abs() < 1e-9);
    }

    #[test]
    fn misses_still_open_at_the_end_are_held_to_the_end() {
        let mut w = ledger();
        for k in 0..3 {
            w.take_state(state(k, k > 0, 0));
        }
        w.resolve_missed_at_end();
        assert_eq!(w.latency.loop_latency.total.len(), 2);
        assert_eq!(w.missed.never_arrived, 2);
    }

    #[test]
    fn a_first_command_that_never_came_still_gives_a_row_with_unknown_errors() {
        let mut w = ledger();
        for k in 0..3 {
            w.take_state(state(k, k == 1, 50_000));
        }
        w.take_command(command(1));
        w.assemble(false);
        let rows = &w.samples.rows;
        assert_eq!(rows.len(), 2, "rows 0 and 1 (row 2 waits for state 3)");
        assert!(rows[0].e_y_m.is_nan() && rows[0].s_rad.is_nan());
        assert!(rows[1].e_y_m.is_finite());
    }
}
