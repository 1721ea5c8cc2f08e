//! `loop-sweep`: the real three-process loop (`supervisor run`) swept over
//! periods, schedules, tick strategies, real-time privileges and a CPU load on
//! both cores, with the timer floor measured under the same conditions (in a
//! thread of this process while the loop runs, or just before it), so the
//! loop's overhead over the operating system is a ratio taken side by side.
#![allow(clippy::disallowed_methods)] // benchmarks time things

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Duration;

use bench::harness::{report, Series};
use bench::load::Load;
use bench::rt::RtArgs;
use bench::timer::Floor;
use clap::Parser;
use hdrhistogram::Histogram;
use helm_report::hgrm::PercentilesUs;
use helm_report::Table;
use rt_shell::TickStrategy;

#[derive(Parser)]
#[command(about = "the whole loop swept over periods, schedules, privileges and load")]
struct Args {
    /// Periods (ms).
    #[arg(long, value_delimiter = ',', default_values_t = [10.0, 5.0, 2.0, 1.0, 0.5])]
    periods_ms: Vec<f64>,
    /// Schedules.
    #[arg(long, value_delimiter = ',', default_values_t = ["event".to_string(), "time".to_string()])]
    schedules: Vec<String>,
    /// Without and with --rt (`off,on`), or one of them.
    #[arg(long, value_delimiter = ',', default_values_t = ["off".to_string(), "on".to_string()])]
    rt: Vec<String>,
    /// Without and with a CPU load on every core (`off,on`), or one of them.
    #[arg(long, value_delimiter = ',', default_values_t = ["off".to_string(), "on".to_string()])]
    load: Vec<String>,
    /// Wall seconds of loop per configuration.
    #[arg(long, default_value_t = 20.0)]
    seconds_per_run: f64,
    /// Wall seconds of timer floor before each run (`--floors before`).
    #[arg(long, default_value_t = 5.0)]
    floor_seconds: f64,
    /// When the timer floor is measured: `during` the run (a thread of this
    /// process waking at the same period, same privileges, for as long as the
    /// run), `before` it, or both (`before,during`: each configuration runs
    /// twice, which shows what the floor's thread costs the loop).
    #[arg(long, value_delimiter = ',', default_values_t = ["during".to_string()])]
    floors: Vec<String>,
    /// How the loops keep their period (`sleep`, `timerfd`); the floor waits
    /// the same way.
    #[arg(long, value_delimiter = ',', default_values_t = ["sleep".to_string()])]
    ticks: Vec<String>,
    /// The receivers' waits to sweep (`event`, `spin`, `hybrid`).
    #[arg(long, value_delimiter = ',', default_values_t = ["event".to_string()])]
    waits: Vec<String>,
    /// One short configuration (2 ms, event, no --rt, no load): checks that it works.
    #[arg(long)]
    quick: bool,
    /// The supervisor binary (default: next to this one).
    #[arg(long)]
    supervisor: Option<PathBuf>,
    /// Output folder.
    #[arg(long, default_value = "out/bench/loop-sweep")]
    out: PathBuf,
    /// Only draw the per-group figures again from the runs already in --out.
    #[arg(long)]
    plot_only: bool,
    /// Also write the table, headed by this command, the commit and the machine,
    /// into this Markdown file (a page of `docs/results/`).
    #[arg(long, value_name = "FILE")]
    write_docs: Option<PathBuf>,
}

struct Config {
    period_ms: f64,
    schedule: String,
    wait: String,
    tick: String,
    floor: String,
    rt: bool,
    load: bool,
}

impl Config {
    /// `2ms-event`, `2ms-event-spin-timerfd-rt-load-floorbefore`: the
    /// receivers' wait, the tick and the floor are named when they are not the
    /// defaults (`event`, `sleep`, `during`).
    fn name(&self) -> String {
        let unless = |v: &str, default: &str, prefix: &str| {
            if v == default {
                String::new()
            } else {
                format!("-{prefix}{v}")
            }
        };
        format!(
            "{}ms-{}{}{}{}{}{}",
            self.period_ms,
            self.schedule,
            unless(&self.wait, "event", ""),
            unless(&self.tick, "sleep", ""),
            if self.rt { "-rt" } else { "" },
            if self.load { "-load" } else { "" },
            unless(&self.floor, "during", "floor"),
        )
    }

