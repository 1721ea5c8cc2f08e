//! `plant-proc bridge --input SPEC` (or a paced `--replay`): the bridge on its own,
//! for commissioning, the way gpsmon shows a receiver: the live input through the
//! same thread and fusion as in the loop, a status line every second, and with
//! `--dump-csv` one row per period, flushed every second so nothing is lost when it
//! is stopped.

use std::io::Write;
use std::path::Path;
use std::sync::atomic::Ordering;

use ipc_types::{exit_code, state_flags};
use rt_shell::{monotonic_ns, sleep_until_ns};
use sensor_bridge::{write_dump_row, BridgeConfig, FusedState, Fusion, DUMP_HEADER};

use super::input;

/// Fixes buffered between the input thread and the monitor.
const RING: usize = 4096;

/// Runs until `duration_s` (or forever); the exit code.
pub(super) fn monitor(
    cfg: &BridgeConfig,
    out: Option<&Path>,
    period_s: f64,
    duration_s: Option<f64>,
) -> i32 {
    let mut csv = match out.map(open_csv).transpose() {
        Ok(w) => w,
        Err(e) => {
            eprintln!("plant-proc bridge: {e}");
            return exit_code::CONFIG;
        }
    };
    let epoch = monotonic_ns();
    let (tx, mut rx) = rtrb::RingBuffer::new(RING);
    // A monitor has no pilot: acknowledgements and routes are read and left.
    let (acks, _unread_acks) = rtrb::RingBuffer::new(1);
    let (routes, _unread_routes) = rtrb::RingBuffer::new(1);
    let inp = match input::start(cfg, epoch, tx, input::Asides { acks, routes }) {
        Ok(i) => i,
        Err(e) => {
            eprintln!("plant-proc bridge: input {}: {e}", cfg.input);
            return exit_code::CONFIG;
        }
    };
    let mut fusion = Fusion::new(cfg);
    let per_second = (1.0 / period_s).round().max(1.0) as u64;
    let mut k = 0u64;
    loop {
        let t = k as f64 * period_s;
        if duration_s.is_some_and(|d| t > d + 1e-9) {
            break;
        }
        sleep_until_ns(epoch + (t * 1e9) as u64);
        while let Ok((at, fix)) = rx.pop() {
            fusion.apply(at, &fix);
        }
        let s = fusion.state(t);
        if let Some(w) = csv.as_mut() {
            if let Err(e) = write_dump_row(w, &s) {
                eprintln!("plant-proc bridge: cannot write the CSV: {e}");
                return exit_code::CONFIG;
            }
        }
        if k.is_multiple_of(per_second) {
            println!("{}", status(&s, &inp.counts.snapshot()));
            if let Some(w) = csv.as_mut() {
                let _ = w.flush();
            }
        }
        k += 1;
        // A replay that has ended, with nothing left in the ring: done.
        if inp.handle.is_finished() && rx.is_empty() {
            println!("{}", status(&s, &inp.counts.snapshot()));
            break;
        }
    }
    inp.stop.store(true, Ordering::Relaxed);
    let _ = inp.handle.join();
    if let Some(w) = csv.as_mut() {
        let _ = w.flush();
    }
    println!(
        "{}: {}; {} datagrams from senders not allowed",
        cfg.input,
        inp.counts.snapshot(),
        inp.counts.foreign()
    );
    exit_code::OK
}

fn open_csv(path: &Path) -> Result<std::io::BufWriter<std::fs::File>, String> {
    let f = std::fs::File::create(path)
        .map_err(|e| format!("{}: cannot write: {e}", path.display()))?;
    let mut w = std::io::BufWriter::new(f);
    writeln!(w, "{DUMP_HEADER}").map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(w)
}

/// One line: position, heading, speed, rate, rudder, which inputs are fresh, lines.
fn status(s: &FusedState, c: &sensor_bridge::LineCounts) -> String {
    let f = |v: Option<f64>, d: usize| v.map_or("-".to_string(), |v| format!("{v:.d$}"));
    let fresh: Vec<&str> = [
        (state_flags::POSITION_FRESH, "pos"),
        (state_flags::HEADING_FRESH, "hdg"),
        (state_flags::VELOCITY_FRESH, "vel"),
        (state_flags::YAW_RATE_FRESH, "rot"),
        (state_flags::RUDDER_FRESH, "rud"),
    ]
    .iter()
    .filter(|(b, _)| s.flags & b != 0)
    .map(|(_, n)| *n)
    .collect();
    format!(
        "t {:7.1} s  lat {} lon {}  hdg {} ({})  sog {} m/s cog {}  rot {} deg/s ({})  rudder {}  fresh [{}]  lines {} used, {} skipped",
        s.t_s,
        f(s.lat_deg, 6),
        f(s.lon_deg, 6),
        f(s.heading_deg.map(|h| h.rem_euclid(360.0)), 1),
        s.heading_source.label(),
        f(s.sog_mps, 2),
        f(s.cog_deg, 1),
        f(s.rot_dps, 2),
        s.yaw_rate_source.label(),
        f(s.rudder_deg, 1),
        fresh.join(" "),
        c.used,
        c.rejected()
    )
}
