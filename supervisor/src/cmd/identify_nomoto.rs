//! `supervisor identify-nomoto`: a first-order Nomoto model fitted to the 10/10
//! and 20/20 zig-zags.

use studies::ship::{nomoto, report};

use super::{DocsPage, ShipArgs};

/// Its arguments.
#[derive(clap::Args)]
pub(crate) struct Args {
    #[command(flatten)]
    ship: ShipArgs,
    /// Print JSON.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    docs: DocsPage,
}

impl Args {
    /// Fits and prints.
    pub(crate) fn run(&self) -> anyhow::Result<()> {
        let page = self.docs.start();
        let (ship, setup) = self.ship.load()?;
        let fit = nomoto::identify(&ship, &setup)?;
        if self.json {
            println!("{}", serde_json::to_string_pretty(&fit)?);
        } else {
            println!("{}", report::nomoto_table(&fit));
        }
        if let Some(p) = page {
            let title = format!(
                "{}: Nomoto model from the zig-zags",
                self.ship.ship.display()
            );
            p.write(
                &title,
                &format!("```text\n{}\n```", report::nomoto_table(&fit).trim_end()),
            )?;
        }
        Ok(())
    }
}