    fn tick(&self) -> anyhow::Result<TickStrategy> {
        <TickStrategy as clap::ValueEnum>::from_str(&self.tick, true)
            .map_err(|e| anyhow::anyhow!("--ticks {}: {e}", self.tick))
    }
}

struct Outcome {
    config: Config,
    loop_latency: PercentilesUs,
    floor: PercentilesUs,
    /// The floor's wake-ups later than a period: what the loop's misses are held to.
    floor_over_period: u64,
    run: RunFacts,
}

/// A run's loop histogram and facts, or why there are none.
type LoopRun = Result<(Histogram<u64>, RunFacts), String>;

/// What a run's summary says besides its loop histogram.
struct RunFacts {
    misses: u64,
    periods: u64,
    cores_busy: f64,
    /// Why it stopped, when not as planned.
    not_completed: Option<String>,
    /// p99 of the parts of the loop ([`PARTS`]), us; NaN where not measured.
    parts_p99_us: Vec<f64>,
    /// The loop's periods, tick 0 to the last planned tick (monotonic ns).
    window_ns: (u64, u64),
}

/// The histograms a run's summary holds besides the loop's, as their p99 in the
/// second table: where a period's time goes.
const PARTS: [&str; 6] = [
    "hop_state",
    "compute_controller",
    "hop_command",
    "compute_observer",
    "compute_plant",
    "wake_lateness_plant",
];

fn configs(a: &Args) -> Vec<Config> {
    if a.quick {
        return vec![Config {
            period_ms: 2.0,
            schedule: "event".into(),
            wait: "event".into(),
            tick: a.ticks.first().cloned().unwrap_or_else(|| "sleep".into()),
            floor: a.floors.first().cloned().unwrap_or_else(|| "during".into()),
            rt: false,
            load: false,
        }];
    }
    let mut v = Vec::new();
    for load in &a.load {
        for rt in &a.rt {
            for schedule in &a.schedules {
                for (wait, tick) in pairs(&a.waits, &a.ticks) {
                    for &period_ms in &a.periods_ms {
                        for floor in &a.floors {
                            v.push(Config {
                                period_ms,
                                schedule: schedule.clone(),
                                wait: wait.clone(),
                                tick: tick.clone(),
                                floor: floor.clone(),
                                rt: rt == "on",
                                load: load == "on",
                            });
                        }
                    }
                }
            }
        }
    }
    v
}

/// Every (a, b) of two lists.
fn pairs<'a>(a: &'a [String], b: &'a [String]) -> impl Iterator<Item = (&'a String, &'a String)> {
    a.iter().flat_map(move |x| b.iter().map(move |y| (x, y)))
}

