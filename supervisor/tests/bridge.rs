#![allow(clippy::disallowed_methods, clippy::expect_used, clippy::unwrap_used)] // tests keep their own time and may panic on broken fixtures
//! The full loop with the sensor bridge in the plant's place, on a real recorded
//! log (`../shared/data/nmea/`; the tests say so and skip when it is absent): the
//! rudder orders reach a UDP listener as HTC/ROR, and a heading cut mid-run stops
//! the steering and records a sensor fault.

mod common;

use std::path::PathBuf;
use std::sync::mpsc;
use std::time::Duration;

use common::{finish_ok, listener, prefix, start_run, temp_dir};

fn bundg() -> Option<PathBuf> {
    common::nmea_log("bundg_zeus_9.log", "the bridge loop")
}

fn run_bridge(tag: &str, log: &std::path::Path, port: u16, seconds: &str) -> PathBuf {
    let out = temp_dir(tag);
    finish_ok(
        start_bridge(&out, tag, log, &format!("udp:127.0.0.1:{port}"), seconds),
        Duration::from_secs(60),
    );
    out
}

fn start_bridge(
    out: &std::path::Path,
    tag: &str,
    log: &std::path::Path,
    output: &str,
    seconds: &str,
) -> std::process::Child {
    let args = [
        "--scenario".to_string(),
        "scenarios/bridge-replay.toml".into(),
        "--duration-s".into(),
        seconds.into(),
        "--set".into(),
        format!("bridge.input=\"replay:{}\"", log.display()),
        "--set".into(),
        format!("bridge.output=\"{output}\""),
    ];
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    start_run(&args, out, &prefix(tag))
}

/// The commanded rudder of every row of `trajectory.csv` (deg).
fn commands(out: &std::path::Path) -> Vec<f64> {
    let text = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = header.iter().position(|h| *h == "rudder_cmd_deg").unwrap();
    lines
        .map(|l| l.split(',').nth(col).unwrap().parse().unwrap())
        .collect()
}

fn orders(rx: &mpsc::Receiver<String>) -> Vec<f64> {
    let mut got = Vec::new();
    while let Ok(d) = rx.recv_timeout(Duration::from_millis(500)) {
        let mut lines = d.lines();
        let (htc, ror) = (lines.next().unwrap(), lines.next().unwrap());
        let a = sensor_bridge::order::parse_order(htc).expect(htc);
        let b = sensor_bridge::order::parse_order(ror).expect(ror);
        assert!((a - b).abs() < 1e-9, "{d}");
        got.push(a);
    }
    got
}

#[test]
fn a_replayed_log_drives_the_loop_and_the_orders_reach_the_steering_system() {
    let Some(log) = bundg() else { return };
    let (port, rx) = listener();
    let out = run_bridge("bridge-orders", &log, port, "6");
    let sent = orders(&rx);
    let cmds = commands(&out);
    // One order per period after the first command, each the command of its
    // period to the 0.1 deg of the sentence.
    assert!(sent.len() >= 55, "{} orders", sent.len());
    for (o, c) in sent.iter().zip(&cmds) {
        assert!((o - c).abs() <= 0.05 + 1e-9, "order {o} for command {c}");
    }
    assert!(
        cmds.iter().any(|c| c.abs() > 0.5),
        "the controller steered: {cmds:?}"
    );
    let summary = common::summary(&out);
    assert_eq!(summary["orders_failed"], 0);
    assert!(summary["orders_sent"].as_u64().unwrap() >= 55, "{summary}");
}

