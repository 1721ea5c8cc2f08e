//! `supervisor run`: the full loop as real processes over iceoryx2. Creates every
//! service (one publisher each), spawns plant, controller and observer (found next
//! to its own executable), watches them, records latencies, acts on faults by
//! policy, stops them with a ladder, and writes the run's files.

use std::collections::BTreeMap;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::{bail, Context};
use ipc_types::{
    command_flags, request, rt_flags, service, state_flags, Heartbeat, ObserverEstimate,
    RudderCommand, ShipState, SupervisorRequest, LAYOUT_VERSION,
};
use rt_shell::ipc::{create_topic, node, termination_requested, Endpoints, Link, TopicLimits};
use rt_shell::{monotonic_ns, Schedule};
use serde::Serialize;

use crate::latency::{self, Recorder};
use crate::scenario::Scenario;
use crate::simulate::{assemble_row, Row};

/// What to do about a fault.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Policy {
    /// Write it to events.jsonl and carry on.
    Record,
    /// Safe state: the plant puts the rudder midships and ignores commands; the loop goes on.
    SafeMidships,
    /// Safe state: the plant holds the last command it had and ignores new ones.
    SafeHold,
    /// Stop the loop.
    Stop,
}

impl Policy {
    fn action(self) -> &'static str {
        match self {
            Policy::Record => "record",
            Policy::SafeMidships => "safe-midships",
            Policy::SafeHold => "safe-hold",
            Policy::Stop => "stop",
        }
    }

    fn request(self) -> Option<u32> {
        match self {
            Policy::SafeMidships => Some(request::SAFE_MIDSHIPS),
            Policy::SafeHold => Some(request::SAFE_HOLD),
            _ => None,
        }
    }
}

/// Options of a run (also its command-line arguments).
#[derive(Debug, Clone, clap::Args)]
pub struct RunOptions {
    /// Scenario file.
    #[arg(long, default_value = "scenarios/paper-retuned.toml")]
    pub scenario: PathBuf,
    /// Output folder.
    #[arg(long, default_value = "out/run")]
    pub out: PathBuf,
    /// Schedule: event-triggered, time-triggered, or lockstep (= `simulate`).
    #[arg(long, value_enum, default_value_t = Schedule::Event)]
    pub schedule: Schedule,
    /// Wall-clock period (ms); default: the control period / --realtime-factor.
    #[arg(long)]
    pub period_ms: Option<f64>,
    /// Ship seconds per wall second.
    #[arg(long, default_value_t = 50.0)]
    pub realtime_factor: f64,
    /// Ship time to run (s); default: the scenario's duration.
    #[arg(long)]
    pub duration_s: Option<f64>,
    /// Controller; default: the scenario's `controller`.
    #[arg(long, value_enum)]
    pub controller: Option<crate::offline::ControllerChoice>,
    /// Ask for SCHED_FIFO, core pinning, mlockall and /dev/cpu_dma_latency = 0.
    #[arg(long)]
    pub rt: bool,
    /// A process silent for this long is hung (ms).
    #[arg(long, default_value_t = 2000)]
    pub heartbeat_timeout_ms: u64,
    /// Rudder demand beyond the limit for longer than this is a fault (ship s).
    #[arg(long, default_value_t = 120.0)]
    pub saturation_fault_s: f64,
    /// What to do on a deadline miss.
    #[arg(long, value_enum, default_value_t = Policy::Record)]
    pub on_deadline_miss: Policy,
    /// What to do on a saturation fault.
    #[arg(long, value_enum, default_value_t = Policy::Record)]
    pub on_saturation: Policy,
    /// Restart a dead or hung process up to this many times in a run (0 = stop the
    /// loop instead). The restarted process resumes from the state in the samples.
    #[arg(long, default_value_t = 0)]
    pub max_restarts: u32,
    /// Start-up time before tick 0 (ms).
    #[arg(long, default_value_t = 500)]
    pub startup_ms: u64,
    /// Folder with plant-proc, control-proc, observer-proc (default: next to this program).
    #[arg(long)]
    pub bin_dir: Option<PathBuf>,
    /// Print the live status line (set when stderr is a terminal).
    #[arg(skip)]
    pub live_status: bool,
    /// Override a scenario value (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
    /// iceoryx2 prefix (default: fresh per run; tests set it to find the run).
    #[arg(long, hide = true)]
    pub prefix: Option<String>,
}

