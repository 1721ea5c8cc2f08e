#![allow(clippy::disallowed_methods, clippy::expect_used, clippy::unwrap_used)] // tests keep their own time and may panic on broken fixtures
//! Real runs with the test-only fixture `liar-controller` in the controller's
//! place: its lies (NaN, absurd, foreign-layout commands, answers to states not
//! yet published, stamps that are not their state's) and its floods are refused
//! by the plant, each counted, the last good command held, and the ship keeps a
//! finite state with its rudder inside the gear's limit. A controller that will
//! not stop is ended by the ladder's SIGKILL.

mod common;

use std::path::{Path, PathBuf};
use std::process::Output;
use std::time::Duration;

use common::{prefix, supervisor, temp_dir, watchdog};

/// Runs `args` with `liar-controller` (in `mode`) as the controller; returns the
/// supervisor's output and the run's folder.
fn run_with_liar(mode: &str, tag: &str, args: &[&str], limit: Duration) -> (Output, PathBuf) {
    let real = Path::new(env!("CARGO_BIN_EXE_supervisor"))
        .parent()
        .unwrap();
    let liar = real.join("liar-controller");
    assert!(
        liar.is_file(),
        "{} is missing: run the tests with `cargo test --workspace`",
        liar.display()
    );
    let bins = temp_dir(&format!("{tag}-bins"));
    for (name, target) in [
        ("plant-proc", real.join("plant-proc")),
        ("observer-proc", real.join("observer-proc")),
        ("control-proc", liar),
    ] {
        std::os::unix::fs::symlink(target, bins.join(name)).unwrap();
    }
    let out = temp_dir(tag);
    let run = supervisor()
        .arg("run")
        .args(args)
        .arg("--bin-dir")
        .arg(&bins)
        .arg("--out")
        .arg(&out)
        .args(["--prefix", &prefix(tag)])
        .env("LIAR_MODE", mode)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    (watchdog(run, limit), out)
}

