//! control-proc: the controller as a process. Computes command k from state k
//! (woken by the state's event, or at its offset in the time schedule) and the
//! latest observer estimate (in lockstep: the estimate from step k-1, waited for).

use std::time::Duration;

use clap::Parser;
use control_proc::process::{state_in_order, ControllerProcessConfig, LastSeen};
use control_proc::Steering;
use ipc_types::{
    exit_code, process_id, request, service, ObserverEstimate, PilotCommand, PilotEvent,
    RouteOffer, RudderCommand, ShipState, SupervisorRequest,
};
use rt_shell::ipc::{termination_requested, Heartbeats, Receiver, Sender};
use rt_shell::Schedule;
use rt_shell::{monotonic_ns, ShellSpec, StartupError, Ticker, TimingArgs};

const SPEC: ShellSpec = ShellSpec {
    program: "control-proc",
    node: "controller",
    heartbeat_id: process_id::CONTROLLER,
};

struct Links {
    state_rx: Receiver<ShipState>,
    estimate_rx: Receiver<ObserverEstimate>,
    command_tx: Sender<RudderCommand>,
    request_rx: Receiver<SupervisorRequest>,
    pilot_rx: Receiver<PilotCommand>,
    route_rx: Receiver<RouteOffer>,
    event_tx: Sender<PilotEvent>,
}

fn main() {
    let args = rt_shell::ProcessArgs::parse();
    rt_shell::exit_with(SPEC.program, run(&args));
}

fn run(args: &rt_shell::ProcessArgs) -> Result<i32, StartupError> {
    let shell = rt_shell::start(
        &SPEC,
        &args.common,
        |cfg: &ControllerProcessConfig, _| {
            Steering::new(cfg).map_err(|e| format!("waypoints_m: {e}"))
        },
        |n| {
            Ok(Links {
                state_rx: Receiver::open(n, service::SHIP_STATE)?,
                estimate_rx: Receiver::open(n, service::OBSERVER_ESTIMATE)?,
                command_tx: Sender::open(n, service::RUDDER_COMMAND)?,
                request_rx: Receiver::open(n, service::SUPERVISOR)?,
                pilot_rx: Receiver::open(n, service::PILOT_COMMAND)?,
                route_rx: Receiver::open(n, service::ROUTE_OFFER)?,
                event_tx: Sender::open(n, service::PILOT_EVENT)?,
            })
        },
    )?;
    let rt_shell::Started {
        config: cfg,
        algorithm: mut ctl,
        links,
        node: n,
        heartbeats: beat_tx,
        realtime: _realtime,
    } = shell;
    let mut l = Loop {
        cfg: &cfg,
        links: &links,
        node: &n,
        beat_tx: &beat_tx,
        timing: &args.timing,
        delta_hat: cfg.initial_delta_hat,
        estimate_seq: None,
        latest: None,
        refused_states: 0,
        lateness: 0,
        stop: false,
        next: cfg.start_sequence,
        tick: 0,
        ticker: args.timing.ticker("control-proc"),
    };
    Ok(l.run(&mut ctl))
}

/// The controller's loop and what it keeps from period to period.
struct Loop<'a> {
    cfg: &'a ControllerProcessConfig,
    links: &'a Links,
    node: &'a rt_shell::ipc::IpcNode,
    beat_tx: &'a Heartbeats,
    timing: &'a TimingArgs,
    /// The observer's estimate in force, and the command it answered.
    delta_hat: f64,
    estimate_seq: Option<u64>,
    /// The last state taken in, and when.
    latest: Option<(ShipState, u64)>,
    /// States refused as out of order so far.
    refused_states: u64,
    /// Wake-up lateness of the last tick (time schedule), ns.
    lateness: u64,
    /// The supervisor asked to stop.
    stop: bool,
    /// The next state sequence to answer: the loop follows the plant's sequence,
    /// so a state skipped after a late wake-up does not leave the count behind.
    next: u64,
    /// Ticks of the time schedule so far.
    tick: u64,
    /// The time schedule's deadlines (this process's offset in each period).
    ticker: Ticker,
}

