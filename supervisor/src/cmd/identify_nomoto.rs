//! `supervisor identify-nomoto`: a first-order Nomoto model fitted to the 10/10
//! and 20/20 zig-zags.

use studies::ship::{nomoto, report};

use super::ShipArgs;

/// Its arguments.
#[derive(clap::Args)]
pub(crate) struct Args {
    #[command(flatten)]
    ship: ShipArgs,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

impl Args {
    /// Fits and prints.
    pub(crate) fn run(&self) -> anyhow::Result<()> {
        let (ship, setup) = self.ship.load()?;
        let fit = nomoto::identify(&ship, &setup)?;
        if self.json {
            println!("{}", serde_json::to_string_pretty(&fit)?);
        } else {
            println!("{}", report::nomoto_table(&fit));
        }
        Ok(())
    }
}
