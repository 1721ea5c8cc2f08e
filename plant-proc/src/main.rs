//! plant-proc binary. The fixed-rate iceoryx2 loop is issue 4; for now the shell
//! checks a ship file and prints its straight-running equilibrium, so a ship file
//! can be validated from the command line.

use std::path::PathBuf;

use anyhow::Context;
use clap::Parser;
use plant_proc::{MmgModel, Ship};

/// Validate a ship file and print its calm-water equilibrium.
#[derive(Parser)]
#[command(version, about)]
struct Args {
    /// Ship description (TOML).
    #[arg(long)]
    ship: PathBuf,
    /// Rudder variant (default: the `[rudder]` table).
    #[arg(long)]
    rudder_variant: Option<String>,
    /// Approach speed (m/s); default: the ship's design speed.
    #[arg(long)]
    speed_mps: Option<f64>,
    /// Also print the straight-running speed at these propeller revolutions (rpm).
    #[arg(long)]
    rpm: Option<f64>,
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    let ship =
        Ship::load(&args.ship, &[], args.rudder_variant.as_deref()).context("loading the ship")?;
    let speed = args.speed_mps.unwrap_or(ship.design_speed_mps());
    let name = ship.name.clone();
    let model = MmgModel::new(ship, 0.1);
    let rps = model.equilibrium_rps(speed);
    println!(
        "{name}: straight running at {speed:.3} m/s needs {:.2} rpm",
        rps * 60.0
    );
    if let Some(rpm) = args.rpm {
        let at = model.equilibrium_speed_mps(rpm / 60.0);
        println!(
            "{name}: at {rpm} rpm it runs straight at {at:.3} m/s ({:.2} kn)",
            at / 0.514444
        );
    }
    Ok(())
}