impl Loop<'_> {
    /// Answers state k with command k until the run's last period.
    fn run(&mut self, ctl: &mut Steering) -> i32 {
        while self.next < self.cfg.periods {
            let Some((state, received_ns)) = self.next_state() else {
                return if self.stop || termination_requested(self.node) {
                    exit_code::STOPPED
                } else {
                    exit_code::PEER_LOST
                };
            };
            if state.sequence >= self.cfg.periods {
                // The plant's last state came before the one due was answered (a
                // late wake-up skipped it): the run is over all the same.
                self.beat_tx.finished(self.next);
                break;
            }
            if let Err(code) = self.estimate_for(&state) {
                return code;
            }
            self.answer(ctl, &state, received_ns);
        }
        exit_code::OK
    }

    /// The newest state in order at or after `next`, and when it came; `None`
    /// once a stop was asked for or the plant fell silent past the peer timeout.
    fn next_state(&mut self) -> Option<(ShipState, u64)> {
        let timing = self.timing;
        let since = monotonic_ns();
        loop {
            if timing.schedule == Schedule::Time {
                self.lateness = self.ticker.wait(self.tick);
                self.tick += 1;
            }
            let (latest, refused) = (&mut self.latest, &mut self.refused_states);
            self.links.state_rx.drain(|s| {
                let now = monotonic_ns();
                // The last state taken in is the one to check the next against.
                let last = latest.map(|(l, _)| LastSeen {
                    sequence: l.sequence,
                    stamp_ns: l.publish_stamp_ns,
                });
                if state_in_order(&s, last, now) {
                    *latest = Some((s, now));
                } else {
                    *refused += 1;
                }
            });
            if let Some((s, at)) = self.latest.filter(|(s, _)| s.sequence >= self.next) {
                return Some((s, at));
            }
            let stop = &mut self.stop;
            self.links
                .request_rx
                .drain(|r| *stop |= r.request == request::STOP);
            let timeout_ns = timing.peer_timeout_ms * 1_000_000;
            if self.stop || termination_requested(self.node) || monotonic_ns() - since > timeout_ns
            {
                return None;
            }
            // Waiting is not being hung, on either schedule.
            self.waiting();
            if timing.schedule != Schedule::Time {
                self.links
                    .state_rx
                    .wait_with(timing.wait_mode(), Duration::from_millis(10));
            }
        }
    }

    /// Takes the observer's estimates; in lockstep waits for exactly the one from
    /// step k-1. Err: the exit code when it does not come.
    fn estimate_for(&mut self, state: &ShipState) -> Result<(), i32> {
        let timing = self.timing;
        let since = monotonic_ns();
        loop {
            let (delta_hat, seq) = (&mut self.delta_hat, &mut self.estimate_seq);
            self.links.estimate_rx.drain(|e| {
                *delta_hat = e.delta_hat;
                *seq = Some(e.command_sequence);
            });
            let needed = timing.schedule == Schedule::Lockstep && state.sequence > 0;
            if !needed || self.estimate_seq.is_some_and(|q| q + 1 >= state.sequence) {
                return Ok(());
            }
            if termination_requested(self.node) {
                return Err(exit_code::STOPPED);
            }
            if monotonic_ns() - since > timing.peer_timeout_ms * 1_000_000 {
                eprintln!(
                    "control-proc: no estimate for step {} within {} ms",
                    state.sequence, timing.peer_timeout_ms
                );
                return Err(exit_code::PEER_LOST);
            }
            self.waiting();
            self.links
                .estimate_rx
                .wait_with(timing.wait_mode(), Duration::from_millis(10));
        }
    }

    /// Takes the operator's commands, steps the controller and its pilot on
    /// `state`, and publishes command k and whatever the pilot did.
    fn answer(&mut self, ctl: &mut Steering, state: &ShipState, received_ns: u64) {
        let t0 = monotonic_ns();
        let event_tx = &self.links.event_tx;
        let mut emit = |e: PilotEvent| {
            event_tx.send(e);
        };
        self.links
            .route_rx
            .drain(|o| ctl.offer(&o, state, &mut emit));
        self.links
            .pilot_rx
            .drain(|c| ctl.operator(&c, state, &mut emit));
        let mut c = ctl.answer(state, self.delta_hat, &mut emit);
        c.state_received_ns = received_ns;
        c.refused_states = self.refused_states;
        c.compute_ns = monotonic_ns() - t0;
        c.publish_stamp_ns = monotonic_ns();
        self.links.command_tx.send(c);
        self.next = state.sequence + 1;
        let last = self.next >= self.cfg.periods;
        self.beat_tx
            .stepped(state.sequence, c.compute_ns, self.lateness, last);
    }

    /// While waiting on a peer: keep the heartbeat (waiting is not being hung) and
    /// hand the last command to a restarted observer.
    fn waiting(&self) {
        self.links.command_tx.refresh();
        self.beat_tx.waiting(self.next);
    }
}