/// A steering system nobody listens for (a TCP port with no server): every
/// order fails. The run must not look like a success: one `order_output_failed`
/// event when the failures begin (not one a period), the counts in the summary,
/// and exit 8 with the reason on the first line.
#[test]
fn orders_that_never_reach_the_steering_system_are_not_a_success() {
    let Some(log) = bundg() else { return };
    // A port that was free a moment ago and has no listener now.
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let out = temp_dir("bridge-no-orders");
    let child = start_bridge(
        &out,
        "bridge-no-orders",
        &log,
        &format!("tcp:127.0.0.1:{port}"),
        "4",
    );
    let o = common::watchdog(child, Duration::from_secs(60));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        o.status.code(),
        Some(8),
        "{stdout}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        stdout.starts_with("NOT COMPLETED, exit 8: no rudder order reached the steering system"),
        "{stdout}"
    );
    let summary = common::summary(&out);
    assert_eq!(summary["stop_reason"]["reason"], "no_orders_sent");
    assert_eq!(summary["orders_sent"], 0);
    assert!(
        summary["orders_failed"].as_u64().unwrap() >= 35,
        "{summary}"
    );
    assert_eq!(summary["faults"]["order_output_failed"], 1, "{summary}");
    let events = std::fs::read_to_string(out.join("events.jsonl")).unwrap();
    let failed: Vec<&str> = events
        .lines()
        .filter(|l| l.contains("\"order_output_failed\""))
        .collect();
    assert_eq!(failed.len(), 1, "{events}");
    // The bridge's own words reach the run's folder, under its name.
    let said = std::fs::read_to_string(out.join("processes.log")).unwrap();
    assert!(
        said.contains("plant: plant-proc bridge: cannot send rudder orders"),
        "{said}"
    );
}

#[test]
fn cutting_the_heading_stops_the_steering_and_records_a_sensor_fault() {
    let Some(log) = bundg() else { return };
    let cut_log = common::without_compass_after_6_s(&log, "bridge-cut-log");
    let (port, rx) = listener();
    let out = run_bridge("bridge-cut", &cut_log, port, "10");
    let sent = orders(&rx);
    let events = std::fs::read_to_string(out.join("events.jsonl")).unwrap();
    let stale: Vec<&str> = events
        .lines()
        .filter(|l| l.contains("\"sensor_stale\""))
        .collect();
    let heading_lost = stale
        .iter()
        .find(|l| l.contains("heading") && !l.contains("state 0:"));
    assert!(heading_lost.is_some(), "{events}");
    let v: serde_json::Value = serde_json::from_str(heading_lost.unwrap()).unwrap();
    let at = v["ship_s"].as_f64().unwrap();
    // Within the heading's 1 s age limit of the cut, give or take the log clock.
    assert!((5.0..9.0).contains(&at), "{at}");
    // From then on the orders are the stale-input rudder, midships.
    let from = (at / 0.1).ceil() as usize + 1;
    assert!(sent.len() > from + 5, "{} orders", sent.len());
    assert!(
        sent[from..].iter().all(|o| *o == 0.0),
        "{:?}",
        &sent[from..]
    );
    assert!(
        sent[..from].iter().any(|o| *o != 0.0),
        "steered before the cut"
    );
    let s = common::summary(&out);
    assert!(s["faults"]["sensor_stale"].as_u64().unwrap() >= 2, "{s}");
}

/// `$...*hh` with the checksum NMEA 0183 asks for: the sentence is well-formed,
/// only its contents are false.
fn with_checksum(body: &str) -> String {
    let sum = body.bytes().fold(0u8, |a, b| a ^ b);
    format!("${body}*{sum:02X}")
}

