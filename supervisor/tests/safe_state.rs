#![allow(clippy::disallowed_methods, clippy::expect_used, clippy::unwrap_used)] // tests keep their own time and may panic on broken fixtures
//! A safe state is a latch: once the plant is in it, it stays there to the run's
//! end, through a restart of the plant, and the plant enters it on its own when
//! commands stop coming, whatever the supervisor does (stopped, here). A run that
//! ends in a safe state exits 6, never 0.

mod common;

use std::time::Duration;

use common::{prefix, start_run, temp_dir};
use nix::sys::signal::{kill, Signal};
use nix::unistd::Pid;

fn events(out: &std::path::Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(out.join("events.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

#[test]
fn a_restarted_plant_keeps_the_safe_state() {
    let out = temp_dir("safe-restart");
    let p = prefix("saferst");
    // The retuned run saturates from the start: a 20 s limit trips, midships.
    let child = start_run(
        &[
            "--period-ms",
            "2",
            "--duration-s",
            "200",
            "--saturation-fault-s",
            "20",
            "--on-saturation",
            "safe-midships",
            "--max-restarts",
            "1",
        ],
        &out,
        &p,
    );
    let plant = common::pid_when_running("plant-proc", &p);
    // 1.5 s of wall time is about 60 s of ship time: well after the safe state.
    std::thread::sleep(Duration::from_millis(1500));
    kill(Pid::from_raw(plant), Signal::SIGKILL).unwrap();
    let o = common::watchdog(child, Duration::from_secs(90));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(6), "{stderr}");
    let ev = events(&out);
    let restart = ev
        .iter()
        .find(|e| e["kind"] == "restart" && e["process"] == "plant")
        .unwrap_or_else(|| panic!("no restart of the plant: {ev:?}"));
    let config = restart["detail"]
        .as_str()
        .unwrap()
        .rsplit(' ')
        .next()
        .unwrap();
    let text = std::fs::read_to_string(config).unwrap();
    assert!(text.contains("safe_rudder_rad = 0.0"), "{text}");
    let restarted_at = ev
        .iter()
        .filter(|e| e["kind"] == "died" && e["process"] == "plant")
        .filter_map(|e| e["ship_s"].as_f64())
        .next()
        .unwrap_or(0.0);
    // Before the fix the restarted plant applied the controller's 35 deg again.
    let rows = scenario::trajectory::read_csv(&out.join("trajectory.csv")).unwrap();
    let after: Vec<_> = rows.iter().filter(|r| r.t_s > restarted_at).collect();
    assert!(after.len() > 500, "{} rows after the restart", after.len());
    for r in after {
        assert!(
            r.rudder_deg.abs() < 1e-9,
            "rudder {} deg at {} s, after the restart at {restarted_at} s",
            r.rudder_deg,
            r.t_s
        );
    }
}

#[test]
fn with_the_supervisor_stopped_a_frozen_controller_holds_the_rudder_only_to_the_limit() {
    let out = temp_dir("safe-own");
    let p = prefix("safeown");
    // Woken, the supervisor finds the controller hung and restarts it.
    let child = start_run(
        &[
            "--period-ms",
            "2",
            "--duration-s",
            "300",
            "--max-restarts",
            "1",
        ],
        &out,
        &p,
    );
    let supervisor = Pid::from_raw(child.id() as i32);
    let controller = Pid::from_raw(common::pid_when_running("control-proc", &p));
    std::thread::sleep(Duration::from_millis(1000));
    // Both frozen: nobody but the plant can act for 3 s (1,500 periods).
    kill(supervisor, Signal::SIGSTOP).unwrap();
    kill(controller, Signal::SIGSTOP).unwrap();
    std::thread::sleep(Duration::from_millis(3000));
    kill(supervisor, Signal::SIGCONT).unwrap();
    kill(controller, Signal::SIGCONT).unwrap();
    let o = common::watchdog(child, Duration::from_secs(90));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(6), "{stderr}");
    let ev = events(&out);
    let own = ev
        .iter()
        .find(|e| e["kind"] == "safe_state" && e["action"] == "none")
        .unwrap_or_else(|| panic!("the plant did not go to its own safe state: {ev:?}"));
    assert!(
        own["detail"]
            .as_str()
            .unwrap()
            .contains("50 periods in a row"),
        "{own}"
    );
    // The plant's own safe state came 50 periods into the freeze: long before the
    // supervisor, woken after 1,500, could order anything.
    let rows = scenario::trajectory::read_csv(&out.join("trajectory.csv")).unwrap();
    let detail = own["detail"].as_str().unwrap();
    let own_at: f64 = detail
        .split("(ship time ")
        .nth(1)
        .and_then(|t| t.split(' ').next())
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("{detail}"));
    // The supervisor, woken after 1,500 periods, found the plant there already.
    let woken_at = own["ship_s"].as_f64().unwrap();
    assert!(
        woken_at - own_at > 100.0,
        "{own_at} s, seen at {woken_at} s"
    );
    // From 35 deg the gear needs 15 s at 2.32 deg/s: midships within 20 s of ship time.
    let midships: Vec<_> = rows.iter().filter(|r| r.t_s > own_at + 20.0).collect();
    assert!(midships.len() > 100, "{} rows", midships.len());
    assert!(
        midships.iter().all(|r| r.rudder_deg.abs() < 1e-9),
        "not midships after the plant's own safe state"
    );
}

/// At 50x real time the miss limit (50 periods) is 100 ms of wall time, less than
/// a process takes to start: the restart the supervisor asked for gets its start-up
/// as grace, in the supervisor and in the plant, instead of putting the ship in
/// its safe state.
#[test]
fn a_restart_the_supervisor_asked_for_is_not_a_run_of_misses() {
    let out = temp_dir("restart-grace");
    let p = prefix("rstgrace");
    let child = start_run(
        &[
            "--period-ms",
            "2",
            "--duration-s",
            "300",
            "--max-restarts",
            "1",
        ],
        &out,
        &p,
    );
    let controller = common::pid_when_running("control-proc", &p);
    std::thread::sleep(Duration::from_millis(1500));
    kill(Pid::from_raw(controller), Signal::SIGKILL).unwrap();
    let o = common::watchdog(child, Duration::from_secs(90));
    let ev = events(&out);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        ev.iter()
            .any(|e| e["kind"] == "restart" && e["process"] == "controller"),
        "{ev:?}"
    );
    for kind in ["consecutive_misses", "safe_state"] {
        assert!(!ev.iter().any(|e| e["kind"] == kind), "{kind}: {ev:?}");
    }
    assert_eq!(o.status.code(), Some(0), "{stderr}");
}
