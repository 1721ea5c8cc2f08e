//! `rt-tail`: the default run (`supervisor run`) with each real-time privilege
//! alone and in the combinations `--rt` is made of, with the machine's steal time
//! around each run, so the privilege that makes a tail shows as a row. On a
//! virtual machine the host's stalls count as steal time; a privilege that keeps
//! the vCPUs busy (a DMA latency of 0 keeps them polling) shows up there.
#![allow(clippy::disallowed_methods)] // benchmarks time things

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use anyhow::Context;
use clap::Parser;
use helm_report::Table;

#[derive(Parser)]
#[command(about = "the default run with each real-time privilege alone and combined")]
struct Args {
    /// Runs of each configuration, one after the other.
    #[arg(long, default_value_t = 1)]
    repeat: u32,
    /// Ship seconds of each run (default: the scenario's own duration).
    #[arg(long)]
    duration_s: Option<f64>,
    /// A short smoke run (1 s of ship time each): checks that it works, not the numbers.
    #[arg(long)]
    quick: bool,
    /// The supervisor binary (default: next to this one).
    #[arg(long)]
    supervisor: Option<PathBuf>,
    /// Output folder.
    #[arg(long, default_value = "out/bench/rt-tail")]
    out: PathBuf,
    /// Also write the table, headed by this command, the commit and the machine,
    /// into this Markdown file (a page of `docs/results/`).
    #[arg(long, value_name = "FILE")]
    write_docs: Option<PathBuf>,
}

/// Each configuration: its name and the `supervisor run` arguments that make it.
const CONFIGURATIONS: &[(&str, &[&str])] = &[
    ("none", &[]),
    ("pin-only", &["--set", "realtime.pin=true"]),
    ("mlock-only", &["--set", "realtime.mlockall=true"]),
    ("fifo-only", &["--set", "realtime.fifo_priority=50"]),
    ("dma-only", &["--set", "realtime.dma_latency_zero=true"]),
    (
        "fifo-pin",
        &[
            "--set",
            "realtime.fifo_priority=50",
            "--set",
            "realtime.pin=true",
        ],
    ),
    ("rt", &["--rt"]),
    (
        "rt-with-dma",
        &["--rt", "--set", "realtime.dma_latency_zero=true"],
    ),
];

/// The machine's steal time so far (ticks of 1/USER_HZ s), from /proc/stat.
fn steal_ticks() -> Option<u64> {
    let stat = std::fs::read_to_string("/proc/stat").ok()?;
    let cpu = stat.lines().find(|l| l.starts_with("cpu "))?;
    cpu.split_whitespace().nth(8)?.parse().ok()
}

fn main() -> anyhow::Result<()> {
    let a = Args::parse();
    let machine = helm_report::machine::Machine::at_start();
    let page = bench::harness::page("rt-tail", a.write_docs.as_deref(), &machine);
    anyhow::ensure!(
        (1..=100).contains(&a.repeat),
        "--repeat {}: expected 1 to 100",
        a.repeat
    );
    let sup = bench::harness::supervisor_binary(a.supervisor.as_deref(), "rt-tail")?;
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let duration_s = if a.quick { Some(1.0) } else { a.duration_s };
    let mut table = Table::new([
        "run",
        "in force",
        "loop p50",
        "loop p99",
        "plant wake-up p99.9",
        "wake-up max",
        "misses",
        "periods",
        "steal ticks",
        "exit",
    ]);
    for round in 1..=a.repeat {
        for (name, args) in CONFIGURATIONS {
            let label = if a.repeat > 1 {
                format!("{name}-{round}")
            } else {
                name.to_string()
            };
            eprintln!("rt-tail: {label}");
            table.row(run(&sup, &a.out.join(&label), &label, args, duration_s)?);
        }
    }
    let conditions = serde_json::json!({
        "scenario": "the default (scenarios/paper-retuned.toml), its 2 ms period",
        "ship_seconds_each": duration_s.map_or("the scenario's".to_string(), |d| d.to_string()),
        "repeat": a.repeat,
        "quick": a.quick,
        "steal": "ticks of 1/USER_HZ s (10 ms on Linux) over the run, all CPUs",
    });
    let body = format!(
        "{}\n\nLatencies in microseconds; `in force` is the plant's privileges beside the \
         1 ns timer slack every run has.\n",
        table.markdown().trim_end()
    );
    let title = "rt-tail: each real-time privilege on the default run";
    let text = format!("# {title}\n\n{body}");
    std::fs::write(a.out.join("rt-tail.md"), &text)?;
    print!("{text}");
    match page {
        Some(p) => Ok(p.write(title, &bench::harness::page_body(&conditions, &body))?),
        None => Ok(()),
    }
}

/// One `supervisor run` and its row; a run that did not finish is a row too.
fn run(
    sup: &Path,
    out: &Path,
    label: &str,
    args: &[&str],
    duration_s: Option<f64>,
) -> anyhow::Result<Vec<String>> {
    let mut cmd = Command::new(sup);
    cmd.arg("run").args(args).arg("--out").arg(out);
    if let Some(d) = duration_s {
        cmd.args(["--duration-s", &d.to_string()]);
    }
    let log = out.with_extension("txt");
    let log_file =
        std::fs::File::create(&log).with_context(|| format!("creating {}", log.display()))?;
    let before = steal_ticks();
    let status = cmd
        .stdout(Stdio::from(log_file.try_clone()?))
        .stderr(Stdio::from(log_file))
        .status()
        .with_context(|| format!("starting {}", sup.display()))?;
    let steal = match (before, steal_ticks()) {
        (Some(b), Some(e)) => (e - b).to_string(),
        _ => "n/a".into(),
    };
    let exit = status.code().map_or("signal".into(), |c| c.to_string());
    let summary = out.join("summary.json");
    let Ok(text) = std::fs::read_to_string(&summary) else {
        let mut row = vec![label.to_string(), "no summary.json".into()];
        row.extend(std::iter::repeat_n("-".to_string(), 6));
        row.extend([steal, exit]);
        return Ok(row);
    };
    let s: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("reading {}", summary.display()))?;
    Ok(row_of(label, &s, steal, exit))
}

/// The table row of one run's `summary.json`.
fn row_of(label: &str, s: &serde_json::Value, steal: String, exit: String) -> Vec<String> {
    let us = |v: &serde_json::Value| v.as_f64().map_or("-".into(), |x| format!("{x:.1}"));
    let in_force: Vec<&str> = s["realtime"]["in_force"]["plant"]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(|x| x.as_str())
        .filter(|p| *p != "timer_slack")
        .collect();
    let (lp, wake) = (&s["latency"]["loop"], &s["latency"]["wake_lateness_plant"]);
    vec![
        label.to_string(),
        if in_force.is_empty() {
            "nothing".into()
        } else {
            in_force.join(", ")
        },
        us(&lp["p50_us"]),
        us(&lp["p99_us"]),
        us(&wake["p99_9_us"]),
        us(&wake["max_us"]),
        s["deadline_misses"].to_string(),
        format!("{} of {}", s["periods_completed"], s["periods_planned"]),
        steal,
        exit,
    ]
}
