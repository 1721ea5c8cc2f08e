#![allow(clippy::disallowed_methods, clippy::expect_used, clippy::unwrap_used)] // tests keep their own time and may panic on broken fixtures
//! The run's latency files are what the HdrHistogram ecosystem expects, and they
//! tell the whole truth: every period is in the loop histogram, misses included.

mod common;

use std::process::Command;
use std::time::Duration;

use common::*;

#[test]
fn every_period_is_in_the_loop_histogram_and_the_files_follow_hdrhistogram() {
    let out = temp_dir("latfiles");
    let p = prefix("latfiles");
    let args = ["--period-ms", "1", "--duration-s", "20"];
    finish_ok(start_run(&args, &out, &p), Duration::from_secs(60));
    let s = summary(&out);
    let periods = s["periods_completed"].as_u64().unwrap();
    assert_eq!(periods, 200, "{s}");
    // One value per period, on time or not: a miss left out would hide the very
    // periods that broke the deadline.
    assert_eq!(s["latency"]["loop"]["count"].as_u64(), Some(periods), "{s}");
    let missed = &s["missed_periods"];
    assert_eq!(
        missed["late"].as_u64().unwrap() + missed["never_arrived"].as_u64().unwrap(),
        s["deadline_misses"].as_u64().unwrap(),
        "{s}"
    );
    // The controller and observer wake on events in this schedule, not on a timer.
    assert!(s["latency"]["wake_lateness_controller"].is_null(), "{s}");
    assert!(s["latency"]["wake_lateness_observer"].is_null(), "{s}");
    assert!(!out.join("latency/wake_lateness_observer.hgrm").exists());
    assert!(s["machine"]["cores"].as_u64().unwrap() >= 1, "{s}");
    assert!(s["faults"]["died"].is_u64(), "{s}");

    let hgrm = std::fs::read_to_string(out.join("latency/loop.hgrm")).unwrap();
    let mut lines = hgrm.lines();
    assert_eq!(
        lines.next().unwrap().split_whitespace().collect::<Vec<_>>(),
        ["Value", "Percentile", "TotalCount", "1/(1-Percentile)"]
    );
    let counts: Vec<u64> = hgrm
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .skip(1)
        .map(|l| l.split_whitespace().nth(2).unwrap().parse().unwrap())
        .collect();
    assert!(
        counts.windows(2).all(|w| w[0] <= w[1]),
        "TotalCount is cumulative"
    );
    assert_eq!(counts.last().copied(), Some(periods));
    let footer: Vec<&str> = hgrm.lines().filter(|l| l.starts_with("#[")).collect();
    assert_eq!(footer.len(), 3, "{hgrm}");
    assert!(
        footer[1].contains(&format!("Total count    = {periods:>12}")),
        "{}",
        footer[1]
    );

    // An independent decoder of the interval log agrees with the summary exactly.
    let check = root().join("scripts/hlog-check");
    match Command::new("python3").arg(&check).arg(&out).output() {
        Err(e) => eprintln!("SKIPPED the reference decoder: python3 not runnable ({e})"),
        Ok(o) if o.status.code() == Some(77) => eprintln!(
            "SKIPPED the reference decoder: {}",
            String::from_utf8_lossy(&o.stderr).trim()
        ),
        Ok(o) => assert!(
            o.status.success(),
            "{}{}",
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        ),
    }
}

#[test]
fn a_log_gets_plain_progress_lines_and_the_run_its_figures() {
    let out = temp_dir("plainstatus");
    let p = prefix("plainstatus");
    let args = ["--duration-s", "150", "--status-every-s", "0.5"];
    let o = finish_ok(start_run(&args, &out, &p), Duration::from_secs(120));
    let stderr = String::from_utf8_lossy(&o.stderr);
    // stderr is a pipe here: no carriage-return redraws, whole lines instead.
    assert!(!stderr.contains('\r'), "{stderr}");
    let lines: Vec<&str> = stderr
        .lines()
        .filter(|l| l.starts_with("supervisor: t = "))
        .collect();
    assert!(lines.len() >= 2, "{stderr}");
    assert!(
        lines.iter().all(|l| l.contains("/ 150 s ship time")),
        "{stderr}"
    );
    for f in [
        "latency.png",
        "fig06_path.png",
        "fig07_cross_track.png",
        "fig09_rudder.png",
    ] {
        let meta = std::fs::metadata(out.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        assert!(meta.len() > 10_000, "{f}: {} bytes", meta.len());
    }
}

/// The latency files cannot be written at the end (their folder was replaced by
/// a file during the run): the summary on disk, written before them, is written
/// again and says the records are incomplete, as the exit code does.
#[test]
fn latency_files_that_cannot_be_written_leave_no_finished_summary() {
    let out = temp_dir("nolatency");
    let p = prefix("nolatency");
    let child = start_run(&["--duration-s", "200"], &out, &p);
    common::pid_when_running("plant-proc", &p);
    let lat = out.join("latency");
    std::fs::remove_dir_all(&lat).unwrap();
    std::fs::write(&lat, b"not a folder").unwrap();
    let o = common::watchdog(child, Duration::from_secs(120));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(9), "{stdout}");
    let s = common::summary(&out);
    assert_eq!(s["stop_reason"]["reason"], "records_incomplete", "{s}");
    assert_eq!(s["completed"], false);
    assert!(
        s["records_error"].as_str().unwrap().contains(".hgrm"),
        "{s}"
    );
}
