//! Before the loop starts: the run's plan (scenario, controller, periods, every
//! option checked), the real-time privileges asked for, how processes are
//! launched, the output folder taken, and the facts the summary reports.

use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::Context;
use control_proc::ControllerKind;
use rt_shell::{monotonic_ns, Schedule};
use scenario::file::{PlantSource, WaitChoice};
use scenario::Scenario;

use super::launch::{Launcher, Privileges};
use super::options::{self, RunOptions};
use super::outputs;
use super::process::PerProcess;

/// A run's inputs, checked before anything is started.
pub(super) struct Plan {
    pub(super) scenario: Scenario,
    pub(super) controller: ControllerKind,
    pub(super) duration_s: f64,
    pub(super) periods: u64,
    pub(super) control_period_s: f64,
    pub(super) period_ms: f64,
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

pub(super) fn plan(opts: &RunOptions) -> anyhow::Result<Plan> {
    let scenario = Scenario::load_with(&opts.scenario, &opts.overrides)?;
    scenario.check_for_run()?;
    for n in &scenario.notices {
        eprintln!("supervisor: notice: {n}");
    }
    let controller = opts.controller.unwrap_or(scenario.file.controller);
    let duration_s = opts.duration_s.unwrap_or(scenario.file.duration_s);
    options::check(opts, duration_s)?;
    let period_ms = period_ms(opts, &scenario);
    let control_period_s = scenario.file.timing.control_period_s;
    anyhow::ensure!(
        scenario.periods(duration_s) >= 1,
        "--duration-s {duration_s}: expected at least one control period ({control_period_s} s of ship time)"
    );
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
    check_spin_under_fifo(opts, &scenario)?;
    check_nmea_tcp(opts, &scenario)?;
    check_telemetry(opts, &scenario)?;
    if let Some(f) = &opts.record {
        crate::record::check_path(f)?;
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

/// Spinning receivers under SCHED_FIFO never give up their core: pinned, the plant
/// and the controller share CPU 0 and the spinning controller starves the plant;
/// unpinned, three spinners and the supervisor need four cores. Measured on 2 cores:
/// `--wait spin --rt` starved the loop into a process fault (a loop latency p50 of
/// 2.3 s). Refused before anything starts.
fn check_spin_under_fifo(opts: &RunOptions, scn: &Scenario) -> anyhow::Result<()> {
    let p = privileges(opts, scn);
    let wait = wait_choice(opts, scn);
    let cores = std::thread::available_parallelism().map_or(1, usize::from);
    anyhow::ensure!(
        !(wait == WaitChoice::Spin && p.fifo_priority.is_some() && (p.pin || cores < 4)),
        "--wait spin with SCHED_FIFO ({}): a spinning receiver never gives up its core, so {}; \
         use --wait hybrid or event with it, or spin without FIFO",
        if opts.rt {
            "--rt"
        } else {
            "realtime.fifo_priority"
        },
        if p.pin {
            "pinned beside the plant on CPU 0 the controller would starve it".to_string()
        } else {
            format!("three spinning processes and the supervisor need 4 cores, and this machine has {cores}")
        }
    );
    Ok(())
}

/// How the receivers wait: `--wait`, else the scenario's `realtime.wait`.
fn wait_choice(opts: &RunOptions, scn: &Scenario) -> WaitChoice {
    opts.wait.map_or(scn.file.realtime.wait, |w| w.choice())
}

/// `--rt` asks for SCHED_FIFO 50, pinning, mlockall and a 1 ns timer slack, on top
/// of the scenario's `[realtime]` table. Not for /dev/cpu_dma_latency = 0: on this
/// kind of VM (a KVM guest idling through haltpoll) it keeps the vCPUs out of halt,
/// the host steals them back (290 ms of steal in a 30 s run, none without) and the
/// loop misses 2-4 times as many deadlines (docs/real-time-loop.md, "The --rt tail"). The scenario
/// can still ask for it (`dma_latency_zero = true`), as on bare metal.
pub(super) fn privileges(opts: &RunOptions, scn: &Scenario) -> Privileges {
    let r = scn.file.realtime;
    Privileges {
        fifo_priority: if opts.rt { Some(50) } else { r.fifo_priority },
        pin: opts.rt || r.pin,
        mlockall: opts.rt || r.mlockall,
        dma_latency_zero: r.dma_latency_zero,
        timer_slack_ns: if opts.rt { Some(1) } else { r.timer_slack_ns },
    }
}

/// What the summary says of the run's set-up.
pub(super) fn run_facts<'a>(
    opts: &'a RunOptions,
    plan: &'a Plan,
    launcher: &Launcher,
    prefix: &'a str,
) -> outputs::RunFacts<'a> {
    let p = privileges(opts, &plan.scenario);
    outputs::RunFacts {
        scenario: &opts.scenario,
        scenario_hash: &plan.scenario.hash,
        controller: plan.controller.name(),
        schedule: opts.schedule,
        wait: launcher.wait.name(),
        tick: launcher.tick.name(),
        epoch_ns: launcher.epoch_ns,
        period_ms: plan.period_ms,
        control_period_s: plan.control_period_s,
        periods_planned: plan.periods,
        rt_requested: p.fifo_priority.is_some() || p.pin || p.mlockall || p.dma_latency_zero,
        prefix,
        cpu_before: (0.0, 0.0),
    }
}

/// Shared memory a run's iceoryx2 segments take at most (every process's ports
/// and data segments, the supervisor's 8,192-sample buffers included): 47 MiB
/// measured as the apparent size of one run's files in `/dev/shm` at layout
/// v10 with a watch, the NMEA server and a pilot client attached (41 MiB
/// before the server's subscriber slot), rounded up with room for the bridge's
/// route publisher and a second watch.
/// tmpfs gives a page only when it is first touched, and a page it cannot give
/// kills the process with SIGBUS, so the whole of it must be free at the start.
const SHM_NEEDED_BYTES: u64 = 56 << 20;

/// Refuses to start when `/dev/shm` has less room than a run may touch: with a
/// 2 MiB `/dev/shm` the plant and the controller died of SIGBUS in their first
/// milliseconds.
pub(super) fn check_shm_space() -> anyhow::Result<()> {
    let Ok(v) = nix::sys::statvfs::statvfs("/dev/shm") else {
        // No /dev/shm to measure: iceoryx2's own error will say what is wrong.
        return Ok(());
    };
    // The C types differ across platforms (u32 on some 32-bit ones).
    #[allow(clippy::unnecessary_cast)]
    let free = v.blocks_available() as u64 * v.fragment_size() as u64;
    let mib = |b: u64| b as f64 / f64::from(1u32 << 20);
    anyhow::ensure!(
        free >= SHM_NEEDED_BYTES,
        "/dev/shm has {:.1} MiB free and a run's shared memory may take up to {:.0} MiB: free space there (`df -h /dev/shm`), or give the container more (`docker run --shm-size=256m`)",
        mib(free),
        mib(SHM_NEEDED_BYTES)
    );
    Ok(())
}

/// The line that says which prefix the run has (what `supervisor watch
/// --prefix` needs) and where it writes.
/// `--nmea-tcp`: the ship must be on a chart, and its address free, before
/// anything starts.
fn check_nmea_tcp(opts: &RunOptions, scenario: &Scenario) -> anyhow::Result<()> {
    let Some(addr) = opts.nmea_tcp else {
        return Ok(());
    };
    anyhow::ensure!(
        opts.nmea_origin.is_some() || scenario.chart_origin().is_some(),
        "--nmea-tcp: {} does not place its ship on a chart (no route file, no bridge or NMEA ship with a fixed origin): give --nmea-origin LAT,LON",
        opts.scenario.display()
    );
    std::net::TcpListener::bind(addr)
        .map(drop)
        .with_context(|| format!("--nmea-tcp {addr}: cannot listen there"))
}

/// `--telemetry` or the scenario's `[telemetry]`: its endpoints, name, rate
/// and key are checked before anything starts, and a TCP address to listen on
/// must be free.
fn check_telemetry(opts: &RunOptions, scenario: &Scenario) -> anyhow::Result<()> {
    let Some(t) = telemetry_plan(opts, scenario) else {
        return Ok(());
    };
    let from = if opts.telemetry_given() {
        "--telemetry".to_string()
    } else {
        format!("{}: [telemetry]", scenario.path.display())
    };
    t.link.check().with_context(|| from.clone())?;
    crate::telemetry::wire::check_ship(&t.ship)
        .map_err(|e| anyhow::anyhow!("--telemetry-ship (or telemetry.ship): {e}"))?;
    anyhow::ensure!(
        (0.1..=100.0).contains(&t.rate_hz),
        "--telemetry-rate-hz {}: expected 0.1 to 100",
        t.rate_hz
    );
    if let Some(f) = &t.command_key {
        crate::telemetry::command::Key::read(f).map_err(|e| {
            anyhow::anyhow!("--telemetry-command-key (or telemetry.remote_command_key_file): {e}")
        })?;
    }
    for e in &t.link.listen {
        if let Some(addr) = e
            .strip_prefix("tcp/")
            .and_then(|a| a.parse::<std::net::SocketAddr>().ok())
        {
            std::net::TcpListener::bind(addr)
                .map(drop)
                .with_context(|| format!("{from} {e}: cannot listen there"))?;
        }
    }
    Ok(())
}

/// What the run's telemetry is to be, if it has one.
pub(crate) struct TelemetryPlan {
    pub(crate) link: crate::telemetry::link::LinkArgs,
    pub(crate) ship: String,
    pub(crate) rate_hz: f64,
    pub(crate) command_key: Option<PathBuf>,
}

/// The run's telemetry: the command line's endpoints, else the scenario's
/// `[telemetry]`; each value the command line gives, else the scenario's.
pub(crate) fn telemetry_plan(opts: &RunOptions, scenario: &Scenario) -> Option<TelemetryPlan> {
    let table = scenario.file.telemetry.as_ref();
    let (listen, connect) = if opts.telemetry_given() {
        (
            opts.telemetry.iter().cloned().collect(),
            opts.telemetry_connect.iter().cloned().collect(),
        )
    } else {
        let t = table?;
        (t.listen.clone(), t.connect.clone())
    };
    let ship = opts
        .telemetry_ship
        .clone()
        .or_else(|| table.and_then(|t| t.ship.clone()))
        .unwrap_or_else(|| {
            let stem = scenario
                .path
                .file_stem()
                .unwrap_or_default()
                .to_string_lossy();
            crate::telemetry::wire::ship_name_from(&stem)
        });
    Some(TelemetryPlan {
        link: crate::telemetry::link::LinkArgs::on(listen, connect),
        ship,
        rate_hz: opts
            .telemetry_rate_hz
            .or_else(|| table.map(|t| t.rate_hz))
            .unwrap_or(10.0),
        command_key: opts
            .telemetry_command_key
            .clone()
            .or_else(|| table.and_then(|t| scenario::telemetry::key_file(&scenario.path, t))),
    })
}

pub(super) fn announcement(prefix: &str, out: &Path) -> String {
    format!(
        "supervisor: run {prefix} into {} (watch it live: supervisor watch --prefix {prefix})\n",
        out.display()
    )
}

/// Creates the output folder with its `config/` and `latency/`, locked for this
/// run; returns the lock and `config/`.
pub(super) fn prepare_out(out: &Path) -> anyhow::Result<(std::fs::File, PathBuf)> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let lock = lock_out(out)?;
    let cfg_dir = out.join("config");
    for d in [cfg_dir.clone(), out.join("latency")] {
        std::fs::create_dir_all(&d).with_context(|| format!("creating {}", d.display()))?;
    }
    Ok((lock, cfg_dir))
}

