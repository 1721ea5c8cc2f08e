//! The sensor bridge: a real ship in place of the simulated plant. As
//! `plant-proc run --bridge`, started by the supervisor, it is the loop's plant
//! (`live.rs`); as `plant-proc bridge --replay FILE --speed max --dump-csv OUT`, it
//! turns a log into the states the loop would have seen (`offline.rs`).

mod input;
mod live;
mod monitor;
mod offline;
mod output;

use std::path::PathBuf;

use ipc_types::exit_code;
use sensor_bridge::{BridgeConfig, Input, LogFormat, Speed};

pub(crate) use live::run;

/// A log to replay, open: a regular file (a folder, a FIFO or a device such as
/// `/dev/zero` is not a recorded log). It is read as a stream, so its size does
/// not bound the memory.
pub(crate) fn open_replay(path: &std::path::Path) -> std::io::Result<std::fs::File> {
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        return Err(std::io::Error::other(
            "not a regular file (a folder, a FIFO or a device): a replay is a recorded log",
        ));
    }
    std::fs::File::open(path)
}

/// Feeds `file` to `reader` a buffer at a time; `each` runs after every buffer
/// (to take the events it made ready) and may stop the reading by returning false.
pub(crate) fn stream_log(
    mut file: impl std::io::Read,
    reader: &mut sensor_bridge::replay::LogReader,
    mut each: impl FnMut(&mut sensor_bridge::replay::LogReader) -> bool,
) -> std::io::Result<()> {
    let mut buf = vec![0u8; 64 * 1024];
    loop {
        let n = match file.read(&mut buf) {
            Ok(0) => break,
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(e),
        };
        reader.push(&buf[..n]);
        if !each(reader) {
            return Ok(());
        }
    }
    reader.finish();
    each(reader);
    Ok(())
}

/// Input format, as `--format` takes it.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub(crate) enum FormatArg {
    /// NMEA 0183 sentences.
    Nmea0183,
    /// canboat PLAIN/FAST NMEA 2000 lines.
    N2kPlain,
    /// NMEA 2000 frames as `candump -L` logs them.
    Candump,
    /// NMEA 2000 frames as a YDWG-02 gateway sends them (raw).
    Ydwg,
    /// NMEA 2000 messages in Actisense N2K ASCII.
    ActisenseAscii,
}

/// `plant-proc bridge` arguments.
#[derive(Debug, Clone, clap::Args)]
pub(crate) struct BridgeArgs {
    /// Replay this recorded log (instead of the settings' input).
    #[arg(long, value_name = "FILE")]
    pub replay: Option<PathBuf>,
    /// Read live from udp:PORT, tcp:HOST:PORT or serial:DEVICE@BAUD (instead of the
    /// settings' input), showing a status line every second.
    #[arg(long, value_name = "SPEC")]
    pub input: Option<String>,
    /// With a live input or a paced replay: stop after this long (s).
    #[arg(long)]
    pub duration_s: Option<f64>,
    /// Replay pacing: realtime, max, or a speed-up factor such as 10.
    #[arg(long)]
    pub speed: Option<String>,
    /// Input format.
    #[arg(long, value_enum)]
    pub format: Option<FormatArg>,
    /// Pace a replay by line order, this many lines a second, ignoring its times
    /// (for a log whose clock is broken; bridge.pace_lines_hz).
    #[arg(long, value_name = "HZ")]
    pub pace_lines_hz: Option<f64>,
    /// Bridge settings: a scenario with a [bridge] table, or a file of its keys
    /// (default: scenarios/bridge-defaults.toml, built in).
    #[arg(long, value_name = "FILE")]
    pub settings: Option<PathBuf>,
    /// Write one row per published state to this CSV.
    #[arg(long, value_name = "FILE")]
    pub dump_csv: Option<PathBuf>,
    /// Period of the states in --dump-csv (s): the loop's control period.
    #[arg(long, default_value_t = 0.1)]
    pub period_s: f64,
}

/// Runs the subcommand; the exit code.
pub(crate) fn main(args: &BridgeArgs) -> i32 {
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
            FormatArg::Candump => LogFormat::Candump,
            FormatArg::Ydwg => LogFormat::Ydwg,
            FormatArg::ActisenseAscii => LogFormat::ActisenseAscii,
        };
    }
    if let Some(hz) = args.pace_lines_hz {
        if !(hz.is_finite() && hz > 0.0 && hz <= 1.0e6) {
            eprintln!("plant-proc bridge: --pace-lines-hz {hz}: expected a rate in (0, 1000000] lines a second");
            return exit_code::CONFIG;
        }
        cfg.pace_lines_hz = hz;
    }
    if let Some(s) = &args.speed {
        match s.parse() {
            Ok(speed) => cfg.replay_speed = speed,
            Err(e) => {
                eprintln!("plant-proc bridge: --speed {s}: expected {e}");
                return exit_code::CONFIG;
            }
        }
    }
    if !(args.period_s.is_finite() && args.period_s > 0.0 && args.period_s <= 60.0) {
        eprintln!(
            "plant-proc bridge: --period-s {}: expected a number in (0, 60]",
            args.period_s
        );
        return exit_code::CONFIG;
    }
    if let Some(d) = args.duration_s.filter(|d| !(d.is_finite() && *d > 0.0)) {
        eprintln!("plant-proc bridge: --duration-s {d}: expected a number above 0");
        return exit_code::CONFIG;
    }
    if let Some(i) = &args.input {
        match i.parse() {
            Ok(input) => cfg.input = input,
            Err(e) => {
                eprintln!("plant-proc bridge: --input {i}: expected {e}");
                return exit_code::CONFIG;
            }
        }
    }
    if let Some(log) = &args.replay {
        cfg.input = Input::Replay(log.clone());
    }
    match (&args.replay, &args.dump_csv, cfg.replay_speed) {
        (Some(log), Some(out), Speed::Max) => offline::dump(&cfg, log, out, args.period_s),
        (Some(_), None, Speed::Max) => {
            eprintln!("plant-proc bridge: --speed max needs --dump-csv OUT.csv (there is nothing to watch)");
            exit_code::CONFIG
        }
        _ => monitor::monitor(
            &cfg,
            args.dump_csv.as_deref(),
            args.period_s,
            args.duration_s,
        ),
    }
}
