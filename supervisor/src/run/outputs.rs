//! What a run leaves behind: `summary.json`, `events.jsonl`, `trajectory.csv`,
//! the latency files and `latency.png`, and the summary as a table.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::Context;
use helm_report::figure::PercentilePlot;
use helm_report::Table;
use ipc_types::rt_flags;
use rt_shell::Schedule;
use serde::Serialize;

use crate::run::faults::{EventKind, StopReason};
use crate::run::latency;
use crate::run::ledger::Ledger;
use crate::run::ledger::MissedPeriods;
use crate::run::process::Process;
use helm_report::machine::Machine;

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
    /// How the receivers waited (`event`, `spin`, `hybrid`).
    pub wait: &'static str,
    /// How each loop kept its period (`sleep`, `timerfd`).
    pub tick: &'static str,
    /// CLOCK_MONOTONIC of tick 0 (ns): where the loop's periods begin, for
    /// lining up other measurements of the same machine (`loop-sweep`'s floor).
    pub epoch_monotonic_ns: u64,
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
    /// How the missed periods are in the loop histogram (every one is).
    pub missed_periods: MissedPeriods,
    /// States the supervisor never received: the gaps in their sequence (the
    /// soak's "zero lost samples").
    pub lost_states: u64,
    /// Faults by kind.
    pub faults: FaultCounts,
    /// Whether the run ended as planned.
    pub completed: bool,
    /// Why it stopped (its exit code follows from it).
    pub stop_reason: StopReason,
    /// Wall time of the run (s).
    pub wall_s: f64,
    /// Latency percentiles (us); null for a quantity nothing measured in this run
    /// (the wake-up lateness of a process that does not wake on a timer).
    pub latency: BTreeMap<&'static str, Option<latency::Percentiles>>,
    /// Real-time privileges asked for, and in force per process.
    pub realtime: RealtimeSummary,
    /// The machine measured on.
    pub machine: Machine,
    /// CPU time the loop's processes used (all of them, restarts included).
    pub cpu: CpuUse,
    /// Process exit codes.
    pub exit_codes: BTreeMap<&'static str, Option<i32>>,
    /// iceoryx2 prefix of the run.
    pub prefix: String,
    /// Rudder orders the sensor bridge sent to the steering system (0 with the
    /// simulated plant, or when orders go nowhere).
    pub orders_sent: u64,
    /// Rudder orders the sensor bridge could not send.
    pub orders_failed: u64,
    /// Progress lines dropped because stderr did not take them (a stopped
    /// terminal, an unread pipe): supervision never waits for them.
    pub status_lines_dropped: u64,
    /// Why the run's records are incomplete (a full disk), if they are.
    pub records_error: Option<String>,
    /// What the track-control system did (absent without a `[pilot]`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pilot: Option<crate::run::pilot_log::PilotSummary>,
    /// Lines of the processes' stderr that did not reach the terminal for the
    /// same reason (every one is in `processes.log`).
    pub process_lines_not_shown: u64,
}

/// Real-time privileges.
#[derive(Debug, Clone, Serialize)]
pub struct RealtimeSummary {
    /// `--rt` was given.
    pub requested: bool,
    /// Per process: which of fifo, pinned, mlockall, dma_latency_zero were in force.
    pub in_force: BTreeMap<&'static str, Vec<&'static str>>,
}

fn rt_names(flags: u32) -> Vec<&'static str> {
    [
        (rt_flags::FIFO, "fifo"),
        (rt_flags::PINNED, "pinned"),
        (rt_flags::MLOCKALL, "mlockall"),
        (rt_flags::DMA_LATENCY_ZERO, "dma_latency_zero"),
        (rt_flags::TIMER_SLACK, "timer_slack"),
    ]
    .iter()
    .filter(|(b, _)| flags & b != 0)
    .map(|(_, n)| *n)
    .collect()
}

