//! `soak`: the whole loop (`supervisor run`) for a long time at a 10 ms period
//! with a CPU load on every core, not in CI. It samples the resident memory of
//! the supervisor and of each loop process every 10 s (`rss.csv`), and reports
//! what a soak must show: every period run, the deadline misses, the states lost
//! between the plant and the supervisor (gaps in their sequence), the commands
//! refused and the states out of order (none in a sound loop), and each
//! process's memory at the start and the end.
#![allow(clippy::disallowed_methods)] // benchmarks time things

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::Context;
use bench::load::Load;
use clap::Parser;
use helm_report::Table;

#[derive(Parser)]
#[command(about = "the whole loop for a long time under load, memory sampled")]
struct Args {
    /// Wall minutes of loop.
    #[arg(long, default_value_t = 30.0)]
    minutes: f64,
    /// Loop period (ms).
    #[arg(long, default_value_t = 10.0)]
    period_ms: f64,
    /// Without the CPU load.
    #[arg(long)]
    no_load: bool,
    /// Ask for real-time privileges (`supervisor run --rt`).
    #[arg(long)]
    rt: bool,
    /// The supervisor binary (default: next to this one).
    #[arg(long)]
    supervisor: Option<PathBuf>,
    /// A short smoke run (12 s, no load): checks that it works, not the numbers.
    #[arg(long)]
    quick: bool,
    /// Output folder.
    #[arg(long, default_value = "out/bench/soak")]
    out: PathBuf,
    /// Also write the report, headed by this command, the commit and the machine,
    /// into this Markdown file (a page of `docs/results/`).
    #[arg(long, value_name = "FILE")]
    write_docs: Option<PathBuf>,
}

