//! `supervisor sensitivity`: manoeuvre indices for the uncertain coefficients.

use std::path::PathBuf;

use studies::ship::sensitivity;

use super::{found, DocsPage, ShipArgs};

/// Its arguments.
#[derive(clap::Args)]
pub(crate) struct Args {
    #[command(flatten)]
    ship: ShipArgs,
    /// Study definition: variants as lists of overrides.
    #[arg(long, default_value = "scenarios/kvlcc2-sensitivity.toml")]
    study: PathBuf,
    /// Print JSON instead of a Markdown table.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    docs: DocsPage,
}

impl Args {
    /// Runs every variant and prints the table.
    pub(crate) fn run(&self) -> anyhow::Result<()> {
        let page = self.docs.start();
        let study_def = sensitivity::Study::load(&found(&self.study)?)?;
        // The base ship, loaded once so that a bad --set or --speed-mps fails before
        // the first variant, naming the command line's value.
        self.ship.load()?;
        let base = sensitivity::Base {
            ship_path: &found(&self.ship.ship)?,
            overrides: &self.ship.overrides,
            rudder_variant: self.ship.rudder_variant.as_deref(),
            step_s: self.ship.step_s,
            speed_mps: self.ship.speed_mps,
        };
        let rows = sensitivity::study(&base, &study_def, |i, n, name| {
            eprintln!("[{i}/{n}] {name}")
        })?;
        if self.json {
            println!("{}", serde_json::to_string_pretty(&rows)?);
        } else {
            println!("{}", sensitivity::markdown(&rows));
        }
        if let Some(p) = page {
            let title = format!("The manoeuvres' sensitivity: {}", self.study.display());
            p.write(&title, &sensitivity::markdown(&rows))?;
        }
        Ok(())
    }
}
