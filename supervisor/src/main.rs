//! `supervisor`: the helmsman command line: `run` (the real-time loop) and the
//! offline studies. This file is the command line and a dispatch; each
//! subcommand is a file of `cmd/` with its own arguments.
#![allow(clippy::disallowed_methods)] // the supervisor owns the clock and its threads

mod cmd;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(version, about = "helmsman supervisor and offline tools")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run the full loop as real processes over iceoryx2 (the main job).
    Run(supervisor::run::RunOptions),
    /// Every controller on many drawn voyages (paths, sea states, currents,
    /// model mismatch), in parallel; `campaign merge` joins shards.
    Campaign(cmd::campaign::CampaignArgs),
    /// Check a scenario, write a new one, or write the reference of every key.
    #[command(subcommand)]
    Scenario(cmd::scenario::ScenarioCmd),
    /// Watch a running loop live: track, errors, rudder and latency in the terminal.
    Watch(supervisor::watch::WatchArgs),
    /// Tell chart plotters and Signal K servers about a running loop: NMEA 0183 over TCP (port 10110).
    NmeaServer(supervisor::nmea_server::NmeaServerArgs),
    /// Tell the shore about a running loop over zenoh (`watch --connect` shows it).
    Telemetry(supervisor::telemetry::TelemetryArgs),
    /// Write a running loop to a recording Rerun's viewer opens (.rrd; needs
    /// the `record` feature).
    Record(supervisor::record::RecordArgs),
    /// Command a running loop's track-control system: status, standby,
    /// heading DEG, track, ack [NUMBER].
    Pilot(cmd::pilot::Args),
    /// Draw the figures of one or more trajectory.csv files, overlaid.
    Plot(cmd::plot::Args),
    /// Run a standard manoeuvre (turning circle or zig-zag) in calm water.
    Manoeuvre(cmd::manoeuvre::Args),
    /// Read a route from a chart plotter or ECDIS (GPX, RTZ, NMEA WPL+RTE) and
    /// show it as the loop would steer it.
    Route(cmd::route::Args),
    /// Fit a first-order Nomoto model to the 10/10 and 20/20 zig-zags.
    IdentifyNomoto(cmd::identify_nomoto::Args),
    /// Run the closed loop offline (the same library code as the real-time loop).
    Simulate(cmd::simulate::Args),
    /// Every controller through the scenario's sensors (the offline twin of its
    /// hardware-in-the-loop run): exact, raw, filtered and smoothed.
    Sensors(cmd::sensors::Args),
    /// FTDO settling time against the initial error (table and PNG).
    FtdoConvergence(cmd::ftdo_convergence::Args),
    /// Compare the standard manoeuvres with reference free-running tests.
    Validate(cmd::validate::Args),
    /// Manoeuvre indices for the uncertain coefficients (docs/design/ship-model.md).
    Sensitivity(cmd::sensitivity::Args),
}

/// The command line, every value-taking option of every subcommand accepting a
/// negative number as its value (`--duration-s -5` reaches the range check with
/// its message, instead of clap taking `-5` for an unknown flag).
fn cli_command() -> clap::Command {
    fn negatives_are_values(c: clap::Command) -> clap::Command {
        c.mut_args(|a| {
            if a.get_action().takes_values() && !a.is_positional() {
                a.allow_negative_numbers(true)
            } else {
                a
            }
        })
        .mut_subcommands(negatives_are_values)
    }
    negatives_are_values(<Cli as clap::CommandFactory>::command())
}

fn parse_cli() -> Cli {
    let matches = cli_command().get_matches();
    <Cli as clap::FromArgMatches>::from_arg_matches(&matches).unwrap_or_else(|e| e.exit())
}

#[cfg(test)]
mod cli_tests;

/// Errors are one line of causes, `error: what: why`, never Rust's debug form or
/// a backtrace (`RUST_BACKTRACE` in the environment included): they are for the
/// person at the terminal. Exit code 1 (docs/faults.md, "Exit codes").
fn main() {
    if let Err(e) = dispatch(parse_cli()) {
        eprintln!("supervisor: error: {e:#}");
        std::process::exit(1);
    }
}

fn dispatch(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Run(opts) => cmd::run::run(opts),
        Command::Campaign(a) => cmd::campaign::campaign_cmd(&a),
        Command::Scenario(c) => cmd::scenario::scenario_cmd(&c),
        Command::Watch(a) => supervisor::watch::watch(&a),
        Command::NmeaServer(a) => supervisor::nmea_server::serve(&a),
        Command::Telemetry(a) => supervisor::telemetry::serve(&a),
        Command::Record(a) => supervisor::record::serve(&a),
        Command::Pilot(a) => a.run(),
        Command::Plot(a) => a.run(),
        Command::Manoeuvre(a) => a.run(),
        Command::Route(a) => a.run(),
        Command::IdentifyNomoto(a) => a.run(),
        Command::Simulate(a) => a.run(),
        Command::Sensors(a) => a.run(),
        Command::FtdoConvergence(a) => a.run(),
        Command::Validate(a) => a.run(),
        Command::Sensitivity(a) => a.run(),
    }
}
