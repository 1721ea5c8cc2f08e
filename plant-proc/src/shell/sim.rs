//! plant-proc: the ship as a fixed-rate process. Publishes state k at tick k,
//! applies command k over period k (held, and counted as a deadline miss, if it has
//! not arrived by tick k+1; waited for in lockstep), heartbeats every tick.

use ipc_types::process_id;
use plant_proc::process::{run_period, state_sample, PeriodOutcome, PlantProcessConfig};
use plant_proc::Plant;
use rt_shell::ipc::{termination_requested, Heartbeats, IpcNode};

use crate::inbox::{Book, Inbox, Links};
use rt_shell::{monotonic_ns, CommonArgs, Schedule, ShellSpec, StartupError, TimingArgs};

pub(crate) const SPEC: ShellSpec = ShellSpec {
    program: "plant-proc",
    node: "plant",
    heartbeat_id: process_id::PLANT,
};

pub(crate) fn run(common: &CommonArgs, timing: &TimingArgs) -> Result<i32, StartupError> {
    let shell = rt_shell::start(
        &SPEC,
        common,
        |cfg: &PlantProcessConfig, path| cfg.build(path),
        Links::open,
    )?;
    let rt_shell::Started {
        config: cfg,
        algorithm: mut plant,
        links,
        node: n,
        heartbeats: beat_tx,
        realtime: _realtime,
    } = shell;
    Ok(plant_loop(&cfg, &mut plant, &links, &n, &beat_tx, timing))
}

/// Publishes state k at tick k and runs period k on command k, to the run's end.
fn plant_loop(
    cfg: &PlantProcessConfig,
    plant: &mut Plant,
    links: &Links,
    n: &IpcNode,
    beat_tx: &Heartbeats,
    timing: &TimingArgs,
) -> i32 {
    let Links {
        state_tx,
        command_rx,
        request_rx,
    } = links;
    let mut book = Book::new(
        cfg.initial.rudder_rad,
        cfg.slot.safe_rudder_rad,
        cfg.slot.command_age,
    );
    let mut last = PeriodOutcome::default();
    let mut inbox = Inbox::resuming(cfg.slot.resumed_state_stamp_ns);
    let mut integrate_ns = 0u64;
    // Tick 0 is the common epoch: every process has had the start-up time to open
    // its services by then.
    let mut ticker = timing.ticker("plant-proc");
    book.lateness_ns = ticker.wait(0);
    for k in cfg.slot.start_sequence..=cfg.slot.periods {
        let t0 = monotonic_ns();
        let mut s = state_sample(plant, k, last);
        book.stamp(&mut s, &mut inbox);
        s.publish_stamp_ns = monotonic_ns();
        state_tx.send(s);
        inbox.published(&s);
        // Integrating the last period plus building and sending this state.
        let compute = integrate_ns + (monotonic_ns() - t0);
        beat_tx.stepped(k, compute, book.lateness_ns, k == cfg.slot.periods);
        book.requests(request_rx);
        // A SIGTERM (the supervisor's ladder, or its death) is a stop.
        book.stop |= termination_requested(n);
        if k == cfg.slot.periods || book.stop {
            break;
        }
        // Command k: waited for in lockstep, otherwise whatever arrived by tick k+1.
        let tick = ticker.deadline_ns(k + 1);
        if timing.schedule == Schedule::Lockstep {
            if let Err(code) = inbox.wait_lockstep(
                command_rx,
                k,
                || {
                    // Waiting on a peer is not being hung: keep the heartbeat, and let a
                    // restarted controller see this state.
                    state_tx.refresh();
                    beat_tx.waiting(k);
                    termination_requested(n)
                },
                timing,
            ) {
                return code;
            }
        } else {
            inbox.wait_until(command_rx, k, tick, timing.wait_mode());
        }
        book.lateness_ns = ticker.wait(k + 1);
        book.settle(&mut inbox);
        let t1 = monotonic_ns();
        last = run_period(plant, book.rudder_rad(), cfg.steps_per_period);
        integrate_ns = monotonic_ns() - t1;
    }
    book.exit_code()
}
