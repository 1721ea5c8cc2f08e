#![allow(clippy::disallowed_methods, clippy::expect_used, clippy::unwrap_used)] // tests keep their own time and may panic on broken fixtures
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

/// Every entry under `dir`, relative to it.
fn walk(dir: &std::path::Path) -> Vec<String> {
    let mut out = Vec::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).unwrap().filter_map(|e| e.ok()) {
            let p = e.path();
            out.push(p.strip_prefix(dir).unwrap().display().to_string());
            if p.is_dir() {
                todo.push(p);
            }
        }
    }
    out
}

/// `supervisor run` under an IPC root made for the test, with its output.
fn run_under_root(root: &std::path::Path, tag: &str) -> std::process::Output {
    let out = temp_dir(tag);
    let bin_dir = std::path::Path::new(env!("CARGO_BIN_EXE_supervisor"))
        .parent()
        .unwrap();
    let child = common::supervisor()
        .args(["run", "--duration-s", "1", "--bin-dir"])
        .arg(bin_dir)
        .arg("--out")
        .arg(&out)
        .args(["--prefix", &prefix(tag)])
        .env("HELMSMAN_IPC_ROOT", root)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    common::watchdog(child, Duration::from_secs(30))
}

/// An IPC root that others can write to, or that another user owns, is refused
/// before anything starts, with the folder named and what to do; one of the
/// user's own with mode 0750 is used.
#[test]
fn an_ipc_root_others_can_change_is_refused() {
    use std::os::unix::fs::PermissionsExt;
    let base = temp_dir("ipc-roots");
    let open = base.join("open");
    std::fs::create_dir_all(&open).unwrap();
    std::fs::set_permissions(&open, std::fs::Permissions::from_mode(0o777)).unwrap();
    let o = run_under_root(&open, "rootopen");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains(&format!("the IPC root {}/", open.display()))
            && stderr.contains("is writable by others (mode 777)")
            && stderr.contains("HELMSMAN_IPC_ROOT"),
        "{stderr}"
    );
    let own = base.join("own");
    std::fs::create_dir_all(&own).unwrap();
    std::fs::set_permissions(&own, std::fs::Permissions::from_mode(0o750)).unwrap();
    let o = run_under_root(&own, "rootown");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // The run used it (iceoryx2 keeps its two folders there) and left nothing else.
    let mut left: Vec<String> = walk(&own);
    left.sort();
    assert_eq!(left, ["nodes", "services"], "left in the root");
    let foreign = base.join("foreign");
    std::fs::create_dir_all(&foreign).unwrap();
    std::fs::set_permissions(&foreign, std::fs::Permissions::from_mode(0o750)).unwrap();
    if chown(&foreign, Some(65534), Some(65534)).is_err() {
        eprintln!("SKIP: not root, cannot make a root that belongs to another user");
        return;
    }
    let o = run_under_root(&foreign, "rootforeign");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("belongs to user 65534"), "{stderr}");
}
