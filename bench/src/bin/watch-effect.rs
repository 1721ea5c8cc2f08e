//! `watch-effect`: what `supervisor watch` costs the loop it watches. The real
//! loop (`supervisor run`, default scenario) is run in rounds, each round once
//! without a watcher, once with `watch --plain` and once with the terminal view
//! (in a pseudo-terminal made by `script`, so it draws as it would over ssh),
//! the order turned each round so a drift of the machine does not favour one;
//! and once with the telemetry to the shore on (`--telemetry`, over loopback,
//! with `watch --connect --plain` as the shore). Every period of every run is
//! in the histograms, misses included.
#![allow(clippy::disallowed_methods)] // benchmarks time things

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

use bench::harness::{report, Series};
use clap::Parser;
use helm_report::hgrm::PercentilesUs;
use helm_report::Table;

#[derive(Parser)]
#[command(about = "the loop's latency without and with a `supervisor watch` attached")]
struct Args {
    /// Rounds (each: no watcher, plain, terminal view, telemetry).
    #[arg(long, default_value_t = 4)]
    rounds: usize,
    /// Wall seconds of loop per run.
    #[arg(long, default_value_t = 20.0)]
    seconds_per_run: f64,
    /// Loop period (ms).
    #[arg(long, default_value_t = 2.0)]
    period_ms: f64,
    /// One short round: checks that it works.
    #[arg(long)]
    quick: bool,
    /// The modes to run, comma-separated (default all: none, plain, tui,
    /// telemetry); a table of two is the telemetry's cost alone.
    #[arg(long, value_delimiter = ',')]
    modes: Vec<String>,
    /// A CPU load on every core during every run (stress-ng, else busy threads).
    #[arg(long)]
    load: bool,
    /// The supervisor binary (default: next to this one).
    #[arg(long)]
    supervisor: Option<PathBuf>,
    /// Output folder.
    #[arg(long, default_value = "out/bench/watch-effect")]
    out: PathBuf,
    /// Also write the table, headed by this command, the commit and the machine,
    /// into this Markdown file (a page of `docs/results/`).
    #[arg(long, value_name = "FILE")]
    write_docs: Option<PathBuf>,
}

const MODES: [&str; 4] = ["none", "plain", "tui", "telemetry"];

fn main() -> anyhow::Result<()> {
    let a = Args::parse();
    let machine = helm_report::machine::Machine::at_start();
    let page = bench::harness::page("watch-effect", a.write_docs.as_deref(), &machine);
    let supervisor = bench::harness::supervisor_binary(a.supervisor.as_deref(), "watch-effect")?;
    let (rounds, seconds) = if a.quick {
        (1, 2.0)
    } else {
        (a.rounds, a.seconds_per_run)
    };
    let tui_ok = Command::new("script").arg("--version").output().is_ok();
    for m in &a.modes {
        anyhow::ensure!(
            MODES.contains(&m.as_str()),
            "--modes: {m} is not one of {}",
            MODES.join(", ")
        );
    }
    let asked = |m: &str| a.modes.is_empty() || a.modes.iter().any(|x| x == m);
    let load = a.load.then(bench::load::Load::start);
    let mut merged: Vec<Option<hdrhistogram::Histogram<u64>>> = vec![None; MODES.len()];
    let mut table = Table::new([
        "round", "mode", "periods", "misses", "p50 us", "p99 us", "p99.9 us", "max us",
    ]);
    let mut runs = Vec::new();
    for round in 0..rounds {
        for k in 0..MODES.len() {
            let m = (k + round) % MODES.len();
            if (MODES[m] == "tui" && !tui_ok) || !asked(MODES[m]) {
                continue;
            }
            let dir = a.out.join(format!("round{round}-{}", MODES[m]));
            let (h, misses, periods) = run_once(&supervisor, MODES[m], a.period_ms, seconds, &dir)
                .map_err(anyhow::Error::msg)?;
            let p = PercentilesUs::of(&h);
            eprintln!(
                "watch-effect: round {round} {:>5}: p99 {:.1} us, {misses} misses",
                MODES[m], p.p99_us
            );
            let cells = p.cells();
            table.row([
                round.to_string(),
                MODES[m].to_string(),
                periods.to_string(),
                misses.to_string(),
                cells[1].clone(),
                cells[3].clone(),
                cells[4].clone(),
                cells[6].clone(),
            ]);
            runs.push(serde_json::json!({"round": round, "mode": MODES[m], "periods": periods, "misses": misses, "p99_us": p.p99_us}));
            match &mut merged[m] {
                Some(t) => t.add(&h).map_err(|e| anyhow::anyhow!("{e:?}"))?,
                slot => *slot = Some(h),
            }
        }
    }
    let series: Vec<Series> = MODES
        .iter()
        .zip(merged)
        .map(|(m, h)| Series {
            name: format!("loop-watch-{m}"),
            note: h
                .is_none()
                .then(|| "`script` (util-linux) not installed: no pseudo-terminal".to_string()),
            histogram: h,
        })
        .collect();
    let conditions = serde_json::json!({
        "loop": "supervisor run, default scenario, event schedule; loop latency = state publish to command at the plant, every period (misses included)",
        "period_ms": a.period_ms,
        "seconds_per_run": seconds,
        "rounds": rounds,
        "load": load.as_ref().map_or("none", |l| l.kind),
        "modes": {"none": "no watcher", "plain": "supervisor watch --plain --every-s 1", "tui": "supervisor watch in a 140x45 pseudo-terminal (script), its default 4 frames a second", "telemetry": "supervisor run --telemetry tcp/127.0.0.1:PORT (10 states a second over zenoh) with supervisor watch --connect --plain --every-s 1 as the shore, on the same machine"},
        "runs": runs,
    });
    drop(load);
    let series: Vec<Series> = series
        .into_iter()
        .filter(|s| asked(s.name.trim_start_matches("loop-watch-")))
        .collect();
    let merged = report(&a.out, "loop", &conditions, &series, machine)?;
    println!("{}", table.markdown());
    if let Some(p) = page {
        let body = format!(
            "The loop's latency, every run of a watcher merged.\n\n{merged}\n\n\
             Each run, in the order run (latencies in us):\n\n{}",
            table.markdown()
        );
        p.write(
            "watch-effect: the loop without and with a watcher",
            &bench::harness::page_body(&conditions, &body),
        )?;
    }
    Ok(())
}

