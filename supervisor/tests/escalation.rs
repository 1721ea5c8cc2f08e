#![allow(clippy::disallowed_methods, clippy::expect_used, clippy::unwrap_used)] // tests keep their own time and may panic on broken fixtures
//! A controller frozen on purpose (SIGSTOP) in a real run: the misses in a row put
//! the plant in its safe state within --consecutive-miss-limit periods, and the
//! silence is a hang after --hang-periods periods or the floor, not seconds later.

mod common;

use std::time::{Duration, Instant};

use common::{prefix, start_run, temp_dir};
use nix::sys::signal::{kill, Signal};
use nix::unistd::Pid;

#[test]
fn a_frozen_controller_is_escalated_in_periods_then_restarted() {
    let out = temp_dir("frozen");
    let child = start_run(
        &["--duration-s", "300", "--max-restarts", "1"],
        &out,
        &prefix("frozen"),
    );
    let t = Instant::now();
    let pid = loop {
        if let Some(p) = common::processes_of_run(&out)
            .into_iter()
            .find(|(_, args)| args[0].ends_with("control-proc"))
            .map(|(pid, _)| pid)
        {
            break p;
        }
        assert!(t.elapsed() < Duration::from_secs(10), "no controller");
        std::thread::sleep(Duration::from_millis(20));
    };
    // Let the loop run, then freeze the controller for 1.5 s.
    std::thread::sleep(Duration::from_millis(1500));
    kill(Pid::from_raw(pid), Signal::SIGSTOP).unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    let _ = kill(Pid::from_raw(pid), Signal::SIGCONT);
    let o = common::watchdog(child, Duration::from_secs(60));
    let events = std::fs::read_to_string(out.join("events.jsonl")).unwrap();
    let parsed: Vec<serde_json::Value> = events
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let first = |kind: &str| {
        parsed
            .iter()
            .find(|e| e["kind"] == kind)
            .unwrap_or_else(|| panic!("no {kind}: {events}"))
    };
    let escalated = first("consecutive_misses");
    assert_eq!(escalated["action"], "safe-midships", "{escalated}");
    let hung = first("hung");
    assert_eq!(hung["process"], "controller", "{hung}");
    assert!(
        hung["detail"].as_str().unwrap().contains("500 ms"),
        "{hung}"
    );
    // The hang is found within the floor (plus a watch period) of the freeze, and
    // the safe state comes first: 50 periods of 2 ms.
    let dt = hung["wall_s"].as_f64().unwrap() - escalated["wall_s"].as_f64().unwrap();
    assert!(
        (0.2..1.2).contains(&dt),
        "{dt} s from the escalation to the hang"
    );
    assert!(parsed.iter().any(|e| e["kind"] == "restart"), "{events}");
    assert!(
        o.status.code().is_some(),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}
