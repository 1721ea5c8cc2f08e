//! observer-proc: the FTDO as a process. For each command k (woken by its event,
//! or at its offset in the time schedule) it takes state k's applied rudder,
//! updates, and publishes the estimate the controller uses at step k+1.

use std::collections::VecDeque;
use std::time::Duration;

use clap::Parser;
use ipc_types::{
    exit_code, process_id, request, service, ObserverEstimate, RudderCommand, ShipState,
    SupervisorRequest,
};
use observer_proc::process::{
    command_usable, current_estimate, estimate_sample, held_sample, input_from, turn_of,
    ObserverProcessConfig, Turn,
};
use observer_proc::Ftdo;
use rt_shell::ipc::{termination_requested, Heartbeats, IpcNode, Receiver, Sender};
use rt_shell::{monotonic_ns, Schedule, ShellSpec, StartupError, Ticker, TimingArgs};

const SPEC: ShellSpec = ShellSpec {
    program: "observer-proc",
    node: "observer",
    heartbeat_id: process_id::OBSERVER,
};

/// States kept to match commands to the state they answered.
const STATE_RING: usize = 64;

struct Links {
    state_rx: Receiver<ShipState>,
    command_rx: Receiver<RudderCommand>,
    estimate_tx: Sender<ObserverEstimate>,
    request_rx: Receiver<SupervisorRequest>,
}

fn main() {
    let args = rt_shell::ProcessArgs::parse();
    rt_shell::exit_with(SPEC.program, run(&args));
}

fn run(args: &rt_shell::ProcessArgs) -> Result<i32, StartupError> {
    let shell = rt_shell::start(
        &SPEC,
        &args.common,
        |cfg: &ObserverProcessConfig, _| {
            let mut ftdo = Ftdo::new(cfg.observer);
            if let Some(state) = cfg.resume {
                ftdo.set_state(state);
            }
            Ok::<_, String>(ftdo)
        },
        |n| {
            Ok(Links {
                state_rx: Receiver::open(n, service::SHIP_STATE)?,
                command_rx: Receiver::open(n, service::RUDDER_COMMAND)?,
                estimate_tx: Sender::open(n, service::OBSERVER_ESTIMATE)?,
                request_rx: Receiver::open(n, service::SUPERVISOR)?,
            })
        },
    )?;
    let rt_shell::Started {
        config: cfg,
        algorithm: mut ftdo,
        links,
        node: n,
        heartbeats: beat_tx,
        realtime: _realtime,
    } = shell;
    let mut states = VecDeque::with_capacity(STATE_RING);
    states.extend(cfg.first_state());
    let mut l = Loop {
        cfg: &cfg,
        links: &links,
        node: &n,
        beat_tx: &beat_tx,
        timing: &args.timing,
        states,
        commands: VecDeque::with_capacity(STATE_RING),
        stop: false,
        done: cfg.start_sequence,
        last_estimate: current_estimate(&ftdo.state()),
        lateness: 0,
        tick: 0,
        ticker: args.timing.ticker("observer-proc"),
    };
    Ok(l.run(&mut ftdo))
}

/// The observer's loop and what it keeps from period to period.
struct Loop<'a> {
    cfg: &'a ObserverProcessConfig,
    links: &'a Links,
    node: &'a IpcNode,
    beat_tx: &'a Heartbeats,
    timing: &'a TimingArgs,
    /// The last states, to match commands to the state they answered.
    states: VecDeque<ShipState>,
    /// Commands not yet used, with their arrival (ns).
    commands: VecDeque<(RudderCommand, u64)>,
    /// The supervisor asked to stop.
    stop: bool,
    /// The next state sequence whose command the observer waits for.
    done: u64,
    /// What an unusable command is answered with: the estimate as it stands.
    last_estimate: ObserverEstimate,
    /// Wake-up lateness of the last tick (time schedule), ns.
    lateness: u64,
    /// Ticks of the time schedule so far.
    tick: u64,
    /// The time schedule's deadlines (this process's offset in each period).
    ticker: Ticker,
}