/// One run in `mode`; returns the loop histogram, the misses and the periods.
fn run_once(
    supervisor: &Path,
    mode: &str,
    period_ms: f64,
    seconds: f64,
    dir: &Path,
) -> Result<(hdrhistogram::Histogram<u64>, u64, u64), String> {
    let prefix = format!("hmwe{}{mode}", std::process::id());
    let duration_s = (seconds * 1e3 / period_ms).round() * 0.1;
    let endpoint = format!("tcp/127.0.0.1:{}", free_port()?);
    let telemetry = ["--telemetry", &endpoint, "--telemetry-ship", "watch-effect"];
    let run = Command::new(supervisor)
        .args([
            "run",
            "--period-ms",
            &period_ms.to_string(),
            "--duration-s",
            &duration_s.to_string(),
        ])
        .args(["--prefix", &prefix])
        .args(if mode == "telemetry" {
            &telemetry[..]
        } else {
            &[]
        })
        .arg("--out")
        .arg(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| format!("starting {}: {e}", supervisor.display()))?;
    let watcher = start_watcher(supervisor, mode, (&prefix, &endpoint), dir)?;
    let out = run.wait_with_output().map_err(|e| e.to_string())?;
    if let Some(mut w) = watcher {
        // It ends by itself within a frame of the supervisor's end and then
        // removes what it had of the run; a kill would leave its node and the
        // services it held behind. Killed only if it has not ended in 5 s.
        let until = std::time::Instant::now() + std::time::Duration::from_secs(5);
        while matches!(w.try_wait(), Ok(None)) && std::time::Instant::now() < until {
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        let _ = w.kill();
        let _ = w.wait();
    }
    let summary = bench::harness::run_summary(dir, &out)?;
    if mode != "none" {
        let seen = std::fs::read_to_string(watch_file(dir)).unwrap_or_default();
        // The terminal view moves the cursor over unchanged cells, so its words
        // stand apart: "misses" is in the status line once a state was seen.
        let marks: &[&str] = match mode {
            "plain" => &["watch: t "],
            "telemetry" => &["watch: t ", "remote watch-effect: "],
            _ => &["helmsman", &prefix, "misses"],
        };
        if !marks.iter().all(|m| seen.contains(m)) {
            return Err(format!(
                "the {mode} watcher never showed the run ({})",
                watch_file(dir).display()
            ));
        }
    }
    let h = bench::hlog::merged(&dir.join("latency/intervals.hlog"), "loop")?;
    let misses = summary["deadline_misses"].as_u64().unwrap_or(0);
    let periods = summary["periods_completed"].as_u64().unwrap_or(0);
    Ok((h, misses, periods))
}

/// What the watcher wrote, so a run counts only if its watcher really watched.
fn watch_file(dir: &Path) -> PathBuf {
    dir.join("watch.txt")
}

/// A TCP port of loopback nobody listens on now.
fn free_port() -> Result<u16, String> {
    std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .map_err(|e| format!("finding a free port: {e}"))
}

fn start_watcher(
    supervisor: &Path,
    mode: &str,
    (prefix, endpoint): (&str, &str),
    dir: &Path,
) -> Result<Option<Child>, String> {
    let exe = supervisor.display().to_string();
    let file = watch_file(dir);
    let _ = std::fs::create_dir_all(dir);
    let child = match mode {
        "none" => return Ok(None),
        "plain" => {
            let out = std::fs::File::create(&file).map_err(|e| e.to_string())?;
            Command::new(supervisor)
                .args(["watch", "--plain", "--every-s", "1", "--prefix", prefix])
                .stdout(out)
                .stderr(Stdio::null())
                .spawn()
        }
        "telemetry" => {
            let out = std::fs::File::create(&file).map_err(|e| e.to_string())?;
            Command::new(supervisor)
                .args(["watch", "--plain", "--every-s", "1", "--wait-s", "30"])
                .args(["--connect", endpoint])
                .stdout(out)
                .stderr(Stdio::null())
                .spawn()
        }
        // `script` records the screen it drew to the file: the terminal view.
        _ => Command::new("script")
            .args([
                "-qfc",
                &format!("stty cols 140 rows 45; {exe} watch --prefix {prefix}"),
            ])
            .arg(&file)
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn(),
    };
    child
        .map(Some)
        .map_err(|e| format!("starting the {mode} watcher: {e}"))
}
