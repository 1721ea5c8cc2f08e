//! control-proc: the controller as a process. Computes command k from state k
//! (woken by the state's event, or at its offset in the time schedule) and the
//! latest observer estimate (in lockstep: the estimate from step k-1, waited for).

use std::time::Duration;

use clap::Parser;
use control_proc::process::{
    command_sample, input_from, refusal_sample, state_in_order, steerable, ControllerProcessConfig,
    LastSeen,
};
use control_proc::Controller;
use ipc_types::{
    exit_code, process_id, request, service, ObserverEstimate, RudderCommand, ShipState,
    SupervisorRequest,
};
use rt_shell::ipc::{termination_requested, Heartbeats, Receiver, Sender};
use rt_shell::Schedule;
use rt_shell::{monotonic_ns, sleep_until_ns, ShellSpec, StartupError, TimingArgs};

const SPEC: ShellSpec = ShellSpec {
    program: "control-proc",
    node: "controller",
    heartbeat_id: process_id::CONTROLLER,
};

struct Links {
    state_rx: Receiver<ShipState>,
    est_rx: Receiver<ObserverEstimate>,
    cmd_tx: Sender<RudderCommand>,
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
        |cfg: &ControllerProcessConfig, _| cfg.build().map_err(|e| format!("waypoints_m: {e}")),
        |n| {
            Ok(Links {
                state_rx: Receiver::open(n, service::SHIP_STATE)?,
                est_rx: Receiver::open(n, service::OBSERVER_ESTIMATE)?,
                cmd_tx: Sender::open(n, service::RUDDER_COMMAND)?,
                req_rx: Receiver::open(n, service::SUPERVISOR)?,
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
    Ok(control_loop(
        &cfg,
        &mut ctl,
        &links,
        &n,
        &beat_tx,
        &args.timing,
    ))
}

/// Answers state k with command k until the run's last period.
fn control_loop(
    cfg: &ControllerProcessConfig,
    ctl: &mut Controller,
    links: &Links,
    n: &rt_shell::ipc::IpcNode,
    beat_tx: &Heartbeats,
    timing: &TimingArgs,
) -> i32 {
    let Links {
        state_rx,
        est_rx,
        cmd_tx,
        req_rx,
    } = links;
    let timeout_ns = timing.peer_timeout_ms * 1_000_000;
    let mut delta_hat = cfg.initial_delta_hat;
    let mut estimate_seq: Option<u64> = None;
    let mut latest: Option<(ShipState, u64)> = None;
    let mut refused_states = 0u64;
    let mut lateness = 0u64;
    let mut stop = false;
    // The next state sequence to answer: the loop follows the plant's sequence, so
    // a state skipped after a late wake-up does not leave the count behind.
    let mut next = cfg.start_sequence;
    let mut tick = 0u64;
    while next < cfg.periods {
        let since = monotonic_ns();
        let state = loop {
            if timing.schedule == Schedule::Time {
                lateness =
                    sleep_until_ns(timing.epoch_ns + tick * timing.period_ns + timing.offset_ns);
                tick += 1;
            }
            state_rx.drain(|s| {
                let now = monotonic_ns();
                // The last state taken in is the one to check the next against.
                let last = latest.map(|(l, _)| LastSeen {
                    sequence: l.sequence,
                    stamp_ns: l.publish_stamp_ns,
                });
                if state_in_order(&s, last, now) {
                    latest = Some((s, now));
                } else {
                    refused_states += 1;
                }
            });
            match latest {
                Some((s, at)) if s.sequence >= next => break Some((s, at)),
                _ => {}
            }
            req_rx.drain(|r| stop |= r.request == request::STOP);
            if stop || termination_requested(n) || monotonic_ns() - since > timeout_ns {
                break None;
            }
            if timing.schedule != Schedule::Time {
                waiting(cmd_tx, beat_tx, next);
                state_rx.wait_with(timing.wait_mode(), Duration::from_millis(10));
            }
        };
        let Some((state, received_ns)) = state else {
            return if stop || termination_requested(n) {
                exit_code::STOPPED
            } else {
                exit_code::PEER_LOST
            };
        };
        if state.sequence >= cfg.periods {
            break;
        }
        // The estimate: in lockstep exactly the one from step k-1.
        let since = monotonic_ns();
        loop {
            est_rx.drain(|e| {
                delta_hat = e.delta_hat;
                estimate_seq = Some(e.command_sequence);
            });
            let needed = timing.schedule == Schedule::Lockstep && state.sequence > 0;
            if !needed || estimate_seq.is_some_and(|q| q + 1 >= state.sequence) {
                break;
            }
            if termination_requested(n) {
                return exit_code::STOPPED;
            }
            if monotonic_ns() - since > timeout_ns {
                eprintln!(
                    "control-proc: no estimate for step {} within {} ms",
                    state.sequence, timing.peer_timeout_ms
                );
                return exit_code::PEER_LOST;
            }
            waiting(cmd_tx, beat_tx, next);
            est_rx.wait_with(timing.wait_mode(), Duration::from_millis(10));
        }
        let t0 = monotonic_ns();
        let mut c = if steerable(&state) {
            let out = ctl.step(&input_from(&state, delta_hat), cfg.period_s);
            command_sample(&out, &state, delta_hat)
        } else {
            refusal_sample(&state, &ctl.state(), cfg.stale_input_rudder_rad, delta_hat)
        };
        c.state_received_ns = received_ns;
        c.refused_states = refused_states;
        c.compute_ns = monotonic_ns() - t0;
        c.publish_stamp_ns = monotonic_ns();
        cmd_tx.send(c);
        next = state.sequence + 1;
        beat_tx.stepped(state.sequence, c.compute_ns, lateness, next >= cfg.periods);
    }
    exit_code::OK
}

/// While waiting on a peer: keep the heartbeat (waiting is not being hung) and hand
/// the last command to a restarted observer.
fn waiting(cmd_tx: &Sender<RudderCommand>, beat_tx: &Heartbeats, sequence: u64) {
    cmd_tx.refresh();
    beat_tx.waiting(sequence);
}