/// One fault or action, stamped.
#[derive(Debug, Clone, Serialize)]
pub struct Event {
    /// Wall time since the run began (s).
    pub wall_s: f64,
    /// Ship time (s), if known.
    pub ship_s: Option<f64>,
    /// `deadline_miss`, `saturation_fault`, `hung`, `died`, `interrupted`, `stop_request`, `sigterm`, `sigkill`, `exit`.
    pub kind: &'static str,
    /// Which process, if any.
    pub process: Option<&'static str>,
    /// Details.
    pub detail: String,
    /// What the supervisor did.
    pub action: &'static str,
}

/// The run's summary (`summary.json`).
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// Scenario file.
    pub scenario: PathBuf,
    /// SHA-256 of scenario and ship.
    pub scenario_hash: String,
    /// Controller.
    pub controller: &'static str,
    /// Schedule.
    pub schedule: Schedule,
    /// Wall-clock period (ms).
    pub period_ms: f64,
    /// Control period in ship time (s).
    pub control_period_s: f64,
    /// Ship seconds per wall second.
    pub realtime_factor: f64,
    /// Periods asked for.
    pub periods_planned: u64,
    /// Trajectory rows written.
    pub periods_completed: u64,
    /// Commands that had not arrived by the next tick.
    pub deadline_misses: u64,
    /// Number of fault events.
    pub faults: usize,
    /// Whether the run ended as planned.
    pub completed: bool,
    /// Wall time of the run (s).
    pub wall_s: f64,
    /// Latency percentiles (us).
    pub latency: BTreeMap<&'static str, latency::Percentiles>,
    /// Real-time privileges asked for, and in force per process.
    pub realtime: RealtimeSummary,
    /// Process exit codes.
    pub exit_codes: BTreeMap<&'static str, Option<i32>>,
    /// iceoryx2 prefix of the run.
    pub prefix: String,
}

/// Real-time privileges.
#[derive(Debug, Clone, Serialize)]
pub struct RealtimeSummary {
    /// `--rt` was given.
    pub requested: bool,
    /// Per process: which of fifo, pinned, mlockall, dma_latency_zero were in force.
    pub in_force: BTreeMap<&'static str, Vec<&'static str>>,
}

const NAMES: [&str; 3] = ["plant", "controller", "observer"];
const BINARIES: [&str; 3] = ["plant-proc", "control-proc", "observer-proc"];

fn rt_names(flags: u32) -> Vec<&'static str> {
    [
        (rt_flags::FIFO, "fifo"),
        (rt_flags::PINNED, "pinned"),
        (rt_flags::MLOCKALL, "mlockall"),
        (rt_flags::DMA_LATENCY_ZERO, "dma_latency_zero"),
    ]
    .iter()
    .filter(|(b, _)| flags & b != 0)
    .map(|(_, n)| *n)
    .collect()
}

/// When started by `cargo run -p supervisor`, cargo built only the supervisor; build
/// the three process binaries too, with the same profile, so they exist and are
/// current. (`cargo run` replaces itself with the program on Unix, so its lock is
/// free.) Nothing happens when the supervisor was not started by cargo.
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
    for b in BINARIES {
        cmd.arg("-p").arg(b);
    }
    eprintln!(
        "supervisor: building the process binaries ({})",
        BINARIES.join(", ")
    );
    let status = cmd
        .stdin(Stdio::null())
        .status()
        .context("running cargo build for the process binaries")?;
    if !status.success() {
        bail!("cargo build of {} failed", BINARIES.join(", "));
    }
    Ok(())
}

/// A prefix unique to this run, so parallel and crashed runs never share services.
pub fn unique_prefix() -> String {
    format!(
        "hm{}x{}",
        std::process::id(),
        monotonic_ns() % 1_000_000_000_000
    )
}

struct Children {
    procs: Vec<(&'static str, Child, Option<i32>)>,
}

impl Children {
    fn poll(&mut self) -> Vec<(&'static str, i32)> {
        let mut ended = Vec::new();
        for (name, child, code) in &mut self.procs {
            if code.is_none() {
                if let Ok(Some(status)) = child.try_wait() {
                    let c = status.code().unwrap_or(-1);
                    *code = Some(c);
                    ended.push((*name, c));
                }
            }
        }
        ended
    }

    fn all_exited(&self) -> bool {
        self.procs.iter().all(|(_, _, c)| c.is_some())
    }

