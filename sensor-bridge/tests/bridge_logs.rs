#![allow(clippy::expect_used, clippy::unwrap_used)] // tests may panic on broken fixtures
//! The bridge on real recorded logs (`../shared/data/nmea/`, never copied into the
//! project) and on our own NMEA 2000 sample. The expected values are read from the
//! logs here with a parser of the test's own, not the bridge's.

use std::path::PathBuf;

use ipc_types::state_flags;
use sensor_bridge::replay::{read_log, states, Log};
use sensor_bridge::{BridgeConfig, FusedState, LogFormat};

const PERIOD_S: f64 = 0.1;

/// The real logs: `HELMSMAN_NMEA_DIR`, or `../shared/data/nmea` beside the project.
fn data_dir() -> Option<PathBuf> {
    let dir = std::env::var_os("HELMSMAN_NMEA_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/data/nmea")
        });
    dir.is_dir().then_some(dir)
}

/// The log's text, or `None` with a plain message when the data is absent.
fn real_log(name: &str) -> Option<Vec<u8>> {
    let Some(dir) = data_dir() else {
        eprintln!(
            "SKIP: no NMEA logs (../shared/data/nmea or HELMSMAN_NMEA_DIR); {name} not tested"
        );
        return None;
    };
    Some(std::fs::read(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}")))
}

fn replay(bytes: &[u8], cfg: &BridgeConfig) -> (Log, Vec<FusedState>) {
    let log = read_log(bytes, cfg);
    let s = states(&log, cfg, PERIOD_S);
    (log, s)
}

/// The test's own reading of the sentences' fields.
fn sentences<'a>(text: &'a str, kind: &str) -> Vec<Vec<&'a str>> {
    text.lines()
        .filter(|l| l.len() > 6 && &l[3..6] == kind)
        .map(|l| {
            l.split('*')
                .next()
                .unwrap_or("")
                .split(',')
                .skip(1)
                .collect()
        })
        .collect()
}

fn ddmm(v: &str, hemi: &str) -> f64 {
    let x: f64 = v.parse().unwrap();
    let d = (x / 100.0).floor();
    let deg = d + (x - 100.0 * d) / 60.0;
    if hemi == "S" || hemi == "W" {
        -deg
    } else {
        deg
    }
}

fn in_set(v: f64, set: &[f64], tol: f64) -> bool {
    set.iter().any(|s| (s - v).abs() <= tol)
}