/// A false fix 1,000 km away and one at latitude `-0000.0000`, each with a valid
/// checksum, in the middle of a real log: the bridge refuses both (a sensor fault
/// in the events), the ship's position in the trajectory never jumps, and the
/// steering goes on.
#[test]
fn a_false_fix_never_steers_the_ship() {
    let Some(log) = bundg() else { return };
    let text = std::fs::read_to_string(&log).unwrap();
    let mut lines: Vec<String> = Vec::new();
    let mut injected = 0;
    for (i, l) in text.lines().enumerate() {
        lines.push(l.to_string());
        if i > 170 && injected < 2 && l.starts_with("$GPGGA,") {
            let f: Vec<&str> = l.split('*').next().unwrap().split(',').collect();
            let lie = if injected == 0 {
                // Ten degrees north of the true fix: 1,112 km in no time.
                format!(
                    "GPGGA,{},6{},N,{},E,1,12,0.60,-5,M,46.8,M,,",
                    f[1],
                    &f[2][1..],
                    f[4]
                )
            } else {
                format!(
                    "GPRMC,{},A,-0000.0000,N,{},E,5.9,235.6,200818,1.4,E,A",
                    f[1], f[4]
                )
            };
            lines.push(with_checksum(&lie));
            injected += 1;
        }
    }
    assert_eq!(injected, 2);
    let dir = temp_dir("bridge-false-fix-log");
    let lying_log = dir.join("two-false-fixes.log");
    std::fs::write(&lying_log, lines.join("\n") + "\n").unwrap();
    let (port, rx) = listener();
    let out = run_bridge("bridge-false-fix", &lying_log, port, "9");
    let sent = orders(&rx);
    assert!(sent.len() > 60, "{} orders", sent.len());
    let traj = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    let mut rows = traj.lines();
    let header: Vec<&str> = rows.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (x, y) = (col("x_m"), col("y_m"));
    let positions: Vec<(f64, f64)> = rows
        .map(|r| {
            let c: Vec<f64> = r
                .split(',')
                .map(|v| v.parse().unwrap_or(f64::NAN))
                .collect();
            (c[x], c[y])
        })
        .collect();
    // The boat makes 3 m/s: 0.3 m a period; 30 m allows for GNSS noise.
    for w in positions.windows(2) {
        let step = (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1);
        assert!(step < 30.0, "the position jumped {step} m: {w:?}");
    }
    let events = std::fs::read_to_string(out.join("events.jsonl")).unwrap();
    let refused: u64 = events
        .lines()
        .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
        .filter(|e| e["kind"] == "sensor_refused")
        .map(|e| e["count"].as_u64().unwrap())
        .sum();
    assert!(refused >= 2, "{events}");
    let s = common::summary(&out);
    assert_eq!(s["faults"]["sensor_refused"].as_u64(), Some(refused), "{s}");
}

/// A capture whose clock stands still (the Raymarine EV-1 capture shipped with
/// sensor-bridge: its 5,000 lines within 56 ms of its own time) replayed into the
/// live loop: the bridge's input says the clock is broken and how to replay it,
/// and stops, rather than pushing the whole log into one period. Paced by line
/// order (`bridge.pace_lines_hz`) the same capture replays. Neither run steers
/// (the capture has no position), and neither looks like a success.
#[test]
fn a_live_replay_whose_clock_stands_still_stops_and_says_why() {
    let log = common::root().join("sensor-bridge/tests/data/real/raymarine-ev1.n2k-plain");
    let run = |tag: &str, extra: &[&str]| {
        let out = temp_dir(tag);
        let mut args = vec![
            "--scenario".to_string(),
            "scenarios/bridge-replay.toml".into(),
            "--duration-s".into(),
            "4".into(),
            "--set".into(),
            format!("bridge.input=\"replay:{}\"", log.display()),
            "--set".into(),
            "bridge.format=\"n2k-plain\"".into(),
        ];
        for e in extra {
            args.extend(["--set".to_string(), e.to_string()]);
        }
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = common::watchdog(
            start_run(&args, &out, &prefix(tag)),
            Duration::from_secs(60),
        );
        let said = std::fs::read_to_string(out.join("processes.log")).unwrap();
        (o, said)
    };
    let (o, said) = run("bridge-broken-clock", &[]);
    assert!(!o.status.success(), "{said}");
    assert!(
        said.contains("the log's clock is broken") && said.contains("--pace-lines-hz"),
        "{said}"
    );
    let (o, said) = run("bridge-paced", &["bridge.pace_lines_hz=1000.0"]);
    assert!(!o.status.success(), "{said}");
    assert!(!said.contains("clock is broken"), "{said}");
    // 1,000 lines a second for the run's 4 s (4,618 when written).
    let lines: u64 = said
        .lines()
        .find_map(|l| {
            l.split(".n2k-plain: ")
                .nth(1)?
                .split(" lines:")
                .next()?
                .parse()
                .ok()
        })
        .unwrap_or(0);
    assert!((3500..=5000).contains(&lines), "{lines} lines: {said}");
}
