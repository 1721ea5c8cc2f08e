#![allow(clippy::disallowed_methods, clippy::expect_used, clippy::unwrap_used)] // tests keep their own time and may panic on broken fixtures
//! A full `/dev/shm` and a full disk, made on purpose: a small tmpfs mounted in
//! the test's own mount namespace (so nothing else on the machine sees it), over
//! `/dev/shm` or over the run's output folder. Needs root and `unshare`; each test
//! says plainly when it skips.

mod common;

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Duration;

use common::{prefix, shm_files, temp_dir, watchdog};

/// `supervisor run ARGS` in a new mount namespace with a tmpfs of `size` on
/// `mount_on`, then the shell commands `after` (the tmpfs goes with the
/// namespace: they copy out what the test reads), or `None` (said) when this
/// machine cannot do that.
fn run_with_tmpfs(
    mount_on: &Path,
    size: &str,
    args: &[String],
    after: &str,
) -> Option<std::process::Output> {
    if !nix::unistd::geteuid().is_root() {
        eprintln!("SKIP: mounting a small tmpfs needs root");
        return None;
    }
    let exe = env!("CARGO_BIN_EXE_supervisor");
    let bin_dir = Path::new(exe).parent().unwrap().display().to_string();
    let script = format!(
        "mount -t tmpfs -o size={size} tmpfs {} || exit 97; {exe} run --bin-dir {bin_dir} {}; rc=$?; {after}; exit $rc",
        mount_on.display(),
        args.join(" ")
    );
    let child = Command::new("unshare")
        .args(["-m", "sh", "-c", &script])
        .current_dir(common::root())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn();
    let Ok(child) = child else {
        eprintln!("SKIP: no `unshare` on this machine");
        return None;
    };
    let o = watchdog(child, Duration::from_secs(120));
    if o.status.code() == Some(97) {
        eprintln!(
            "SKIP: cannot mount a tmpfs here: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        return None;
    }
    Some(o)
}

/// Before: with 2 MiB of /dev/shm the plant and the controller died of SIGBUS in
/// their first milliseconds (exit 4). Now the run is refused before anything
/// starts, with the room there is and the room it needs.
#[test]
fn a_full_dev_shm_is_refused_before_anything_starts() {
    let out = temp_dir("full-shm");
    let args = [
        "--duration-s".into(),
        "20".into(),
        "--out".into(),
        out.display().to_string(),
    ];
    let Some(o) = run_with_tmpfs(Path::new("/dev/shm"), "2m", &args, "true") else {
        return;
    };
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("/dev/shm has 2.0 MiB free"), "{stderr}");
    assert!(!stderr.contains("SIGBUS"), "{stderr}");
}

/// Before: half a CSV row at the end, no summary, and exit 1 as if the run had
/// not started, with the run's management segment left in /dev/shm. Now every
/// line of both records is whole, the summary is written first, and exit 9 says
/// the records are incomplete.
#[test]
fn a_full_disk_keeps_whole_rows_and_the_summary() {
    let dir = temp_dir("full-disk");
    let out = dir.join("run");
    let p = prefix("fulldisk");
    let args = [
        "--duration-s".into(),
        "400".into(),
        "--prefix".into(),
        p.clone(),
        "--out".into(),
        out.display().to_string(),
    ];
    let kept = temp_dir("full-disk-kept");
    let after = format!(
        "cp {}/summary.json {}/trajectory.csv {}/events.jsonl {}/",
        out.display(),
        out.display(),
        out.display(),
        kept.display()
    );
    let Some(o) = run_with_tmpfs(&dir, "1m", &args, &after) else {
        return;
    };
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        o.status.code(),
        Some(9),
        "{stdout}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(stdout.starts_with("NOT COMPLETED, exit 9"), "{stdout}");
    assert!(stdout.contains("are incomplete"), "{stdout}");
    assert!(shm_files(&p).is_empty(), "{:?}", shm_files(&p));
    let summary = common::summary(&kept);
    assert_eq!(
        summary["stop_reason"]["reason"], "records_incomplete",
        "{summary}"
    );
    assert!(
        summary["records_error"]
            .as_str()
            .unwrap()
            .contains("No space left"),
        "{summary}"
    );
    // Every line whole: each row has every column, each event is JSON.
    let rows = std::fs::read_to_string(kept.join("trajectory.csv")).unwrap();
    let columns = rows.lines().next().unwrap().split(',').count();
    assert!(rows.lines().count() > 100, "{} rows", rows.lines().count());
    assert!(rows.ends_with('\n'));
    for l in rows.lines() {
        assert_eq!(l.split(',').count(), columns, "a cut row: {l}");
    }
    let events = std::fs::read_to_string(kept.join("events.jsonl")).unwrap();
    for l in events.lines() {
        serde_json::from_str::<serde_json::Value>(l).unwrap();
    }
}