/// Resident memory (KiB) of `pid`, from /proc.
fn rss_kib(pid: u32) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = status.lines().find(|l| l.starts_with("VmRSS:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// The loop's processes: children of `parent`, by the name of their binary.
fn children(parent: u32) -> Vec<(String, u32)> {
    let mut out = Vec::new();
    let Ok(dir) = std::fs::read_dir("/proc") else {
        return out;
    };
    for e in dir.flatten() {
        let Some(pid) = e.file_name().to_str().and_then(|s| s.parse::<u32>().ok()) else {
            continue;
        };
        let Ok(stat) = std::fs::read_to_string(format!("/proc/{pid}/stat")) else {
            continue;
        };
        // pid (comm) state ppid ...: comm may hold spaces, so split after ')'.
        let Some((head, tail)) = stat.rsplit_once(')') else {
            continue;
        };
        let ppid = tail.split_whitespace().nth(1).and_then(|p| p.parse().ok());
        if ppid == Some(parent) {
            let comm = head.split_once('(').map_or("?", |(_, c)| c).to_string();
            out.push((comm, pid));
        }
    }
    out.sort();
    out
}

fn main() -> anyhow::Result<()> {
    let mut a = Args::parse();
    let machine = helm_report::machine::Machine::at_start();
    let page = bench::harness::page("soak", a.write_docs.as_deref(), &machine);
    if a.quick {
        (a.minutes, a.no_load) = (0.2, true);
    }
    anyhow::ensure!(
        a.minutes > 0.0 && a.minutes <= 7.0 * 24.0 * 60.0,
        "--minutes {}: expected (0, 10080]",
        a.minutes
    );
    let sup = bench::harness::supervisor_binary(a.supervisor.as_deref(), "soak")?;
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let load = (!a.no_load).then(Load::start);
    // The default scenario's control period is 0.1 s of ship time.
    let duration_s = a.minutes * 60.0 * (100.0 / a.period_ms);
    let run_dir = a.out.join("run");
    let mut cmd = Command::new(&sup);
    cmd.args(["run", "--period-ms", &a.period_ms.to_string()])
        .args(["--duration-s", &format!("{duration_s}")])
        .arg("--out")
        .arg(&run_dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit());
    if a.rt {
        cmd.arg("--rt");
    }
    let mut child = cmd
        .spawn()
        .with_context(|| format!("starting {}", sup.display()))?;
    let rss = sample_memory(&a.out.join("rss.csv"), &mut child, a.minutes)?;
    drop(load);
    let out = child.wait_with_output()?;
    let (title, body) = report(&a, &run_dir, duration_s, &rss, out.status.code())?;
    let text = format!("# {title}\n\n{body}");
    std::fs::write(a.out.join("soak.md"), &text)?;
    print!("{text}");
    match page {
        Some(p) => Ok(p.write(&title, &body)?),
        None => Ok(()),
    }
}

/// Samples memory every 10 s until `child` exits; returns (name, first, last) KiB.
fn sample_memory(
    csv: &Path,
    child: &mut std::process::Child,
    minutes: f64,
) -> anyhow::Result<Vec<(String, u64, u64)>> {
    use std::io::Write;
    let mut f = std::fs::File::create(csv)?;
    writeln!(f, "wall_s,process,pid,rss_kib")?;
    let started = Instant::now();
    let mut seen: Vec<(String, u64, u64)> = Vec::new();
    let mut next = Duration::from_secs(10);
    while child.try_wait()?.is_none() {
        if started.elapsed() >= next {
            next += Duration::from_secs(10);
            let mut procs = vec![("supervisor".to_string(), child.id())];
            procs.extend(children(child.id()));
            for (name, pid) in procs {
                let Some(kib) = rss_kib(pid) else { continue };
                writeln!(
                    f,
                    "{:.0},{name},{pid},{kib}",
                    started.elapsed().as_secs_f64()
                )?;
                match seen.iter_mut().find(|(n, _, _)| *n == name) {
                    Some(s) => s.2 = kib,
                    None => seen.push((name, kib, kib)),
                }
            }
            f.flush()?;
            let done = 100.0 * (started.elapsed().as_secs_f64() / (minutes * 60.0)).min(1.0);
            // A line a minute into a log; one line rewritten on a terminal.
            if std::io::IsTerminal::is_terminal(&std::io::stderr()) {
                eprint!("\rsoak: {done:5.1} %");
            } else if next.as_secs().is_multiple_of(60) {
                eprintln!("soak: {done:5.1} %");
            }
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    eprintln!();
    Ok(seen)
}

/// The soak's title and its report: the conditions, what the run counted, its
/// latencies and each process's memory.
fn report(
    a: &Args,
    run: &Path,
    duration_s: f64,
    rss: &[(String, u64, u64)],
    code: Option<i32>,
) -> anyhow::Result<(String, String)> {
    let text = std::fs::read_to_string(run.join("summary.json"))
        .with_context(|| format!("reading {}/summary.json", run.display()))?;
    let s: serde_json::Value = serde_json::from_str(&text)?;
    let title = format!(
        "Soak: {} min at {} ms, {}, {}",
        a.minutes,
        a.period_ms,
        if a.no_load { "no load" } else { "under load" },
        if a.rt { "--rt" } else { "no --rt" }
    );
    let conditions = serde_json::json!({
        "command run": format!("supervisor run --period-ms {} --duration-s {duration_s}{}",
            a.period_ms, if a.rt { " --rt" } else { "" }),
        "load": if a.no_load { "none" } else { "stress-ng --cpu (all cores)" },
        "memory": "each process's VmRSS every 10 s (rss.csv)",
    });
    let mut counts = Table::new(["what", "count"]);
    counts.row([
        "supervisor exit code".to_string(),
        code.map_or("killed by a signal".into(), |c| c.to_string()),
    ]);
    counts.row([
        "stop reason".to_string(),
        s["stop_reason"]["reason"]
            .as_str()
            .unwrap_or("-")
            .to_string(),
    ]);
    counts.row([
        "periods".to_string(),
        format!("{} of {}", s["periods_completed"], s["periods_planned"]),
    ]);
    counts.row([
        "deadline misses (late, never came)".to_string(),
        format!(
            "{} ({}, {})",
            s["deadline_misses"], s["missed_periods"]["late"], s["missed_periods"]["never_arrived"]
        ),
    ]);
    counts.row(["states lost".to_string(), s["lost_states"].to_string()]);
    for key in [
        "bad_commands",
        "bad_states",
        "safe_states",
        "restarts",
        "died",
        "hung",
    ] {
        counts.row([key.replace('_', " "), s["faults"][key].to_string()]);
    }
    let mut lat = Table::new(["series", "p50", "p99", "p99.9", "max"]);
    for key in ["loop", "wake_lateness_plant"] {
        let p = &s["latency"][key];
        let us = |k: &str| p[k].as_f64().map_or("-".into(), |x| format!("{x:.1}"));
        lat.row([
            key.to_string(),
            us("p50_us"),
            us("p99_us"),
            us("p99_9_us"),
            us("max_us"),
        ]);
    }
    let mut mem = Table::new(["process", "RSS at 10 s (KiB)", "RSS at the end (KiB)"]);
    for (name, first, last) in rss {
        mem.row([name.clone(), first.to_string(), last.to_string()]);
    }
    let tables = format!(
        "{}\n\nLatencies (us), every period included:\n\n{}\n\n{}\n",
        counts.markdown().trim_end(),
        lat.markdown().trim_end(),
        mem.markdown().trim_end()
    );
    Ok((title, bench::harness::page_body(&conditions, &tables)))
}
