#![allow(clippy::disallowed_methods, clippy::expect_used, clippy::unwrap_used)] // tests keep their own time and may panic on broken fixtures
//! The track-control system on a real ship's data, through the sensor bridge
//! (a recorded log from `../shared/data/nmea/`; the tests say so and skip when
//! it is absent): a compass lost mid-run drops track control to its safe mode,
//! the bridge stops ordering the rudder and raises the alarm as an `ALR`, and
//! the run is not a success; an `ACK` sentence on the bridge's input
//! acknowledges an alarm.

mod common;

use std::net::UdpSocket;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use common::{listener, prefix, start_run, temp_dir, watchdog};

fn bundg() -> Option<PathBuf> {
    common::nmea_log("bundg_zeus_9.log", "the bridge's pilot")
}

/// A pilot engaged 3 s in (the first fixes have come) anywhere near the log's
/// short track, so what is tested is the sensors, not the route; `off_track_m`
/// as given.
fn pilot_table(off_track_m: f64) -> String {
    format!(
        "pilot = {{ engage_max_cross_track_m = 5000.0, engage_max_course_difference_deg = 180.0, off_track_m = {off_track_m:?}, course_difference_deg = 180.0, low_speed_mps = 0.0, early_course_change_s = 60.0, end_of_route_warning_s = 0.0, backup_navigator_after_s = 30.0, fallback = \"last-heading\", actions = [{{ at_s = 3.0, command = \"track\" }}] }}"
    )
}

fn run(
    out: &Path,
    tag: &str,
    input: &str,
    output_port: u16,
    set: &[String],
    seconds: &str,
) -> std::process::Child {
    run_with(out, tag, (input, output_port), set, seconds, &[])
}

/// [`run`] with `extra` options of `supervisor run`.
fn run_with(
    out: &Path,
    tag: &str,
    (input, output_port): (&str, u16),
    set: &[String],
    seconds: &str,
    extra: &[&str],
) -> std::process::Child {
    let mut args = vec![
        "--scenario".to_string(),
        "scenarios/bridge-replay.toml".into(),
        "--duration-s".into(),
        seconds.into(),
        "--set".into(),
        format!("bridge.input=\"{input}\""),
        "--set".into(),
        format!("bridge.output=\"udp:127.0.0.1:{output_port}\""),
    ];
    for s in set {
        args.push("--set".into());
        args.push(s.clone());
    }
    args.extend(extra.iter().map(|e| e.to_string()));
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    start_run(&args, out, &prefix(tag))
}

/// The ALR sentences among `datagrams`, as (number, active, acknowledged).
fn alarms(datagrams: &[String]) -> Vec<(String, bool, bool)> {
    datagrams
        .iter()
        .flat_map(|d| d.lines())
        .filter(|l| l.contains("ALR,"))
        .map(|l| {
            let f: Vec<&str> = l.split('*').next().unwrap().split(',').collect();
            (f[2].to_string(), f[3] == "A", f[4] == "A")
        })
        .collect()
}

#[test]
fn a_lost_compass_drops_track_control_to_its_safe_mode_and_the_run_is_not_a_success() {
    let Some(log) = bundg() else { return };
    let cut_log = common::without_compass_after_6_s(&log, "pilot-cut-log");
    let (port, rx) = listener();
    let out = temp_dir("pilot-cut");
    let input = format!("replay:{}", cut_log.display());
    let child = run(&out, "pilotcut", &input, port, &[pilot_table(5000.0)], "12");
    let o = watchdog(child, Duration::from_secs(60));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(10), "{stderr}");
    let s = common::summary(&out);
    assert_eq!(s["stop_reason"]["reason"], "pilot_fell_back", "{s}");
    let since = s["stop_reason"]["since_s"].as_f64().unwrap();
    assert!((5.0..9.0).contains(&since), "{since}");
    assert_eq!(
        s["pilot"]["final_mode"]["mode"], "standby",
        "{}",
        s["pilot"]
    );
    let datagrams: Vec<String> = rx.try_iter().collect();
    // The heading sensor failure went out as an ALR, active and unacknowledged.
    let alr = alarms(&datagrams);
    assert!(alr.contains(&("107".into(), true, false)), "{alr:?}");
    // Orders before the fall-back; after it none but the last, midships one.
    let orders: Vec<&String> = datagrams.iter().filter(|d| d.contains("ROR,")).collect();
    let expected_before = (since / 0.1) as usize;
    assert!(
        orders.len() >= expected_before / 2 && orders.len() <= expected_before + 3,
        "{} orders for a fall-back at {since} s",
        orders.len()
    );
    let events = std::fs::read_to_string(out.join("events.jsonl")).unwrap();
    assert!(events.contains("as the rules prescribe"), "{events}");
}