#[test]
fn bundg_positions_headings_and_rudder_come_from_the_log() {
    let Some(bytes) = real_log("bundg_zeus_9.log") else {
        return;
    };
    let text = String::from_utf8_lossy(&bytes).into_owned();
    let (log, states) = replay(&bytes, &BridgeConfig::defaults());
    let mut fixes: Vec<(f64, f64)> = Vec::new();
    for f in sentences(&text, "GGA").iter().filter(|f| f[5] != "0") {
        fixes.push((ddmm(f[1], f[2]), ddmm(f[3], f[4])));
    }
    for f in sentences(&text, "RMC").iter().filter(|f| f[1] == "A") {
        fixes.push((ddmm(f[2], f[3]), ddmm(f[4], f[5])));
    }
    for f in sentences(&text, "GLL").iter().filter(|f| f[5] == "A") {
        fixes.push((ddmm(f[0], f[1]), ddmm(f[2], f[3])));
    }
    let signed = |v: &str, ew: &str| v.parse::<f64>().unwrap() * if ew == "W" { -1.0 } else { 1.0 };
    let headings: Vec<f64> = sentences(&text, "HDG")
        .iter()
        .map(|f| (f[0].parse::<f64>().unwrap() + signed(f[3], f[4])).rem_euclid(360.0))
        .collect();
    let rudders: Vec<f64> = sentences(&text, "XDR")
        .iter()
        .filter_map(|f| {
            f.chunks(4)
                .find(|g| g.len() == 4 && g[3] == "RUDDER")
                .map(|g| g[1].parse().unwrap())
        })
        .collect();
    assert!(fixes.len() > 400 && headings.len() > 1400 && rudders.len() > 140);
    // About 143 s of log, one state per 0.1 s.
    assert!(
        (140.0..150.0).contains(&log.duration_s),
        "{}",
        log.duration_s
    );
    assert_eq!(
        states.len() as f64,
        (log.duration_s / PERIOD_S).floor() + 1.0
    );
    let (mut with_position, mut steerable) = (0, 0);
    for s in &states {
        if let (Some(a), Some(o)) = (s.lat_deg, s.lon_deg) {
            with_position += 1;
            assert!(
                fixes
                    .iter()
                    .any(|(fa, fo)| (fa - a).abs() < 1e-9 && (fo - o).abs() < 1e-9),
                "{s:?}"
            );
        }
        if let Some(h) = s.heading_deg {
            assert!(in_set(h.rem_euclid(360.0), &headings, 1e-4), "{h}");
            assert_eq!(s.heading_source.label(), "HDG");
        }
        if let Some(r) = s.rudder_deg {
            assert!(in_set(r, &rudders, 1e-5), "{r}");
        }
        if s.flags & state_flags::STEERING_INPUTS == state_flags::STEERING_INPUTS {
            steerable += 1;
        }
    }
    // Everything but the first two seconds (before the first fix, and the gate's
    // three consistent fixes to acquire it) has a position, and the yaw rate, with
    // no ROT in this log, is fitted to the heading.
    assert!(
        with_position >= states.len() - 24,
        "{with_position} of {}",
        states.len()
    );
    assert!(
        steerable >= states.len() - 24,
        "{steerable} of {}",
        states.len()
    );
    let last = states.last().unwrap();
    assert_eq!(last.yaw_rate_source.label(), "HDG");
    assert!(last.flags & state_flags::YAW_RATE_FROM_HEADING != 0);
    // 5.5 kn is 2.8 m/s.
    assert!((2.5..3.2).contains(&last.sog_mps.unwrap()), "{last:?}");
    assert_eq!(log.counts.total(), text.lines().count() as u64);
    assert_eq!(
        (
            log.counts.bad_checksum,
            log.counts.too_long,
            log.counts.malformed
        ),
        (0, 0, 0),
        "{}",
        log.counts
    );
    // GLC is a sentence nobody knows.
    assert_eq!(log.counts.unknown, 146, "{}", log.counts);
}

/// A line the test's own check finds broken: no `$`/`!`, over 80 characters, or a
/// checksum that does not match.
fn broken(line: &str) -> bool {
    let l = line.trim();
    if l.is_empty() || l.starts_with('#') {
        return false;
    }
    if !(l.starts_with('$') || l.starts_with('!')) || l.len() > 80 {
        return true;
    }
    match l[1..].rsplit_once('*') {
        Some((body, cs)) => {
            u8::from_str_radix(cs, 16).ok() != Some(body.bytes().fold(0, |a, b| a ^ b))
        }
        None => false,
    }
}

#[test]
fn every_bad_line_of_gofree_is_counted_and_none_stops_the_bridge() {
    let Some(bytes) = real_log("gofree-merrimac.log") else {
        return;
    };
    let text = String::from_utf8_lossy(&bytes).into_owned();
    let (log, states) = replay(&bytes, &BridgeConfig::defaults());
    let bad = text.lines().filter(|l| broken(l)).count() as u64;
    assert!(bad > 300, "{bad}");
    let c = log.counts;
    assert_eq!(c.total(), text.lines().count() as u64, "{c}");
    assert_eq!(
        c.not_nmea + c.too_long + c.bad_checksum + c.malformed,
        bad,
        "{c}"
    );
    // The run-together VLW fragments and the misaligned XDR rudder groups are
    // among them, and the data around them still arrives.
    assert!(c.used > 1500, "{c}");
    let last = states.last().unwrap();
    assert!(
        last.lat_deg.is_some() && last.heading_deg.is_some(),
        "{last:?}"
    );
    // The yacht is at anchor: no speed, and no drift made up from the course.
    assert!(
        last.sog_mps.unwrap() < 0.3 && last.v_mps == Some(0.0),
        "{last:?}"
    );
}

