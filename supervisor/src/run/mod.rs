//! `supervisor run`: the full loop as real processes over iceoryx2. Creates every
//! service (one publisher each), starts plant, controller and observer, watches
//! them, records latencies, decides about faults by policy, stops them with a
//! ladder, and writes the run's files.
//!
//! - [`options`]: the command line and the policies;
//! - [`process`]: the processes as a type;
//! - [`launch`]: binaries, services, spawning, restart configurations;
//! - [`watch`]: samples, rows, latencies and health while the loop runs;
//! - [`faults`]: events, and the one place a fault becomes a decision;
//! - [`stop`]: the stop ladder;
//! - [`latency`]: HdrHistogram recorders and their files;
//! - [`outputs`]: the summary and the files of the run.

pub mod faults;
pub mod journal;
pub mod latency;
pub mod launch;
pub mod options;
pub mod outputs;
pub mod process;
pub mod sample_order;
pub mod state_faults;
pub mod stop;
pub mod sweep;
pub mod watch;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::Context;
use control_proc::ControllerKind;
use ipc_types::service;
use rt_shell::ipc::{node, termination_requested, IpcNode, Receiver, Sender};
use rt_shell::{monotonic_ns, Schedule};
use scenario::file::PlantSource;
use scenario::Scenario;

pub use faults::StopReason;
pub use options::{Policy, RunOptions, StatusStyle};
pub use outputs::Summary;

use faults::{decide, Action, Decision, EventKind, Fault};
use launch::{Children, ConfigSource, Launcher, Privileges};
use process::{PerProcess, Process};
use watch::{Found, Inputs, Rules, Watch};

/// A run's inputs, checked before anything is started.
struct Plan {
    scenario: Scenario,
    controller: ControllerKind,
    duration_s: f64,
    periods: u64,
    control_period_s: f64,
    period_ms: f64,
}

/// The wall-clock period (ms): `--period-ms`, or the control period at the
/// real-time factor (1x for a bridge, which steers a real ship).
pub fn period_ms(opts: &RunOptions, scenario: &Scenario) -> f64 {
    let bridge = scenario.plant_source() == PlantSource::Bridge;
    let factor = opts.realtime_factor.unwrap_or(if bridge {
        1.0
    } else {
        options::DEFAULT_REALTIME_FACTOR
    });
    opts.period_ms
        .unwrap_or(1e3 * scenario.file.timing.control_period_s / factor)
}

fn plan(opts: &RunOptions) -> anyhow::Result<Plan> {
    let scenario = Scenario::load_with(&opts.scenario, &opts.overrides)?;
    let controller = opts.controller.unwrap_or(scenario.file.controller);
    let duration_s = opts.duration_s.unwrap_or(scenario.file.duration_s);
    options::check(opts, duration_s)?;
    let period_ms = period_ms(opts, &scenario);
    let control_period_s = scenario.file.timing.control_period_s;
    let bridge = scenario.plant_source() == PlantSource::Bridge;
    anyhow::ensure!(
        (0.05..=10_000.0).contains(&period_ms),
        "--period-ms {period_ms}: expected 0.05 to 10000 ms"
    );
    if bridge {
        // A real ship neither waits for its commands nor runs faster than time.
        anyhow::ensure!(
            opts.schedule != Schedule::Lockstep,
            "{}: [plant] source = \"bridge\" needs --schedule event or time: a real ship does not wait",
            opts.scenario.display()
        );
        anyhow::ensure!(
            (period_ms - 1e3 * control_period_s).abs() < 1e-9,
            "{}: with the bridge the period is the scenario's control period ({} ms), not {period_ms} ms",
            opts.scenario.display(),
            1e3 * control_period_s
        );
    }
    Ok(Plan {
        periods: scenario.periods(duration_s),
        scenario,
        controller,
        duration_s,
        control_period_s,
        period_ms,
    })
}

/// `--rt` asks for SCHED_FIFO 50, pinning, mlockall and a 1 ns timer slack, on top
/// of the scenario's `[realtime]` table. Not for /dev/cpu_dma_latency = 0: on this
/// kind of VM (a KVM guest idling through haltpoll) it keeps the vCPUs out of halt,
/// the host steals them back (290 ms of steal in a 30 s run, none without) and the
/// loop misses 2-4 times as many deadlines (README, "The --rt tail"). The scenario
/// can still ask for it (`dma_latency_zero = true`), as on bare metal.
fn privileges(opts: &RunOptions, scn: &Scenario) -> Privileges {
    let r = scn.file.realtime;
    Privileges {
        fifo_priority: if opts.rt { Some(50) } else { r.fifo_priority },
        pin: opts.rt || r.pin,
        mlockall: opts.rt || r.mlockall,
        dma_latency_zero: r.dma_latency_zero,
        timer_slack_ns: if opts.rt { Some(1) } else { r.timer_slack_ns },
    }
}