/// `log` sent to `port` as a sensor would send it, a second of it each second,
/// until the flag is set.
fn feed(log: &Path, port: u16) -> (Arc<AtomicBool>, std::thread::JoinHandle<()>) {
    let done = Arc::new(AtomicBool::new(false));
    let feeding = done.clone();
    let text = std::fs::read_to_string(log).unwrap();
    let to = format!("127.0.0.1:{port}");
    let feeder = std::thread::spawn(move || {
        let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
        let mut last_time = String::new();
        for l in text.lines().filter(|l| l.starts_with('$')) {
            if feeding.load(Ordering::Relaxed) {
                return;
            }
            if let Some(t) = l.strip_prefix("$GPGGA,").and_then(|r| r.split(',').next()) {
                if !last_time.is_empty() && t != last_time {
                    std::thread::sleep(Duration::from_secs(1));
                }
                last_time = t.to_string();
            }
            let _ = sock.send_to(format!("{l}\r\n").as_bytes(), &to);
        }
    });
    (done, feeder)
}

/// `body` as an NMEA 0183 sentence with its checksum, ending in CR LF.
fn sentence(body: &str) -> String {
    let sum = body.bytes().fold(0u8, |a, b| a ^ b);
    format!("${body}*{sum:02X}\r\n")
}

