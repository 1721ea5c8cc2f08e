//! `supervisor campaign`: the command line of the studies' campaign (issue 11):
//! run a campaign or a shard of one, or merge shards, and write runs.csv,
//! summary.md and .json, and the pictures.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use clap::{Args, Subcommand};
use control_proc::ControllerKind;
use studies::campaign::rows::{self, CsvRows};
use studies::campaign::{self, draw::CampaignFile, output, summary, Plan};

/// `supervisor campaign ...`.
#[derive(Args)]
#[command(args_conflicts_with_subcommands = true)]
pub(crate) struct CampaignArgs {
    /// `merge DIR... --out DIR` joins shards.
    #[command(subcommand)]
    pub merge: Option<CampaignCommand>,
    /// Draws in the whole campaign.
    #[arg(long, default_value_t = 1000)]
    pub runs: u64,
    /// Seed of the draws.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output folder.
    #[arg(long, default_value = "out/campaign")]
    pub out: PathBuf,
    /// Controllers, comma-separated (`smc,afsmc,afsmc-ftdo,helm`; default all).
    #[arg(long, value_delimiter = ',')]
    pub controllers: Vec<String>,
    /// Run only shard I of N (`I/N`, I from 0): the runs whose index is I modulo N.
    #[arg(long)]
    pub shard: Option<String>,
    /// 50 draws, for a quick look or CI (overrides --runs).
    #[arg(long)]
    pub quick: bool,
    /// The campaign file (what is drawn, and how runs are judged).
    #[arg(long, default_value = "scenarios/campaign.toml")]
    pub file: PathBuf,
    /// Leave out the pictures.
    #[arg(long)]
    pub no_figures: bool,
    /// Threads to sail on (default: SLURM_CPUS_PER_TASK when a Slurm job sets
    /// it, else one per core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Override a value of the base scenario for every draw (repeatable), e.g.
    /// `--set 'guidance.law="ilos"'`; after the campaign file's `base_set`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
    #[command(flatten)]
    pub docs: super::DocsPage,
}

/// Subcommands of `campaign`.
#[derive(Subcommand)]
pub(crate) enum CampaignCommand {
    /// Join the shards in DIR... into one campaign in --out.
    Merge {
        /// Shard folders, each with its runs.csv and campaign.json.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output folder.
        #[arg(long, default_value = "out/campaign")]
        out: PathBuf,
        /// Leave out the pictures.
        #[arg(long)]
        no_figures: bool,
        /// Merge even when draws are missing (a shard failed), saying which.
        #[arg(long)]
        partial: bool,
    },
}

/// What a campaign folder records of how it was made (`campaign.json`), so a
/// merge can check its shards belong together and draw the worst runs again.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize, PartialEq)]
struct Made {
    file: PathBuf,
    seed: u64,
    runs: u64,
    shard: (u64, u64),
    controllers: Vec<String>,
    /// The `--set` overrides of the base scenario.
    #[serde(default)]
    set: Vec<String>,
}

fn parse_shard(text: Option<&str>) -> anyhow::Result<(u64, u64)> {
    let Some(t) = text else { return Ok((0, 1)) };
    let (i, n) = t
        .split_once('/')
        .with_context(|| format!("--shard {t}: expected I/N, as 3/8"))?;
    let (i, n): (u64, u64) = (
        i.trim()
            .parse()
            .with_context(|| format!("--shard {t}: I is not a number"))?,
        n.trim()
            .parse()
            .with_context(|| format!("--shard {t}: N is not a number"))?,
    );
    if n == 0 || i >= n {
        bail!("--shard {t}: expected 0 <= I < N");
    }
    Ok((i, n))
}

fn controllers(names: &[String]) -> anyhow::Result<Vec<ControllerKind>> {
    if names.is_empty() {
        return Ok(ControllerKind::ALL.to_vec());
    }
    names
        .iter()
        .map(|n| {
            ControllerKind::from_name(n).with_context(|| {
                let all: Vec<_> = ControllerKind::ALL.iter().map(|k| k.name()).collect();
                format!(
                    "--controllers: unknown controller `{n}`, expected one of {}",
                    all.join(", ")
                )
            })
        })
        .collect()
}

/// The threads to sail on: `--threads`, else the CPUs a Slurm job was given,
/// else one per core.
fn threads(given: Option<usize>) -> anyhow::Result<usize> {
    if let Some(n) = given {
        anyhow::ensure!((1..=4096).contains(&n), "--threads {n}: expected 1 to 4096");
        return Ok(n);
    }
    if let Ok(v) = std::env::var("SLURM_CPUS_PER_TASK") {
        return match v.trim().parse::<usize>() {
            Ok(n) if n >= 1 => Ok(n),
            _ => bail!("SLURM_CPUS_PER_TASK={v:?}: expected a number of CPUs (or give --threads)"),
        };
    }
    Ok(std::thread::available_parallelism().map_or(1, usize::from))
}