/// Takes the output folder for this run: two runs writing one folder would mix
/// their configurations and interleave their trajectories. The lock is the
/// kernel's (flock), so a run that died leaves nothing that blocks the next.
pub(super) fn lock_out(out: &Path) -> anyhow::Result<std::fs::File> {
    let path = out.join(".lock");
    let f = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .with_context(|| format!("creating {}", path.display()))?;
    match f.try_lock() {
        Ok(()) => Ok(f),
        Err(std::fs::TryLockError::WouldBlock) => anyhow::bail!(
            "{} is being written by another run (it holds {}): give this one another --out",
            out.display(),
            path.display()
        ),
        Err(std::fs::TryLockError::Error(e)) => {
            Err(e).with_context(|| format!("locking {}", path.display()))
        }
    }
}

/// How this run's processes are started: tick 0 is `--startup-ms` from now.
pub(super) fn launcher(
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
        wait: wait_choice(opts, &plan.scenario),
        spin_us: plan.scenario.file.realtime.hybrid_spin_us,
        tick: opts
            .tick
            .map_or(plan.scenario.file.realtime.tick, |t| t.choice()),
        plant_source: plan.scenario.plant_source(),
        voices: None,
    }
}

/// How long a process may be silent before it is hung: `--hang-periods` loop
/// periods, never less than the `--heartbeat-timeout-ms` floor.
pub(super) fn hang_timeout(opts: &RunOptions, period_ms: f64) -> Duration {
    let periods_ms = f64::from(opts.hang_periods) * period_ms;
    Duration::from_secs_f64(periods_ms.max(opts.heartbeat_timeout_ms as f64) / 1e3)
}

pub(super) fn write_config(dir: &Path, name: &str, text: &str) -> anyhow::Result<PathBuf> {
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, text).with_context(|| format!("writing {}", p.display()))?;
    Ok(p)
}
