//! The commands a plant (simulated or the bridge) has received for the current
//! period, and the two ways of waiting for them.

use std::time::Duration;

use ipc_types::{
    exit_code, request, service, state_flags, RudderCommand, ShipState, SupervisorRequest,
};
use plant_proc::process::{CommandAgeAction, CommandAgeLimit, Published};
use rt_shell::ipc::{IpcError, IpcNode, Receiver, Sender, WaitMode};
use rt_shell::{monotonic_ns, TimingArgs};

/// A plant's ends of the loop's services: it publishes the state and takes the
/// commands and the supervisor's requests.
pub(crate) struct Links {
    /// The state it publishes.
    pub state_tx: Sender<ShipState>,
    /// The controller's commands.
    pub command_rx: Receiver<RudderCommand>,
    /// The supervisor's requests.
    pub request_rx: Receiver<SupervisorRequest>,
}

impl Links {
    /// Opens them on node `n`.
    pub(crate) fn open(n: &IpcNode) -> Result<Links, IpcError> {
        Ok(Links {
            state_tx: Sender::open(n, service::SHIP_STATE)?,
            command_rx: Receiver::open(n, service::RUDDER_COMMAND)?,
            request_rx: Receiver::open(n, service::SUPERVISOR)?,
        })
    }
}

/// What a plant (simulated or the bridge) keeps from period to period: the
/// command in force, misses, latencies and the supervisor's requests.
#[derive(Debug, Default)]
pub(crate) struct Book {
    /// The commanded rudder in force (rad): the last command that arrived.
    pub command_rad: f64,
    /// Commands that had not arrived by their deadline so far.
    pub misses: u64,
    /// Latency of the command applied over the last period (ns; 0 if held).
    pub latency_ns: u64,
    /// The last period ran on a held command.
    pub held: bool,
    /// Wake-up lateness of the last tick (ns).
    pub lateness_ns: u64,
    /// The supervisor asked to stop.
    pub stop: bool,
    /// A safe state (ordered by the supervisor, or the plant's own at the command
    /// age limit, or in force before a restart): the rudder angle from then on (rad).
    pub safe: Option<f64>,
    /// Periods in a row run on a held command.
    pub held_in_a_row: u32,
    /// What to do when they reach the limit.
    pub age: CommandAgeLimit,
    /// Held periods that do not count towards the limit: the supervisor is
    /// restarting the controller ([`request::RESTART_GRACE`]).
    pub grace: u64,
    /// What the last command said of the pilot: in standby (no order is to
    /// leave), and the alarms active and unacknowledged.
    pub pilot: PilotShown,
}

/// The pilot as the last command shows it.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub(crate) struct PilotShown {
    /// Standby: the autopilot gives no order.
    pub standby: bool,
    /// Alarms active (bits).
    pub active: u32,
    /// Alarms unacknowledged (bits).
    pub unacknowledged: u32,
    /// The highest route number the pilot holds (waiting or in force), and
    /// whether a command has said so since this process started: `None` before.
    pub routes_seen: Option<u64>,
}

impl Book {
    /// Starts with `command_rad` in force, `safe` (a safe state from before a
    /// restart) and the plant's own command age limit.
    pub(crate) fn new(command_rad: f64, safe: Option<f64>, age: CommandAgeLimit) -> Book {
        Book {
            command_rad,
            safe,
            age,
            ..Book::default()
        }
    }

    /// The rudder to apply or order: the safe one once ordered.
    pub(crate) fn rudder_rad(&self) -> f64 {
        self.safe.unwrap_or(self.command_rad)
    }

    /// Writes the period's bookkeeping into state sample `s`.
    pub(crate) fn stamp(&self, s: &mut ShipState, inbox: &mut Inbox) {
        if self.held {
            s.flags |= state_flags::COMMAND_HELD;
        }
        if self.safe.is_some() {
            s.flags |= state_flags::SAFE_STATE;
        }
        s.deadline_misses = self.misses;
        s.command_latency_ns = self.latency_ns;
        s.wake_lateness_ns = self.lateness_ns;
        if let Some((seq, latency)) = inbox.late.take() {
            s.late_command_sequence = seq;
            s.late_command_latency_ns = latency;
        }
        if inbox.refused_count > inbox.refused_reported {
            s.flags |= state_flags::COMMAND_REJECTED;
        }
        inbox.refused_reported = inbox.refused_count;
        s.refused_commands = inbox.refused_count;
        s.last_refusal = inbox.last_refusal;
    }

    /// Takes the supervisor's requests.
    pub(crate) fn requests(&mut self, rx: &Receiver<SupervisorRequest>) {
        rx.drain(|r| match r.request {
            request::STOP => self.stop = true,
            request::SAFE_MIDSHIPS => self.safe = Some(0.0),
            request::SAFE_HOLD => self.safe = Some(self.safe.unwrap_or(self.command_rad)),
            request::RESTART_GRACE => self.grace = r.periods,
            _ => {}
        });
    }

