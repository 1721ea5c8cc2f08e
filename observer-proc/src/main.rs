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
use rt_shell::{monotonic_ns, sleep_until_ns, Schedule, ShellSpec, StartupError, TimingArgs};

const SPEC: ShellSpec = ShellSpec {
    program: "observer-proc",
    node: "observer",
    heartbeat_id: process_id::OBSERVER,
};

/// States kept to match commands to the state they answered.
const STATE_RING: usize = 64;

struct Links {
    state_rx: Receiver<ShipState>,
    cmd_rx: Receiver<RudderCommand>,
    est_tx: Sender<ObserverEstimate>,
    req_rx: Receiver<SupervisorRequest>,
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
                cmd_rx: Receiver::open(n, service::RUDDER_COMMAND)?,
                est_tx: Sender::open(n, service::OBSERVER_ESTIMATE)?,
                req_rx: Receiver::open(n, service::SUPERVISOR)?,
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
    Ok(observer_loop(
        &cfg,
        &mut ftdo,
        &links,
        &n,
        &beat_tx,
        &args.timing,
    ))
}

/// Updates on command k (with state k's applied rudder) until the run's end.
fn observer_loop(
    cfg: &ObserverProcessConfig,
    ftdo: &mut Ftdo,
    links: &Links,
    n: &IpcNode,
    beat_tx: &Heartbeats,
    timing: &TimingArgs,
) -> i32 {
    let Links {
        state_rx,
        cmd_rx,
        est_tx,
        req_rx,
    } = links;
    let timeout_ns = timing.peer_timeout_ms * 1_000_000;
    let mut states: VecDeque<ShipState> = VecDeque::with_capacity(STATE_RING);
    states.extend(cfg.first_state());
    let mut commands: VecDeque<(RudderCommand, u64)> = VecDeque::with_capacity(STATE_RING);
    let mut stop = false;
    let mut done = cfg.start_sequence;
    // What an unusable command is answered with: the estimate as it stands.
    let mut last_estimate = current_estimate(&ftdo.state());
    let mut lateness = 0u64;
    let mut k = 0u64;
    while done < cfg.periods {
        if timing.schedule == Schedule::Time {
            lateness = sleep_until_ns(timing.epoch_ns + k * timing.period_ns + timing.offset_ns);
            k += 1;
        }
        let since = monotonic_ns();
        // Wait for a command whose state has been seen.
        let next = loop {
            state_rx.drain(|s| {
                if states.len() == STATE_RING {
                    states.pop_front();
                }
                states.push_back(s);
            });
            cmd_rx.drain(|c| {
                if commands.len() == STATE_RING {
                    commands.pop_front();
                }
                commands.push_back((c, monotonic_ns()));
            });
            if timing.schedule == Schedule::Time {
                // Only the latest command counts; older ones are dropped.
                while commands.len() > 1 {
                    commands.pop_front();
                }
            }
            // Copies, commands come back and forged stamps go; the first command
            // whose state is here is the next update.
            let mut i = 0;
            let mut ready = None;
            while i < commands.len() {
                match turn_of(&commands[i].0, done, &states) {
                    Turn::Drop => {
                        commands.remove(i);
                    }
                    Turn::Wait => i += 1,
                    Turn::Use(s) => {
                        ready = commands.remove(i).map(|(c, at)| (c, at, s));
                        break;
                    }
                }
            }
            if ready.is_some() {
                break ready;
            }
            req_rx.drain(|r| stop |= r.request == request::STOP);
            if stop
                || termination_requested(n)
                || (timing.schedule != Schedule::Time && monotonic_ns() - since > timeout_ns)
            {
                break None;
            }
            if timing.schedule == Schedule::Time && commands.is_empty() {
                break None;
            }
            // Waiting is not being hung; a restarted controller gets the last estimate.
            est_tx.refresh();
            beat_tx.waiting(done);
            cmd_rx.wait_with(timing.wait_mode(), Duration::from_millis(10));
        };
        let Some((c, received_ns, s)) = next else {
            if stop || termination_requested(n) {
                return exit_code::STOPPED;
            }
            if timing.schedule == Schedule::Time {
                continue;
            }
            return exit_code::PEER_LOST;
        };
        let t0 = monotonic_ns();
        let mut e = if command_usable(&c) {
            estimate_sample(&ftdo.step(&input_from(&c, &s), cfg.period_s), &c)
        } else {
            held_sample(&last_estimate, &c)
        };
        e.command_received_ns = received_ns;
        e.compute_ns = monotonic_ns() - t0;
        e.publish_stamp_ns = monotonic_ns();
        est_tx.send(e);
        last_estimate = e;
        done = c.state_sequence + 1;
        beat_tx.stepped(
            c.state_sequence,
            e.compute_ns,
            lateness,
            done >= cfg.periods,
        );
    }
    exit_code::OK
}
