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
    /// Output folder.
    #[arg(long, default_value = "out/bench/soak")]
    out: PathBuf,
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
    let a = Args::parse();
    let sup = a.supervisor.clone().unwrap_or_else(|| {
        std::env::current_exe()
            .ok()
            .and_then(|p| p.parent().map(|d| d.join("supervisor")))
            .unwrap_or_else(|| PathBuf::from("supervisor"))
    });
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
    report(&a, &run_dir, &rss, out.status.code())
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

fn report(
    a: &Args,
    run: &Path,
    rss: &[(String, u64, u64)],
    code: Option<i32>,
) -> anyhow::Result<()> {
    let text = std::fs::read_to_string(run.join("summary.json"))
        .with_context(|| format!("reading {}/summary.json", run.display()))?;
    let s: serde_json::Value = serde_json::from_str(&text)?;
    let loop_p = &s["latency"]["loop"];
    let mut md = format!(
        "# Soak: {} min at {} ms, load {}, --rt {}\n\nsupervisor exit code {code:?}; periods {} of {}; deadline misses {}; states lost {}; bad commands {}; bad states {}; safe states {}\n\nloop latency (us): p50 {} p99 {} p99.9 {} max {}\n\n| process | RSS at 10 s (KiB) | RSS at the end (KiB) |\n|---|---|---|\n",
        a.minutes,
        a.period_ms,
        if a.no_load { "off" } else { "stress-ng --cpu (all cores)" },
        a.rt,
        s["periods_completed"],
        s["periods_planned"],
        s["deadline_misses"],
        s["lost_states"],
        s["faults"]["bad_commands"],
        s["faults"]["bad_states"],
        s["faults"]["safe_states"],
        loop_p["p50_us"],
        loop_p["p99_us"],
        loop_p["p99_9_us"],
        loop_p["max_us"],
    );
    for (name, first, last) in rss {
        md.push_str(&format!("| {name} | {first} | {last} |\n"));
    }
    std::fs::write(a.out.join("soak.md"), &md)?;
    print!("{md}");
    Ok(())
}
