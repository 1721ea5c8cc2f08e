#![allow(clippy::disallowed_methods, clippy::expect_used, clippy::unwrap_used)] // tests keep their own time and may panic on broken fixtures
//! `supervisor watch` beside a real loop: it sees the run, follows it to its end,
//! and the run it watched is as clean as one nobody watched.

mod common;

use std::process::Stdio;
use std::time::Duration;

use common::*;

#[test]
fn watch_follows_a_running_loop_to_its_end_without_disturbing_it() {
    let out = temp_dir("watch");
    let p = prefix("watch");
    let run = start_run(&["--duration-s", "300"], &out, &p);
    let watcher = supervisor()
        .args(["watch", "--plain", "--every-s", "0.5", "--prefix", &p])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    finish_ok(run, Duration::from_secs(120));
    let w = watchdog(watcher, Duration::from_secs(60));
    let text = String::from_utf8_lossy(&w.stdout);
    assert!(
        w.status.success(),
        "{text}\n{}",
        String::from_utf8_lossy(&w.stderr)
    );
    let lines: Vec<&str> = text
        .lines()
        .filter(|l| l.starts_with("watch: t "))
        .collect();
    assert!(lines.len() >= 3, "{text}");
    // It read the run's scenario from the supervisor's command line.
    assert!(lines.iter().any(|l| l.contains("/ 300 s")), "{text}");
    let last = text.lines().last().unwrap();
    assert!(last.contains("t 300.0 s / 300 s (100.0 %)"), "{last}");
    assert!(last.contains(" 0 dropped by the watch"), "{last}");

    let s = summary(&out);
    assert_eq!(s["periods_completed"].as_u64(), Some(3000), "{s}");
    assert_eq!(s["lost_states"].as_u64(), Some(0), "{s}");
    assert_eq!(s["faults"]["bad_states"].as_u64(), Some(0), "{s}");
    assert_eq!(s["faults"]["bad_commands"].as_u64(), Some(0), "{s}");
    // The watcher outlived the run and took what was left of it with it.
    assert!(shm_files(&p).is_empty(), "left behind: {:?}", shm_files(&p));
    assert!(
        String::from_utf8_lossy(&w.stderr)
            .contains(&format!("attached to the run under prefix {p}")),
        "{}",
        String::from_utf8_lossy(&w.stderr)
    );
}

/// A watcher given a prefix no run has says so and leaves nothing behind (it once
/// left a management segment for every prefix it was given).
#[test]
fn watching_a_run_that_does_not_exist_leaves_nothing() {
    let p = prefix("ghost");
    let o = watchdog(
        supervisor()
            .args(["watch", "--plain", "--wait-s", "0.5", "--prefix", &p])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
        Duration::from_secs(30),
    );
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains(&format!("no loop under the prefix {p}")),
        "{stderr}"
    );
    assert!(shm_files(&p).is_empty(), "left behind: {:?}", shm_files(&p));
}