/// A loop being watched: its processes and its ends of the services.
struct Running<'a> {
    opts: &'a RunOptions,
    source: ConfigSource<'a>,
    launcher: Launcher,
    cfg_dir: PathBuf,
    children: Children,
    inputs: Inputs,
    requests: Sender<ipc_types::SupervisorRequest>,
    node: IpcNode,
    restarts: u32,
    safe_ordered: bool,
    /// Events and rows, written as the run goes.
    journal: Option<journal::Journal>,
}

/// Runs the loop; returns the summary (also written to `out/summary.json`).
pub fn run(opts: &RunOptions) -> anyhow::Result<Summary> {
    let plan = plan(opts)?;
    let machine = helm_report::machine::Machine::at_start();
    let out = &opts.out;
    let cfg_dir = out.join("config");
    for d in [out.clone(), cfg_dir.clone(), out.join("latency")] {
        std::fs::create_dir_all(&d).with_context(|| format!("creating {}", d.display()))?;
    }
    let source = ConfigSource {
        scenario: &plan.scenario,
        controller: plan.controller,
        periods: plan.periods,
    };
    let mut configs = PerProcess::<PathBuf>::default();
    for p in Process::ALL {
        configs[p] = write_config(&cfg_dir, p.name(), &source.fresh(p)?)?;
    }
    let binaries = launch::binaries(opts.bin_dir.as_deref())?;
    for dead in sweep::sweep_dead_runs() {
        eprintln!("supervisor: removed what the dead run {dead} left in /dev/shm");
    }
    let prefix = opts.prefix.clone().unwrap_or_else(launch::unique_prefix);
    let node = node(&prefix, "supervisor")?;
    let services = launch::create_services(&node)?;
    let inputs = Inputs {
        states: Receiver::open_watcher(&node, service::SHIP_STATE)?,
        commands: Receiver::open_watcher(&node, service::RUDDER_COMMAND)?,
        estimates: Receiver::open_watcher(&node, service::OBSERVER_ESTIMATE)?,
        heartbeats: Receiver::open_watcher(&node, service::HEARTBEAT)?,
    };
    let requests = Sender::open(&node, service::SUPERVISOR)?;
    let launcher = launcher(opts, &plan, binaries, &prefix);
    // The ship first, so that the bridge finds it listening.
    let _ship = match plan.scenario.nmea_ship_config() {
        Some(c) => {
            let path = write_config(&cfg_dir, "nmea-ship", &toml::to_string(&c)?)?;
            Some(launcher.spawn_ship(&path)?)
        }
        None => None,
    };
    let mut children = Children::default();
    for p in Process::ALL {
        children.0[p].child = Some(launcher.spawn(p, &configs[p])?);
    }
    let rules = Rules {
        control_period_s: plan.control_period_s,
        saturation_fault_s: opts.saturation_fault_s,
        surface: plan.scenario.control.surface_for(plan.controller),
        design: plan.scenario.control.design_model,
        consecutive_miss_limit: opts.consecutive_miss_limit,
    };
    let mut w = Watch::new(rules, plan.periods);
    let mut r = Running {
        opts,
        source,
        launcher,
        cfg_dir,
        children,
        inputs,
        requests,
        node,
        restarts: 0,
        safe_ordered: false,
        journal: Some(journal::Journal::create(out)?),
    };
    let reason = r.watch(&mut w, &plan)?;
    let reason = r.finish(&mut w, reason, plan.periods);
    let facts = outputs::RunFacts {
        scenario: &opts.scenario,
        scenario_hash: &plan.scenario.hash,
        controller: plan.controller.name(),
        schedule: opts.schedule,
        wait: r.launcher.wait.name(),
        period_ms: plan.period_ms,
        control_period_s: plan.control_period_s,
        periods_planned: plan.periods,
        rt_requested: {
            let p = privileges(opts, &plan.scenario);
            p.fifo_priority.is_some() || p.pin || p.mlockall || p.dma_latency_zero
        },
        prefix: &prefix,
    };
    if let Some(j) = r.journal.take() {
        j.finish(&w)?;
    }
    let exit_codes = r.children.exit_codes().0;
    let summary = outputs::summary(&facts, &w, reason, exit_codes, machine.at_end());
    outputs::write_all(out, &w, &summary)?;
    let all_exited = r.children.all_exited();
    rt_shell::ipc::cleanup_dead_nodes(&r.node);
    drop(r);
    drop(services);
    if all_exited {
        if let Err(e) = rt_shell::ipc::remove_domain_segment(&prefix) {
            eprintln!("supervisor: warning: {e}");
        }
    }
    Ok(summary)
}