#[test]
fn pypilot_magnetic_heading_needs_a_variation() {
    let Some(bytes) = real_log("pypilot.log") else {
        return;
    };
    let (_, without) = replay(&bytes, &BridgeConfig::defaults());
    assert!(without
        .iter()
        .all(|s| s.heading_deg.is_none() && s.flags & state_flags::HEADING_FRESH == 0));
    let mut cfg = BridgeConfig::defaults();
    cfg.magnetic_variation_deg = Some(2.0);
    let (log, with) = replay(&bytes, &cfg);
    let h = with.last().unwrap().heading_deg.unwrap();
    // The last HDM is 218.652 M; ROT comes in deg/min.
    assert!((h - 220.652).abs() < 1e-3, "{h}");
    assert_eq!(with.last().unwrap().yaw_rate_source.label(), "ROT");
    assert!(log.duration_s > 0.0, "paced at 4800 baud although untimed");
}

#[test]
fn our_n2k_sample_decodes_to_the_values_it_was_made_from() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/sample.n2k-plain");
    let bytes = std::fs::read(&path).unwrap();
    let mut cfg = BridgeConfig::defaults();
    cfg.format = LogFormat::N2kPlain;
    let (log, states) = replay(&bytes, &cfg);
    let c = log.counts;
    assert_eq!(
        (c.malformed, c.unused, c.comments, c.void),
        (1, 1, 1, 2),
        "{c}"
    );
    // At 2.9 s: the last data before the not-available messages at 3.0 s.
    let s = states.iter().find(|s| (s.t_s - 2.9).abs() < 1e-9).unwrap();
    let (lat, lon) = (s.lat_deg.unwrap(), s.lon_deg.unwrap());
    assert!(
        (lat - 52.85002).abs() < 2e-7 && (lon - 5.30998).abs() < 2e-7,
        "{lat} {lon}"
    );
    assert!(
        (s.heading_deg.unwrap() - (230.0 + 0.5 * 2.8)).abs() < 0.01,
        "{s:?}"
    );
    assert!((s.rot_dps.unwrap() - 0.5).abs() < 1e-5 && s.yaw_rate_source.label() == "127251");
    assert!((s.rudder_deg.unwrap() + 3.9).abs() < 0.006);
    assert!((s.cog_deg.unwrap() - 231.0).abs() < 0.006 && (s.sog_mps.unwrap() - 2.9).abs() < 1e-9);
    assert!((s.rudder_order_deg.unwrap() - 5.0).abs() < 0.006);
    assert_eq!(s.flags & state_flags::ALL_FRESH, state_flags::ALL_FRESH);
    // The not-available values at 3.0 s are no data: the position keeps its last
    // value and ages.
    let end = states.last().unwrap();
    assert_eq!(end.lat_deg, Some(lat));
}

/// The plausibility gates refuse nothing a real boat sent: three logs from three
/// boats (a motor yacht's Zeus plotter, a GoFree multiplexer, pypilot) pass the
/// shipped limits without one refusal, so a refusal in the loop means a sample
/// no boat of these could have produced.
#[test]
fn real_logs_pass_the_plausibility_gates() {
    for (name, variation) in [
        ("bundg_zeus_9.log", None),
        ("gofree-merrimac.log", None),
        ("pypilot.log", Some(1.0)),
    ] {
        let Some(bytes) = real_log(name) else { return };
        let cfg = BridgeConfig {
            magnetic_variation_deg: variation,
            ..BridgeConfig::defaults()
        };
        let (_, states) = replay(&bytes, &cfg);
        let last = states.last().unwrap();
        assert_eq!(
            (last.refused_samples, last.last_refused),
            (0, 0),
            "{name}: {} samples refused",
            last.refused_samples
        );
    }
}