fn main() -> anyhow::Result<()> {
    let a = Args::parse();
    let machine = helm_report::machine::Machine::at_start();
    let page = bench::harness::page("loop-sweep", a.write_docs.as_deref(), &machine);
    let supervisor = bench::harness::supervisor_binary(a.supervisor.as_deref(), "loop-sweep")?;
    if a.plot_only {
        return plot_groups(&a.out, &configs(&a));
    }
    let (run_s, floor_s) = if a.quick {
        (2.0, 1.0)
    } else {
        (a.seconds_per_run, a.floor_seconds)
    };
    let all = configs(&a);
    let mut outcomes = Vec::new();
    // Configurations that gave no loop histogram, and why: rows of the table too.
    let mut failed: Vec<(String, String)> = Vec::new();
    let mut series = Vec::new();
    let n = all.len();
    for (i, c) in all.into_iter().enumerate() {
        let name = c.name();
        eprintln!("loop-sweep: [{}/{n}] {name}", i + 1);
        let period = Duration::from_secs_f64(c.period_ms / 1e3);
        let (floor, run) = measure_config(&c, &supervisor, (run_s, floor_s), &a.out.join(&name))?;
        let floor_over_period = floor.count_between(period.as_nanos() as u64 + 1, u64::MAX);
        let (histogram, note) = match run {
            Ok((loop_h, run)) => {
                outcomes.push(Outcome {
                    loop_latency: PercentilesUs::of(&loop_h),
                    floor: PercentilesUs::of(&floor),
                    floor_over_period,
                    config: c,
                    run,
                });
                (Some(loop_h), None)
            }
            Err(e) => {
                failed.push((name.clone(), e.clone()));
                (None, Some(e))
            }
        };
        series.push(Series {
            name: format!("{name}-loop"),
            histogram,
            note,
        });
        series.push(Series {
            name: format!("{name}-floor"),
            histogram: Some(floor),
            note: None,
        });
    }
    let table = sweep_table(&outcomes, &failed);
    println!("loop-sweep (latencies in us)\n{}", table.text());
    let conditions = serde_json::json!({
        "loop": "supervisor run, default scenario; loop latency = state publish to command at the plant, every period (misses included)",
        "floor": "wake-up lateness of a thread of loop-sweep at the same period, same privileges, load and tick strategy, during the run (or just before it: a name ending -floorbefore)",
        "seconds_per_run": run_s,
        "floor_seconds": floor_s,
        "waits": a.waits,
        "ticks": a.ticks,
        "floors": a.floors,
        "quick": a.quick,
        "sweep": outcomes.iter().map(|o| serde_json::json!({
            "config": o.config.name(),
            "misses": o.run.misses,
            "periods": o.run.periods,
            "misses_per_100k": 1e5 * o.run.misses as f64 / o.run.periods.max(1) as f64,
            "cores_busy": o.run.cores_busy,
            "not_completed": o.run.not_completed,
            "loop_p99_us": o.loop_latency.p99_us,
            "floor_p99_us": o.floor.p99_us,
            "loop_p99_over_floor_p99": o.loop_latency.p99_us / o.floor.p99_us,
            "floor_later_than_a_period": o.floor_over_period,
        })).collect::<Vec<_>>(),
        "shortest_zero_miss_period_ms": shortest_zero_miss(&outcomes),
    });
    if let Some(p) = &page {
        write_docs(p, &outcomes, &table, run_s, floor_s)?;
    }
    // The page, when asked for, has the sweep's own table (above).
    report(
        &a.out,
        "loop-sweep: loop latency and timer floor",
        &conditions,
        &series,
        machine,
    )?;
    plot_groups(&a.out, &configs(&a))
}

/// One figure per schedule, privileges and load: the loop latency of every
/// period swept, read back from each run's interval log.
#[cfg(feature = "plots")]
fn plot_groups(out: &Path, configs: &[Config]) -> anyhow::Result<()> {
    type Runs = Vec<(String, hdrhistogram::Histogram<u64>)>;
    let mut groups: std::collections::BTreeMap<String, Runs> = std::collections::BTreeMap::new();
    for c in configs {
        let log = out.join(c.name()).join("latency/intervals.hlog");
        let Ok(h) = bench::hlog::merged(&log, "loop") else {
            continue;
        };
        let key = c
            .name()
            .split_once('-')
            .map_or(String::new(), |(_, k)| k.to_string());
        groups
            .entry(key)
            .or_default()
            .push((format!("{} ms", c.period_ms), h));
    }
    for (key, runs) in &groups {
        let path = out.join(format!("loop-{key}.png"));
        bench::harness::draw(
            &path,
            format!("loop latency, {key}: every period, misses included"),
            runs.iter().map(|(n, h)| (n.clone(), h)).collect(),
        )?;
    }
    Ok(())
}

#[cfg(not(feature = "plots"))]
fn plot_groups(_: &Path, _: &[Config]) -> anyhow::Result<()> {
    Ok(())
}