/// How this run's processes are started: tick 0 is `--startup-ms` from now.
fn launcher(
    opts: &RunOptions,
    plan: &Plan,
    binaries: PerProcess<PathBuf>,
    prefix: &str,
) -> Launcher {
    Launcher {
        binaries,
        prefix: prefix.to_string(),
        schedule: opts.schedule,
        period_ns: (plan.period_ms * 1e6).round() as u64,
        epoch_ns: monotonic_ns() + opts.startup_ms * 1_000_000,
        privileges: privileges(opts, &plan.scenario),
        wait: opts
            .wait
            .map_or(plan.scenario.file.realtime.wait, |w| w.choice()),
        spin_us: plan.scenario.file.realtime.hybrid_spin_us,
        plant_source: plan.scenario.plant_source(),
    }
}

/// How long a process may be silent before it is hung: `--hang-periods` loop
/// periods, never less than the `--heartbeat-timeout-ms` floor.
fn hang_timeout(opts: &RunOptions, period_ms: f64) -> Duration {
    let periods_ms = f64::from(opts.hang_periods) * period_ms;
    Duration::from_secs_f64(periods_ms.max(opts.heartbeat_timeout_ms as f64) / 1e3)
}

fn write_config(dir: &Path, name: &str, text: &str) -> anyhow::Result<PathBuf> {
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, text).with_context(|| format!("writing {}", p.display()))?;
    Ok(p)
}