/// What the summary is made of besides the watch.
pub struct RunFacts<'a> {
    /// The scenario file.
    pub scenario: &'a Path,
    /// Its hash.
    pub scenario_hash: &'a str,
    /// The controller.
    pub controller: &'static str,
    /// The schedule.
    pub schedule: Schedule,
    /// The wait strategy.
    pub wait: &'static str,
    /// How the loops kept their period.
    pub tick: &'static str,
    /// CLOCK_MONOTONIC of tick 0 (ns).
    pub epoch_ns: u64,
    /// Wall-clock period (ms).
    pub period_ms: f64,
    /// Control period (ship s).
    pub control_period_s: f64,
    /// Periods planned.
    pub periods_planned: u64,
    /// Real-time privileges were asked for.
    pub rt_requested: bool,
    /// The run's prefix.
    pub prefix: &'a str,
    /// The CPU time of the children reaped before the loop (s, user and system).
    pub cpu_before: (f64, f64),
}

/// CPU time of the loop's processes, from getrusage(RUSAGE_CHILDREN) once they
/// have been reaped, less what the children reaped before the loop started used
/// (the `cargo build` of `cargo run`): what a wait strategy costs.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct CpuUse {
    /// User time (s).
    pub user_s: f64,
    /// System time (s).
    pub system_s: f64,
    /// (user + system) / wall time: how many cores the loop kept busy.
    pub cores_busy: f64,
}

impl CpuUse {
    /// User and system time (s) of every child reaped so far.
    pub fn children_so_far() -> (f64, f64) {
        use nix::sys::resource::{getrusage, UsageWho};
        let Ok(u) = getrusage(UsageWho::RUSAGE_CHILDREN) else {
            return (0.0, 0.0);
        };
        let secs = |t: nix::sys::time::TimeVal| t.tv_sec() as f64 + t.tv_usec() as f64 * 1e-6;
        (secs(u.user_time()), secs(u.system_time()))
    }

    /// The CPU time of the children reaped since `before` ([`Self::children_so_far`])
    /// over `wall_s`.
    pub fn of_children_since(before: (f64, f64), wall_s: f64) -> Self {
        let (u, s) = Self::children_so_far();
        let (user_s, system_s) = ((u - before.0).max(0.0), (s - before.1).max(0.0));
        CpuUse {
            user_s,
            system_s,
            cores_busy: (user_s + system_s) / wall_s.max(1e-9),
        }
    }
}

/// Fault events of a run, by kind.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct FaultCounts {
    /// Deadline-miss events (each may cover several missed periods).
    pub deadline_miss_events: usize,
    /// Saturation faults.
    pub saturation: usize,
    /// Times a steering input from the sensors went stale.
    pub sensor_stale: usize,
    /// Sensor samples the bridge refused as implausible.
    pub sensor_refused: usize,
    /// Times the misses in a row reached `--consecutive-miss-limit`.
    pub consecutive_misses: usize,
    /// Times the bridge's rudder orders started failing to reach the steering
    /// system (each a run of failures; `orders_failed` counts the orders).
    pub order_output_failed: usize,
    /// Commands the plant refused.
    pub bad_commands: usize,
    /// States out of order, or refused by the controller.
    pub bad_states: usize,
    /// Processes that died before their end.
    pub died: usize,
    /// Processes that fell silent.
    pub hung: usize,
    /// Restarts.
    pub restarts: usize,
    /// Safe states ordered.
    pub safe_states: usize,
    /// SIGINT or SIGTERM to the supervisor.
    pub interrupted: usize,
}

impl FaultCounts {
    fn of(events: &[crate::run::faults::Event]) -> Self {
        let mut c = FaultCounts::default();
        for e in events {
            let slot = match e.kind {
                EventKind::DeadlineMiss => &mut c.deadline_miss_events,
                EventKind::SaturationFault => &mut c.saturation,
                EventKind::SensorStale => &mut c.sensor_stale,
                EventKind::SensorRefused => &mut c.sensor_refused,
                EventKind::ConsecutiveMisses => &mut c.consecutive_misses,
                EventKind::OrderOutputFailed => &mut c.order_output_failed,
                EventKind::BadCommand => &mut c.bad_commands,
                EventKind::BadState => &mut c.bad_states,
                EventKind::Died => &mut c.died,
                EventKind::Hung => &mut c.hung,
                EventKind::Restart => &mut c.restarts,
                EventKind::SafeState => &mut c.safe_states,
                EventKind::Interrupted => &mut c.interrupted,
                EventKind::StopRequest
                | EventKind::Sigterm
                | EventKind::Sigkill
                | EventKind::Exit
                | EventKind::Pilot => continue,
            };
            // One event may stand for several refused commands or bad states.
            *slot += match e.kind {
                EventKind::BadCommand | EventKind::BadState | EventKind::SensorRefused => {
                    e.count as usize
                }
                _ => 1,
            };
        }
        c
    }

