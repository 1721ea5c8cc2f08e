//! Starting the loop: the process binaries (built first when the supervisor was
//! started by `cargo run`), the run's services, the processes themselves with
//! their command lines, and a restarted process's configuration rebuilt from the
//! samples.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

use anyhow::{bail, Context};
use control_proc::ControllerKind;
use ipc_types::{
    service, Heartbeat, ObserverEstimate, PilotCommand, PilotEvent, RouteOffer, RudderCommand,
    ShipState, SupervisorRequest,
};
use plant_proc::process::{BridgeProcessConfig, PlantProcessConfig, PlantSlot};
use rt_shell::ipc::{
    create_topic, IpcNode, TopicLimits, TopicOwner, SUBSCRIBER_BUFFER, WATCHER_BUFFER,
};
use rt_shell::{monotonic_ns, Schedule};
use scenario::file::PlantSource;
use scenario::Scenario;

use crate::run::ledger::Samples;
use crate::run::process::{PerProcess, Process};

/// A prefix unique to this run, so parallel and crashed runs never share services:
/// `hm<supervisor pid>x<12 clock digits>_`, a form the sweep of dead runs
/// (`run::sweep`) reads back.
pub fn unique_prefix() -> String {
    format!(
        "hm{}x{:012}_",
        std::process::id(),
        monotonic_ns() % 1_000_000_000_000
    )
}

/// The folder of the process binaries: `--bin-dir`, or the supervisor's own
/// folder (after building them, when cargo started the supervisor).
pub fn binaries(bin_dir: Option<&Path>) -> anyhow::Result<PerProcess<PathBuf>> {
    let dir = match bin_dir {
        Some(d) => d.to_path_buf(),
        None => {
            let exe = std::env::current_exe().context("finding the supervisor's own path")?;
            let dir = exe.parent().map(Path::to_path_buf).unwrap_or_default();
            build_siblings_if_run_by_cargo(&dir)?;
            dir
        }
    };
    let paths = PerProcess(Process::ALL.map(|p| dir.join(p.binary())));
    for (_, b) in paths.iter() {
        if b.is_file() {
            continue;
        }
        if bin_dir.is_some() {
            bail!(
                "{} not found: --bin-dir {} must hold plant-proc, control-proc and observer-proc",
                b.display(),
                dir.display()
            );
        }
        bail!(
            "{} not found next to the supervisor: the three process binaries must sit beside it. \
             In a checkout: cargo build --release --workspace (cargo run builds them itself); \
             installed: scripts/install puts all four in one folder; or give --bin-dir DIR",
            b.display()
        );
    }
    Ok(paths)
}

/// When started by `cargo run -p supervisor`, cargo built only the supervisor; build
/// the process binaries too, with the same profile, so they exist and are current.
/// (`cargo run` replaces itself with the program on Unix, so its lock is free.)
/// Nothing happens when the supervisor was not started by cargo.
fn build_siblings_if_run_by_cargo(bin_dir: &Path) -> anyhow::Result<()> {
    let (Ok(cargo), Ok(manifest)) = (std::env::var("CARGO"), std::env::var("CARGO_MANIFEST_DIR"))
    else {
        return Ok(());
    };
    let workspace = Path::new(&manifest).join("../Cargo.toml");
    if !workspace.is_file() {
        return Ok(());
    }
    let profile = bin_dir
        .file_name()
        .and_then(|n| n.to_str())
        .unwrap_or("debug");
    let mut cmd = Command::new(cargo);
    cmd.arg("build").arg("--manifest-path").arg(&workspace);
    match profile {
        "debug" => {}
        "release" => {
            cmd.arg("--release");
        }
        other => {
            cmd.arg("--profile").arg(other);
        }
    }
    let names: Vec<&str> = Process::ALL.iter().map(|p| p.binary()).collect();
    // The supervisor in the selection too: the same packages as the build that
    // made it, so cargo finds every shared crate built with the same features and
    // only links the three binaries.
    cmd.arg("-p").arg("supervisor");
    for b in &names {
        cmd.arg("-p").arg(b);
    }
    eprintln!(
        "supervisor: building the process binaries ({})",
        names.join(", ")
    );
    let status = cmd
        .stdin(Stdio::null())
        .status()
        .context("running cargo build for the process binaries")?;
    if !status.success() {
        bail!("cargo build of {} failed", names.join(", "));
    }
    Ok(())
}

/// States a process that joins the run receives at once.
pub const STATE_HISTORY: usize = 4;

