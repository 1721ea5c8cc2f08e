#![allow(clippy::expect_used, clippy::unwrap_used)] // tests may panic on broken fixtures
//! Every iceoryx2 file of a run is its owner's alone, checked by mode while the
//! loop runs; a management segment planted by another user is refused.

mod common;

use std::os::unix::fs::{chown, MetadataExt};
use std::path::PathBuf;
use std::time::{Duration, Instant};

use common::{prefix, start_run, temp_dir};

/// Every file under `dir` (recursively) whose name contains `prefix`.
fn files_of(dir: &str, prefix: &str) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut todo = vec![PathBuf::from(dir)];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d)
            .into_iter()
            .flatten()
            .filter_map(|e| e.ok())
        {
            let p = e.path();
            if p.is_dir() {
                todo.push(p);
            } else if e.file_name().to_string_lossy().contains(prefix) {
                out.push(p);
            }
        }
    }
    out
}

#[test]
fn every_file_of_a_run_is_owner_only() {
    let out = temp_dir("modes");
    let pre = prefix("modes");
    let child = start_run(&["--duration-s", "200"], &out, &pre);
    let t = Instant::now();
    // Until the three processes have joined (their heartbeats are in the rows).
    while std::fs::read_to_string(out.join("trajectory.csv")).map_or(0, |t| t.lines().count()) < 50
    {
        assert!(t.elapsed() < Duration::from_secs(20), "no rows");
        std::thread::sleep(Duration::from_millis(20));
    }
    let files: Vec<PathBuf> = files_of("/dev/shm", &pre)
        .into_iter()
        .chain(files_of("/tmp/iceoryx2", &pre))
        .collect();
    assert!(files.len() > 20, "{files:?}");
    let open: Vec<String> = files
        .iter()
        .filter_map(|p| {
            let m = std::fs::metadata(p).ok()?.mode();
            (m & 0o077 != 0).then(|| format!("{:o} {}", m & 0o777, p.display()))
        })
        .collect();
    assert!(open.is_empty(), "readable or writable by others: {open:?}");
    assert!(files
        .iter()
        .any(|p| p.to_string_lossy().ends_with("global_mgmt")));
    common::finish_ok(child, Duration::from_secs(60));
}

#[test]
fn a_management_segment_planted_by_another_user_is_refused() {
    let pre = prefix("planted");
    let planted = PathBuf::from(format!("/dev/shm/{pre}_node.0_10_0.global_mgmt"));
    std::fs::write(&planted, [0u8; 16]).unwrap();
    if chown(&planted, Some(65534), Some(65534)).is_err() {
        let _ = std::fs::remove_file(&planted);
        eprintln!("SKIP: not root, cannot plant a file as another user");
        return;
    }
    let out = temp_dir("planted");
    let o = common::watchdog(
        start_run(&["--duration-s", "1"], &out, &pre),
        Duration::from_secs(30),
    );
    // The planted file, and the segment the refused supervisor's own node made.
    for f in common::shm_files(&pre) {
        let _ = std::fs::remove_file(format!("/dev/shm/{f}"));
    }
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("owned by user 65534"), "{stderr}");
}