impl Loop<'_> {
    /// Updates on command k (with state k's applied rudder) until the run's end.
    fn run(&mut self, ftdo: &mut Ftdo) -> i32 {
        let timing = self.timing;
        while self.done < self.cfg.periods {
            if timing.schedule == Schedule::Time {
                self.lateness = self.ticker.wait(self.tick);
                self.tick += 1;
            }
            let Some((c, received_ns, s)) = self.next_command() else {
                if self.stop || termination_requested(self.node) {
                    return exit_code::STOPPED;
                }
                if self.plant_finished() {
                    self.beat_tx.finished(self.done);
                    break;
                }
                if timing.schedule == Schedule::Time {
                    // A tick without a command is waiting, not being hung.
                    self.beat_tx.waiting(self.done);
                    continue;
                }
                return exit_code::PEER_LOST;
            };
            self.update(ftdo, &c, &s, received_ns);
        }
        exit_code::OK
    }

    /// Waits for a command whose state has been seen: the command, its arrival and
    /// its state; `None` on a stop, at the peer timeout, once the plant has
    /// finished ([`Loop::plant_finished`]), or (time schedule) when this tick has
    /// no command.
    fn next_command(&mut self) -> Option<(RudderCommand, u64, ShipState)> {
        let timing = self.timing;
        let since = monotonic_ns();
        loop {
            self.take_samples();
            if let Some(ready) = self.ready() {
                return Some(ready);
            }
            if self.plant_finished() {
                return None;
            }
            let stop = &mut self.stop;
            self.links
                .request_rx
                .drain(|r| *stop |= r.request == request::STOP);
            let timed_out = timing.schedule != Schedule::Time
                && monotonic_ns() - since > timing.peer_timeout_ms * 1_000_000;
            if self.stop || termination_requested(self.node) || timed_out {
                return None;
            }
            if timing.schedule == Schedule::Time && self.commands.is_empty() {
                return None;
            }
            // Waiting is not being hung; a restarted controller gets the last estimate.
            self.links.estimate_tx.refresh();
            self.beat_tx.waiting(self.done);
            self.links
                .command_rx
                .wait_with(timing.wait_mode(), Duration::from_millis(10));
        }
    }

    /// The plant has published its last state and no command that came is ready:
    /// the controller skipped the last step (a late wake-up), and an answer to it
    /// could no longer be applied, so nothing is left to wait for. A command sent
    /// before that state is taken with it (the states are drained first).
    fn plant_finished(&self) -> bool {
        self.states
            .back()
            .is_some_and(|s| s.sequence >= self.cfg.periods)
    }

    /// Takes the states and commands that came, each kept in a bounded ring.
    fn take_samples(&mut self) {
        let states = &mut self.states;
        self.links.state_rx.drain(|s| {
            if states.len() == STATE_RING {
                states.pop_front();
            }
            states.push_back(s);
        });
        let commands = &mut self.commands;
        self.links.command_rx.drain(|c| {
            if commands.len() == STATE_RING {
                commands.pop_front();
            }
            commands.push_back((c, monotonic_ns()));
        });
        if self.timing.schedule == Schedule::Time {
            // Only the latest command counts; older ones are dropped.
            while self.commands.len() > 1 {
                self.commands.pop_front();
            }
        }
    }

    /// Copies, commands come back and forged stamps go; the first command whose
    /// state is here is the next update.
    fn ready(&mut self) -> Option<(RudderCommand, u64, ShipState)> {
        let mut i = 0;
        while i < self.commands.len() {
            match turn_of(&self.commands[i].0, self.done, &self.states) {
                Turn::Drop => {
                    self.commands.remove(i);
                }
                Turn::Wait => i += 1,
                Turn::Use(s) => return self.commands.remove(i).map(|(c, at)| (c, at, s)),
            }
        }
        None
    }

    /// Updates on command `c` with its state `s` (or answers an unusable command
    /// with the estimate as it stands) and publishes the estimate.
    fn update(&mut self, ftdo: &mut Ftdo, c: &RudderCommand, s: &ShipState, received_ns: u64) {
        let t0 = monotonic_ns();
        let mut e = if command_usable(c) {
            estimate_sample(&ftdo.step(&input_from(c, s), self.cfg.period_s), c)
        } else {
            held_sample(&self.last_estimate, c)
        };
        e.command_received_ns = received_ns;
        e.compute_ns = monotonic_ns() - t0;
        e.publish_stamp_ns = monotonic_ns();
        self.links.estimate_tx.send(e);
        self.last_estimate = e;
        self.done = c.state_sequence + 1;
        let last = self.done >= self.cfg.periods;
        self.beat_tx
            .stepped(c.state_sequence, e.compute_ns, self.lateness, last);
    }
}
