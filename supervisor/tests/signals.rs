#![allow(clippy::disallowed_methods, clippy::expect_used, clippy::unwrap_used)] // tests keep their own time and may panic on broken fixtures
//! The signals that end a run, sent to the real supervisor at every moment of
//! its start and in the loop: SIGINT, SIGTERM and SIGHUP each end it with exit
//! 130, say which signal it was, stop every process and leave nothing in
//! `/dev/shm`; a run started under `nohup` ignores SIGHUP as `nohup` asks.

mod common;

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use common::{prefix, processes_of_run, shm_files, start_run, temp_dir, watchdog};
use nix::sys::signal::{kill, Signal};
use nix::unistd::Pid;

/// Whether process `pid` catches `sig` (`SigCgt` in its status), i.e. its
/// handler is in place.
fn catches(pid: u32, sig: Signal) -> bool {
    std::fs::read_to_string(format!("/proc/{pid}/status"))
        .ok()
        .and_then(|s| {
            s.lines()
                .find_map(|l| l.strip_prefix("SigCgt:"))
                .and_then(|m| u64::from_str_radix(m.trim(), 16).ok())
        })
        .is_some_and(|m| m & (1 << (sig as i32 - 1)) != 0)
}

/// Waits (at most 5 s) until the supervisor catches `sig`, then `delay` more.
fn signal_after(child: &Child, sig: Signal, delay: Duration) {
    let t = Instant::now();
    while !catches(child.id(), sig) && t.elapsed() < Duration::from_secs(5) {
        std::thread::yield_now();
    }
    std::thread::sleep(delay);
    kill(Pid::from_raw(child.id() as i32), sig).unwrap();
}

/// What a run ended by a signal must leave: exit 130, the signal named, no
/// process of the run and nothing of its prefix in /dev/shm.
fn ended_cleanly_by(o: &std::process::Output, sig: Signal, out: &Path, prefix: &str, what: &str) {
    let (stdout, stderr) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    assert_eq!(o.status.code(), Some(130), "{what}: {stdout}{stderr}");
    let named = stderr.contains(sig.as_str())
        || std::fs::read_to_string(out.join("events.jsonl"))
            .is_ok_and(|e| e.contains(sig.as_str()));
    assert!(named, "{what}: {sig} not named: {stdout}{stderr}");
    if out.join("summary.json").exists() {
        assert_eq!(
            common::summary(out)["stop_reason"]["reason"],
            "interrupted",
            "{what}"
        );
        assert!(
            stdout.starts_with("NOT COMPLETED, exit 130"),
            "{what}: {stdout}"
        );
    }
    let t = Instant::now();
    while !processes_of_run(out).is_empty() && t.elapsed() < Duration::from_secs(10) {
        std::thread::sleep(Duration::from_millis(50));
    }
    assert!(processes_of_run(out).is_empty(), "{what}: processes left");
    assert!(
        shm_files(prefix).is_empty(),
        "{what}: {:?}",
        shm_files(prefix)
    );
}

/// A signal from the moment the supervisor's handler is in place to well inside
/// the loop: before, SIGHUP killed it at any moment (no summary, children left to
/// notice on their own), and SIGINT or SIGTERM before its node's first wait did.
#[test]
fn a_signal_at_any_moment_of_the_start_ends_the_run_cleanly() {
    let signals = [Signal::SIGINT, Signal::SIGTERM, Signal::SIGHUP];
    for (i, ms) in [0u64, 2, 10, 30, 80, 200, 500].into_iter().enumerate() {
        let sig = signals[i % 3];
        let tag = format!("sig{i}");
        let (out, prefix) = (temp_dir(&tag), prefix(&tag));
        let child = start_run(&["--duration-s", "600"], &out, &prefix);
        signal_after(&child, sig, Duration::from_millis(ms));
        let o = watchdog(child, Duration::from_secs(60));
        ended_cleanly_by(&o, sig, &out, &prefix, &format!("{sig} after {ms} ms"));
        let _ = std::fs::remove_dir_all(&out);
    }
}

/// SIGHUP in the middle of the loop: the stop ladder, the run's records and its
/// summary, as for Ctrl-C, even though the terminal is gone.
#[test]
fn sighup_in_the_loop_writes_the_summary_and_stops_every_process() {
    let (out, prefix) = (temp_dir("sighup"), prefix("sighup"));
    let child = start_run(&["--duration-s", "600"], &out, &prefix);
    let t = Instant::now();
    while rows(&out) < 20 && t.elapsed() < Duration::from_secs(30) {
        std::thread::sleep(Duration::from_millis(20));
    }
    kill(Pid::from_raw(child.id() as i32), Signal::SIGHUP).unwrap();
    let o = watchdog(child, Duration::from_secs(60));
    ended_cleanly_by(&o, Signal::SIGHUP, &out, &prefix, "SIGHUP in the loop");
    let s = common::summary(&out);
    assert!(s["periods_completed"].as_u64().unwrap() >= 20, "{s}");
    assert_eq!(rows(&out) as u64, s["periods_completed"].as_u64().unwrap());
}

fn rows(out: &Path) -> usize {
    std::fs::read_to_string(out.join("trajectory.csv"))
        .map_or(0, |t| t.lines().count().saturating_sub(1))
}

/// Under `nohup`, SIGHUP is ignored from the start and stays ignored: the run
/// completes.
#[test]
fn a_run_under_nohup_ignores_sighup() {
    let (out, prefix) = (temp_dir("nohup"), prefix("nohup"));
    let bin_dir = Path::new(env!("CARGO_BIN_EXE_supervisor"))
        .parent()
        .unwrap();
    let child = Command::new("nohup")
        .arg(env!("CARGO_BIN_EXE_supervisor"))
        .args(["run", "--duration-s", "100", "--prefix", &prefix])
        .arg("--bin-dir")
        .arg(bin_dir)
        .arg("--out")
        .arg(&out)
        .current_dir(common::root())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn();
    let Ok(child) = child else {
        eprintln!("SKIP a_run_under_nohup_ignores_sighup: no `nohup` on this machine");
        return;
    };
    let t = Instant::now();
    while rows(&out) < 5 && t.elapsed() < Duration::from_secs(30) {
        std::thread::sleep(Duration::from_millis(10));
    }
    kill(Pid::from_raw(child.id() as i32), Signal::SIGHUP).unwrap();
    let o = watchdog(child, Duration::from_secs(60));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(common::summary(&out)["stop_reason"]["reason"], "finished");
}