    /// Process faults: died or hung.
    pub fn process(&self) -> usize {
        self.died + self.hung
    }
}

/// Builds the summary of a watched run.
pub fn summary(
    f: &RunFacts,
    w: &Ledger,
    reason: StopReason,
    exit_codes: [Option<i32>; 3],
    machine: Machine,
) -> Summary {
    let latency = w
        .latency
        .all()
        .into_iter()
        .map(|r| (r.name, (!r.total.is_empty()).then(|| r.percentiles())))
        .collect();
    let (orders_sent, orders_failed) = w.orders();
    Summary {
        scenario: f.scenario.to_path_buf(),
        scenario_hash: f.scenario_hash.to_string(),
        controller: f.controller,
        schedule: f.schedule,
        wait: f.wait,
        tick: f.tick,
        epoch_monotonic_ns: f.epoch_ns,
        period_ms: f.period_ms,
        control_period_s: f.control_period_s,
        realtime_factor: f.control_period_s * 1e3 / f.period_ms,
        periods_planned: f.periods_planned,
        periods_completed: w.samples.rows.len() as u64,
        deadline_misses: w.misses(),
        missed_periods: w.missed,
        lost_states: w.order.lost_states(),
        faults: FaultCounts::of(&w.events),
        completed: reason == StopReason::Finished,
        stop_reason: reason,
        wall_s: w.wall_s(),
        latency,
        realtime: RealtimeSummary {
            requested: f.rt_requested,
            in_force: w
                .health
                .iter()
                .map(|(p, h)| (p.name(), rt_names(h.rt_flags)))
                .collect(),
        },
        exit_codes: Process::ALL
            .iter()
            .zip(exit_codes)
            .map(|(p, c)| (p.name(), c))
            .collect(),
        machine,
        cpu: CpuUse::of_children_since(f.cpu_before, w.wall_s()),
        prefix: f.prefix.to_string(),
        orders_sent,
        orders_failed,
        status_lines_dropped: 0,
        process_lines_not_shown: 0,
        records_error: None,
        pilot: w.pilot.summary(w.samples.commands.values().next_back()),
    }
}

/// Writes `summary.json`.
pub fn write_summary(out: &Path, s: &Summary) -> anyhow::Result<()> {
    std::fs::write(out.join("summary.json"), serde_json::to_string_pretty(s)?)
        .context("writing summary.json")
}

/// Writes the summary, the latency files and figure into `out` (the journal has
/// written the events and the rows as the run went).
pub fn write_all(out: &Path, w: &Ledger, s: &Summary) -> anyhow::Result<()> {
    // The summary first: on a disk that takes little more, it matters most.
    write_summary(out, s)?;
    let lat_dir = out.join("latency");
    let recorders = w.latency.all();
    for r in recorders.iter().filter(|r| !r.total.is_empty()) {
        r.write_hgrm(&lat_dir)
            .with_context(|| format!("writing {}.hgrm", r.name))?;
    }
    latency::write_interval_log(&lat_dir.join("intervals.hlog"), &recorders)
        .context("writing intervals.hlog")?;
    let schedule = format!("{:?}", s.schedule).to_lowercase();
    let h = &w.latency.loop_latency.total;
    PercentilePlot {
        series: vec![("loop latency".into(), h)],
        caption: format!(
            "loop latency (state publish -> command at the plant), {schedule} schedule, {:.2} ms period, n = {}, {} deadline misses (all in the distribution)",
            s.period_ms,
            h.len(),
            s.deadline_misses
        ),
        limit_us: Some((s.period_ms * 1e3, format!("period {:.2} ms", s.period_ms))),
    }
    .write(&out.join("latency.png"))
    .context("writing latency.png")?;
    Ok(())
}

