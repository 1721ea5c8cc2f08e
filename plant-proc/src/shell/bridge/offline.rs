//! `--replay FILE --speed max --dump-csv OUT`: the states a bridge would have
//! published over a log, computed as fast as possible, one CSV row each, as the
//! log streams in.

use std::io::Write;
use std::path::Path;

use ipc_types::exit_code;
use sensor_bridge::replay::{LogReader, States};
use sensor_bridge::{write_dump_row, BridgeConfig, FusedState, DUMP_HEADER};

/// What a dump wrote: rows, and the first fix's position.
#[derive(Default)]
struct Written {
    rows: u64,
    origin: Option<(f64, f64)>,
}

/// Replays `log` into `out`; prints what was read.
pub(super) fn dump(cfg: &BridgeConfig, log: &Path, out: &Path, period_s: f64) -> i32 {
    let file = match super::open_replay(log) {
        Ok(f) => f,
        Err(e) => {
            eprintln!("plant-proc bridge: {}: cannot read: {e}", log.display());
            return exit_code::CONFIG;
        }
    };
    let mut csv = match std::fs::File::create(out) {
        Ok(f) => std::io::BufWriter::new(f),
        Err(e) => {
            eprintln!("plant-proc bridge: {}: cannot write: {e}", out.display());
            return exit_code::CONFIG;
        }
    };
    let mut reader = LogReader::new(cfg);
    let mut states = States::new(cfg, period_s);
    let mut written = Written::default();
    let mut wrote: std::io::Result<()> = writeln!(csv, "{DUMP_HEADER}");
    let mut row = |s: FusedState| {
        if wrote.is_ok() {
            wrote = write_dump_row(&mut csv, &s);
        }
        written.rows += 1;
        if written.origin.is_none() {
            written.origin = s.lat_deg.zip(s.lon_deg);
        }
    };
    let read = super::stream_log(file, &mut reader, |r| {
        while let Some(e) = r.pop() {
            states.event(&e, &mut row);
        }
        r.broken_clock().is_none()
    });
    if let Err(e) = read {
        eprintln!("plant-proc bridge: {}: cannot read: {e}", log.display());
        return exit_code::CONFIG;
    }
    if let Some(b) = reader.broken_clock() {
        // States made from its times would be a long log squeezed into an instant.
        let _ = std::fs::remove_file(out);
        eprintln!("plant-proc bridge: {}: {b}", log.display());
        return exit_code::CONFIG;
    }
    states.finish(reader.duration_s(), &mut row);
    if let Err(e) = wrote.and_then(|()| csv.flush()) {
        eprintln!("plant-proc bridge: {}: cannot write: {e}", out.display());
        return exit_code::CONFIG;
    }
    report(cfg, log, out, period_s, &reader, &written);
    exit_code::OK
}

fn report(
    cfg: &BridgeConfig,
    log: &Path,
    out: &Path,
    period_s: f64,
    reader: &LogReader,
    written: &Written,
) {
    println!("{}: {}", log.display(), reader.counts());
    let fast = reader.fast_packets();
    if fast != Default::default() {
        println!("  {fast}");
    }
    for (line, reason) in reader.first_rejects() {
        println!("  line {line}: {reason}");
    }
    if reader.clock_jumps() > 0 {
        println!(
            "  warning: the log's clock jumped {} time(s) by more than {} s; each jump was taken as one second",
            reader.clock_jumps(),
            cfg.max_clock_step_s
        );
    }
    println!(
        "{} states over {:.1} s of log (every {period_s} s) -> {}",
        written.rows,
        reader.duration_s(),
        out.display()
    );
    if let Some(f) = written.origin {
        println!(
            "origin of x_north_m/y_east_m: {:.6} N {:.6} E (first fix)",
            f.0, f.1
        );
    }
}
