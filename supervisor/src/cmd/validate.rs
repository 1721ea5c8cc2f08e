//! `supervisor validate`: the standard manoeuvres against reference free-running
//! tests, and the IMO MSC.137(76) criteria.

use std::path::PathBuf;

use studies::ship::{imo, validation};

use super::{found, DocsPage, ShipArgs};

/// Its arguments.
#[derive(clap::Args)]
pub(crate) struct Args {
    #[command(flatten)]
    ship: ShipArgs,
    /// Reference results.
    #[arg(
        long,
        default_value = "scenarios/reference/simman2008-marin-kvlcc2.toml"
    )]
    reference: PathBuf,
    /// Print JSON instead of a Markdown table.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    docs: DocsPage,
}

impl Args {
    /// Compares and prints.
    pub(crate) fn run(&self) -> anyhow::Result<()> {
        let page = self.docs.start();
        let (ship, setup) = self.ship.load()?;
        let reference = validation::Reference::load(&found(&self.reference)?)?;
        let rows = validation::compare(&ship, &setup, &reference)?;
        let imo = imo::judge(&ship, &setup)?;
        let l_over_v_s = ship.length_m() / setup.approach_speed_mps;
        if self.json {
            let all = serde_json::json!({ "comparison": rows, "imo_msc137": imo, "l_over_v_s": l_over_v_s });
            println!("{}", serde_json::to_string_pretty(&all)?);
        }
        let tables = format!(
            "{}\n\n{}",
            validation::markdown(&rows),
            imo::markdown(&imo, l_over_v_s)
        );
        if !self.json {
            println!("{tables}");
        }
        if let Some(p) = page {
            let title = format!(
                "{}: the standard manoeuvres against {}",
                self.ship.ship.display(),
                self.reference.display()
            );
            p.write(&title, &tables)?;
        }
        Ok(())
    }
}