    fn signal(&self, sig: nix::sys::signal::Signal) {
        for (_, child, code) in &self.procs {
            if code.is_none() {
                let _ = nix::sys::signal::kill(nix::unistd::Pid::from_raw(child.id() as i32), sig);
            }
        }
    }
}

/// The state of a run while it is watched.
struct Watch {
    started: Instant,
    events: Vec<Event>,
    /// States by sequence: those not yet in a row, and the last `KEEP_BEHIND_ROWS`
    /// before them (a restart resumes from them).
    states: BTreeMap<u64, ShipState>,
    /// Commands by the state sequence they answer, kept like `states`.
    commands: BTreeMap<u64, RudderCommand>,
    rows: Vec<Row>,
    next_row: u64,
    loop_latency: Recorder,
    hop_state: Recorder,
    hop_command: Recorder,
    compute_plant: Recorder,
    compute_controller: Recorder,
    compute_observer: Recorder,
    lateness: [Recorder; 3],
    last_beat: [Option<Instant>; 3],
    finished: [bool; 3],
    rt_in_force: [u32; 3],
    misses: u64,
    saturated_since: Option<f64>,
    saturation_reported: bool,
    last_interval: f64,
    in_force: Option<RudderCommand>,
    policy_stop: Option<&'static str>,
    safe_request: Option<u32>,
    safe_sent: bool,
    last_estimate: Option<ObserverEstimate>,
}

impl Watch {
    fn event(
        &mut self,
        kind: &'static str,
        process: Option<&'static str>,
        detail: String,
        action: &'static str,
    ) {
        let ship_s = self.states.values().next_back().map(|s| s.t_s);
        self.events.push(Event {
            wall_s: self.started.elapsed().as_secs_f64(),
            ship_s,
            kind,
            process,
            detail,
            action,
        });
    }

    /// Closes the current latency interval of every recorder.
    fn close_intervals(&mut self, now_s: f64) {
        let start = self.last_interval;
        for r in [
            &mut self.loop_latency,
            &mut self.hop_state,
            &mut self.hop_command,
            &mut self.compute_plant,
            &mut self.compute_controller,
            &mut self.compute_observer,
        ]
        .into_iter()
        .chain(self.lateness.iter_mut())
        {
            r.close_interval(start, now_s);
        }
        self.last_interval = now_s;
    }

