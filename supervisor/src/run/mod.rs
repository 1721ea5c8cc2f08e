//! `supervisor run`: the full loop as real processes over iceoryx2. Creates every
//! service (one publisher each), starts plant, controller and observer, watches
//! them, records latencies, decides about faults by policy, stops them with a
//! ladder, and writes the run's files.
//!
//! - [`options`]: the command line and the policies;
//! - [`setup`]: the plan, the privileges, the launcher and the output folder's lock;
//! - [`sweep`]: what dead runs left in `/dev/shm`, removed without ever blocking;
//! - [`journal`]: records and progress lines, written off the supervising thread;
//! - [`process`]: the processes as a type;
//! - [`launch`]: binaries, services, spawning, restart configurations;
//! - [`ledger`]: the run's book-keeping: samples, latencies and health while the loop runs;
//! - [`rows`]: the trajectory's rows made of the samples;
//! - [`faults`]: events, and the one place a fault becomes a decision;
//! - [`stop`]: the stop ladder;
//! - [`latency`]: HdrHistogram recorders and their files;
//! - [`outputs`]: the summary and the files of the run.

pub mod companion;
pub mod faults;
pub mod journal;
pub mod latency;
pub mod launch;
pub mod ledger;
pub mod options;
pub mod outputs;
pub mod pilot_log;
pub mod process;
pub mod rows;
pub mod sample_order;
pub mod setup;
pub mod signals;
pub mod state_faults;
pub mod stop;
pub mod sweep;
pub mod voices;

use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::Context;
use ipc_types::service;
use rt_shell::ipc::{node_without_signal_handling, IpcNode, Sender};

pub use faults::StopReason;
pub use options::{Policy, RunOptions, StatusStyle};
pub use outputs::Summary;

use faults::{decide, Action, Decision, EventKind, Fault};
use launch::{Children, ConfigSource, Launcher};
use ledger::{Found, Inputs, Ledger, Rules};
use process::{PerProcess, Process};

pub use setup::period_ms;
use setup::{hang_timeout, launcher, plan, prepare_out, run_facts, write_config, Plan};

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
    /// The safe state the supervisor ordered, if it did.
    safe_ordered: Option<faults::SafeState>,
    /// The plant's first report of a safe state has been looked at (and, if it
    /// was the plant's own, recorded).
    safe_noticed: bool,
    /// Events and rows, written as the run goes.
    journal: Option<journal::Journal>,
    /// SIGINT, SIGTERM and SIGHUP.
    signals: signals::Signals,
}