/// The summary as a table for the terminal.
pub fn table(s: &Summary) -> String {
    let status = if s.completed {
        "completed".to_string()
    } else {
        format!("NOT completed ({})", reason_words(s.stop_reason))
    };
    let mut t = Table::new([
        "latency (us)",
        "n",
        "p50",
        "p90",
        "p99",
        "p99.9",
        "p99.99",
        "max",
    ]);
    for (name, p) in s.latency.iter().filter_map(|(n, p)| Some((n, p.as_ref()?))) {
        t.row(std::iter::once(name.to_string()).chain(p.values.cells()));
    }
    // A run that did not succeed says so before anything else.
    let headline = if s.completed {
        String::new()
    } else {
        format!(
            "NOT COMPLETED, exit {}: {}\n",
            s.stop_reason.exit_code(),
            reason_words(s.stop_reason)
        )
    };
    format!(
        "{headline}Loop: {} on {} ({} schedule, {} wait, {} tick), {:.2} ms period = {:.0}x real time\n  periods {} of {}, {status}; the processes kept {:.2} cores busy\n  deadline misses {} (in the loop histogram: {} at their late arrival, {} never arrived, at their hold time)\n  faults: saturation {}, sensor stale {}, sensor refused {}, bad commands {}, bad states {} (states lost {}), orders not sent {} of {}, process {} (died {}, hung {}), restarts {}, safe states {}\n  real-time: requested {}, in force: {}\n{}\n  wall time {:.1} s",
        s.controller,
        s.scenario.display(),
        format!("{:?}", s.schedule).to_lowercase(),
        s.wait,
        s.tick,
        s.period_ms,
        s.realtime_factor,
        s.periods_completed,
        s.periods_planned,
        s.cpu.cores_busy,
        s.deadline_misses,
        s.missed_periods.late,
        s.missed_periods.never_arrived,
        s.faults.saturation,
        s.faults.sensor_stale,
        s.faults.sensor_refused,
        s.faults.bad_commands,
        s.faults.bad_states,
        s.lost_states,
        s.orders_failed,
        s.orders_sent + s.orders_failed,
        s.faults.process(),
        s.faults.died,
        s.faults.hung,
        s.faults.restarts,
        s.faults.safe_states,
        s.realtime.requested,
        s.realtime
            .in_force
            .iter()
            .map(|(p, r)| format!(
                "{p} {}",
                if r.is_empty() { "none".into() } else { r.join("+") }
            ))
            .collect::<Vec<_>>()
            .join(", "),
        t.text(),
        s.wall_s
    ) + &lost_words(s.lost_states)
}

/// States the supervisor lost left periods it knows nothing of: no row and no
/// latency, which the table of percentiles alone would hide.
fn lost_words(lost: u64) -> String {
    if lost == 0 {
        return String::new();
    }
    format!(
        "\n  {lost} state(s) never reached the supervisor (its buffer of {} overflowed while it was stopped or starved): their periods have no row and are in no histogram",
        rt_shell::ipc::WATCHER_BUFFER
    )
}

fn reason_words(r: StopReason) -> String {
    match r {
        StopReason::Finished => "finished".into(),
        StopReason::Policy { fault } => format!("stopped by policy on {}", fault.describe()),
        StopReason::ProcessFault { fault } => {
            format!("process fault: {}, and no restart was left", fault.describe())
        }
        StopReason::Interrupted => "interrupted".into(),
        StopReason::Incomplete => "incomplete: some periods have no row".into(),
        StopReason::SafeState { since_s } if since_s.is_finite() => format!(
            "ended in a safe state: from {since_s:.1} s of ship time the rudder no longer followed the controller"
        ),
        StopReason::SafeState { .. } => {
            "ended in a safe state: the rudder no longer followed the controller".into()
        }
        StopReason::NoSensorData => "no sensor data: no state ever had a fresh position, heading, velocity and yaw rate, so the ship was never steered".into(),
        StopReason::RecordsIncomplete => "the run's records are incomplete (see records_error): trajectory.csv and events.jsonl end at their last whole line".into(),
        StopReason::PilotFellBack { since_s } => format!(
            "the pilot fell back: at {since_s:.1} s of ship time a failed sensor dropped track control to its safe mode, and it was not engaged again"
        ),
        StopReason::NoOrdersSent => "no rudder order reached the steering system: every one the bridge tried to send failed, so the loop never steered the ship".into(),
    }
}