    fn recorders(&self) -> Vec<&Recorder> {
        let mut v = vec![
            &self.loop_latency,
            &self.hop_state,
            &self.hop_command,
            &self.compute_plant,
            &self.compute_controller,
            &self.compute_observer,
        ];
        v.extend(self.lateness.iter());
        v
    }
}

/// Runs the loop; returns the summary (also written to `out/summary.json`).
pub fn run(opts: &RunOptions) -> anyhow::Result<Summary> {
    let scn = Scenario::load_with(&opts.scenario, &opts.overrides)?;
    let kind = match opts.controller.map(|c| c.kinds()) {
        None => scn.file.controller,
        Some(k) if k.len() == 1 => k[0],
        Some(_) => bail!("--controller all: the loop runs one controller"),
    };
    let duration = opts.duration_s.unwrap_or(scn.file.duration_s);
    anyhow::ensure!(
        duration > 0.0 && duration.is_finite(),
        "--duration-s {duration}: expected a positive number of seconds"
    );
    anyhow::ensure!(
        opts.realtime_factor > 0.0 && opts.realtime_factor.is_finite(),
        "--realtime-factor {}: expected > 0",
        opts.realtime_factor
    );
    let periods = scn.periods(duration);
    let control_period_s = scn.file.timing.control_period_s;
    let period_ms = opts
        .period_ms
        .unwrap_or(1e3 * control_period_s / opts.realtime_factor);
    anyhow::ensure!(
        (0.05..=10_000.0).contains(&period_ms),
        "--period-ms {period_ms}: expected 0.05 to 10000 ms"
    );
    let period_ns = (period_ms * 1e6).round() as u64;
    let realtime_factor = control_period_s * 1e3 / period_ms;

    let out = &opts.out;
    let cfg_dir = out.join("config");
    let lat_dir = out.join("latency");
    for d in [out, &cfg_dir, &lat_dir] {
        std::fs::create_dir_all(d).with_context(|| format!("creating {}", d.display()))?;
    }
    let write_cfg = |name: &str, text: String| -> anyhow::Result<PathBuf> {
        let p = cfg_dir.join(format!("{name}.toml"));
        std::fs::write(&p, text).with_context(|| format!("writing {}", p.display()))?;
        Ok(p)
    };
    let cfg_paths = [
        write_cfg("plant", toml::to_string(&scn.plant_config(periods))?)?,
        write_cfg(
            "controller",
            toml::to_string(&scn.controller_config(kind, periods))?,
        )?,
        write_cfg("observer", toml::to_string(&scn.observer_config(periods))?)?,
    ];
    let bin_dir = match &opts.bin_dir {
        Some(d) => d.clone(),
        None => std::env::current_exe()?
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default(),
    };
    if opts.bin_dir.is_none() {
        build_siblings_if_run_by_cargo(&bin_dir)?;
    }
    let binaries: Vec<PathBuf> = BINARIES.iter().map(|b| bin_dir.join(b)).collect();
    for b in &binaries {
        if !b.is_file() {
            bail!("{} not found next to the supervisor; build the process binaries: cargo build --release --workspace (or start the supervisor with cargo run, which builds them)", b.display());
        }
    }

    let prefix = opts.prefix.clone().unwrap_or_else(unique_prefix);
    let n = node(&prefix, "supervisor")?;
    let one = TopicLimits {
        max_publishers: 1,
        max_subscribers: 4,
        history: 1,
    };
    let owners = [
        create_topic::<ShipState>(&n, service::SHIP_STATE, one)?,
        create_topic::<RudderCommand>(&n, service::RUDDER_COMMAND, one)?,
        create_topic::<ObserverEstimate>(&n, service::OBSERVER_ESTIMATE, one)?,
        create_topic::<Heartbeat>(
            &n,
            service::HEARTBEAT,
            TopicLimits {
                max_publishers: 3,
                max_subscribers: 2,
                history: 0,
            },
        )?,
        create_topic::<SupervisorRequest>(
            &n,
            service::SUPERVISOR,
            TopicLimits {
                max_publishers: 1,
                max_subscribers: 4,
                history: 0,
            },
        )?,
    ];
    let state_rx = Link::<ShipState>::open(&n, service::SHIP_STATE, Endpoints::Receive)?;
    let cmd_rx = Link::<RudderCommand>::open(&n, service::RUDDER_COMMAND, Endpoints::Receive)?;
    let est_rx =
        Link::<ObserverEstimate>::open(&n, service::OBSERVER_ESTIMATE, Endpoints::Receive)?;
    let beat_rx = Link::<Heartbeat>::open(&n, service::HEARTBEAT, Endpoints::Receive)?;
    let req_tx = Link::<SupervisorRequest>::open(&n, service::SUPERVISOR, Endpoints::Send)?;

    let epoch_ns = monotonic_ns() + opts.startup_ms * 1_000_000;
    let spawn = |i: usize, config: &Path| -> anyhow::Result<Child> {
        let offset = if opts.schedule == Schedule::Time {
            i as u64 * period_ns / 3
        } else {
            0
        };
        let mut cmd = Command::new(&binaries[i]);
        if i == 0 {
            cmd.arg("run");
        }
        cmd.arg("--prefix").arg(&prefix).arg("--config").arg(config);
        cmd.arg("--schedule")
            .arg(format!("{:?}", opts.schedule).to_lowercase());
        cmd.arg("--period-ns")
            .arg(period_ns.to_string())
            .arg("--epoch-ns")
            .arg(epoch_ns.to_string())
            .arg("--offset-ns")
            .arg(offset.to_string());
        // --rt asks for everything; otherwise the scenario's [realtime] table.
        let r = scn.file.realtime;
        let fifo = if opts.rt { Some(50) } else { r.fifo_priority };
        if let Some(p) = fifo {
            cmd.arg("--fifo-priority").arg(p.to_string());
        }
        if opts.rt || r.pin {
            // Plant and controller share core 0, the observer core 1 (spec: a hop on
            // one core avoids waking a halted vCPU).
            cmd.arg("--cpu").arg(if i == 2 { "1" } else { "0" });
        }
        if opts.rt || r.mlockall {
            cmd.arg("--mlockall");
        }
        if opts.rt || r.dma_latency_zero {
            cmd.arg("--dma-latency-zero");
        }
        // Own process group: a terminal's Ctrl-C reaches the supervisor only, which
        // then stops the children by its ladder.
        std::os::unix::process::CommandExt::process_group(&mut cmd, 0);
        cmd.stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::inherit());
        cmd.spawn()
            .with_context(|| format!("starting {}", binaries[i].display()))
    };
    let mut children = Children { procs: Vec::new() };
    for (i, cfg) in cfg_paths.iter().enumerate() {
        children.procs.push((NAMES[i], spawn(i, cfg)?, None));
    }
    let mut restarts = 0u32;