/// Runs `supervisor campaign`.
pub(crate) fn campaign_cmd(a: &CampaignArgs) -> anyhow::Result<()> {
    if let Some(CampaignCommand::Merge {
        dirs,
        out,
        no_figures,
        partial,
    }) = &a.merge
    {
        return merge_cmd(dirs, out, *no_figures, *partial);
    }
    let runs = if a.quick { 50 } else { a.runs };
    if runs == 0 {
        bail!("--runs 0: expected at least one draw");
    }
    let file_path = helm_config::shipped::locate(&a.file)?;
    let mut file = CampaignFile::load(&file_path)?;
    file.base_set.extend(a.overrides.iter().cloned());
    let plan = Plan {
        file,
        file_path,
        seed: a.seed,
        runs,
        shard: parse_shard(a.shard.as_deref())?,
        controllers: controllers(&a.controllers)?,
    };
    let n = plan.indices().len() as u64;
    let threads = threads(a.threads)?;
    eprintln!(
        "campaign: {n} of {runs} draws (shard {}/{}), {} controllers, {threads} threads",
        plan.shard.0,
        plan.shard.1,
        plan.controllers.len(),
    );
    let bar = indicatif::ProgressBar::new(n);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "  [{bar:40}] {pos}/{len} draws {elapsed} (eta {eta})",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    let page = a.docs.start();
    let t = std::time::Instant::now();
    let rows = campaign::run_on_threads(&plan, threads, &|| bar.inc(1))?;
    bar.finish_and_clear();
    eprintln!("campaign: {n} draws in {:.1} s", t.elapsed().as_secs_f64());
    let made = Made {
        file: a.file.clone(),
        seed: a.seed,
        runs,
        shard: plan.shard,
        controllers: plan
            .controllers
            .iter()
            .map(|k| k.name().to_string())
            .collect(),
        set: a.overrides.clone(),
    };
    let out = &a.out;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    output::write_csv(&out.join("runs.csv"), &rows)?;
    drop(rows);
    let md = write_all(out, &plan, &made, !a.no_figures)?;
    if let Some(p) = page {
        p.write(
            &format!(
                "The campaign: {runs} drawn voyages, seed {}{}",
                a.seed,
                super::with_overrides(&a.overrides)
            ),
            &md,
        )?;
    }
    Ok(())
}

/// Everything but `runs.csv` (already in `out`), from it, a row at a time:
/// one campaign and a merge of its shards write the same bytes.
fn write_all(out: &Path, plan: &Plan, made: &Made, figures: bool) -> anyhow::Result<String> {
    std::fs::write(
        out.join("campaign.json"),
        serde_json::to_string_pretty(made)?,
    )?;
    let rows = &CsvRows::new(&out.join("runs.csv"));
    let s = summary::summarise(plan.seed, rows)?;
    std::fs::write(out.join("summary.json"), serde_json::to_string_pretty(&s)?)?;
    let md = summary::markdown_with_rows(&s, rows)?;
    std::fs::write(out.join("summary.md"), &md)?;
    println!("{md}");
    if figures {
        campaign::figures::cdfs(&out.join("cdf.png"), rows)?;
        campaign::figures::against_sea(&out.join("against_sea.png"), rows)?;
        campaign::figures::worst_draws(out, plan, rows)?;
    }
    println!(
        "wrote {}/runs.csv, summary.md, summary.json, campaign.json{}",
        out.display(),
        if figures {
            ", cdf.png, against_sea.png, worst_*.png"
        } else {
            ""
        }
    );
    Ok(md)
}

fn merge_cmd(dirs: &[PathBuf], out: &Path, no_figures: bool, partial: bool) -> anyhow::Result<()> {
    let mut shards = Vec::new();
    let mut first: Option<Made> = None;
    let mut covered = Vec::new();
    for d in dirs {
        let p = d.join("campaign.json");
        let text =
            std::fs::read_to_string(&p).with_context(|| format!("reading {}", p.display()))?;
        let made: Made = serde_json::from_str(&text).with_context(|| format!("{}", p.display()))?;
        if let Some(f) = &first {
            if (f.seed, f.runs, &f.controllers, &f.file, &f.set)
                != (
                    made.seed,
                    made.runs,
                    &made.controllers,
                    &made.file,
                    &made.set,
                )
            {
                bail!(
                    "{}: another campaign (seed, runs, controllers, file or --set differ from {})",
                    p.display(),
                    dirs[0].display()
                );
            }
        }
        covered.push(made.shard);
        first.get_or_insert(made);
        shards.push(d.join("runs.csv"));
    }
    let Some(made) = first else {
        bail!("no shard given")
    };
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    // Merged beside the real name, which it takes only once judged whole.
    let part = out.join("runs.csv.part");
    let merged = rows::merge_files(&shards, &part).inspect_err(|_| {
        let _ = std::fs::remove_file(&part);
    })?;
    if merged.draws != made.runs {
        let of = made.shard.1;
        let missing: Vec<u64> = (0..of).filter(|i| !covered.contains(&(*i, of))).collect();
        let what = format!(
            "{} of {} draws present; shards {missing:?} of {of} missing",
            merged.draws, made.runs
        );
        // A failed shard must not make a campaign that looks whole.
        if !partial {
            let _ = std::fs::remove_file(&part);
            bail!("campaign merge: {what}: did a shard fail? (--partial merges what there is)");
        }
        eprintln!("campaign merge: warning: {what} (--partial)");
    }
    let runs_csv = out.join("runs.csv");
    std::fs::rename(&part, &runs_csv)
        .with_context(|| format!("renaming {} to {}", part.display(), runs_csv.display()))?;
    let file_path = helm_config::shipped::locate(&made.file)?;
    let mut file = CampaignFile::load(&file_path)?;
    file.base_set.extend(made.set.iter().cloned());
    let plan = Plan {
        file,
        file_path,
        seed: made.seed,
        runs: made.runs,
        shard: (0, 1),
        controllers: controllers(&made.controllers)?,
    };
    let whole = Made {
        shard: (0, 1),
        ..made
    };
    write_all(out, &plan, &whole, !no_figures).map(drop)
}
