//! plant-proc: the ship as a fixed-rate process, one file per subcommand.
//! `run`: the simulated plant of a loop (`sim.rs`); `bridge`: a real ship's
//! sensors in its place (`bridge/`); `nmea-ship`: the simulated ship speaking
//! NMEA (`nmea_ship.rs`); `check`: a ship file (`check.rs`).
#![allow(clippy::disallowed_methods)] // the shell owns the clock and its threads

mod bridge;
mod check;
mod inbox;
mod nmea_ship;
mod sim;

use std::path::PathBuf;

use clap::{Parser, Subcommand};
use rt_shell::{CommonArgs, TimingArgs};

#[derive(Parser)]
#[command(version, about = "helmsman plant process")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run as the plant of a loop (started by `supervisor run`).
    Run {
        /// The real ship: the sensor bridge, with its `[bridge]` settings in the
        /// configuration file, in place of the simulation.
        #[arg(long)]
        bridge: bool,
        #[command(flatten)]
        common: CommonArgs,
        #[command(flatten)]
        timing: TimingArgs,
    },
    /// A real ship's sensors in place of the simulation: NMEA in, the same state
    /// samples out, rudder orders as HTC/ROR; or a log replayed to a CSV.
    Bridge(bridge::BridgeArgs),
    /// The simulated ship speaking only NMEA 0183 (GGA, RMC, VTG, HDT, ROT, RSA)
    /// and obeying HTC/ROR rudder orders: the far end of a hardware-in-the-loop run.
    NmeaShip(nmea_ship::NmeaShipArgs),
    /// Validate a ship file and print its calm-water equilibrium.
    Check {
        /// Ship description (TOML).
        #[arg(long)]
        ship: PathBuf,
        /// Rudder variant (default: the `[rudder]` table).
        #[arg(long)]
        rudder_variant: Option<String>,
        /// Approach speed (m/s); default: the ship's design speed.
        #[arg(long)]
        speed_mps: Option<f64>,
        /// Also print the straight-running speed at these revolutions (rpm).
        #[arg(long)]
        rpm: Option<f64>,
    },
}

fn main() {
    match Cli::parse().command {
        Command::Check {
            ship,
            rudder_variant,
            speed_mps,
            rpm,
        } => std::process::exit(check::check(
            &ship,
            rudder_variant.as_deref(),
            speed_mps,
            rpm,
        )),
        Command::Run {
            bridge: false,
            common,
            timing,
        } => rt_shell::exit_with(sim::SPEC.program, sim::run(&common, &timing)),
        Command::Run {
            bridge: true,
            common,
            timing,
        } => rt_shell::exit_with("plant-proc run --bridge", bridge::run(&common, &timing)),
        Command::Bridge(args) => std::process::exit(bridge::main(&args)),
        Command::NmeaShip(args) => std::process::exit(nmea_ship::main(&args)),
    }
}
