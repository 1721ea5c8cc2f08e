//! `supervisor simulate`: the closed loop offline, through the same library code
//! as the real-time loop.

use std::path::PathBuf;

use clap::ValueEnum;
use control_proc::ControllerKind;
use scenario::{Sailing, Scenario};
use studies::paper::{metrics, simulate};

use super::found;

/// Which controller(s) `simulate` runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum ControllerChoice {
    /// Plain SMC.
    Smc,
    /// AF-SMC.
    Afsmc,
    /// AF-SMC + FTDO.
    AfsmcFtdo,
    /// helmsman's own controller.
    Helm,
    /// The paper's three.
    Paper,
    /// All four: the paper's three and helm.
    All,
}

impl ControllerChoice {
    fn kinds(self) -> Vec<ControllerKind> {
        match self {
            ControllerChoice::Smc => vec![ControllerKind::Smc],
            ControllerChoice::Afsmc => vec![ControllerKind::Afsmc],
            ControllerChoice::AfsmcFtdo => vec![ControllerKind::AfsmcFtdo],
            ControllerChoice::Helm => vec![ControllerKind::Helm],
            ControllerChoice::Paper => ControllerKind::PAPER.to_vec(),
            ControllerChoice::All => ControllerKind::ALL.to_vec(),
        }
    }
}

/// Its arguments.
#[derive(clap::Args)]
pub(crate) struct Args {
    /// Scenario file.
    #[arg(long, default_value = "scenarios/paper-retuned.toml")]
    scenario: PathBuf,
    /// Which controller(s).
    #[arg(long, value_enum, default_value_t = ControllerChoice::All)]
    controller: ControllerChoice,
    /// Output folder.
    #[arg(long, default_value = "out/simulate")]
    out: PathBuf,
    /// Override a scenario value, e.g. `--set design_model="paper"` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
    /// Steer on what the scenario's NMEA ship's sensors say, read by its bridge
    /// (noise, rates, latency, dropouts, and the navigation filter when
    /// `[bridge.filter]` is on), instead of on the exact state: the offline twin of
    /// the hardware-in-the-loop run (`scenarios/paper-hil.toml`).
    #[arg(long)]
    through_sensors: bool,
    #[command(flatten)]
    docs: super::DocsPage,
}

impl Args {
    /// Sails every controller asked for; prints the metrics and the path errors.
    pub(crate) fn run(&self) -> anyhow::Result<()> {
        let page = self.docs.start();
        let scn = Scenario::load_with(&found(&self.scenario)?, &self.overrides)?;
        for n in &scn.notices {
            eprintln!("supervisor: notice: {n}");
        }
        let kinds = self.controller.kinds();
        let sailing = if self.through_sensors {
            Sailing::ThroughSensors
        } else {
            Sailing::Exact
        };
        let bar = indicatif::ProgressBar::new(1000 * kinds.len() as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{prefix:>12} [{bar:40}] {percent:>3}% {elapsed}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        let index: std::collections::HashMap<&str, u64> = kinds
            .iter()
            .enumerate()
            .map(|(i, k)| (k.name(), i as u64))
            .collect();
        let all = simulate::simulate_all(&scn, &kinds, sailing, &self.out, |name, f| {
            bar.set_prefix(name.to_string());
            bar.set_position(1000 * index.get(name).copied().unwrap_or(0) + (1000.0 * f) as u64);
        })?;
        bar.finish_and_clear();
        let tables = metrics::markdown(&scn, &all);
        println!("{tables}");
        // The same measure for every controller: the distance to the planned path.
        let path_errors = std::fs::read_to_string(self.out.join("path_errors.md")).ok();
        if let Some(t) = &path_errors {
            println!("{t}");
        }
        if let Some(p) = page {
            let body = format!("{tables}\n\n{}", path_errors.unwrap_or_default());
            p.write(
                &format!(
                    "{}{}: every controller asked for, offline",
                    scn.file.name,
                    super::with_overrides(&self.overrides)
                ),
                &body,
            )?;
        }
        println!(
        "wrote {}/{{{}}}/trajectory.csv, metrics.json, metrics.md, path_errors.md, fig06..fig12 PNGs",
        self.out.display(),
        kinds.iter().map(|k| k.name()).collect::<Vec<_>>().join(",")
    );
        Ok(())
    }
}