/// Runs the loop; returns the summary (also written to `out/summary.json`).
pub fn run(opts: &RunOptions) -> anyhow::Result<Summary> {
    let signals = signals::Signals::install().context("installing the signal handlers")?;
    let plan = plan(opts)?;
    let machine = helm_report::machine::Machine::at_start();
    let out = &opts.out;
    let (_lock, cfg_dir) = prepare_out(out)?;
    let source = ConfigSource {
        scenario: &plan.scenario,
        controller: plan.controller,
        periods: plan.periods,
        command_age: options::command_age(opts),
    };
    let mut configs = PerProcess::<PathBuf>::default();
    for p in Process::ALL {
        configs[p] = write_config(&cfg_dir, p.name(), &source.fresh(p)?)?;
    }
    let binaries = launch::binaries(opts.bin_dir.as_deref())?;
    signals.not_yet()?;
    // After the build `cargo run` makes the supervisor do: the summary's CPU use
    // is the loop's.
    let cpu_before = outputs::CpuUse::children_so_far();
    sweep::sweep_and_say();
    let prefix = opts.prefix.clone().unwrap_or_else(launch::unique_prefix);
    signals.not_yet()?;
    setup::check_shm_space()?;
    let node = node_without_signal_handling(&prefix, "supervisor")?;
    let start = || -> anyhow::Result<_> {
        let services = launch::create_services(&node)?;
        let inputs = Inputs::open(&node)?;
        let requests = Sender::open(&node, service::SUPERVISOR)?;
        let journal = journal::Journal::create(out)?;
        let voices = voices::Voices::create(out)?;
        // The last moment nothing needs stopping; from the first spawn on, the
        // watch answers a signal with the stop ladder.
        signals.not_yet()?;
        Ok((services, inputs, requests, journal, voices))
    };
    let (services, inputs, requests, mut journal, voices) = match start() {
        Ok(started) => started,
        Err(e) => {
            // Nothing of the loop runs: what the node made goes with it.
            drop(node);
            let _ = rt_shell::ipc::remove_domain_segment(&prefix);
            return Err(e);
        }
    };
    journal.status(setup::announcement(&prefix, out));
    let mut launcher = launcher(opts, &plan, binaries, &prefix);
    launcher.voices = Some(voices.clone());
    // The ship first, so that the bridge finds it listening.
    let ship = match plan.scenario.nmea_ship_config() {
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
    let (server, telemetry, recorder) = companions(opts, &launcher, &plan);
    let rules = Rules {
        control_period_s: plan.control_period_s,
        saturation_fault_s: opts.saturation_fault_s,
        surface: plan.scenario.control.surface_for(plan.controller),
        design: plan.scenario.control.design_model,
        consecutive_miss_limit: opts.consecutive_miss_limit,
    };
    let mut w = Ledger::new(rules, plan.periods);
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
        safe_ordered: None,
        safe_noticed: false,
        journal: Some(journal),
        signals,
    };
    let reason = r.supervise(&mut w, &plan)?;
    let reason = r.finish(&mut w, reason, plan.periods);
    // The simulated NMEA ship ends with the loop (SIGTERM, waited for): its pipe
    // must close too before the voices are settled, or they wait for it in vain.
    drop((server, ship));
    voices.settle(Duration::from_secs(2));
    let mut facts = run_facts(opts, &plan, &r.launcher, &prefix);
    facts.cpu_before = cpu_before;
    let codes = r.children.exit_codes().0;
    let mut summary = outputs::summary(&facts, &w, reason, codes, machine.at_end());
    summary.process_lines_not_shown = voices.dropped();
    r.conclude(&w, &mut summary);
    // After the summary is written: the telemetry sends it to the shore as it ends.
    drop((telemetry, recorder));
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

/// The processes beside the loop that the options ask for: the NMEA server,
/// the telemetry, the recorder.
fn companions(
    opts: &RunOptions,
    launcher: &Launcher,
    plan: &Plan,
) -> (
    Option<companion::Companion>,
    Option<companion::Companion>,
    Option<companion::Companion>,
) {
    let recorder = opts.record.as_ref().and_then(|f| {
        launcher
            .spawn_recorder(f, &opts.out.join("summary.json"))
            .map_err(|e| eprintln!("supervisor: warning: {e:#}: no recording"))
            .ok()
    });
    (
        nmea_server(opts, launcher),
        telemetry(opts, launcher, plan),
        recorder,
    )
}

/// `--nmea-tcp`'s server. The loop runs already: a server that cannot start
/// is said, not fatal.
fn nmea_server(opts: &RunOptions, launcher: &Launcher) -> Option<companion::Companion> {
    opts.nmea_tcp.and_then(|addr| {
        launcher
            .spawn_nmea_server(addr, opts.nmea_origin)
            .map_err(|e| eprintln!("supervisor: warning: {e:#}: no NMEA 0183 server"))
            .ok()
    })
}

/// `--telemetry`'s process. The loop runs already: one that cannot start is
/// said, not fatal.
fn telemetry(opts: &RunOptions, launcher: &Launcher, plan: &Plan) -> Option<companion::Companion> {
    let t = setup::telemetry_plan(opts, &plan.scenario)?;
    launcher
        .spawn_telemetry(&t, &opts.out.join("summary.json"))
        .map_err(|e| eprintln!("supervisor: warning: {e:#}: no telemetry"))
        .ok()
}

impl Running<'_> {
    /// Watches until every process has finished or something stops the loop.
    fn supervise(&mut self, w: &mut Ledger, plan: &Plan) -> anyhow::Result<StopReason> {
        let heartbeat_timeout = hang_timeout(self.opts, plan.period_ms);
        let grace_startup = Duration::from_millis(self.opts.startup_ms) + heartbeat_timeout;
        let mut last_status = Instant::now();
        let mut last_plain = Instant::now();
        let mut all_finished_at: Option<Instant> = None;
        // Heartbeats are judged only over time the supervisor itself was awake: one
        // that was stopped (SIGSTOP, a stalled VM) anywhere between two checks must
        // not take its own silence for every process's and restart a healthy plant.
        let mut last_check = Instant::now();
        let mut judged_from = Instant::now();
        loop {
            self.inputs.states.wait(Duration::from_millis(2));
            w.drain(&self.inputs);
            w.close_interval(false);
            self.notice_safe_state(w);
            self.find_exits(w);
            if Process::ALL.iter().all(|p| w.health[*p].finished) {
                // A process that finished its run but does not exit is left to the
                // stop ladder after the hang timeout, not waited for for ever.
                let since = *all_finished_at.get_or_insert_with(Instant::now);
                if self.children.all_exited() || since.elapsed() > heartbeat_timeout {
                    return Ok(StopReason::Finished);
                }
            }
            if last_check.elapsed() > heartbeat_timeout / 4 {
                judged_from = Instant::now();
            }
            last_check = Instant::now();
            if w.started.elapsed() > grace_startup && judged_from.elapsed() > heartbeat_timeout {
                self.find_hung(w, heartbeat_timeout);
            }
            let mut reason = self.decide_all(w)?;
            if let Some(sig) = self.signals.received() {
                self.interrupted(w, sig);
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
                let line = match self.opts.status {
                    StatusStyle::Live => Some(format!("\r{}   ", status_text(w, plan))),
                    StatusStyle::Plain
                        if last_plain.elapsed().as_secs_f64() >= self.opts.status_every_s =>
                    {
                        last_plain = Instant::now();
                        Some(format!(
                            "supervisor: {}\n",
                            status_text(w, plan).trim_start()
                        ))
                    }
                    _ => None,
                };
                if let (Some(l), Some(j)) = (line, self.journal.as_mut()) {
                    j.status(l);
                }
            }
        }
    }

    /// Exits found: a process that exits 0 has finished its run by its own
    /// account (the shells exit 0 only at their run's end), even when its last
    /// heartbeat has not been read yet, which under load it often has not.
    fn find_exits(&mut self, w: &mut Ledger) {
        for (p, code) in self.children.poll() {
            if code != 0 {
                w.found.push(Found {
                    fault: Fault::Died(p),
                    ship_s: w.ship_s(),
                    detail: exit_words(code),
                    count: 1,
                });
            } else {
                w.health[p].finished = true;
                w.event(
                    EventKind::Exit,
                    Some(p),
                    "finished its run".into(),
                    Action::None,
                );
            }
        }
    }

    fn find_hung(&mut self, w: &mut Ledger, timeout: Duration) {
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
    fn decide_all(&mut self, w: &mut Ledger) -> anyhow::Result<Option<StopReason>> {
        let mut reason = None;
        for f in std::mem::take(&mut w.found) {
            let decision = decide(f.fault, self.opts, self.restarts);
            record(w, &f, decision.action());
            match decision {
                Decision::Record => {}
                Decision::SafeState(s) if self.safe_ordered.is_none() => {
                    self.safe_ordered = Some(s);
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
    fn restart(&mut self, w: &mut Ledger, p: Process) -> anyhow::Result<()> {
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
                // A process start (40-120 ms) is longer than the miss limit at 50x
                // real time (50 periods = 100 ms): the restart the supervisor asked
                // for gets the hang timeout, after which the hang rule judges it.
                let grace = self.restart_grace_periods();
                w.controller_restarted(grace);
                stop::send_request_for(&self.requests, ipc_types::request::RESTART_GRACE, grace);
            }
            // Its last estimate and the states it answered are in shared memory
            // already: the resume must start from them, not from what the watch
            // had drained by chance (a missed last estimate repeats an update).
            Process::Observer => w.drain(&self.inputs),
        }
        let attempt = self.restarts;
        let text = self.source.resume(p, &w.samples, self.safe_rudder_rad(w))?;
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

    /// The periods a restarted controller has to start in: the hang timeout.
    fn restart_grace_periods(&self) -> u64 {
        let period_ms = self.launcher.period_ns as f64 / 1e6;
        (hang_timeout(self.opts, period_ms).as_secs_f64() * 1e3 / period_ms).ceil() as u64
    }

    /// The rudder of the safe state in force (rad), for a restarted plant to keep:
    /// midships, or for a hold the rudder of the last state.
    fn safe_rudder_rad(&self, w: &Ledger) -> Option<f64> {
        let last = w.samples.states.values().next_back();
        let hold = match self.safe_ordered {
            Some(s) => s == faults::SafeState::HoldLast,
            None if w.safe_since().is_some() => {
                self.source.command_age.action == plant_proc::process::CommandAgeAction::Hold
            }
            None => return None,
        };
        Some(if hold {
            last.map_or(0.0, |s| s.rudder_rad)
        } else {
            0.0
        })
    }

    /// Records the first state that reports a safe state: ordered by the
    /// supervisor, or the plant's own at its command age limit.
    fn notice_safe_state(&mut self, w: &mut Ledger) {
        if self.safe_noticed {
            return;
        }
        let Some((sequence, t_s)) = w.safe_since() else {
            return;
        };
        self.safe_noticed = true;
        if self.safe_ordered.is_none() {
            let limit = self.source.command_age.limit_periods;
            w.event(
                EventKind::SafeState,
                Some(Process::Plant),
                format!(
                    "the plant went to its own safe state by state {} (ship time {:.1} s) after {limit} periods in a row without a command; commands are ignored from now on",
                    sequence, t_s
                ),
                Action::None,
            );
        }
    }

    fn interrupted(&mut self, w: &mut Ledger, sig: nix::sys::signal::Signal) {
        if sig == nix::sys::signal::Signal::SIGHUP {
            // The terminal is gone: a write to it would fail (and a failed print
            // panics), so what is still said goes nowhere; the run's files keep it.
            signals::detach_from_terminal();
        }
        w.event(
            EventKind::Interrupted,
            None,
            format!("{} received by the supervisor", signals::describe(sig)),
            Action::Stop,
        );
    }

    /// The run's records finished and its summary written. A full disk loses
    /// records, not the run's end: the summary says so, and the exit code.
    fn conclude(&mut self, w: &Ledger, summary: &mut Summary) {
        summary.status_lines_dropped = self.journal.as_ref().map_or(0, |j| j.status_dropped());
        let lost = |e: String, summary: &mut Summary| {
            summary.records_error.get_or_insert(e);
            if summary.stop_reason == StopReason::Finished {
                summary.stop_reason = StopReason::RecordsIncomplete;
                summary.completed = false;
            }
        };
        if let Some(Err(e)) = self.journal.take().map(|j| j.finish(w)) {
            lost(format!("{e:#}"), summary);
        }
        if let Err(e) = outputs::write_all(&self.opts.out, w, summary) {
            eprintln!(
                "supervisor: error: {e:#}: what follows on stdout is the only summary of the run"
            );
            lost(format!("{e:#}"), summary);
            // The summary went to disk before the failure: it must not say the
            // run finished when its records did not.
            let _ = outputs::write_summary(&self.opts.out, summary);
        }
    }

    /// Stops what still runs, takes the last samples, and settles the reason.
    fn finish(&mut self, w: &mut Ledger, reason: StopReason, periods: u64) -> StopReason {
        if let (StatusStyle::Live, Some(j)) = (self.opts.status, self.journal.as_mut()) {
            j.status("\n".into());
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
        self.notice_safe_state(w);
        if reason != StopReason::Finished {
            reason
        } else if !w.steerable_seen() {
            StopReason::NoSensorData
        } else if let (0, 1..) = w.orders() {
            StopReason::NoOrdersSent
        } else if let Some(since_s) = w
            .safe_since()
            .map(|(_, t_s)| t_s)
            .or(self.safe_ordered.map(|_| f64::NAN))
        {
            // The rudder stopped following the controller: not a success, however
            // many periods ran.
            StopReason::SafeState { since_s }
        } else if let Some(since_s) = w.pilot.fell_back_s() {
            StopReason::PilotFellBack { since_s }
        } else if w.samples.rows.len() as u64 != periods {
            StopReason::Incomplete
        } else {
            reason
        }
    }
}

/// A process's exit in words: its code, or the signal that killed it.
fn exit_words(code: i32) -> String {
    // `Children::poll` gives a killed child 128 + its signal, as shells do.
    match nix::sys::signal::Signal::try_from(code - 128) {
        Ok(nix::sys::signal::Signal::SIGBUS) if code > 128 => {
            "killed by SIGBUS before finishing its run (its shared memory could not be backed: is /dev/shm full?)".into()
        }
        Ok(sig) if code > 128 => format!("killed by {sig} before finishing its run"),
        _ => format!("exited with code {code} before finishing its run"),
    }
}

fn record(w: &mut Ledger, f: &Found, action: Action) {
    let process = match f.fault {
        Fault::DeadlineMiss
        | Fault::SensorStale
        | Fault::SensorRefused
        | Fault::OrderOutputFailed
        | Fault::ConsecutiveMisses => Some(Process::Plant),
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
        pilot: None,
    });
}

fn status_text(w: &Ledger, plan: &Plan) -> String {
    let t = w.ship_s().unwrap_or(0.0);
    let p99 = w.latency.loop_latency.total.value_at_quantile(0.99) as f64 / 1e3;
    let done = 100.0 * w.samples.next_row as f64 / plan.periods.max(1) as f64;
    format!(
        "  t = {t:7.1} / {:.0} s ship time  {done:5.1} %  misses {}  loop p99 {p99:8.1} us",
        plan.duration_s,
        w.misses()
    )
}
