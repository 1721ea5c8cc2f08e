#![allow(clippy::disallowed_methods, clippy::expect_used, clippy::unwrap_used)] // tests keep their own time and may panic on broken fixtures
//! The real process set: the supervisor binary starts plant-proc, control-proc and
//! observer-proc over iceoryx2. Every test uses its own iceoryx2 prefix (so they run
//! in parallel and after a crashed run) and runs its children under a watchdog.

mod common;

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::*;

#[test]
fn full_loop_with_a_generous_period_has_no_deadline_misses() {
    let out = temp_dir("generous");
    let p = prefix("gen");
    let child = start_run(
        &[
            "--schedule",
            "event",
            "--period-ms",
            "100",
            "--duration-s",
            "5",
        ],
        &out,
        &p,
    );
    finish_ok(child, Duration::from_secs(60));
    let s = summary(&out);
    assert_eq!(s["deadline_misses"], 0, "{s}");
    assert_eq!(s["periods_completed"], 50);
    assert_eq!(s["completed"], true);
    assert!(s["latency"]["loop"]["count"].as_u64().unwrap() >= 49);
    for f in [
        "events.jsonl",
        "trajectory.csv",
        "latency/loop.hgrm",
        "latency/intervals.hlog",
        "latency.png",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    assert!(shm_files(&p).is_empty(), "left behind: {:?}", shm_files(&p));
}

/// `--tick timerfd`: the plant, the controller and the observer (time schedule,
/// so each keeps its own offset in the period) wait on a periodic timerfd, and
/// the run is the same run: every period, none missed, the choice in the summary.
#[test]
fn every_process_can_keep_its_period_with_a_timerfd() {
    let out = temp_dir("timerfd");
    let p = prefix("tfd");
    let args = [
        "--schedule",
        "time",
        "--tick",
        "timerfd",
        "--period-ms",
        "100",
    ];
    let child = start_run(&[&args[..], &["--duration-s", "3"]].concat(), &out, &p);
    finish_ok(child, Duration::from_secs(60));
    let s = summary(&out);
    assert_eq!(
        (s["tick"].as_str(), s["completed"].as_bool()),
        (Some("timerfd"), Some(true))
    );
    assert_eq!(
        (
            s["periods_completed"].as_u64(),
            s["deadline_misses"].as_u64()
        ),
        (Some(30), Some(0)),
        "{s}"
    );
    let epoch = s["epoch_monotonic_ns"].as_u64().unwrap();
    assert!(epoch > 0 && epoch < rt_shell::monotonic_ns(), "{s}");
    let log = std::fs::read_to_string(out.join("processes.log")).unwrap_or_default();
    assert!(!log.contains("timerfd unavailable"), "{log}");
}

#[test]
fn lockstep_equals_offline_bit_for_bit() {
    let out = temp_dir("lockstep");
    let p = prefix("lock");
    let child = start_run(
        &[
            "--schedule",
            "lockstep",
            "--period-ms",
            "0.5",
            "--duration-s",
            "60",
        ],
        &out,
        &p,
    );
    finish_ok(child, Duration::from_secs(120));
    let rows = offline_rows(60.0);
    let offline = out.join("offline.csv");
    scenario::trajectory::write_csv(&offline, &rows).unwrap();
    let a = std::fs::read(out.join("trajectory.csv")).unwrap();
    let b = std::fs::read(&offline).unwrap();
    assert_eq!(rows.len(), 600);
    assert!(
        a == b,
        "multi-process lockstep trajectory differs from the offline one"
    );
}

#[test]
fn a_second_rudder_publisher_is_refused_and_sigint_stops_everything_cleanly() {
    let out = temp_dir("sigint");
    let p = prefix("sig");
    let run = start_run(
        &[
            "--schedule",
            "event",
            "--period-ms",
            "20",
            "--duration-s",
            "3000",
        ],
        &out,
        &p,
    );
    // Wait until the loop is running: the controller's config exists and services are up.
    let cfg = out.join("config/controller.toml");
    let t = Instant::now();
    while !cfg.is_file() && t.elapsed() < Duration::from_secs(20) {
        std::thread::sleep(Duration::from_millis(50));
    }
    std::thread::sleep(Duration::from_millis(1500));
    // A misbehaving second controller on the same run: its publisher must be refused.
    let exe = Path::new(env!("CARGO_BIN_EXE_supervisor"))
        .parent()
        .unwrap()
        .join("control-proc");
    let intruder = Command::new(exe)
        .args(["--prefix", &p, "--config"])
        .arg(&cfg)
        .args([
            "--schedule",
            "event",
            "--period-ns",
            "20000000",
            "--epoch-ns",
            "0",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let o = watchdog(intruder, Duration::from_secs(30));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(
        o.status.code(),
        Some(ipc_types::exit_code::IPC),
        "intruder stderr: {err}"
    );
    assert!(
        err.contains("creating a publisher on helmsman/rudder_command"),
        "{err}"
    );
    // SIGINT to the supervisor stops the whole loop and leaves no shared memory.
    nix::sys::signal::kill(
        nix::unistd::Pid::from_raw(run.id() as i32),
        nix::sys::signal::Signal::SIGINT,
    )
    .unwrap();
    let o = watchdog(run, Duration::from_secs(30));
    assert_eq!(
        o.status.code(),
        Some(130),
        "an interrupted run exits with its own code"
    );
    let s = summary(&out);
    assert_eq!(s["completed"], false);
    assert_eq!(s["stop_reason"]["reason"], "interrupted", "{s}");
    for (name, code) in s["exit_codes"].as_object().unwrap() {
        assert_eq!(
            code,
            &serde_json::json!(ipc_types::exit_code::STOPPED),
            "{name} did not stop on request: {s}"
        );
    }
    let events = std::fs::read_to_string(out.join("events.jsonl")).unwrap();
    assert!(
        events.contains("\"interrupted\"") && events.contains("\"stop_request\""),
        "{events}"
    );
    assert!(shm_files(&p).is_empty(), "left behind: {:?}", shm_files(&p));
}

#[test]
fn a_saturation_fault_puts_the_plant_in_the_safe_state() {
    let out = temp_dir("safe");
    let p = prefix("safe");
    // The retuned run saturates from the start (285 m off the path): a 20 s limit trips.
    let child = start_run(
        &[
            "--schedule",
            "lockstep",
            "--period-ms",
            "0.5",
            "--duration-s",
            "80",
            "--saturation-fault-s",
            "20",
            "--on-saturation",
            "safe-midships",
        ],
        &out,
        &p,
    );
    // Every period ran, but in a safe state: not a success.
    let o = common::watchdog(child, Duration::from_secs(60));
    assert_eq!(
        o.status.code(),
        Some(6),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.starts_with("NOT COMPLETED, exit 6: ended in a safe state"),
        "{stdout}"
    );
    assert_eq!(common::summary(&out)["stop_reason"]["reason"], "safe_state");
    let events = std::fs::read_to_string(out.join("events.jsonl")).unwrap();
    assert!(
        events.contains("\"saturation_fault\"") && events.contains("\"safe_state\""),
        "{events}"
    );
    // From 35 deg the gear needs 15 s at 2.32 deg/s: midships well before 40 s.
    let rows = scenario::trajectory::read_csv(&out.join("trajectory.csv")).unwrap();
    let mut checked = 0;
    for r in rows {
        let (t, rudder) = (r.t_s, r.rudder_deg);
        if t > 40.0 {
            assert!(
                rudder.abs() < 1e-9,
                "rudder {rudder} deg at {t} s in the safe state"
            );
            checked += 1;
        }
    }
    assert!(checked > 300);
    assert!(shm_files(&p).is_empty());
}

#[test]
fn a_killed_controller_is_restarted_and_resumes_from_its_samples() {
    let out = temp_dir("restart");
    let p = prefix("rst");
    let run = start_run(
        &[
            "--schedule",
            "lockstep",
            "--period-ms",
            "2",
            "--duration-s",
            "200",
            "--max-restarts",
            "1",
        ],
        &out,
        &p,
    );
    // Kill the controller once the loop is well under way.
    common::kill_when_running("control-proc", &p);
    finish_ok(run, Duration::from_secs(90));
    let events = std::fs::read_to_string(out.join("events.jsonl")).unwrap();
    assert!(
        events.contains("\"died\"") && events.contains("\"restart\""),
        "{events}"
    );
    let s = summary(&out);
    assert_eq!(s["periods_completed"], 2000, "{s}");
    // Resumed from the samples: the track stays with the uninterrupted offline run.
    let rows = offline_rows(200.0);
    let text = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    let last: Vec<f64> = text
        .lines()
        .last()
        .unwrap()
        .split(',')
        .take(3)
        .map(|x| x.parse().unwrap())
        .collect();
    let offline = rows.last().unwrap();
    let dist = (last[1] - offline.x_m).hypot(last[2] - offline.y_m);
    eprintln!("after the restart the final position is {dist} m from the offline run");
    assert!(dist < 5.0, "{dist} m from the offline run");
    assert!(shm_files(&p).is_empty(), "left behind: {:?}", shm_files(&p));
}

#[test]
fn a_killed_observer_in_lockstep_is_restarted_and_the_run_equals_offline_byte_for_byte() {
    let out = temp_dir("restart-observer");
    let p = prefix("rsto");
    let args = [
        "--schedule",
        "lockstep",
        "--period-ms",
        "2",
        "--duration-s",
        "200",
        "--max-restarts",
        "1",
    ];
    let run = start_run(&args, &out, &p);
    common::kill_when_running("observer-proc", &p);
    // Before the fix, the restarted observer waited for a state the plant no longer
    // published, and the run died of the 5 s peer timeout.
    finish_ok(run, Duration::from_secs(90));
    let events = std::fs::read_to_string(out.join("events.jsonl")).unwrap();
    assert!(events.contains("\"restart\""), "{events}");
    let offline = out.join("offline.csv");
    scenario::trajectory::write_csv(&offline, &offline_rows(200.0)).unwrap();
    assert!(
        std::fs::read(&offline).unwrap() == std::fs::read(out.join("trajectory.csv")).unwrap(),
        "the run after the observer's restart differs from the offline run"
    );
}
