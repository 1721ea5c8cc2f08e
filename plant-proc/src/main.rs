//! plant-proc: the ship as a fixed-rate process. Publishes state k at tick k,
//! applies command k over period k (held, and counted as a deadline miss, if it has
//! not arrived by tick k+1; waited for in lockstep), heartbeats every tick.
//! Also: `plant-proc check --ship FILE` validates a ship file.

use std::path::PathBuf;
use std::time::Duration;

use clap::{Parser, Subcommand};
use ipc_types::{
    exit_code, process_id, request, service, state_flags, RudderCommand, ShipState,
    SupervisorRequest,
};
use plant_proc::process::{run_period, state_sample, PeriodOutcome, PlantProcessConfig};
use plant_proc::Plant;
use plant_proc::{MmgModel, Ship};
use rt_shell::ipc::{termination_requested, Heartbeats, IpcNode, Receiver, Sender, WaitMode};
use rt_shell::{
    monotonic_ns, sleep_until_ns, CommonArgs, Schedule, ShellSpec, StartupError, TimingArgs,
};

const SPEC: ShellSpec = ShellSpec {
    program: "plant-proc",
    node: "plant",
    heartbeat_id: process_id::PLANT,
};

struct Links {
    state_tx: Sender<ShipState>,
    command_rx: Receiver<RudderCommand>,
    req_rx: Receiver<SupervisorRequest>,
}

#[derive(Parser)]
#[command(version, about = "helmsman plant process")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run as the plant of a loop (started by `supervisor run`).
    Run {
        #[command(flatten)]
        common: CommonArgs,
        #[command(flatten)]
        timing: TimingArgs,
    },
    /// Validate a ship file and print its calm-water equilibrium.
    Check {
        /// Ship description (TOML).
        #[arg(long)]
        ship: PathBuf,
        /// Rudder variant (default: the `[rudder]` table).
        #[arg(long)]
        rudder_variant: Option<String>,
        /// Approach speed (m/s); default: the ship's design speed.
        #[arg(long)]
        speed_mps: Option<f64>,
        /// Also print the straight-running speed at these revolutions (rpm).
        #[arg(long)]
        rpm: Option<f64>,
    },
}

fn main() {
    match Cli::parse().command {
        Command::Check {
            ship,
            rudder_variant,
            speed_mps,
            rpm,
        } => std::process::exit(check(&ship, rudder_variant.as_deref(), speed_mps, rpm)),
        Command::Run { common, timing } => rt_shell::exit_with(SPEC.program, run(&common, &timing)),
    }
}

fn check(
    path: &std::path::Path,
    variant: Option<&str>,
    speed: Option<f64>,
    rpm: Option<f64>,
) -> i32 {
    let ship = match Ship::load(path, &[], variant) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return exit_code::CONFIG;
        }
    };
    let speed = speed.unwrap_or(ship.design_speed_mps());
    let name = ship.name.clone();
    let model = MmgModel::new(ship, 0.1);
    println!(
        "{name}: straight running at {speed:.3} m/s needs {:.2} rpm",
        model.equilibrium_rps(speed) * 60.0
    );
    if let Some(rpm) = rpm {
        let at = model.equilibrium_speed_mps(rpm / 60.0);
        println!(
            "{name}: at {rpm} rpm it runs straight at {at:.3} m/s ({:.2} kn)",
            at / 0.514444
        );
    }
    exit_code::OK
}

