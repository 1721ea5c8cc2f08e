//! `campaign-speed`: the time a whole campaign takes on this machine, every
//! controller on every draw, over all cores (issue 11's target: 1,000 draws with
//! the four controllers in under two minutes on two cores). No figures: the
//! draws, the sailing and the metrics only, as `supervisor campaign` runs them.
#![allow(clippy::disallowed_methods)] // benchmarks time things

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use clap::Parser;
use control_proc::ControllerKind;
use helm_report::machine::Machine;
use studies::campaign::{draw::CampaignFile, run, Plan};

#[derive(Parser)]
#[command(about = "the wall time of a whole campaign")]
struct Args {
    /// Draws.
    #[arg(long, default_value_t = 1000)]
    runs: u64,
    /// Seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// The campaign file.
    #[arg(long, default_value = "scenarios/campaign.toml")]
    file: PathBuf,
    /// 20 draws: checks that it works.
    #[arg(long)]
    quick: bool,
    /// Output folder.
    #[arg(long, default_value = "out/bench/campaign")]
    out: PathBuf,
}

fn main() -> anyhow::Result<()> {
    let a = Args::parse();
    let runs = if a.quick { 20 } else { a.runs };
    let plan = Plan {
        file: CampaignFile::load(&a.file)?,
        file_path: a.file.clone(),
        seed: a.seed,
        runs,
        shard: (0, 1),
        controllers: ControllerKind::ALL.to_vec(),
    };
    let machine = Machine::at_start();
    let t = Instant::now();
    let rows = run(&plan, &|| {})?;
    let wall_s = t.elapsed().as_secs_f64();
    let sailed_s: f64 = rows
        .iter()
        .filter_map(|r| r.measured.time_to_last_waypoint_s)
        .sum();
    let summary = serde_json::json!({
        "draws": runs,
        "controllers": plan.controllers.iter().map(|k| k.name()).collect::<Vec<_>>(),
        "runs": rows.len(),
        "wall_s": wall_s,
        "ship_seconds_to_the_last_waypoint": sailed_s,
        "threads": std::thread::available_parallelism().map_or(1, usize::from),
        "machine": machine.at_end(),
    });
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    std::fs::write(
        a.out.join("summary.json"),
        serde_json::to_string_pretty(&summary)?,
    )?;
    println!(
        "campaign-speed: {runs} draws x {} controllers = {} runs in {wall_s:.1} s",
        plan.controllers.len(),
        rows.len()
    );
    Ok(())
}