/// Local clients that may command the pilot at once (`supervisor pilot`, the
/// bridge's `ACK` input, a watch).
const PILOT_CLIENTS: usize = 6;

/// Creates every service of the run, one publisher each (a second process cannot
/// publish states or commands), before any process starts. Dropping the owners
/// removes the services.
pub fn create_services(node: &IpcNode) -> anyhow::Result<Vec<TopicOwner>> {
    // Three more subscribers than the loop and the supervisor use, kept for
    // `supervisor watch` and `supervisor nmea-server` (a restarting process may
    // hold a second port briefly).
    let data = TopicLimits {
        max_publishers: 1,
        max_subscribers: 7,
        history: 1,
        subscriber_buffer: WATCHER_BUFFER,
    };
    // A restarted observer needs the state its first command answers. In lockstep
    // the plant has published the next state by then (that command's answer does
    // not wait for the observer), so one sample of history held only the next one
    // and the observer waited for ever (4 runs in 12 under load); the loop is at
    // most two states ahead of the observer, four leave a margin.
    let states = TopicLimits {
        history: STATE_HISTORY,
        ..data
    };
    let heartbeat = TopicLimits {
        max_publishers: Process::ALL.len(),
        max_subscribers: 2,
        history: 0,
        subscriber_buffer: WATCHER_BUFFER,
    };
    let requests = TopicLimits {
        max_publishers: 1,
        max_subscribers: 4,
        history: 0,
        subscriber_buffer: WATCHER_BUFFER,
    };
    // A few samples a run: the loop's buffer, not the watchers' (every
    // publisher's shared memory grows with it).
    let pilot_commands = TopicLimits {
        max_publishers: PILOT_CLIENTS,
        max_subscribers: 3,
        history: 0,
        subscriber_buffer: SUBSCRIBER_BUFFER,
    };
    let pilot_events = TopicLimits {
        max_publishers: 2,
        max_subscribers: PILOT_CLIENTS + 2,
        history: 0,
        subscriber_buffer: SUBSCRIBER_BUFFER,
    };
    Ok(vec![
        create_topic::<ShipState>(node, service::SHIP_STATE, states)?,
        create_topic::<RudderCommand>(node, service::RUDDER_COMMAND, data)?,
        create_topic::<ObserverEstimate>(node, service::OBSERVER_ESTIMATE, data)?,
        create_topic::<Heartbeat>(node, service::HEARTBEAT, heartbeat)?,
        create_topic::<SupervisorRequest>(node, service::SUPERVISOR, requests)?,
        // Any local client may command the pilot; a restarted controller must
        // not take an old command again, so nothing is kept for it.
        create_topic::<PilotCommand>(node, service::PILOT_COMMAND, pilot_commands)?,
        create_topic::<PilotEvent>(node, service::PILOT_EVENT, pilot_events)?,
        create_topic::<RouteOffer>(node, service::ROUTE_OFFER, pilot_events)?,
    ])
}

/// Real-time privileges to ask each process for.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Privileges {
    /// SCHED_FIFO priority.
    pub fifo_priority: Option<u8>,
    /// Pin each process to its CPU ([`Process::cpu`]).
    pub pin: bool,
    /// mlockall.
    pub mlockall: bool,
    /// Hold /dev/cpu_dma_latency at 0.
    pub dma_latency_zero: bool,
    /// Timer slack (ns).
    pub timer_slack_ns: Option<u64>,
}

/// How every process of the run is started.
pub struct Launcher {
    /// The binaries.
    pub binaries: PerProcess<PathBuf>,
    /// The run's iceoryx2 prefix.
    pub prefix: String,
    /// The schedule.
    pub schedule: Schedule,
    /// Wall-clock period (ns).
    pub period_ns: u64,
    /// Monotonic time of tick 0 (ns).
    pub epoch_ns: u64,
    /// Privileges asked for.
    pub privileges: Privileges,
    /// How the receivers wait.
    pub wait: scenario::file::WaitChoice,
    /// Hybrid wait's spin (us).
    pub spin_us: u64,
    /// How each loop keeps its period.
    pub tick: scenario::file::TickChoice,
    /// The simulated plant or the sensor bridge in the plant's place.
    pub plant_source: PlantSource,
    /// Where the processes' stderr goes (inherited when `None`).
    pub voices: Option<crate::run::voices::Voices>,
}

