//! `--replay FILE --speed max --dump-csv OUT`: the states a bridge would have
//! published over a log, computed as fast as possible, one CSV row each.

use std::io::Write;
use std::path::Path;

use ipc_types::exit_code;
use plant_proc::bridge::nmea0183::Decoding;
use plant_proc::bridge::replay::{read_log, states};
use plant_proc::bridge::{write_dump_csv, BridgeConfig};

/// Replays `log` into `out`; prints what was read.
pub fn dump(cfg: &BridgeConfig, log: &Path, out: &Path, period_s: f64) -> i32 {
    let bytes = match super::read_replay(log) {
        Ok(b) => b,
        Err(e) => {
            eprintln!("plant-proc bridge: {}: cannot read: {e}", log.display());
            return exit_code::CONFIG;
        }
    };
    let decoding = Decoding {
        rudder_sign: cfg.rudder_sign,
    };
    let decoded = read_log(&bytes, cfg.format, &decoding, cfg.untimed_baud);
    let rows = states(&decoded, cfg.fusion(), period_s);
    let written = std::fs::File::create(out).and_then(|f| {
        let mut w = std::io::BufWriter::new(f);
        write_dump_csv(&mut w, &rows)?;
        w.flush()
    });
    if let Err(e) = written {
        eprintln!("plant-proc bridge: {}: cannot write: {e}", out.display());
        return exit_code::CONFIG;
    }
    println!("{}: {}", log.display(), decoded.counts);
    for (line, reason) in &decoded.first_rejects {
        println!("  line {line}: {reason}");
    }
    if decoded.clock_jumps > 0 {
        println!(
            "  warning: the log's clock jumped {} time(s) by more than {} s; each jump was taken as one second",
            decoded.clock_jumps,
            plant_proc::bridge::replay::MAX_CLOCK_STEP_S
        );
    }
    println!(
        "{} states over {:.1} s of log (every {period_s} s) -> {}",
        rows.len(),
        decoded.duration_s,
        out.display()
    );
    if let Some(f) = rows.iter().find_map(|s| s.lat_deg.zip(s.lon_deg)) {
        println!(
            "origin of x_north_m/y_east_m: {:.6} N {:.6} E (first fix)",
            f.0, f.1
        );
    }
    exit_code::OK
}
