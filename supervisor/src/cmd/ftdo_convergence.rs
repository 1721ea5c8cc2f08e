//! `supervisor ftdo-convergence`: the observer's settling time against its
//! initial error.

use std::path::PathBuf;

use anyhow::Context;
use scenario::Scenario;
use studies::paper::convergence;

use super::{found, DocsPage};

/// Its arguments.
#[derive(clap::Args)]
pub(crate) struct Args {
    /// Scenario whose observer gains and control period to use.
    #[arg(long, default_value = "scenarios/paper.toml")]
    scenario: PathBuf,
    /// Settling tolerance on |Delta_hat - Delta| (rad/s).
    #[arg(long, default_value_t = 1e-5)]
    tolerance: f64,
    /// Write the figure here.
    #[arg(long)]
    plot: Option<PathBuf>,
    #[command(flatten)]
    docs: DocsPage,
}

impl Args {
    /// Prints the table, and draws the figure when asked.
    pub(crate) fn run(&self) -> anyhow::Result<()> {
        let page = self.docs.start();
        let scn = Scenario::load(&found(&self.scenario)?)?;
        let rows = convergence::settling_table(
            scn.file.observer,
            scn.file.timing.control_period_s,
            self.tolerance,
        );
        let table = convergence::markdown(&rows, self.tolerance);
        println!("{table}");
        if let Some(p) = page {
            let title = format!("The observer's settling time: {}", self.scenario.display());
            p.write(&title, &table)?;
        }
        if let Some(p) = &self.plot {
            convergence::plot(p, &rows).with_context(|| format!("writing {}", p.display()))?;
            println!("plot written to {}", p.display());
        }
        Ok(())
    }
}