    let mut w = Watch {
        started: Instant::now(),
        events: Vec::new(),
        states: BTreeMap::new(),
        commands: BTreeMap::new(),
        rows: Vec::with_capacity(periods as usize),
        next_row: 0,
        loop_latency: Recorder::new(
            "loop",
            "state publish at the plant to the command's arrival at the plant",
        ),
        hop_state: Recorder::new(
            "hop_state",
            "state publish to its receipt by the controller",
        ),
        hop_command: Recorder::new(
            "hop_command",
            "command publish to its receipt by the observer",
        ),
        compute_plant: Recorder::new(
            "compute_plant",
            "plant: integrating one period and publishing the state",
        ),
        compute_controller: Recorder::new("compute_controller", "controller: one control step"),
        compute_observer: Recorder::new("compute_observer", "observer: one FTDO update"),
        lateness: [
            Recorder::new(
                "wake_lateness_plant",
                "plant wake-up lateness against its absolute deadline",
            ),
            Recorder::new(
                "wake_lateness_controller",
                "controller wake-up lateness (time schedule only)",
            ),
            Recorder::new(
                "wake_lateness_observer",
                "observer wake-up lateness (time schedule only)",
            ),
        ],
        last_beat: [None; 3],
        finished: [false; 3],
        rt_in_force: [0; 3],
        misses: 0,
        saturated_since: None,
        saturation_reported: false,
        last_interval: 0.0,
        in_force: None,
        policy_stop: None,
        safe_request: None,
        safe_sent: false,
        last_estimate: None,
    };
    let surface = scn.control.surface;
    let design = scn.control.design_model;
    let heartbeat_timeout = Duration::from_millis(opts.heartbeat_timeout_ms);
    let grace_startup = Duration::from_millis(opts.startup_ms) + heartbeat_timeout;
    let mut stop_reason: Option<&'static str> = None;
    let mut last_status = Instant::now();
    let mut completed = false;

