#![allow(clippy::disallowed_methods, clippy::expect_used, clippy::unwrap_used)] // tests keep their own time and may panic on broken fixtures
//! The track-control system through real processes: an operator commanding a
//! running loop with `supervisor pilot` (accepted, refused with the reason,
//! every answer in `events.jsonl` and the summary), a loop without a pilot
//! saying so, and a scripted run in lockstep equal to its offline twin.

mod common;

use std::path::Path;
use std::time::{Duration, Instant};

use common::{finish_ok, pilot, prefix, root, start_run, supervisor, temp_dir, text, watchdog};
use control_proc::ControllerKind;
use plant_proc::Environment;
use scenario::Scenario;

fn wait_for_loop(out: &Path) {
    let t = Instant::now();
    while !out.join("config/controller.toml").is_file() && t.elapsed() < Duration::from_secs(30) {
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// The shipped pilot scenario without its script: the pilot waits in standby
/// for the test's commands; `duration_s` of ship time at 10x real time.
fn start_unscripted(out: &Path, p: &str, duration_s: &str) -> std::process::Child {
    let args = [
        "--scenario",
        "scenarios/north-sea-pilot.toml",
        "--set",
        "pilot.actions = []",
        "--duration-s",
        duration_s,
        "--realtime-factor",
        "10",
    ];
    start_run(&args, out, p)
}

#[test]
fn an_operator_commands_a_running_loop_and_every_answer_is_recorded() {
    let out = temp_dir("pilot-live");
    let p = prefix("pilot");
    let run = start_unscripted(&out, &p, "400");
    wait_for_loop(&out);
    let o = pilot(&p, &["status"]);
    assert!(
        o.status.success() && text(&o).contains("mode: standby"),
        "{}",
        text(&o)
    );
    let o = pilot(&p, &["heading", "400"]);
    assert!(
        !o.status.success() && text(&o).contains("a set heading must be in [0, 360) deg"),
        "{}",
        text(&o)
    );
    let o = pilot(&p, &["ack", "105"]);
    assert!(
        !o.status.success() && text(&o).contains("nothing to acknowledge"),
        "{}",
        text(&o)
    );
    let o = pilot(&p, &["ack", "7"]);
    assert!(
        !o.status.success() && text(&o).contains("101 to 110"),
        "{}",
        text(&o)
    );
    let o = pilot(&p, &["track"]);
    assert!(
        o.status.success() && text(&o).contains("accepted"),
        "{}",
        text(&o)
    );
    let o = pilot(&p, &["status"]);
    assert!(text(&o).contains("mode: track control"), "{}", text(&o));
    let o = pilot(&p, &["heading", "10"]);
    assert!(o.status.success(), "{}", text(&o));
    let o = pilot(&p, &["status"]);
    assert!(
        text(&o).contains("heading control, set 10.0 deg"),
        "{}",
        text(&o)
    );
    finish_ok(run, Duration::from_secs(120));
    let events = std::fs::read_to_string(out.join("events.jsonl")).unwrap();
    let pilot_lines: Vec<&str> = events
        .lines()
        .filter(|l| l.contains("\"kind\":\"pilot\""))
        .collect();
    let refused = pilot_lines.iter().filter(|l| l.contains("refused")).count();
    let by_operator = pilot_lines
        .iter()
        .filter(|l| l.contains("by the operator"))
        .count();
    assert_eq!((refused, by_operator), (2, 2), "{pilot_lines:#?}");
    let s = common::summary(&out);
    let ps = &s["pilot"];
    assert_eq!(ps["commands_refused"], 2, "{ps}");
    assert_eq!(ps["mode_changes_by_operator"], 2, "{ps}");
    assert_eq!(ps["events_lost"], 0, "{ps}");
    assert_eq!(ps["final_mode"]["mode"], "heading", "{ps}");
}

#[test]
fn a_loop_without_a_pilot_says_so_to_the_operator() {
    let out = temp_dir("pilot-none");
    let p = prefix("nopilot");
    let run = start_run(
        &["--duration-s", "150", "--realtime-factor", "10"],
        &out,
        &p,
    );
    wait_for_loop(&out);
    let o = pilot(&p, &["track"]);
    assert!(
        !o.status.success() && text(&o).contains("no track-control system"),
        "{}",
        text(&o)
    );
    let o = pilot(&p, &["status"]);
    assert!(text(&o).contains("mode: none"), "{}", text(&o));
    finish_ok(run, Duration::from_secs(120));
    assert!(common::summary(&out)
        .get("pilot")
        .is_some_and(|v| v["commands_refused"] == 1));
}

/// `scenarios/north-sea-pilot.toml` with `set`, for `duration_s`, in lockstep
/// through the processes and offline: the output folder, once the two
/// trajectories were found the same to the byte (the processes take every
/// action at the step the offline loop does).
fn lockstep_equals_offline(tag: &str, set: &[&str], duration_s: f64) -> std::path::PathBuf {
    let out = temp_dir(tag);
    let duration = format!("{duration_s}");
    let mut args = vec!["--scenario", "scenarios/north-sea-pilot.toml"];
    for s in set {
        args.extend(["--set", s]);
    }
    args.extend([
        "--schedule",
        "lockstep",
        "--period-ms",
        "0.5",
        "--duration-s",
        &duration,
    ]);
    finish_ok(
        start_run(&args, &out, &prefix(tag)),
        Duration::from_secs(300),
    );
    let mut overrides: Vec<String> = set.iter().map(|s| s.to_string()).collect();
    overrides.push(format!("duration_s = {duration_s:?}"));
    let scn =
        Scenario::load_with(&root().join("scenarios/north-sea-pilot.toml"), &overrides).unwrap();
    let env = Environment::new(&scn.file.environment, &scn.ship, &scn.path).unwrap();
    let rows = scenario::closed_loop::simulate(
        &scn,
        ControllerKind::Helm,
        env,
        Default::default(),
        |_| {},
    )
    .unwrap();
    let offline = out.join("offline.csv");
    scenario::trajectory::write_csv(&offline, &rows).unwrap();
    let a = std::fs::read(out.join("trajectory.csv")).unwrap();
    let b = std::fs::read(&offline).unwrap();
    assert!(
        a == b,
        "the scripted lockstep run differs from its offline twin"
    );
    out
}

/// A route the scenario offers at a stated time (`pilot.routes`), accepted by
/// the officer's script, through the processes in lockstep: the same run as
/// offline to the byte, and the summary counts both offers and the acceptance.
#[test]
fn a_scripted_route_offer_in_lockstep_equals_offline_and_is_counted() {
    let actions = "pilot.actions = [{ at_s = 0.0, command = \"track\" }, { at_s = 110.0, command = \"accept-route\", route = 2 }]";
    let routes = "pilot.routes = [{ at_s = 50.0, waypoints_m = [[0.0, 0.0], [5000.0, 0.0]] }, { at_s = 100.0, name = \"DETOUR\", waypoints_m = [[0.0, 150.0], [4000.0, 150.0], [6000.0, 2000.0]] }]";
    let out = lockstep_equals_offline("pilot-route-script", &[actions, routes], 300.0);
    let ps = &common::summary(&out)["pilot"];
    let counts = (
        ps["routes_offered"].as_u64(),
        ps["routes_accepted"].as_u64(),
    );
    assert_eq!(counts, (Some(2), Some(1)), "{ps}");
}

/// The officer's whole watch on the north-sea route through the processes,
/// made to raise every alarm a route can: no acknowledgement (so the back-up
/// navigator is called), a low-speed limit above the ship's speed and a tight
/// course-difference limit; standby at the end. Every mode change of the
/// script and the one the end of the route prescribes is in the record.
#[test]
fn a_whole_scripted_watch_in_lockstep_raises_every_route_alarm_and_equals_offline() {
    let actions = "pilot.actions = [{ at_s = 0.0, command = \"track\" }, { at_s = 2500.0, command = \"heading\", set_deg = 92.0 }, { at_s = 2800.0, command = \"track\" }, { at_s = 2800.0, command = \"heading\", set_deg = 50.0 }, { at_s = 3150.0, command = \"track\" }, { at_s = 3500.0, command = \"standby\" }]";
    let set = [
        actions,
        "pilot.low_speed_mps = 7.5",
        "pilot.course_difference_deg = 10.0",
    ];
    let out = lockstep_equals_offline("pilot-watch-all", &set, 3600.0);
    let ev: Vec<serde_json::Value> = std::fs::read_to_string(out.join("events.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
        .filter(|v| v["kind"] == "pilot")
        .map(|v| v["pilot"].clone())
        .collect();
    let change = |alarm: &str, change: &str| {
        ev.iter()
            .any(|e| e["event"] == "alarm" && e["alarm"] == alarm && e["change"] == change)
    };
    for alarm in [
        "early-course-change",
        "course-change",
        "off-track",
        "course-difference",
        "low-speed",
        "end-of-route-approaching",
        "end-of-route-reached",
    ] {
        assert!(change(alarm, "raised"), "{alarm} never raised: {ev:#?}");
    }
    assert!(change("early-course-change", "backup-navigator"), "{ev:#?}");
    let modes: Vec<(String, String, bool)> = ev
        .iter()
        .filter(|e| e["event"] == "mode-changed")
        .map(|e| {
            let m = |v: &serde_json::Value| v["mode"].as_str().unwrap().to_string();
            (m(&e["from"]), m(&e["to"]), e["by_operator"] == true)
        })
        .collect();
    let want = [
        ("standby", "track", true),
        ("track", "heading", true),
        ("heading", "heading", true),
        ("heading", "track", true),
        ("track", "heading", false),
        ("heading", "standby", true),
    ];
    let got: Vec<(&str, &str, bool)> = modes
        .iter()
        .map(|(a, b, c)| (a.as_str(), b.as_str(), *c))
        .collect();
    assert_eq!(got, want);
    let s = common::summary(&out);
    assert_eq!(s["pilot"]["commands_refused"], 1, "{}", s["pilot"]);
    assert_eq!(s["stop_reason"]["reason"], "finished", "{s}");
}

/// The live view's keys command the pilot: `supervisor watch` on a
/// pseudo-terminal, `t` typed into it, and track control engaged by a local
/// client; the view shows the pilot's line and the answer.
#[test]
fn a_key_in_the_live_view_engages_track_control() {
    use std::io::{Read, Write};
    let out = temp_dir("pilot-watch");
    let p = prefix("pilotwatch");
    let run = start_unscripted(&out, &p, "300");
    wait_for_loop(&out);
    let size = nix::pty::Winsize {
        ws_row: 45,
        ws_col: 140,
        ws_xpixel: 0,
        ws_ypixel: 0,
    };
    let pty = nix::pty::openpty(Some(&size), None).unwrap();
    let slave = std::fs::File::from(pty.slave);
    let snapshot = out.join("watch.txt");
    let watcher = supervisor()
        .args(["watch", "--prefix", &p, "--snapshot"])
        .arg(&snapshot)
        .stdin(slave.try_clone().unwrap())
        .stdout(slave.try_clone().unwrap())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(slave);
    let mut master = std::fs::File::from(pty.master);
    // The screen is read and thrown away, so the view never blocks on it.
    let mut reader = master.try_clone().unwrap();
    std::thread::spawn(move || {
        let mut buf = [0u8; 65_536];
        while reader.read(&mut buf).is_ok_and(|n| n > 0) {}
    });
    // Once the view shows the loop, the officer engages.
    let t = Instant::now();
    while pilot(&p, &["status"]).status.code() != Some(0) && t.elapsed() < Duration::from_secs(20) {
    }
    std::thread::sleep(Duration::from_secs(2));
    master.write_all(b"t").unwrap();
    let t = Instant::now();
    while !text(&pilot(&p, &["status"])).contains("track control") {
        assert!(
            t.elapsed() < Duration::from_secs(20),
            "the key never engaged track control"
        );
        std::thread::sleep(Duration::from_millis(200));
    }
    std::thread::sleep(Duration::from_secs(1));
    master.write_all(b"q").unwrap();
    let w = watchdog(watcher, Duration::from_secs(30));
    assert!(w.status.success(), "{}", String::from_utf8_lossy(&w.stderr));
    let screen = std::fs::read_to_string(&snapshot).unwrap();
    assert!(screen.contains("pilot: track control"), "{screen}");
    assert!(screen.contains("Track accepted"), "{screen}");
    finish_ok(run, Duration::from_secs(120));
    let events = std::fs::read_to_string(out.join("events.jsonl")).unwrap();
    assert!(
        events.contains("command Track accepted, from a local client"),
        "{events}"
    );
}

/// A controller killed in heading control is restarted in heading control, its
/// events numbered on: the pilot does not drop to standby, take its scripted
/// actions again, or lose the count.
#[test]
fn a_restarted_controller_keeps_the_pilots_mode_and_its_events_numbering() {
    let actions = "pilot.actions = [{ at_s = 0.0, command = \"track\" }, { at_s = 5.0, command = \"heading\", set_deg = 20.0 }]";
    let out = with_the_controller_killed("pilot-restart", &[actions], "200");
    let s = common::summary(&out);
    let ps = &s["pilot"];
    assert_eq!(ps["final_mode"]["mode"], "heading", "{ps}");
    assert_eq!(ps["mode_changes_by_operator"], 2, "{ps}");
    assert_eq!(ps["mode_changes_prescribed"], 0, "{ps}");
    assert_eq!(ps["commands_accepted"], 2, "{ps}");
    assert_eq!(ps["events_lost"], 0, "{ps}");
}

/// A controller killed after the officer accepted a scripted route is
/// restarted on that route, not on the scenario's: the track it measures its
/// cross-track error to after the restart is the route 150 m east.
#[test]
fn a_restarted_controller_stays_on_the_scripted_route_accepted() {
    let actions = "pilot.actions = [{ at_s = 0.0, command = \"track\" }, { at_s = 3.0, command = \"accept-route\", route = 1 }]";
    let routes = "pilot.routes = [{ at_s = 2.0, waypoints_m = [[0.0, 150.0], [9000.0, 150.0]] }]";
    let out = with_the_controller_killed("pilot-route-restart", &[actions, routes], "300");
    let csv = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    let last: Vec<f64> = csv
        .lines()
        .last()
        .unwrap()
        .split(',')
        .take(12)
        .map(|v| v.parse().unwrap())
        .collect();
    // Columns 2 and 11: east (m) and the cross-track error (m).
    let (east_m, e_y_m) = (last[2], last[11]);
    assert!(
        (e_y_m - (east_m - 150.0)).abs() < 5.0,
        "east {east_m} m, e_y {e_y_m} m"
    );
}

/// The north-sea pilot scenario with `set`, in lockstep for `duration_s`, its
/// controller killed once it runs and restarted (once) by the supervisor: the
/// run's folder.
fn with_the_controller_killed(tag: &str, set: &[&str], duration_s: &str) -> std::path::PathBuf {
    let out = temp_dir(tag);
    let p = prefix(&tag.replace('-', ""));
    let mut args = vec!["--scenario", "scenarios/north-sea-pilot.toml"];
    for s in set {
        args.extend(["--set", s]);
    }
    args.extend(["--schedule", "lockstep", "--period-ms", "2"]);
    args.extend(["--duration-s", duration_s, "--max-restarts", "1"]);
    let run = start_run(&args, &out, &p);
    common::kill_when_running("control-proc", &p);
    finish_ok(run, Duration::from_secs(120));
    let events = std::fs::read_to_string(out.join("events.jsonl")).unwrap();
    assert!(events.contains("\"restart\""), "{events}");
    out
}
