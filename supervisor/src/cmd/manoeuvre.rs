//! `supervisor manoeuvre`: a standard manoeuvre (turning circle or zig-zag) in
//! calm water.

use std::path::PathBuf;

use anyhow::Context;
use clap::ValueEnum;
use studies::ship::manoeuvre::{self, Side};
use studies::ship::{figure, report};

use super::{create_parent, ShipArgs};

/// Which manoeuvre.
#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum Kind {
    /// A turning circle.
    Turning,
    /// A zig-zag.
    Zigzag,
}

/// Its arguments.
#[derive(clap::Args)]
pub(crate) struct Args {
    #[command(flatten)]
    ship: ShipArgs,
    /// Which manoeuvre.
    #[arg(long)]
    kind: Kind,
    /// Rudder angle (deg).
    #[arg(long, default_value_t = 35.0)]
    rudder_deg: f64,
    /// Check heading for the zig-zag (deg); default: equal to the rudder angle.
    #[arg(long)]
    check_deg: Option<f64>,
    /// Side of the (first) rudder order.
    #[arg(long, value_enum, default_value_t = Side::Starboard)]
    side: Side,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
    /// Write a PNG of the track and of heading/rudder against time (default
    /// file: out/manoeuvre/KIND-RUDDER-SIDE.png).
    #[arg(long, value_name = "FILE")]
    plot: Option<Option<PathBuf>>,
    /// Write the time series as CSV (default file: out/manoeuvre/KIND-RUDDER-SIDE.csv;
    /// columns in docs/ship-model.md, "Standard manoeuvres").
    #[arg(long, value_name = "FILE")]
    csv: Option<Option<PathBuf>>,
}

impl Args {
    /// `out/manoeuvre/turning-35-starboard.EXT`: beside the other commands' output,
    /// never in the folder the command happens to be started from.
    fn default_file(&self, ext: &str) -> PathBuf {
        let kind = match self.kind {
            Kind::Turning => "turning",
            Kind::Zigzag => "zigzag",
        };
        let side = format!("{:?}", self.side).to_lowercase();
        PathBuf::from("out/manoeuvre").join(format!("{kind}-{}-{side}.{ext}", self.rudder_deg))
    }

    fn file(&self, choice: &Option<Option<PathBuf>>, ext: &str) -> Option<PathBuf> {
        choice
            .as_ref()
            .map(|f| f.clone().unwrap_or_else(|| self.default_file(ext)))
    }
}

impl Args {
    /// Sails it and prints the table; writes the CSV and the figure when asked.
    pub(crate) fn run(&self) -> anyhow::Result<()> {
        let m = self;
        let rudder_deg = m.rudder_deg;
        anyhow::ensure!(
            rudder_deg > 0.0 && rudder_deg <= 35.0,
            "--rudder-deg {rudder_deg}: expected (0, 35]"
        );
        let (ship, setup) = m.ship.load()?;
        let side = m.side;
        let (text, log, title) = match m.kind {
            Kind::Turning => {
                let r = manoeuvre::turning(&ship, &setup, rudder_deg, side)?;
                let text = if m.json {
                    serde_json::to_string_pretty(&r)?
                } else {
                    report::turning_table(&r)
                };
                let title = format!("{} - {rudder_deg} deg turn to {side:?}", ship.name);
                (text, r.log, title)
            }
            Kind::Zigzag => {
                let check = m.check_deg.unwrap_or(rudder_deg);
                let r = manoeuvre::zigzag(&ship, &setup, rudder_deg, check, side)?;
                let text = if m.json {
                    serde_json::to_string_pretty(&r)?
                } else {
                    report::zigzag_table(&r)
                };
                let title = format!(
                    "{} - {rudder_deg}/{check} zig-zag, {side:?} first",
                    ship.name
                );
                (text, r.log, title)
            }
        };
        println!("{text}");
        if let Some(path) = m.file(&m.csv, "csv") {
            create_parent(&path)?;
            report::write_csv(&path, &log)
                .with_context(|| format!("writing {}", path.display()))?;
            if !m.json {
                println!("time series written to {}", path.display());
            }
        }
        if let Some(path) = m.file(&m.plot, "png") {
            create_parent(&path)?;
            figure::manoeuvre(&path, &title, &log, ship.length_m())
                .with_context(|| format!("writing {}", path.display()))?;
            if !m.json {
                println!("plot written to {}", path.display());
            }
        }
        Ok(())
    }
}