    loop {
        state_rx.wait(Duration::from_millis(2));
        drain(
            &mut w,
            &state_rx,
            &cmd_rx,
            &est_rx,
            &beat_rx,
            &surface,
            &design,
            control_period_s,
            opts,
        );
        let now_s = w.started.elapsed().as_secs_f64();
        if now_s - w.last_interval >= 1.0 {
            w.close_intervals(now_s);
        }
        // Dead and hung processes, handled together below.
        let mut faults: Vec<(usize, &'static str, String)> = Vec::new();
        for (name, code) in children.poll() {
            let i = NAMES.iter().position(|n| *n == name).unwrap_or(0);
            if code != 0 || !w.finished[i] {
                faults.push((
                    i,
                    "died",
                    format!("exited with code {code} before finishing its run"),
                ));
            } else {
                w.event("exit", Some(name), "finished its run".into(), "none");
            }
        }
        if w.finished.iter().all(|f| *f) && children.all_exited() {
            completed = true;
            break;
        }
        if termination_requested(&n) {
            w.event(
                "interrupted",
                None,
                "SIGINT or SIGTERM received by the supervisor".into(),
                "stop",
            );
            stop_reason.get_or_insert("interrupted");
        }
        if w.started.elapsed() > grace_startup {
            for i in 0..NAMES.len() {
                let stale = w.last_beat[i].is_none_or(|t| t.elapsed() > heartbeat_timeout);
                if stale && !w.finished[i] && children.procs[i].2.is_none() {
                    faults.push((
                        i,
                        "hung",
                        format!("no heartbeat for {} ms", opts.heartbeat_timeout_ms),
                    ));
                }
            }
        }
        for (i, fault, detail) in faults {
            let restart = restarts < opts.max_restarts;
            w.event(
                fault,
                Some(NAMES[i]),
                detail,
                if restart { "restart" } else { "stop" },
            );
            if restart {
                restarts += 1;
                restart_process(
                    &mut w,
                    &mut children,
                    i,
                    &n,
                    &scn,
                    kind,
                    periods,
                    &cfg_dir,
                    restarts,
                    &spawn,
                )?;
            } else {
                stop_reason.get_or_insert(fault);
            }
        }
        if w.saturation_reported && opts.on_saturation == Policy::Stop {
            stop_reason.get_or_insert("saturation_fault");
        }
        if let Some(reason) = w.policy_stop {
            stop_reason.get_or_insert(reason);
        }
        if let (Some(req), false) = (w.safe_request, w.safe_sent) {
            w.safe_sent = true;
            req_tx.send(SupervisorRequest {
                layout_version: LAYOUT_VERSION,
                request: req,
                stamp_ns: monotonic_ns(),
            });
            let what = if req == request::SAFE_MIDSHIPS {
                "rudder midships"
            } else {
                "hold the last command"
            };
            w.event(
                "safe_state",
                Some("plant"),
                format!("ordered the plant to {what}; commands are ignored from now on"),
                "request",
            );
        }
        if stop_reason.is_some() {
            break;
        }
        if opts.live_status && last_status.elapsed() > Duration::from_millis(250) {
            last_status = Instant::now();
            let t = w.states.values().next_back().map_or(0.0, |s| s.t_s);
            let p99 = w.loop_latency.total.value_at_quantile(0.99) as f64 / 1e3;
            eprint!("\r  t = {t:7.1} / {:.0} s ship time  {:5.1} %  misses {}  loop p99 {p99:8.1} us   ", duration, 100.0 * w.next_row as f64 / periods as f64, w.misses);
        }
    }
    if opts.live_status {
        eprintln!();
    }
    stop_ladder(&mut w, &mut children, &req_tx);
    drain(
        &mut w,
        &state_rx,
        &cmd_rx,
        &est_rx,
        &beat_rx,
        &surface,
        &design,
        control_period_s,
        opts,
    );
    assemble(&mut w, &surface, &design, true);
    w.close_intervals(w.started.elapsed().as_secs_f64());

    // Outputs.
    crate::offline::write_trajectory(&out.join("trajectory.csv"), &w.rows)
        .context("writing trajectory.csv")?;
    for r in w.recorders() {
        r.write_hgrm(&lat_dir)
            .with_context(|| format!("writing {}.hgrm", r.name))?;
    }
    latency::write_interval_log(&lat_dir.join("intervals.hlog"), &w.recorders())
        .context("writing intervals.hlog")?;
    let mut ev = std::io::BufWriter::new(
        std::fs::File::create(out.join("events.jsonl")).context("creating events.jsonl")?,
    );
    for e in &w.events {
        writeln!(ev, "{}", serde_json::to_string(e)?)?;
    }
    ev.flush()?;
    let mut lat = BTreeMap::new();
    for r in w.recorders() {
        lat.insert(r.name, r.percentiles());
    }
    let summary = Summary {
        scenario: opts.scenario.clone(),
        scenario_hash: scn.hash.clone(),
        controller: kind.name(),
        schedule: opts.schedule,
        period_ms,
        control_period_s,
        realtime_factor,
        periods_planned: periods,
        periods_completed: w.rows.len() as u64,
        deadline_misses: w.misses,
        faults: w
            .events
            .iter()
            .filter(|e| !matches!(e.kind, "exit" | "stop_request" | "sigterm" | "sigkill"))
            .count(),
        completed: completed && stop_reason.is_none() && w.rows.len() as u64 == periods,
        wall_s: w.started.elapsed().as_secs_f64(),
        latency: lat,
        realtime: RealtimeSummary {
            requested: opts.rt
                || scn.file.realtime.fifo_priority.is_some()
                || scn.file.realtime.pin
                || scn.file.realtime.mlockall
                || scn.file.realtime.dma_latency_zero,
            in_force: NAMES
                .iter()
                .enumerate()
                .map(|(i, n)| (*n, rt_names(w.rt_in_force[i])))
                .collect(),
        },
        exit_codes: children.procs.iter().map(|(n, _, c)| (*n, *c)).collect(),
        prefix: prefix.clone(),
    };
    std::fs::write(
        out.join("summary.json"),
        serde_json::to_string_pretty(&summary)?,
    )
    .context("writing summary.json")?;
    crate::figures::latency_png(
        &out.join("latency.png"),
        &w.loop_latency,
        period_ms,
        &format!(
            "{} schedule, {:.2} ms period",
            format!("{:?}", opts.schedule).to_lowercase(),
            period_ms
        ),
    )
    .map_err(|e| anyhow::anyhow!("writing latency.png: {e}"))?;
    drop((state_rx, cmd_rx, est_rx, beat_rx, req_tx));
    drop(owners);
    rt_shell::ipc::cleanup_dead_nodes(&n);
    drop(n);
    if children.all_exited() {
        if let Err(e) = rt_shell::ipc::remove_domain_segment(&prefix) {
            eprintln!("supervisor: warning: {e}");
        }
    }
    Ok(summary)
}

#[allow(clippy::too_many_arguments)]
fn drain(
    w: &mut Watch,
    state_rx: &Link<ShipState>,
    cmd_rx: &Link<RudderCommand>,
    est_rx: &Link<ObserverEstimate>,
    beat_rx: &Link<Heartbeat>,
    surface: &helm_math::SlidingSurface,
    design: &helm_math::NomotoModel,
    control_period_s: f64,
    opts: &RunOptions,
) {
    state_rx.drain(|s| {
        if s.sequence > 0 {
            if s.flags & state_flags::COMMAND_HELD == 0 {
                w.loop_latency.record(s.command_latency_ns);
            }
            w.lateness[0].record(s.wake_lateness_ns);
        }
        if s.deadline_misses > w.misses {
            let d = s.deadline_misses - w.misses;
            w.misses = s.deadline_misses;
            w.event(
                "deadline_miss",
                Some("plant"),
                format!(
                    "{d} command(s) missing at tick {}; last command held",
                    s.sequence
                ),
                opts.on_deadline_miss.action(),
            );
            if opts.on_deadline_miss == Policy::Stop {
                w.policy_stop = Some("deadline_miss");
            }
            w.safe_request = w.safe_request.or(opts.on_deadline_miss.request());
        }
        w.states.insert(s.sequence, s);
    });
    cmd_rx.drain(|c| {
        w.hop_state
            .record(c.state_received_ns.saturating_sub(c.state_stamp_ns));
        w.compute_controller.record(c.compute_ns);
        // Saturation fault: the demand beyond the limit for longer than allowed.
        if c.flags & command_flags::SATURATED != 0 {
            let t = c.state_sequence as f64 * control_period_s;
            let since = *w.saturated_since.get_or_insert(t);
            if t - since > opts.saturation_fault_s && !w.saturation_reported {
                w.saturation_reported = true;
                let action = opts.on_saturation.action();
                w.safe_request = w.safe_request.or(opts.on_saturation.request());
                w.events.push(Event {
                    wall_s: w.started.elapsed().as_secs_f64(),
                    ship_s: Some(t),
                    kind: "saturation_fault",
                    process: Some("controller"),
                    detail: format!(
                        "rudder demand beyond the limit for {:.1} s (limit {} s)",
                        t - since,
                        opts.saturation_fault_s
                    ),
                    action,
                });
            }
        } else {
            w.saturated_since = None;
            w.saturation_reported = false;
        }
        w.commands.insert(c.state_sequence, c);
    });
    est_rx.drain(|e| {
        w.last_estimate = Some(e);
        if let Some(c) = w.commands.get(&e.command_sequence) {
            w.hop_command
                .record(e.command_received_ns.saturating_sub(c.publish_stamp_ns));
        }
        w.compute_observer.record(e.compute_ns);
    });
    beat_rx.drain(|b| {
        let i = (b.process.clamp(1, 3) - 1) as usize;
        w.last_beat[i] = Some(Instant::now());
        w.rt_in_force[i] = b.rt_flags;
        if b.state == ipc_types::heartbeat_state::FINISHED {
            w.finished[i] = true;
        }
        let stepped = b.state != ipc_types::heartbeat_state::WAITING;
        if i == 0 && b.sequence > 0 && stepped {
            w.compute_plant.record(b.last_compute_ns);
        }
        if i > 0 && stepped && b.last_wake_lateness_ns > 0 {
            w.lateness[i].record(b.last_wake_lateness_ns);
        }
    });
    assemble(w, surface, design, false);
}

/// Turns received samples into rows. Row k needs state k, the command that answered
/// it and state k+1 (for the period's rate limit). A step without its own command
/// (a deadline miss, or a step the time schedule skipped) gets the command that was
/// in force, once a later command or the end of the run shows it will not come.
fn assemble(
    w: &mut Watch,
    surface: &helm_math::SlidingSurface,
    design: &helm_math::NomotoModel,
    finished: bool,
) {
    loop {
        let k = w.next_row;
        let (Some(s), Some(next)) = (w.states.get(&k), w.states.get(&(k + 1))) else {
            break;
        };
        let command = match w.commands.get(&k) {
            Some(c) => *c,
            None => {
                let later = w.commands.range(k + 1..).next().is_some();
                match w.in_force {
                    Some(c) if later || finished => c,
                    _ => break,
                }
            }
        };
        let row = assemble_row(
            s,
            &command,
            next.flags & state_flags::RUDDER_RATE_LIMITED != 0,
            surface,
            design,
        );
        w.rows.push(row);
        w.in_force = Some(command);
        w.next_row += 1;
    }
    // Samples behind the rows stay for a while: a restart resumes from them.
    let keep_from = w.next_row.saturating_sub(KEEP_BEHIND_ROWS);
    while w
        .states
        .first_key_value()
        .is_some_and(|(k, _)| *k < keep_from)
    {
        w.states.pop_first();
    }
    while w
        .commands
        .first_key_value()
        .is_some_and(|(k, _)| *k < keep_from)
    {
        w.commands.pop_first();
    }
}

/// Samples kept behind the last assembled row, for restarts.
const KEEP_BEHIND_ROWS: u64 = 256;

/// Restarts process `i` from the state in the last samples it and its peers
/// published (killing it first if it is hung).
#[allow(clippy::too_many_arguments)]
fn restart_process(
    w: &mut Watch,
    children: &mut Children,
    i: usize,
    node: &rt_shell::ipc::IpcNode,
    scn: &Scenario,
    kind: control_proc::ControllerKind,
    periods: u64,
    cfg_dir: &Path,
    attempt: u32,
    spawn: &dyn Fn(usize, &Path) -> anyhow::Result<Child>,
) -> anyhow::Result<()> {
    let (_, child, code) = &mut children.procs[i];
    if code.is_none() {
        let _ = child.kill();
        *code = child.wait().ok().and_then(|s| s.code()).or(Some(-9));
    }
    // The dead process still holds its publisher slot until its node is reclaimed.
    rt_shell::ipc::cleanup_dead_nodes(node);
    let text = match i {
        0 => {
            let mut cfg = scn.plant_config(periods);
            if let Some(s) = w.states.values().next_back() {
                cfg.initial = plant_proc::process::state_from_sample(s);
                cfg.start_sequence = s.sequence;
            }
            toml::to_string(&cfg)?
        }
        1 => {
            let mut cfg = scn.controller_config(kind, periods);
            if let Some(c) = w.commands.values().next_back().copied() {
                if let Some(s) = w.states.get(&c.state_sequence) {
                    cfg.resume = Some(control_proc::process::ControllerProcessConfig::state_after(
                        s, &c,
                    ));
                    cfg.start_sequence = c.state_sequence + 1;
                }
            }
            if let Some(e) = w.last_estimate {
                cfg.initial_delta_hat = e.delta_hat;
            }
            toml::to_string(&cfg)?
        }
        _ => {
            let mut cfg = scn.observer_config(periods);
            if let Some(e) = w.last_estimate {
                if let Some(s) = w.states.get(&e.command_sequence) {
                    cfg.resume = Some(observer_proc::process::state_after(&e, s));
                    cfg.start_sequence = e.command_sequence + 1;
                }
            }
            toml::to_string(&cfg)?
        }
    };
    let path = cfg_dir.join(format!("{}-restart{attempt}.toml", NAMES[i]));
    std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))?;
    children.procs[i] = (NAMES[i], spawn(i, &path)?, None);
    w.last_beat[i] = Some(Instant::now());
    w.event(
        "restart",
        Some(NAMES[i]),
        format!("restart {attempt} from {}", path.display()),
        "restarted",
    );
    Ok(())
}