/// A run of `duration_s` with the liar in `mode`, which must succeed.
fn run_to_the_end(mode: &str, tag: &str, duration_s: &str) -> PathBuf {
    let (o, out) = run_with_liar(
        mode,
        tag,
        &["--duration-s", duration_s],
        Duration::from_secs(60),
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    out
}

/// Every row's position and heading finite, and its applied rudder (column 8)
/// within the Tianjin's 35 deg; returns the number of rows.
fn the_ship_came_to_no_harm(out: &Path) -> usize {
    let mut rows = 0;
    for r in scenario::trajectory::read_csv(&out.join("trajectory.csv")).unwrap() {
        assert!(
            r.x_m.is_finite() && r.y_m.is_finite() && r.psi_deg.is_finite(),
            "{r:?}"
        );
        assert!(r.rudder_deg.abs() <= 35.0 + 1e-9, "{r:?}");
        rows += 1;
    }
    rows
}

fn events_of(out: &Path, kind: &str) -> Vec<serde_json::Value> {
    std::fs::read_to_string(out.join("events.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
        .filter(|e| e["kind"] == kind)
        .collect()
}

#[test]
fn a_lying_controller_is_refused_and_the_ship_comes_to_no_harm() {
    let out = run_to_the_end("lies", "liar", "60");
    // The liar answers every state. A refusal is reported with the next state, so
    // an answer to one of the last states that comes after the plant's last tick
    // is never reported: on a loaded machine the last lies may go uncounted.
    every_lie_is_refused(&out, 595);
}

/// In lockstep the plant waits for each state's answer: a lie (one claiming a
/// state not yet published among them) is that answer, refused, and the plant
/// holds the last good command at once. Before, the lie about its sequence left
/// the plant waiting out the 5 s peer timeout, and the run died at state 8.
#[test]
fn in_lockstep_a_lying_controller_costs_no_peer_timeout() {
    let (o, out) = run_with_liar(
        "lies",
        "liarlock",
        &["--duration-s", "60", "--schedule", "lockstep"],
        Duration::from_secs(60),
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // Only the last answer, after the plant's last state, goes unreported.
    every_lie_is_refused(&out, 599);
    let s = common::summary(&out);
    let lies = (0..599).filter(|&k| fixtures::lies_about(k)).count() as u64;
    assert!(s["deadline_misses"].as_u64().unwrap() >= lies, "{s}");
}

/// Every lie about the first `counted` states was refused and reported, and the
/// ship came to no harm.
fn every_lie_is_refused(out: &Path, counted: u64) {
    let lies = |n: u64| (0..n).filter(|&k| fixtures::lies_about(k)).count() as u64;
    let refused: u64 = events_of(out, "bad_command")
        .iter()
        .map(|e| e["count"].as_u64().unwrap())
        .sum();
    assert!(
        (lies(counted)..=lies(600)).contains(&refused),
        "{refused} refusals counted for {} lies ({} before state {counted})",
        lies(600),
        lies(counted)
    );
    let s = common::summary(out);
    assert_eq!(
        s["faults"]["bad_commands"].as_u64().unwrap(),
        refused,
        "{s}"
    );
    // Each kind of lie is named in some event.
    let details: String = events_of(out, "bad_command")
        .iter()
        .map(|e| e["detail"].as_str().unwrap().to_string())
        .collect();
    for reason in [
        "not a finite number",
        "for a state not yet published",
        "stamp",
    ] {
        assert!(details.contains(reason), "no refusal {reason}: {details}");
    }
    assert_eq!(the_ship_came_to_no_harm(out), 600);
}

#[test]
fn a_flood_of_commands_is_refused_in_one_event_per_state_and_the_true_ones_steer() {
    let out = run_to_the_end("flood", "flood", "30");
    let s = common::summary(&out);
    let refused = s["faults"]["bad_commands"].as_u64().unwrap();
    let events = events_of(&out, "bad_command").len();
    // Every false command is refused, but one event per state reports them.
    assert!(refused >= 300 * fixtures::FLOOD as u64 / 2, "{s}");
    assert!(events <= 301, "{events} bad_command events for 300 states");
    assert_eq!(the_ship_came_to_no_harm(&out), 300);
    // Only a command answering its state, first of its kind, is applied: the
    // misses are those a true run has, not one per flood.
    assert!(s["deadline_misses"].as_u64().unwrap() < 30, "{s}");
}

#[test]
fn a_controller_deaf_to_stop_and_sigterm_is_killed_by_the_ladder() {
    let (o, out) = run_with_liar(
        "deaf",
        "deaf",
        &["--duration-s", "10"],
        Duration::from_secs(60),
    );
    let stderr = String::from_utf8_lossy(&o.stderr);
    for kind in ["stop_request", "sigterm", "sigkill"] {
        assert_eq!(events_of(&out, kind).len(), 1, "{kind}: {stderr}");
    }
    // Killed by SIGKILL (exit code 128 + 9, as shells report it), and nothing of
    // the run left running; the run itself was complete.
    let s = common::summary(&out);
    assert_eq!(s["exit_codes"]["controller"], 137, "{s}");
    assert_eq!(s["completed"], true, "{s}");
    assert!(common::processes_of_run(&out).is_empty());
    assert_eq!(the_ship_came_to_no_harm(&out), 100);
}

/// A controller that leaves the run's last state unanswered (as a late wake-up
/// on the last period does) and exits 0 has finished, and so has the observer,
/// which has no command left to wait for. Before, the observer waited out the
/// 5 s peer timeout and the run ended "died" (event schedule), or it fell silent
/// on every tick and was taken for hung (time schedule), and a process that
/// exited 0 without a last heartbeat was never counted as finished.
#[test]
fn a_controller_that_skips_the_last_state_ends_a_finished_run() {
    for schedule in ["event", "time"] {
        let (o, out) = run_with_liar(
            "skip-last",
            &format!("skiplast-{schedule}"),
            &["--duration-s", "10", "--schedule", schedule],
            Duration::from_secs(60),
        );
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{schedule}: {stderr}");
        let s = common::summary(&out);
        assert_eq!(s["completed"], true, "{schedule}: {s}");
        for p in ["plant", "controller", "observer"] {
            assert_eq!(s["exit_codes"][p], 0, "{schedule} {p}: {s}");
        }
        // The last period had no command of its own: the plant held, a miss.
        assert!(
            s["deadline_misses"].as_u64().unwrap() >= 1,
            "{schedule}: {s}"
        );
        assert!(events_of(&out, "died").is_empty(), "{schedule}: {stderr}");
        assert!(events_of(&out, "hung").is_empty(), "{schedule}: {stderr}");
        assert_eq!(the_ship_came_to_no_harm(&out), 100, "{schedule}");
    }
}
