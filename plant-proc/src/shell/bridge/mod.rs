//! The sensor bridge: a real ship in place of the simulated plant. As
//! `plant-proc run --bridge`, started by the supervisor, it is the loop's plant
//! (`live.rs`); as `plant-proc bridge --replay FILE --speed max --dump-csv OUT`, it
//! turns a log into the states the loop would have seen (`offline.rs`).

mod input;
mod live;
mod offline;
mod output;

use std::path::PathBuf;

use ipc_types::exit_code;
use plant_proc::bridge::{BridgeConfig, LogFormat};

pub use live::run;

/// Input format, as `--format` takes it.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum FormatArg {
    /// NMEA 0183 sentences.
    Nmea0183,
    /// canboat PLAIN/FAST NMEA 2000 lines.
    N2kPlain,
}

/// `plant-proc bridge` arguments.
#[derive(Debug, Clone, clap::Args)]
pub struct BridgeArgs {
    /// Replay this recorded log (instead of the settings' input).
    #[arg(long, value_name = "FILE")]
    pub replay: Option<PathBuf>,
    /// Replay pacing: realtime, max, or a speed-up factor such as 10.
    #[arg(long)]
    pub speed: Option<String>,
    /// Input format.
    #[arg(long, value_enum)]
    pub format: Option<FormatArg>,
    /// Bridge settings: a scenario with a [bridge] table, or a file of its keys
    /// (default: scenarios/bridge-defaults.toml, built in).
    #[arg(long, value_name = "FILE")]
    pub settings: Option<PathBuf>,
    /// Write one row per published state to this CSV (with --replay and --speed max).
    #[arg(long, value_name = "FILE")]
    pub dump_csv: Option<PathBuf>,
    /// Period of the states in --dump-csv (s): the loop's control period.
    #[arg(long, default_value_t = 0.1)]
    pub period_s: f64,
}

/// Runs the subcommand; the exit code.
pub fn main(args: &BridgeArgs) -> i32 {
    let mut cfg = match &args.settings {
        Some(p) => match BridgeConfig::load(p) {
            Ok(c) => c,
            Err(e) => {
                eprintln!("plant-proc bridge: {e}");
                return exit_code::CONFIG;
            }
        },
        None => BridgeConfig::defaults(),
    };
    if let Some(f) = args.format {
        cfg.format = match f {
            FormatArg::Nmea0183 => LogFormat::Nmea0183,
            FormatArg::N2kPlain => LogFormat::N2kPlain,
        };
    }
    if let Some(s) = &args.speed {
        cfg.replay_speed = s.clone();
    }
    if let Err(e) = cfg.speed() {
        eprintln!(
            "plant-proc bridge: --speed {}: expected {e}",
            cfg.replay_speed
        );
        return exit_code::CONFIG;
    }
    match (&args.replay, &args.dump_csv) {
        (Some(log), Some(out)) => offline::dump(&cfg, log, out, args.period_s),
        _ => {
            eprintln!(
                "plant-proc bridge: nothing to do: give --replay FILE --speed max --dump-csv OUT.csv, \
                 or start it from the supervisor with a scenario whose [plant] source = \"bridge\""
            );
            exit_code::CONFIG
        }
    }
}