impl Launcher {
    /// Starts `cmd` for the process called `name`, its stderr to the voices.
    pub(super) fn start(
        &self,
        mut cmd: Command,
        name: &'static str,
        what: &Path,
    ) -> anyhow::Result<Child> {
        // Own process group: a terminal's Ctrl-C reaches the supervisor only, which
        // then stops the children by its ladder.
        std::os::unix::process::CommandExt::process_group(&mut cmd, 0);
        cmd.stdin(Stdio::null()).stdout(Stdio::null());
        cmd.stderr(match self.voices {
            Some(_) => Stdio::piped(),
            None => Stdio::inherit(),
        });
        let mut child = cmd
            .spawn()
            .with_context(|| format!("starting {} ({name})", what.display()))?;
        if let (Some(v), Some(pipe)) = (&self.voices, child.stderr.take()) {
            v.follow(name, pipe);
        }
        Ok(child)
    }

    /// Starts process `p` with configuration file `config`.
    pub fn spawn(&self, p: Process, config: &Path) -> anyhow::Result<Child> {
        let offset_ns = if self.schedule == Schedule::Time {
            p.time_slot() * self.period_ns / Process::ALL.len() as u64
        } else {
            0
        };
        let mut cmd = Command::new(&self.binaries[p]);
        cmd.args(p.subcommand());
        if p == Process::Plant && self.plant_source == PlantSource::Bridge {
            cmd.arg("--bridge");
        }
        cmd.arg("--prefix")
            .arg(&self.prefix)
            .arg("--config")
            .arg(config);
        cmd.arg("--schedule")
            .arg(format!("{:?}", self.schedule).to_lowercase());
        cmd.arg("--period-ns").arg(self.period_ns.to_string());
        cmd.arg("--epoch-ns").arg(self.epoch_ns.to_string());
        cmd.arg("--offset-ns").arg(offset_ns.to_string());
        cmd.arg("--wait").arg(self.wait.name());
        cmd.arg("--spin-us").arg(self.spin_us.to_string());
        cmd.arg("--tick").arg(self.tick.name());
        let r = self.privileges;
        if let Some(prio) = r.fifo_priority {
            cmd.arg("--fifo-priority").arg(prio.to_string());
        }
        if r.pin {
            cmd.arg("--cpu").arg(p.cpu().to_string());
        }
        if r.mlockall {
            cmd.arg("--mlockall");
        }
        if r.dma_latency_zero {
            cmd.arg("--dma-latency-zero");
        }
        if let Some(ns) = r.timer_slack_ns {
            cmd.arg("--timer-slack-ns").arg(ns.to_string());
        }
        self.start(cmd, p.name(), &self.binaries[p])
    }
}

/// One running (or ended) process.
#[derive(Debug, Default)]
pub struct Slot {
    /// The child, once started.
    pub child: Option<Child>,
    /// Its exit code, once it has exited (-1: killed by a signal).
    pub code: Option<i32>,
}

/// The loop's processes.
#[derive(Debug, Default)]
pub struct Children(pub PerProcess<Slot>);

impl Children {
    /// The processes that exited since the last call, with their codes.
    pub fn poll(&mut self) -> Vec<(Process, i32)> {
        let mut ended = Vec::new();
        for (p, slot) in self.0.iter_mut() {
            if let (Some(child), None) = (&mut slot.child, slot.code) {
                if let Ok(Some(status)) = child.try_wait() {
                    let c = exit_code_of(status);
                    slot.code = Some(c);
                    ended.push((p, c));
                }
            }
        }
        ended
    }

    /// Whether `p` is still running.
    pub fn running(&self, p: Process) -> bool {
        self.0[p].child.is_some() && self.0[p].code.is_none()
    }

    /// Whether every process has exited.
    pub fn all_exited(&self) -> bool {
        Process::ALL.iter().all(|p| !self.running(*p))
    }

    /// Sends `sig` to every process still running.
    pub fn signal(&self, sig: nix::sys::signal::Signal) {
        for (_, slot) in self.0.iter() {
            if let (Some(child), None) = (&slot.child, slot.code) {
                let pid = nix::unistd::Pid::from_raw(child.id() as i32);
                let _ = nix::sys::signal::kill(pid, sig);
            }
        }
    }

    /// Kills `p` if it still runs and waits for it.
    pub fn kill(&mut self, p: Process) {
        let slot = &mut self.0[p];
        if let (Some(child), None) = (&mut slot.child, slot.code) {
            let _ = child.kill();
            slot.code = Some(child.wait().map_or(128 + 9, exit_code_of));
        }
    }

    /// The exit codes so far.
    pub fn exit_codes(&self) -> PerProcess<Option<i32>> {
        PerProcess(self.0 .0.each_ref().map(|s| s.code))
    }
}