    /// At the tick: command k if it came, otherwise a miss and the old one held.
    pub(crate) fn settle(&mut self, inbox: &mut Inbox) {
        match inbox.pending.take() {
            Some((c, at)) => {
                self.command_rad = c.command_rad;
                self.pilot = PilotShown {
                    standby: c.flags & ipc_types::command_flags::STANDBY != 0,
                    active: c.alarms_active,
                    unacknowledged: c.alarms_unacknowledged,
                    routes_seen: Some(c.route_offered.max(c.route)),
                };
                self.latency_ns = at.saturating_sub(c.state_stamp_ns);
                self.held = false;
            }
            None => {
                self.misses += 1;
                self.latency_ns = 0;
                self.held = true;
            }
        }
        if !self.held {
            self.held_in_a_row = 0;
            self.grace = 0;
        } else if self.grace > 0 {
            self.grace -= 1;
        } else {
            self.held_in_a_row = self.held_in_a_row.saturating_add(1);
        }
        let limit = self.age.limit_periods;
        if limit > 0 && self.held_in_a_row >= limit && self.safe.is_none() {
            self.safe = Some(match self.age.action {
                CommandAgeAction::Midships => 0.0,
                CommandAgeAction::Hold => self.command_rad,
            });
        }
    }

    /// Whether this period's rudder is to be ordered: not while the pilot is
    /// in standby, unless the supervisor has ordered a safe state.
    pub(crate) fn orders_rudder(&self) -> bool {
        !self.pilot.standby || self.safe.is_some()
    }

    /// The process's exit code at the end of the loop.
    pub(crate) fn exit_code(&self) -> i32 {
        if self.stop {
            exit_code::STOPPED
        } else {
            exit_code::OK
        }
    }
}

/// The commands the plant has received for the current period.
#[derive(Default)]
pub(crate) struct Inbox {
    /// Command k and its arrival (ns).
    pub pending: Option<(RudderCommand, u64)>,
    /// A command for an earlier state that came after its deadline: its sequence
    /// and latency (ns), reported with the next state so the missed period has its
    /// true value in the loop histogram.
    pub late: Option<(u64, u64)>,
    /// The states published, which commands must answer.
    pub published: Published,
    /// The sequence of the last command refused ([`Published::fault`]).
    pub refused: Option<u64>,
    /// Commands refused so far.
    pub refused_count: u64,
    /// Why the last one was ([`ipc_types::refusal`]).
    pub last_refusal: u64,
    /// Of them, those a state has already reported.
    pub refused_reported: u64,
}

impl Inbox {
    /// An inbox whose first state had `resumed_stamp_ns` when a plant before a
    /// restart published it.
    pub(crate) fn resuming(resumed_stamp_ns: Option<u64>) -> Inbox {
        Inbox {
            published: Published::resuming(resumed_stamp_ns),
            ..Inbox::default()
        }
    }

    /// State `s` is published: commands now answer it.
    pub(crate) fn published(&mut self, s: &ShipState) {
        self.published.publish(s.sequence, s.publish_stamp_ns);
    }

    fn take(&mut self, rx: &Receiver<RudderCommand>, k: u64) {
        rx.drain(|c| {
            let at = monotonic_ns();
            if let Some(code) = self.published.fault(&c) {
                self.refused = Some(c.state_sequence);
                self.refused_count += 1;
                self.last_refusal = code;
                return;
            }
            if c.state_sequence == k {
                self.published.answer();
                self.pending = Some((c, at));
            } else if c.state_sequence < k {
                self.late = Some((c.state_sequence, at.saturating_sub(c.state_stamp_ns)));
            }
        });
    }

    /// Waits on the command's event until the next tick, so its arrival is stamped
    /// when it arrives; the tick itself is kept by the absolute sleep after.
    pub(crate) fn wait_until(
        &mut self,
        rx: &Receiver<RudderCommand>,
        k: u64,
        tick_ns: u64,
        mode: WaitMode,
    ) {
        loop {
            self.take(rx, k);
            let now = monotonic_ns();
            if self.pending.is_some() || now >= tick_ns {
                return;
            }
            rx.wait_with(mode, Duration::from_nanos(tick_ns - now));
        }
    }

    /// Waits for command k however long it takes, up to the peer timeout;
    /// `waiting` keeps the heartbeat and says whether to give up.
    pub(crate) fn wait_lockstep(
        &mut self,
        rx: &Receiver<RudderCommand>,
        k: u64,
        mut waiting: impl FnMut() -> bool,
        timing: &TimingArgs,
    ) -> Result<(), i32> {
        let since = monotonic_ns();
        // Only a refusal that comes while the plant waits for command k counts.
        self.refused = None;
        loop {
            self.take(rx, k);
            // The controller answers each state once in lockstep, so a refused
            // command claiming state k or one not yet published (a lie about its
            // sequence) is its answer: the plant holds the last good one instead of
            // waiting out the peer timeout. A refused answer to an earlier state
            // is a stale duplicate; command k may still come.
            if self.pending.is_some() || self.refused.is_some_and(|s| s >= k) {
                return Ok(());
            }
            if waiting() {
                return Err(exit_code::STOPPED);
            }
            if monotonic_ns() - since > timing.peer_timeout_ms * 1_000_000 {
                eprintln!(
                    "plant-proc: no command for state {k} within {} ms",
                    timing.peer_timeout_ms
                );
                return Err(exit_code::PEER_LOST);
            }
            rx.wait_with(timing.wait_mode(), Duration::from_millis(10));
        }
    }
}