fn run(common: &CommonArgs, timing: &TimingArgs) -> Result<i32, StartupError> {
    let shell = rt_shell::start(
        &SPEC,
        common,
        |cfg: &PlantProcessConfig, path| cfg.build(path),
        |n| {
            Ok(Links {
                state_tx: Sender::open(n, service::SHIP_STATE)?,
                command_rx: Receiver::open(n, service::RUDDER_COMMAND)?,
                req_rx: Receiver::open(n, service::SUPERVISOR)?,
            })
        },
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
        req_rx,
    } = links;
    let mut held_rad = cfg.initial.rudder_rad;
    let (mut last, mut misses, mut latency_ns, mut held) =
        (PeriodOutcome::default(), 0u64, 0u64, false);
    let mut inbox = Inbox::default();
    let mut stop = false;
    // A safe state ordered by the supervisor: the rudder angle to command from then on.
    let mut safe: Option<f64> = None;
    let mut integrate_ns = 0u64;
    // Tick 0 is the common epoch: every process has had the start-up time to open
    // its services by then.
    let mut lateness_ns = sleep_until_ns(timing.epoch_ns);
    for k in cfg.start_sequence..=cfg.periods {
        let t0 = monotonic_ns();
        let mut s = state_sample(plant, k, last);
        if held {
            s.flags |= state_flags::COMMAND_HELD;
        }
        if safe.is_some() {
            s.flags |= state_flags::SAFE_STATE;
        }
        s.deadline_misses = misses;
        s.command_latency_ns = latency_ns;
        s.wake_lateness_ns = lateness_ns;
        if let Some((seq, latency)) = inbox.late.take() {
            s.late_command_sequence = seq;
            s.late_command_latency_ns = latency;
        }
        s.publish_stamp_ns = monotonic_ns();
        state_tx.send(s);
        // Integrating the last period plus building and sending this state.
        let compute = integrate_ns + (monotonic_ns() - t0);
        beat_tx.stepped(k, compute, lateness_ns, k == cfg.periods);
        req_rx.drain(|r| match r.request {
            request::STOP => stop = true,
            request::SAFE_MIDSHIPS => safe = Some(0.0),
            request::SAFE_HOLD => safe = Some(safe.unwrap_or(held_rad)),
            _ => {}
        });
        if k == cfg.periods || stop || termination_requested(n) {
            break;
        }
        // Command k: waited for in lockstep, otherwise whatever arrived by tick k+1.
        let tick = timing.epoch_ns + (k + 1) * timing.period_ns;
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
        lateness_ns = sleep_until_ns(tick);
        match inbox.pending.take() {
            Some((c, at)) => {
                held_rad = c.command_rad;
                latency_ns = at.saturating_sub(c.state_stamp_ns);
                held = false;
            }
            None => {
                misses += 1;
                latency_ns = 0;
                held = true;
            }
        }
        let t1 = monotonic_ns();
        last = run_period(plant, safe.unwrap_or(held_rad), cfg.steps_per_period);
        integrate_ns = monotonic_ns() - t1;
    }
    if stop {
        exit_code::STOPPED
    } else {
        exit_code::OK
    }
}

/// The commands the plant has received for the current period.
#[derive(Default)]
struct Inbox {
    /// Command k and its arrival (ns).
    pending: Option<(RudderCommand, u64)>,
    /// A command for an earlier state that came after its deadline: its sequence
    /// and latency (ns), reported with the next state so the missed period has its
    /// true value in the loop histogram.
    late: Option<(u64, u64)>,
}

impl Inbox {
    fn take(&mut self, rx: &Receiver<RudderCommand>, k: u64) {
        rx.drain(|c| {
            let at = monotonic_ns();
            if c.state_sequence == k {
                self.pending = Some((c, at));
            } else if c.state_sequence < k {
                self.late = Some((c.state_sequence, at.saturating_sub(c.state_stamp_ns)));
            }
        });
    }

    /// Waits on the command's event until the next tick, so its arrival is stamped
    /// when it arrives; the tick itself is kept by the absolute sleep after.
    fn wait_until(&mut self, rx: &Receiver<RudderCommand>, k: u64, tick_ns: u64, mode: WaitMode) {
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
    fn wait_lockstep(
        &mut self,
        rx: &Receiver<RudderCommand>,
        k: u64,
        mut waiting: impl FnMut() -> bool,
        timing: &TimingArgs,
    ) -> Result<(), i32> {
        let since = monotonic_ns();
        loop {
            self.take(rx, k);
            if self.pending.is_some() {
                return Ok(());
            }
            let interrupted = waiting();
            if interrupted || monotonic_ns() - since > timing.peer_timeout_ms * 1_000_000 {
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