impl Running<'_> {
    /// Watches until every process has finished or something stops the loop.
    fn watch(&mut self, w: &mut Watch, plan: &Plan) -> anyhow::Result<StopReason> {
        let heartbeat_timeout = hang_timeout(self.opts, plan.period_ms);
        let grace_startup = Duration::from_millis(self.opts.startup_ms) + heartbeat_timeout;
        let mut last_status = Instant::now();
        let mut last_plain = Instant::now();
        let mut all_finished_at: Option<Instant> = None;
        loop {
            self.inputs.states.wait(Duration::from_millis(2));
            w.drain(&self.inputs);
            w.close_interval(false);
            self.find_exits(w);
            if Process::ALL.iter().all(|p| w.health[*p].finished) {
                // A process that finished its run but does not exit is left to the
                // stop ladder after the hang timeout, not waited for for ever.
                let since = *all_finished_at.get_or_insert_with(Instant::now);
                if self.children.all_exited() || since.elapsed() > heartbeat_timeout {
                    return Ok(StopReason::Finished);
                }
            }
            if w.started.elapsed() > grace_startup {
                self.find_hung(w, heartbeat_timeout);
            }
            let mut reason = self.decide_all(w)?;
            if termination_requested(&self.node) {
                w.event(
                    EventKind::Interrupted,
                    None,
                    "SIGINT or SIGTERM received by the supervisor".into(),
                    Action::Stop,
                );
                reason.get_or_insert(StopReason::Interrupted);
            }
            if let Some(r) = reason {
                return Ok(r);
            }
            if last_status.elapsed() > Duration::from_millis(250) {
                last_status = Instant::now();
                if let Some(j) = self.journal.as_mut() {
                    j.sync(w);
                }
                match self.opts.status {
                    StatusStyle::Live => eprint!("\r{}   ", status_text(w, plan)),
                    StatusStyle::Plain
                        if last_plain.elapsed().as_secs_f64() >= self.opts.status_every_s =>
                    {
                        last_plain = Instant::now();
                        eprintln!("supervisor: {}", status_text(w, plan).trim_start());
                    }
                    _ => {}
                }
            }
        }
    }

    fn find_exits(&mut self, w: &mut Watch) {
        for (p, code) in self.children.poll() {
            if code != 0 || !w.health[p].finished {
                w.found.push(Found {
                    fault: Fault::Died(p),
                    ship_s: w.ship_s(),
                    detail: format!("exited with code {code} before finishing its run"),
                    count: 1,
                });
            } else {
                w.event(
                    EventKind::Exit,
                    Some(p),
                    "finished its run".into(),
                    Action::None,
                );
            }
        }
    }

    fn find_hung(&mut self, w: &mut Watch, timeout: Duration) {
        for p in Process::ALL {
            let h = w.health[p];
            let stale = h.last_beat.is_none_or(|t| t.elapsed() > timeout);
            if stale && !h.finished && self.children.running(p) {
                w.found.push(Found {
                    fault: Fault::Hung(p),
                    ship_s: w.ship_s(),
                    detail: format!("no heartbeat for {} ms", timeout.as_millis()),
                    count: 1,
                });
            }
        }
    }

    /// Decides about every fault found, records each with its action, and acts.
    fn decide_all(&mut self, w: &mut Watch) -> anyhow::Result<Option<StopReason>> {
        let mut reason = None;
        for f in std::mem::take(&mut w.found) {
            let decision = decide(f.fault, self.opts, self.restarts);
            record(w, &f, decision.action());
            match decision {
                Decision::Record => {}
                Decision::SafeState(s) if !self.safe_ordered => {
                    self.safe_ordered = true;
                    stop::send_request(&self.requests, s.request());
                    w.event(
                        EventKind::SafeState,
                        Some(Process::Plant),
                        format!(
                            "ordered the plant to {}; commands are ignored from now on",
                            s.describe()
                        ),
                        Action::Request,
                    );
                }
                Decision::SafeState(_) => {}
                Decision::Restart(p) => {
                    self.restarts += 1;
                    self.restart(w, p)?;
                }
                Decision::Stop(r) => {
                    reason.get_or_insert(r);
                }
            }
        }
        Ok(reason)
    }

    /// Restarts `p` from the state in the last samples it and its peers published
    /// (killing it first if it is hung).
    fn restart(&mut self, w: &mut Watch, p: Process) -> anyhow::Result<()> {
        self.children.kill(p);
        // The dead process still holds its publisher slot until its node is reclaimed.
        rt_shell::ipc::cleanup_dead_nodes(&self.node);
        // A counting process's last samples first, so its counts are complete
        // before the new one's start from 0.
        match p {
            Process::Plant => {
                w.drain(&self.inputs);
                w.plant_restarted();
            }
            Process::Controller => {
                w.drain(&self.inputs);
                w.controller_restarted();
            }
            Process::Observer => {}
        }
        let attempt = self.restarts;
        let text = self.source.resume(p, &w.samples)?;
        let path = write_config(
            &self.cfg_dir,
            &format!("{}-restart{attempt}", p.name()),
            &text,
        )?;
        self.children.0[p].child = Some(self.launcher.spawn(p, &path)?);
        self.children.0[p].code = None;
        w.health[p].last_beat = Some(Instant::now());
        w.event(
            EventKind::Restart,
            Some(p),
            format!("restart {attempt} from {}", path.display()),
            Action::Restarted,
        );
        Ok(())
    }

    /// Stops what still runs, takes the last samples, and settles the reason.
    fn finish(&mut self, w: &mut Watch, reason: StopReason, periods: u64) -> StopReason {
        if self.opts.status == StatusStyle::Live {
            eprintln!();
        }
        stop::stop_ladder(w, &mut self.children, &self.requests);
        w.drain(&self.inputs);
        // Faults in the last samples are recorded; there is nothing left to act on.
        for f in std::mem::take(&mut w.found) {
            let action = decide(f.fault, self.opts, self.restarts).action();
            record(w, &f, action);
        }
        w.resolve_missed_at_end();
        w.assemble(true);
        w.close_interval(true);
        if reason == StopReason::Finished && w.samples.rows.len() as u64 != periods {
            StopReason::Incomplete
        } else {
            reason
        }
    }
}

fn record(w: &mut Watch, f: &Found, action: Action) {
    let process = match f.fault {
        Fault::DeadlineMiss | Fault::SensorStale | Fault::ConsecutiveMisses => Some(Process::Plant),
        Fault::Saturation | Fault::BadCommand => Some(Process::Controller),
        Fault::BadState => Some(Process::Plant),
        Fault::Died(p) | Fault::Hung(p) => Some(p),
    };
    w.events.push(faults::Event {
        wall_s: w.wall_s(),
        ship_s: f.ship_s,
        kind: f.fault.event_kind(),
        process,
        detail: f.detail.clone(),
        count: f.count,
        action,
    });
}

fn status_text(w: &Watch, plan: &Plan) -> String {
    let t = w.ship_s().unwrap_or(0.0);
    let p99 = w.latency.loop_latency.total.value_at_quantile(0.99) as f64 / 1e3;
    let done = 100.0 * w.samples.next_row as f64 / plan.periods.max(1) as f64;
    format!(
        "  t = {t:7.1} / {:.0} s ship time  {done:5.1} %  misses {}  loop p99 {p99:8.1} us",
        plan.duration_s,
        w.misses()
    )
}