/// Stop request, grace period, SIGTERM, SIGKILL.
fn stop_ladder(w: &mut Watch, children: &mut Children, req_tx: &Link<SupervisorRequest>) {
    let wait_for = |children: &mut Children, w: &mut Watch, limit: Duration| {
        let t = Instant::now();
        while !children.all_exited() && t.elapsed() < limit {
            for (name, code) in children.poll() {
                w.event(
                    "exit",
                    Some(name),
                    format!("exited with code {code}"),
                    "none",
                );
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        children.all_exited()
    };
    if children.all_exited() {
        return;
    }
    w.event(
        "stop_request",
        None,
        "asking every process to stop".into(),
        "request",
    );
    req_tx.send(SupervisorRequest {
        layout_version: LAYOUT_VERSION,
        request: request::STOP,
        stamp_ns: monotonic_ns(),
    });
    if wait_for(children, w, Duration::from_secs(2)) {
        return;
    }
    w.event("sigterm", None, "grace period over".into(), "SIGTERM");
    children.signal(nix::sys::signal::Signal::SIGTERM);
    if wait_for(children, w, Duration::from_secs(2)) {
        return;
    }
    w.event(
        "sigkill",
        None,
        "still running after SIGTERM".into(),
        "SIGKILL",
    );
    children.signal(nix::sys::signal::Signal::SIGKILL);
    wait_for(children, w, Duration::from_secs(2));
}
