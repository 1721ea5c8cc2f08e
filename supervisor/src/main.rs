//! `supervisor`: the helmsman command line. Offline tools (manoeuvres, Nomoto
//! identification, sensitivity) link the plant library directly.

use std::path::PathBuf;

use anyhow::Context;
use clap::{Parser, Subcommand, ValueEnum};
use plant_proc::Ship;
use supervisor::manoeuvre::{self, ManoeuvreSetup, Side};
use supervisor::{nomoto, plot, report, sensitivity, validation};

#[derive(Parser)]
#[command(version, about = "helmsman supervisor and offline tools")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// Options shared by every command that loads a ship.
#[derive(clap::Args, Clone)]
struct ShipArgs {
    /// Ship description (TOML).
    #[arg(long, default_value = "scenarios/ships/kvlcc2.toml")]
    ship: PathBuf,
    /// Rudder variant from the ship file (default: its `[rudder]` table).
    #[arg(long)]
    rudder_variant: Option<String>,
    /// Override a ship value, e.g. `--set propeller.x_p_over_lpp=-0.69` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
    /// Integration step (s).
    #[arg(long, default_value_t = 0.5)]
    step_s: f64,
    /// Approach speed (m/s); default: the ship's design speed.
    #[arg(long)]
    speed_mps: Option<f64>,
}

impl ShipArgs {
    fn load(&self) -> anyhow::Result<(Ship, ManoeuvreSetup)> {
        anyhow::ensure!(
            self.step_s.is_finite() && self.step_s > 0.0 && self.step_s <= 5.0,
            "--step-s {}: expected a step in (0, 5] s",
            self.step_s
        );
        let ship = Ship::load(&self.ship, &self.overrides, self.rudder_variant.as_deref())?;
        let mut setup = ManoeuvreSetup::standard(&ship, self.step_s);
        if let Some(speed) = self.speed_mps {
            anyhow::ensure!(
                speed > 0.5 && speed < 20.0,
                "--speed-mps {speed}: expected (0.5, 20) m/s"
            );
            setup.approach_speed_mps = speed;
        }
        Ok((ship, setup))
    }
}

#[derive(Clone, Copy, ValueEnum)]
enum Kind {
    Turning,
    Zigzag,
}

#[derive(Subcommand)]
enum Command {
    /// Run a standard manoeuvre (turning circle or zig-zag) in calm water.
    Manoeuvre {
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
        /// Write a PNG of the track and of heading/rudder against time.
        #[arg(long)]
        plot: Option<PathBuf>,
        /// Write the time series as CSV.
        #[arg(long)]
        csv: Option<PathBuf>,
    },
    /// Fit a first-order Nomoto model to the 10/10 and 20/20 zig-zags.
    IdentifyNomoto {
        #[command(flatten)]
        ship: ShipArgs,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Compare the standard manoeuvres with reference free-running tests.
    Validate {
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
    },
    /// Manoeuvre indices for the uncertain coefficients (spec 1.10 item 5).
    Sensitivity {
        #[command(flatten)]
        ship: ShipArgs,
        /// Study definition: variants as lists of overrides.
        #[arg(long, default_value = "scenarios/kvlcc2-sensitivity.toml")]
        study: PathBuf,
        /// Print JSON instead of a Markdown table.
        #[arg(long)]
        json: bool,
    },
}

fn main() -> anyhow::Result<()> {
    match Cli::parse().command {
        Command::Manoeuvre {
            ship,
            kind,
            rudder_deg,
            check_deg,
            side,
            json,
            plot: plot_path,
            csv,
        } => {
            anyhow::ensure!(
                rudder_deg > 0.0 && rudder_deg <= 35.0,
                "--rudder-deg {rudder_deg}: expected (0, 35]"
            );
            let (ship, setup) = ship.load()?;
            let (text, log, title) = match kind {
                Kind::Turning => {
                    let r = manoeuvre::turning(&ship, &setup, rudder_deg, side)?;
                    let text = if json {
                        serde_json::to_string_pretty(&r)?
                    } else {
                        report::turning_table(&r)
                    };
                    (
                        text,
                        r.log,
                        format!("{} - {rudder_deg} deg turn to {side:?}", ship.name),
                    )
                }
                Kind::Zigzag => {
                    let check = check_deg.unwrap_or(rudder_deg);
                    let r = manoeuvre::zigzag(&ship, &setup, rudder_deg, check, side)?;
                    let text = if json {
                        serde_json::to_string_pretty(&r)?
                    } else {
                        report::zigzag_table(&r)
                    };
                    (
                        text,
                        r.log,
                        format!(
                            "{} - {rudder_deg}/{check} zig-zag, {side:?} first",
                            ship.name
                        ),
                    )
                }
            };
            println!("{text}");
            if let Some(path) = csv {
                report::write_csv(&path, &log)
                    .with_context(|| format!("writing {}", path.display()))?;
            }
            if let Some(path) = plot_path {
                plot::manoeuvre(&path, &title, &log, ship.length_m())
                    .map_err(|e| anyhow::anyhow!("writing {}: {e}", path.display()))?;
                if !json {
                    println!("plot written to {}", path.display());
                }
            }
        }
        Command::IdentifyNomoto { ship, json } => {
            let (ship, setup) = ship.load()?;
            let fit = nomoto::identify(&ship, &setup)?;
            if json {
                println!("{}", serde_json::to_string_pretty(&fit)?);
            } else {
                println!("{}", report::nomoto_table(&fit));
            }
        }
        Command::Validate {
            ship,
            reference,
            json,
        } => {
            let (ship, setup) = ship.load()?;
            let reference = validation::Reference::load(&reference)?;
            let rows = validation::compare(&ship, &setup, &reference)?;
            if json {
                println!("{}", serde_json::to_string_pretty(&rows)?);
            } else {
                println!("{}", validation::markdown(&rows));
            }
        }
        Command::Sensitivity { ship, study, json } => {
            let study_def = sensitivity::Study::load(&study)?;
            let rows = sensitivity::run(
                &ship.ship,
                ship.rudder_variant.as_deref(),
                ship.step_s,
                &study_def,
                |i, n, name| {
                    eprintln!("[{i}/{n}] {name}");
                },
            )?;
            if json {
                println!("{}", serde_json::to_string_pretty(&rows)?);
            } else {
                println!("{}", sensitivity::markdown(&rows));
            }
        }
    }
    Ok(())
}
