//! `merge-memory`: the peak memory and wall time of `supervisor campaign
//! merge` over shards of 1,000 to 100,000 draws, to show that the merge's
//! memory does not grow with the draws. The shards hold the campaign's real
//! draws (`draw` of the seed and index, as a campaign makes them) with
//! measurements made up from a hash of the draw, so that 100,000 draws take
//! seconds to write instead of hours to sail; the merge cannot tell.
#![allow(clippy::disallowed_methods)] // benchmarks time things

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use anyhow::{bail, Context};
use clap::Parser;
use control_proc::ControllerKind;
use helm_report::machine::Machine;
use helm_report::Table;
use studies::campaign::draw::{draw, CampaignFile};
use studies::campaign::output::{csv_line, COLUMNS};
use studies::campaign::RunRow;
use studies::track::measure::Measured;

#[derive(Parser)]
#[command(about = "peak memory of a campaign merge against the number of draws")]
struct Args {
    /// Draws of each campaign merged, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "1000,10000,100000")]
    draws: Vec<u64>,
    /// Shards each campaign is cut into.
    #[arg(long, default_value_t = 8)]
    shards: u64,
    /// 200 and 2,000 draws: checks that it works.
    #[arg(long)]
    quick: bool,
    /// The campaign file whose draws the shards hold.
    #[arg(long, default_value = "scenarios/campaign.toml")]
    file: PathBuf,
    /// Seed of the draws.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// The supervisor to run (default: the one beside this program).
    #[arg(long)]
    supervisor: Option<PathBuf>,
    /// Where the shards and merges go (removed after each).
    #[arg(long, default_value = "out/bench/merge-memory")]
    work: PathBuf,
    /// Also write the table as a results page.
    #[arg(long)]
    write_docs: Option<PathBuf>,
    /// Run the command after `--` as the only child and print its peak
    /// resident memory in KiB (how each merge is measured on its own).
    #[arg(long, hide = true)]
    measure: bool,
    #[arg(last = true, hide = true)]
    command: Vec<String>,
}

fn main() -> anyhow::Result<()> {
    let a = Args::parse();
    if a.measure {
        return measure(&a.command);
    }
    let machine = Machine::at_start();
    let page = bench::harness::page("merge-memory", a.write_docs.as_deref(), &machine);
    let draws = if a.quick {
        vec![200, 2000]
    } else {
        a.draws.clone()
    };
    let sup = match &a.supervisor {
        Some(p) => p.clone(),
        None => std::env::current_exe()?.with_file_name("supervisor"),
    };
    let mut t = Table::new(
        [
            "draws",
            "rows",
            "runs.csv (MB)",
            "figures",
            "merge wall (s)",
            "peak resident (MiB)",
        ]
        .map(String::from)
        .to_vec(),
    );
    for &n in &draws {
        let dir = a.work.join(n.to_string());
        let _ = std::fs::remove_dir_all(&dir);
        let shards = write_shards(&a, n, &dir)?;
        for figures in [false, true] {
            let out = dir.join(if figures { "merged-figures" } else { "merged" });
            let mut cmd = vec![sup.display().to_string(), "campaign".into(), "merge".into()];
            cmd.extend(shards.iter().map(|s| s.display().to_string()));
            cmd.extend(["--out".into(), out.display().to_string()]);
            if !figures {
                cmd.push("--no-figures".into());
            }
            let started = Instant::now();
            let kib = measured(&cmd)?;
            let wall_s = started.elapsed().as_secs_f64();
            let csv = out.join("runs.csv");
            let bytes = std::fs::metadata(&csv)
                .with_context(|| format!("{}", csv.display()))?
                .len();
            let rows = n * ControllerKind::ALL.len() as u64;
            let mib = kib as f64 / 1024.0;
            eprintln!("merge-memory: {n} draws, figures {figures}: {wall_s:.1} s, {mib:.1} MiB");
            t.row(vec![
                n.to_string(),
                rows.to_string(),
                format!("{:.1}", bytes as f64 / 1e6),
                if figures { "drawn" } else { "none" }.into(),
                format!("{wall_s:.1}"),
                format!("{mib:.1}"),
            ]);
        }
        std::fs::remove_dir_all(&dir)?;
    }
    let body = format!(
        "`supervisor campaign merge` of {} shards of the four controllers' rows, \
         without the figures (`--no-figures`) and with them (the worst draw of \
         each controller sailed again and drawn): peak resident memory of the \
         merge process (getrusage of it alone), wall time, and the merged \
         file's size.\n\n{}\n\
         The shards hold the campaign's real draws with made-up measurements \
         (a hash of the draw), so that they can be written in seconds; the \
         merge reads, sorts and summarises them as it would sailed ones.\n",
        a.shards,
        t.markdown()
    );
    println!("{body}");
    if let Some(p) = page {
        p.write("Campaign merge: memory against the draws", &body)?;
    }
    Ok(())
}

