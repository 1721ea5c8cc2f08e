#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic on broken fixtures
//! Real NMEA 2000 captures (`tests/data/real/`, with their sources and licences):
//! each decodes into what it carries, and where one GNSS sends its position
//! twice, once in a single frame (129025) and once as a fast packet put together
//! from its frames (129029), the two agree.

use std::path::PathBuf;

use sensor_bridge::replay::{read_log, Log};
use sensor_bridge::{BridgeConfig, LogFormat, Source};

fn capture(name: &str, format: LogFormat) -> (Log, BridgeConfig) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/real")
        .join(name);
    let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut cfg = BridgeConfig::defaults();
    cfg.format = format;
    (read_log(&bytes, &cfg), cfg)
}

/// The fixes from `pgn`: (log time, lat, lon).
fn positions(log: &Log, pgn: u32) -> Vec<(f64, f64, f64)> {
    log.events
        .iter()
        .filter(|e| e.fix.source == Source::Nmea2000(pgn))
        .filter_map(|e| Some((e.t_s, e.fix.lat_deg?, e.fix.lon_deg?)))
        .collect()
}

fn metres(a: (f64, f64), b: (f64, f64)) -> f64 {
    let dn = (a.0 - b.0).to_radians() * 6_371_000.0;
    let de = (a.1 - b.1).to_radians() * 6_371_000.0 * a.0.to_radians().cos();
    dn.hypot(de)
}

/// Each 129029 put together from frames lies within 5 m of the 129025 sent
/// nearest in time by the same receiver (a boat at most a few knots: under 3 m
/// in the half second between them, plus the rapid update's 1e-7 deg).
fn gnss_agrees_with_rapid_update(log: &Log) -> usize {
    let whole = positions(log, 129029);
    let rapid = positions(log, 129025);
    assert!(
        !whole.is_empty() && !rapid.is_empty(),
        "{} {}",
        whole.len(),
        rapid.len()
    );
    for (t, lat, lon) in &whole {
        let near = rapid
            .iter()
            .min_by(|a, b| (a.0 - t).abs().total_cmp(&(b.0 - t).abs()))
            .unwrap();
        let d = metres((*lat, *lon), (near.1, near.2));
        assert!(
            d < 5.0,
            "129029 at {t} s is {d:.1} m from 129025 at {} s",
            near.0
        );
    }
    whole.len()
}

/// Successive positions put together from frames make a track a ship can sail:
/// under 30 m/s between any two (a byte out of place moves a fix by kilometres).
fn positions_make_a_track(log: &Log) -> usize {
    let whole = positions(log, 129029);
    for w in whole.windows(2) {
        let (a, b) = (w[0], w[1]);
        let d = metres((a.1, a.2), (b.1, b.2));
        assert!(
            d <= 30.0 * (b.0 - a.0) + 1.0,
            "{d:.1} m from {a:?} to {b:?}"
        );
    }
    whole.len()
}

#[test]
fn furuno_autopilot_frames_make_positions_headings_and_rates() {
    let (log, _) = capture("furuno-fap7011c-maneuvers.n2k-plain", LogFormat::N2kPlain);
    let fp = log.fast_packets;
    assert!(fp.whole > 500, "{fp}");
    // Frames lost in a capture of a real bus are few; none of the autopilot's.
    assert!(fp.dropped * 100 < fp.whole, "{fp}");
    // Its 129025 carries no position (all "not available"): the track is the check.
    let n = positions_make_a_track(&log);
    assert!(n > 20, "{n} GNSS positions from frames");
    // Its 127237 (put together too) says "not available" for the commanded
    // rudder: the autopilot steered by heading. No number may come of it.
    assert!(log.events.iter().all(|e| e.fix.rudder_order_deg.is_none()));
    assert!(log
        .events
        .iter()
        .any(|e| e.fix.heading_true_deg.is_some() || e.fix.heading_magnetic_deg.is_some()));
    assert!(log.events.iter().any(|e| e.fix.rot_dps.is_some()));
    assert_eq!(log.broken_clock, None);
}

#[test]
fn a_ydwg_gateway_capture_makes_gnss_positions_from_frames() {
    let (log, _) = capture("merrimac-2020.ydwg", LogFormat::Ydwg);
    assert!(
        gnss_agrees_with_rapid_update(&log) >= 2,
        "{}",
        log.fast_packets
    );
    positions_make_a_track(&log);
    assert!(log.events.iter().any(|e| e.fix.rot_dps.is_some()));
    assert_eq!(log.counts.not_nmea, 0, "{}", log.counts);
}

#[test]
fn a_candump_log_makes_rudder_heading_rate_and_position() {
    let (log, _) = capture("candump-sample3.candump", LogFormat::Candump);
    let has = |f: &dyn Fn(&sensor_bridge::Fix) -> bool| log.events.iter().any(|e| f(&e.fix));
    assert!(has(&|f| f.rudder_deg.is_some()), "{}", log.counts);
    assert!(has(
        &|f| f.heading_true_deg.is_some() || f.heading_magnetic_deg.is_some()
    ));
    assert!(has(&|f| f.rot_dps.is_some()));
    assert!(has(&|f| f.lat_deg.is_some()));
    assert!(log.fast_packets.whole > 10, "{}", log.fast_packets);
    // About 18 s of capture, not squeezed and not stretched.
    assert!((10.0..40.0).contains(&log.duration_s), "{}", log.duration_s);
}

#[test]
fn an_actisense_ascii_capture_makes_position_and_course() {
    let (log, _) = capture(
        "actisense-format.actisense-ascii",
        LogFormat::ActisenseAscii,
    );
    assert!(
        log.events.iter().any(|e| e.fix.lat_deg.is_some()),
        "{}",
        log.counts
    );
    assert!(log.events.iter().any(|e| e.fix.sog_mps.is_some()));
}

/// The Aava's FAST capture: 129029 whole on one line, beside 129025.
#[test]
fn whole_gnss_messages_agree_with_the_rapid_update() {
    let (log, _) = capture("aava.n2k-plain", LogFormat::N2kPlain);
    assert!(gnss_agrees_with_rapid_update(&log) > 100);
    assert_eq!(log.fast_packets.whole, 0, "whole messages are not frames");
}

/// A capture whose 5,000 lines are stamped within 56 ms is refused as a broken
/// clock, not turned into one state; paced by line order it decodes.
#[test]
fn a_capture_whose_clock_stands_still_is_found_out() {
    let (log, mut cfg) = capture("raymarine-ev1.n2k-plain", LogFormat::N2kPlain);
    let b = log.broken_clock.expect("a broken clock");
    assert_eq!(b.line, 2001, "{b}");
    assert!(log.duration_s < 0.06, "{}", log.duration_s);
    cfg.pace_lines_hz = 1000.0;
    let bytes = std::fs::read(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/real/raymarine-ev1.n2k-plain"),
    )
    .unwrap();
    let paced = read_log(&bytes, &cfg);
    assert_eq!(paced.broken_clock, None);
    assert!(
        (paced.duration_s - 4.999).abs() < 0.01,
        "{}",
        paced.duration_s
    );
    assert!(paced.events.iter().any(|e| e.fix.rudder_deg.is_some()));
    assert!(paced
        .events
        .iter()
        .any(|e| e.fix.rudder_order_deg.is_some()));
}