/// A child's exit code; a killed child gets 128 + its signal, as shells report it.
fn exit_code_of(status: std::process::ExitStatus) -> i32 {
    use std::os::unix::process::ExitStatusExt;
    status
        .code()
        .unwrap_or_else(|| 128 + status.signal().unwrap_or(0))
}

/// What a process's configuration is made from.
pub struct ConfigSource<'a> {
    /// The scenario.
    pub scenario: &'a Scenario,
    /// The controller.
    pub controller: ControllerKind,
    /// Periods in the run.
    pub periods: u64,
    /// What the plant does on its own when commands stop coming.
    pub command_age: plant_proc::process::CommandAgeLimit,
}

impl ConfigSource<'_> {
    /// The configuration of `p` for a fresh start, as TOML.
    pub fn fresh(&self, p: Process) -> anyhow::Result<String> {
        let s = self.scenario;
        Ok(match p {
            Process::Plant => {
                let slot = PlantSlot::fresh(self.periods, self.command_age);
                match s.bridge_config(self.periods) {
                    Some(b) => toml::to_string(&BridgeProcessConfig { slot, ..b })?,
                    None => toml::to_string(&PlantProcessConfig {
                        slot,
                        ..s.plant_config(self.periods)
                    })?,
                }
            }
            Process::Controller => {
                toml::to_string(&s.controller_config(self.controller, self.periods))?
            }
            Process::Observer => toml::to_string(&s.observer_config(self.periods))?,
        })
    }

    /// The configuration of `p` resuming from the last samples it and its peers
    /// published, as TOML; a plant keeps `safe_rudder_rad`, the safe state in force.
    pub fn resume(
        &self,
        p: Process,
        samples: &Samples,
        safe_rudder_rad: Option<f64>,
    ) -> anyhow::Result<String> {
        let s = self.scenario;
        Ok(match p {
            Process::Plant if s.bridge.is_some() => {
                // A restarted bridge picks up the sensors where they are now; it
                // continues the sequence and the order in force.
                let mut cfg = s.bridge_config(self.periods).context("bridge settings")?;
                if let Some(c) = samples.commands.values().next_back() {
                    cfg.initial_order_rad = c.command_rad;
                }
                cfg.slot = PlantSlot::fresh(self.periods, self.command_age)
                    .resuming(samples.states.values().next_back(), safe_rudder_rad);
                toml::to_string(&cfg)?
            }
            Process::Plant => {
                let mut cfg = s.plant_config(self.periods);
                let last = samples.states.values().next_back();
                if let Some(st) = last {
                    cfg.initial = plant_proc::process::state_from_sample(st);
                }
                cfg.slot = PlantSlot::fresh(self.periods, self.command_age)
                    .resuming(last, safe_rudder_rad);
                toml::to_string(&cfg)?
            }
            Process::Controller => {
                let mut cfg = s.controller_config(self.controller, self.periods);
                let last = samples.commands.values().next_back();
                if let Some((c, st)) =
                    last.and_then(|c| Some((c, samples.states.get(&c.state_sequence)?)))
                {
                    cfg.resume = Some(control_proc::process::ControllerProcessConfig::state_after(
                        st, c,
                    ));
                    cfg.start_sequence = c.state_sequence + 1;
                    // The pilot goes on as it was: its mode, its events'
                    // numbering, the route the operator accepted.
                    cfg.resume_pilot_mode =
                        control_proc::pilot_wire::mode_of(c.pilot_mode, c.set_heading_rad);
                    cfg.resume_pilot_events = c.pilot_events;
                    cfg.resume_route = samples
                        .routes
                        .get(&c.route)
                        .map(control_proc::process::ResumedRoute::of);
                    cfg.resume_route_id = c.route;
                }
                if let Some(e) = samples.last_estimate {
                    cfg.initial_delta_hat = e.delta_hat;
                }
                toml::to_string(&cfg)?
            }
            Process::Observer => {
                let mut cfg = s.observer_config(self.periods);
                if let Some(e) = samples.last_estimate {
                    if let Some(st) = samples.states.get(&e.command_sequence) {
                        cfg.resume = Some(observer_proc::process::state_after(&e, st));
                        cfg.start_sequence = e.command_sequence + 1;
                        cfg.first_state_rudder_rad = samples
                            .states
                            .get(&cfg.start_sequence)
                            .map(|s| s.rudder_rad);
                    }
                }
                toml::to_string(&cfg)?
            }
        })
    }
}