/// Writes `n` draws cut into the shards' folders as `supervisor campaign
/// --shard I/N` leaves them; returns the folders.
fn write_shards(a: &Args, n: u64, dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let file = CampaignFile::load(&a.file)?;
    let names: Vec<&str> = ControllerKind::ALL.iter().map(|k| k.name()).collect();
    let mut dirs = Vec::new();
    let mut writers = Vec::new();
    for i in 0..a.shards {
        let d = dir.join(format!("shard-{i}"));
        std::fs::create_dir_all(&d)?;
        let made = serde_json::json!({
            "file": a.file, "seed": a.seed, "runs": n, "shard": [i, a.shards],
            "controllers": names, "set": [],
        });
        std::fs::write(
            d.join("campaign.json"),
            serde_json::to_string_pretty(&made)?,
        )?;
        let mut w = BufWriter::new(std::fs::File::create(d.join("runs.csv"))?);
        writeln!(w, "{}", COLUMNS.join(","))?;
        writers.push(w);
        dirs.push(d);
    }
    for k in 0..n {
        let d = draw(&file, a.seed, k);
        let w = &mut writers[(k % a.shards) as usize];
        for (c, name) in names.iter().enumerate() {
            let row = RunRow {
                draw: d.clone(),
                controller: (*name).to_string(),
                measured: made_up(k * 16 + c as u64),
                route_check: None,
            };
            writeln!(w, "{}", csv_line(&row))?;
        }
    }
    for w in writers {
        w.into_inner().map_err(|e| e.into_error())?.sync_all()?;
    }
    Ok(dirs)
}

/// A uniform number in [0, 1) from `k` (splitmix64).
fn unit(k: u64) -> f64 {
    let mut z = k.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    (z ^ (z >> 31)) as f64 / 2f64.powi(64)
}

/// Measurements of the right sizes, some turns never reached, some ships lost.
fn made_up(k: u64) -> Measured {
    let u = |i: u64| unit(k * 8 + i);
    let rms = 20.0 + 200.0 * u(0);
    Measured {
        rms_path_error_m: rms,
        max_path_error_m: rms * (2.0 + u(1)),
        max_near_turns_m: (u(2) > 0.02).then(|| rms * (1.5 + u(3))),
        mean_second_halves_m: rms * 0.3 * u(4),
        rudder_total_variation_deg: 100.0 + 900.0 * u(5),
        time_saturated_s: 1000.0 * u(6) * u(6),
        time_to_last_waypoint_s: (u(7) > 0.01).then(|| 1000.0 + 3000.0 * u(3)),
        final_path_error_m: rms * u(2),
        lost: u(7) <= 0.01,
    }
}

/// Runs `cmd` through this program's `--measure`, so that the peak memory of
/// its children is the merge's alone; returns it in KiB.
fn measured(cmd: &[String]) -> anyhow::Result<u64> {
    let me = std::env::current_exe()?;
    let out = Command::new(me)
        .arg("--measure")
        .arg("--")
        .args(cmd)
        .output()
        .context("starting the measurement")?;
    if !out.status.success() {
        bail!(
            "{} failed: {}",
            cmd.join(" "),
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let text = String::from_utf8_lossy(&out.stdout);
    text.lines()
        .last()
        .and_then(|l| l.trim().parse().ok())
        .with_context(|| format!("no peak memory in {text:?}"))
}

fn measure(cmd: &[String]) -> anyhow::Result<()> {
    let Some((program, args)) = cmd.split_first() else {
        bail!("--measure: no command after --");
    };
    let status = Command::new(program)
        .args(args)
        .stdout(std::process::Stdio::null())
        .status()
        .with_context(|| format!("starting {program}"))?;
    if !status.success() {
        bail!("{program} exited with {status}");
    }
    let usage = nix::sys::resource::getrusage(nix::sys::resource::UsageWho::RUSAGE_CHILDREN)?;
    println!("{}", usage.max_rss());
    Ok(())
}