/// One configuration's loop run and its timer floor (during or before it, as
/// the configuration says), under its privileges and load.
fn measure_config(
    c: &Config,
    supervisor: &Path,
    (run_s, floor_s): (f64, f64),
    dir: &Path,
) -> anyhow::Result<(Histogram<u64>, LoopRun)> {
    let load = c.load.then(Load::start);
    let rt = RtArgs {
        pin: c.rt,
        fifo_priority: c.rt.then_some(50),
        mlockall: c.rt,
        // The loop's privileges: --rt leaves the DMA latency alone, and the
        // default scenario sets a 1 ns timer slack with or without --rt.
        dma_latency_zero: false,
        timer_slack_ns: Some(1),
    };
    let period = Duration::from_secs_f64(c.period_ms / 1e3);
    let tick = c.tick()?;
    let (floor, run) = if c.floor == "before" {
        let floor = bench::timer::measure(period, Duration::from_secs_f64(floor_s), rt, tick);
        (floor, run_loop(supervisor, c, run_s, dir))
    } else {
        let stop = Arc::new(AtomicBool::new(false));
        let during = Floor::start(period, rt, tick, None, stop);
        let run = run_loop(supervisor, c, run_s, dir);
        // The loop's periods only: not the supervisor's start-up or its
        // figures at the end, which the loop does not see either.
        let (from, to) = run.as_ref().map_or((0, 0), |(_, f)| f.window_ns);
        (during.finish_within(from, to), run)
    };
    drop(load);
    Ok((floor, run))
}

/// Runs `supervisor run` for one configuration; returns the loop histogram, the
/// misses and the periods.
fn run_loop(supervisor: &Path, c: &Config, seconds: f64, dir: &Path) -> LoopRun {
    // A folder left by an earlier sweep would be read back as this run's when the
    // run writes nothing (refused before it starts): it goes first.
    match std::fs::remove_dir_all(dir) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
            return Err(format!("clearing {}: {e}", dir.display()));
        }
        _ => {}
    }
    let periods = (seconds * 1e3 / c.period_ms).round().max(10.0);
    // The default scenario's control period is 0.1 ship seconds.
    let duration_s = periods * 0.1;
    let mut cmd = Command::new(supervisor);
    cmd.arg("run")
        .args([
            "--period-ms",
            &c.period_ms.to_string(),
            "--duration-s",
            &duration_s.to_string(),
        ])
        .args([
            "--schedule",
            &c.schedule,
            "--wait",
            &c.wait,
            "--tick",
            &c.tick,
        ])
        .arg("--out")
        .arg(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    if c.rt {
        cmd.arg("--rt");
    }
    let out = cmd
        .output()
        .map_err(|e| format!("starting {}: {e}", supervisor.display()))?;
    let summary = bench::harness::run_summary(dir, &out)?;
    let h = bench::hlog::merged(&dir.join("latency/intervals.hlog"), "loop")?;
    let facts = RunFacts {
        misses: summary["deadline_misses"].as_u64().unwrap_or(0),
        periods: summary["periods_planned"].as_u64().unwrap_or(0),
        cores_busy: summary["cpu"]["cores_busy"].as_f64().unwrap_or(f64::NAN),
        not_completed: (summary["completed"] != true).then(|| {
            summary["stop_reason"]["reason"]
                .as_str()
                .unwrap_or("unknown")
                .to_string()
        }),
        window_ns: {
            let epoch = summary["epoch_monotonic_ns"].as_u64().unwrap_or(0);
            let periods = summary["periods_planned"].as_u64().unwrap_or(0);
            (epoch, epoch + (periods as f64 * c.period_ms * 1e6) as u64)
        },
        parts_p99_us: PARTS
            .iter()
            .map(|p| summary["latency"][p]["p99_us"].as_f64().unwrap_or(f64::NAN))
            .collect(),
    };
    Ok((h, facts))
}