fn free_udp_port() -> u16 {
    UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// An `ACK` on the bridge's input acknowledges the alarm it names; the
/// bridge's `ALR` of a standing alarm goes again every `bridge.alarm_repeat_s`
/// (1 s here), before the acknowledgement and after it while still active.
#[test]
fn an_ack_sentence_on_the_bridge_acknowledges_the_alarm_it_names() {
    let Some(log) = bundg() else { return };
    let input_port = free_udp_port();
    let (port, rx) = listener();
    let out = temp_dir("pilot-ack");
    // Off track beyond 1 m: raised as soon as track control is engaged.
    let child = run(
        &out,
        "pilotack",
        &format!("udp:{input_port}"),
        port,
        &[pilot_table(1.0), "bridge.alarm_repeat_s=1.0".into()],
        "25",
    );
    let (done, feeder) = feed(&log, input_port);
    let mut seen = Vec::new();
    // Until `want` has come `times` times.
    let wait_for = |seen: &mut Vec<String>, want: (&str, bool, bool), times: usize| {
        let t = Instant::now();
        let want = (want.0.to_string(), want.1, want.2);
        while t.elapsed() < Duration::from_secs(20) {
            if let Ok(d) = rx.recv_timeout(Duration::from_millis(200)) {
                seen.push(d);
            }
            if alarms(seen).iter().filter(|a| **a == want).count() >= times {
                return true;
            }
        }
        false
    };
    assert!(
        wait_for(&mut seen, ("103", true, false), 3),
        "no off-track ALR, or not repeated: {:?}",
        alarms(&seen)
    );
    UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .send_to(
            sentence("ECACK,103").as_bytes(),
            format!("127.0.0.1:{input_port}"),
        )
        .unwrap();
    assert!(
        wait_for(&mut seen, ("103", true, true), 2),
        "not acknowledged, or not repeated: {:?}",
        alarms(&seen)
    );
    let o = watchdog(child, Duration::from_secs(90));
    done.store(true, Ordering::Relaxed);
    let _ = feeder.join();
    let stderr = String::from_utf8_lossy(&o.stderr);
    let events = std::fs::read_to_string(out.join("events.jsonl")).unwrap();
    assert!(
        events.contains("from an ACK sentence on the bridge"),
        "{events}\n{stderr}"
    );
    assert!(events.contains("Acknowledged"), "{events}");
}

/// `log` without its GNSS after line 200 (about 6 s in): no position, no speed
/// or course over ground.
fn without_gnss_after_6_s(log: &Path, tag: &str) -> PathBuf {
    let text = std::fs::read_to_string(log).unwrap();
    let gnss = ["GGA,", "RMC,", "GLL,", "VTG,", "GNS,"];
    let cut: Vec<&str> = text
        .lines()
        .enumerate()
        .filter(|(i, l)| *i < 200 || !gnss.iter().any(|g| l.contains(g)))
        .map(|(_, l)| l)
        .collect();
    let p = temp_dir(tag).join("no-gnss-after-6s.log");
    std::fs::write(&p, cut.join("\n") + "\n").unwrap();
    p
}

/// The pilot's events of a run, as `events.jsonl` has them.
fn pilot_events(out: &Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(out.join("events.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
        .filter(|v| v["kind"] == "pilot")
        .map(|v| v["pilot"].clone())
        .collect()
}

fn raised(events: &[serde_json::Value], alarm: &str) -> bool {
    events
        .iter()
        .any(|e| e["event"] == "alarm" && e["alarm"] == alarm && e["change"] == "raised")
}

/// A prescribed change of mode to `to` ("heading", "standby").
fn fell_to(events: &[serde_json::Value], to: &str) -> bool {
    events
        .iter()
        .any(|e| e["event"] == "mode-changed" && e["by_operator"] == false && e["to"]["mode"] == to)
}

/// A 12 s run of the bridge on `input` with the pilot `table`, which must end
/// in a fall-back (exit 10): the pilot's events.
fn fell_back(
    out: &Path,
    tag: &str,
    input: &str,
    port: u16,
    table: String,
) -> Vec<serde_json::Value> {
    let child = run(out, tag, input, port, &[table], "12");
    let o = watchdog(child, Duration::from_secs(60));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(10), "{stderr}");
    pilot_events(out)
}

#[test]
fn a_lost_gnss_drops_track_control_to_the_configured_fall_back() {
    let Some(log) = bundg() else { return };
    let cut = without_gnss_after_6_s(&log, "pilot-gnss-log");
    let input = format!("replay:{}", cut.display());
    for (fallback, to) in [("last-heading", "heading"), ("midships", "standby")] {
        let (port, _rx) = listener();
        let out = temp_dir(&format!("pilot-gnss-{fallback}"));
        // Engaged at 3 s, and asked again at 10 s with the GNSS gone: refused.
        let table = pilot_table(5000.0)
            .replace("last-heading", fallback)
            .replace(
                "command = \"track\" }]",
                "command = \"track\" }, { at_s = 10.0, command = \"track\" }]",
            );
        let ev = fell_back(&out, &format!("gnss{to}"), &input, port, table);
        // Whichever of the GNSS's quantities went stale first: the fall-back
        // follows at once, and the other's alarm (a track-control one) never comes.
        assert!(
            raised(&ev, "position-failure") || raised(&ev, "speed-failure"),
            "{ev:#?}"
        );
        assert!(!raised(&ev, "heading-failure"), "{ev:#?}");
        assert!(fell_to(&ev, to), "{fallback}: {ev:#?}");
        let refused = ev
            .iter()
            .find(|e| e["event"] == "refused")
            .unwrap_or_else(|| panic!("{ev:#?}"));
        assert_eq!(refused["reason"]["reason"], "sensor-invalid", "{refused}");
    }
}

/// Heading control needs only the compass, and a lost compass ends it in
/// standby.
#[test]
fn heading_control_ends_in_standby_when_its_compass_is_lost() {
    let Some(log) = bundg() else { return };
    let cut = common::without_compass_after_6_s(&log, "pilot-hold-log");
    let (port, _rx) = listener();
    let out = temp_dir("pilot-hold");
    let table = pilot_table(5000.0).replace(
        "actions = [{ at_s = 3.0, command = \"track\" }]",
        "actions = [{ at_s = 3.0, command = \"heading\", set_deg = 240.0 }]",
    );
    let input = format!("replay:{}", cut.display());
    let ev = fell_back(&out, "pilothold", &input, port, table);
    assert!(raised(&ev, "heading-failure"), "{ev:#?}");
    assert!(fell_to(&ev, "standby"), "{ev:#?}");
    assert!(
        ev.iter().any(|e| e["event"] == "mode-changed"
            && e["from"]["mode"] == "heading"
            && e["to"]["mode"] == "standby"),
        "{ev:#?}"
    );
}

/// A chart plotter sends a route as WPL and RTE sentences to the bridge while
/// the loop runs in track control: it is offered, not steered, until the
/// operator accepts it with `supervisor pilot accept-route`; then it is the
/// track, and the summary counts both. A bridge killed and restarted numbers
/// the next route after the one in force: counting from 1 again, it would
/// offer a new route under the number the operator accepted before.
#[test]
fn a_route_from_a_plotter_is_steered_only_once_the_operator_accepts_it() {
    let Some(log) = bundg() else { return };
    let input_port = free_udp_port();
    let (port, _rx) = listener();
    let out = temp_dir("pilot-route");
    // `run` names the run's prefix after its tag.
    let p = prefix("pilotroute");
    let input = format!("udp:{input_port}");
    let radius = "guidance.turns.plan=\"radius\"".to_string();
    let child = run_with(
        &out,
        "pilotroute",
        (&input, port),
        &[pilot_table(5000.0), radius],
        "45",
        &["--max-restarts", "1"],
    );
    let (done, feeder) = feed(&log, input_port);
    let t = Instant::now();
    while !common::text(&common::pilot(&p, &["status"])).contains("mode: track control") {
        assert!(t.elapsed() < Duration::from_secs(20), "never engaged");
        std::thread::sleep(Duration::from_millis(300));
    }
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    let offer = |route: &[String], number: &str| {
        for l in route {
            sock.send_to(l.as_bytes(), format!("127.0.0.1:{input_port}"))
                .unwrap();
        }
        let t = Instant::now();
        while !common::text(&common::pilot(&p, &["status"]))
            .contains(&format!("route offered: {number}"))
        {
            assert!(t.elapsed() < Duration::from_secs(20), "never offered");
            std::thread::sleep(Duration::from_millis(300));
        }
    };
    // A right angle between legs of 1 km: no room for the radius the ship
    // turns on, so the route check refuses it.
    offer(
        &[
            sentence("ECWPL,5251.0094,N,00518.8172,E,HERE"),
            sentence("ECWPL,5251.5494,N,00518.8172,E,NORTH"),
            sentence("ECWPL,5251.5494,N,00519.7116,E,EAST"),
            sentence("ECRTE,1,1,c,TIGHT,HERE,NORTH,EAST"),
        ],
        "1",
    );
    let o = common::pilot(&p, &["accept-route"]);
    let said = common::text(&o);
    assert!(
        !o.status.success() && said.contains("the turn at WP2 needs"),
        "{said}"
    );
    // From near the log's first fix, 1 NM towards 230 deg, as OpenCPN sends it.
    offer(
        &[
            sentence("ECWPL,5251.0094,N,00518.8172,E,HERE"),
            sentence("ECWPL,5250.3400,N,00517.6400,E,THERE"),
            sentence("ECRTE,1,1,c,NEW,HERE,THERE"),
        ],
        "2",
    );
    let status = common::text(&common::pilot(&p, &["status"]));
    assert!(status.contains("route: the scenario's"), "{status}");
    let o = common::pilot(&p, &["accept-route"]);
    assert!(o.status.success(), "{}", common::text(&o));
    let status = common::text(&common::pilot(&p, &["status"]));
    assert!(status.contains("route: 2,"), "{status}");
    let o = common::pilot(&p, &["accept-route"]);
    assert!(
        !o.status.success() && common::text(&o).contains("no route is waiting"),
        "{}",
        common::text(&o)
    );
    kill_and_wait_for_restart("plant-proc", &p);
    let after = [
        sentence("ECWPL,5251.0094,N,00518.8172,E,HERE"),
        sentence("ECWPL,5250.6700,N,00518.2300,E,HALF"),
        sentence("ECRTE,1,1,c,AFTER,HERE,HALF"),
    ];
    let number = offered_when_listened_to(&p, &sock, input_port, &after);
    assert!(
        number >= 3,
        "route {number} offered after route 2 was accepted"
    );
    let w = watchdog(child, Duration::from_secs(120));
    done.store(true, Ordering::Relaxed);
    let _ = feeder.join();
    let s = common::summary(&out);
    let ps = &s["pilot"];
    assert_eq!(
        (
            ps["routes_offered"].as_u64(),
            ps["routes_accepted"].as_u64()
        ),
        (Some(number), Some(1)),
        "{ps}\n{}",
        String::from_utf8_lossy(&w.stderr)
    );
}

/// Kills this run's `binary` and waits until the supervisor has restarted it.
fn kill_and_wait_for_restart(binary: &str, p: &str) {
    let before = common::pid_when_running(binary, p);
    common::kill_when_running(binary, p);
    let t = Instant::now();
    while common::pid_when_running(binary, p) == before {
        assert!(t.elapsed() < Duration::from_secs(20), "never restarted");
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// The number of the route `lines` once offered: a restarted bridge listens
/// again a little after it starts, so the route goes until it is offered.
fn offered_when_listened_to(p: &str, sock: &UdpSocket, port: u16, lines: &[String]) -> u64 {
    let t = Instant::now();
    loop {
        for l in lines {
            sock.send_to(l.as_bytes(), format!("127.0.0.1:{port}"))
                .unwrap();
        }
        std::thread::sleep(Duration::from_millis(700));
        let status = common::text(&common::pilot(p, &["status"]));
        let offered = status
            .lines()
            .find_map(|l| l.strip_prefix("route offered: "));
        if let Some(k) = offered.and_then(|k| k.split(' ').next()) {
            return k.parse().unwrap();
        }
        assert!(
            t.elapsed() < Duration::from_secs(20),
            "never offered: {status}"
        );
    }
}