fn shortest_zero_miss(outcomes: &[Outcome]) -> serde_json::Value {
    let mut groups = std::collections::BTreeMap::new();
    for o in outcomes.iter().filter(|o| o.run.misses == 0) {
        let c = &o.config;
        let key = format!(
            "{}{}{}",
            c.schedule,
            if c.rt { "-rt" } else { "" },
            if c.load { "-load" } else { "" }
        );
        let e = groups.entry(key).or_insert(f64::INFINITY);
        *e = f64::min(*e, c.period_ms);
    }
    serde_json::to_value(groups).unwrap_or_default()
}

fn sweep_table(outcomes: &[Outcome], failed: &[(String, String)]) -> Table {
    let mut t = Table::new([
        "config",
        "loop p50",
        "loop p99",
        "loop p99.9",
        "loop max",
        "floor p99",
        "p99 ratio",
        "misses",
        "floor > period",
        "per 100k",
        "cores busy",
        "ended",
    ]);
    for o in outcomes {
        let us = |x: f64| format!("{x:.1}");
        let r = &o.run;
        t.row([
            o.config.name(),
            us(o.loop_latency.p50_us),
            us(o.loop_latency.p99_us),
            us(o.loop_latency.p99_9_us),
            us(o.loop_latency.max_us),
            us(o.floor.p99_us),
            format!("{:.2}", o.loop_latency.p99_us / o.floor.p99_us),
            r.misses.to_string(),
            o.floor_over_period.to_string(),
            format!("{:.0}", 1e5 * r.misses as f64 / r.periods.max(1) as f64),
            format!("{:.2}", r.cores_busy),
            r.not_completed
                .clone()
                .unwrap_or_else(|| "completed".into()),
        ]);
    }
    for (name, why) in failed {
        let mut cells = vec![name.clone()];
        cells.extend(std::iter::repeat_n("-".to_string(), 10));
        // One line of the reason: the run's own first error line.
        cells.push(why.lines().next().unwrap_or("").replace('|', "/"));
        t.row(cells);
    }
    t
}

/// The p99 of each part of the loop, per configuration.
fn parts_table(outcomes: &[Outcome]) -> Table {
    let mut t = Table::new(std::iter::once("config").chain(PARTS.iter().copied()));
    for o in outcomes {
        t.row(
            std::iter::once(o.config.name())
                .chain(o.run.parts_p99_us.iter().map(|v| format!("{v:.1}"))),
        );
    }
    t
}

/// The results page: the tables under this command, the commit and the machine.
fn write_docs(
    page: &helm_report::results::Page,
    outcomes: &[Outcome],
    table: &Table,
    run_s: f64,
    floor_s: f64,
) -> anyhow::Result<()> {
    let body = format!(
        "`supervisor run` on the default scenario, {run_s} s of loop per row; the floor is \
         the wake-up lateness of a thread of `loop-sweep` at the same period with the same \
         privileges, load and tick strategy, measured while the loop runs (a name ending \
         `-floorbefore`: for {floor_s} s just before). \"floor > period\" counts the \
         floor's wake-ups later than a period, what the loop's misses are held to. Latencies in microseconds; every period is in the loop \
         histogram (late commands at their true latency, commands that never came at their \
         hold time). A name says the period, the schedule, the receivers' wait when it is \
         not `event`, `-timerfd` when the loops keep their period with a periodic timerfd, `-rt` for `--rt` (FIFO 50, pinning, mlockall) and `-load` for \
         `stress-ng --cpu 2`; every row has the default scenario's 1 ns timer slack. \
         \"cores busy\" is the loop's processes' CPU time over the wall time.\n\n{}\n\
         Where a period's time goes, p99 of each part (us): the state's hop to the \
         controller, its step, the command's hop, the observer's update, the plant's \
         period with publishing, and the plant's wake-up lateness.\n\n{}",
        table.markdown(),
        parts_table(outcomes).markdown()
    );
    page.write("The whole loop: latency beside the timer floor", &body)?;
    Ok(())
}
