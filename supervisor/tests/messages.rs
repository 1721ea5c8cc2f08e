#![allow(clippy::expect_used, clippy::unwrap_used)] // tests may panic on broken fixtures
//! What a user meets at the terminal when the input is wrong, old or hostile:
//! one line naming the file, the option or the key and what was expected, never
//! Rust's debug text or a backtrace, and never a hang.

mod common;

use std::process::Stdio;
use std::time::Duration;

use common::temp_dir;

/// `supervisor ARGS` with `RUST_BACKTRACE=1` set, under the watchdog.
fn supervisor(args: &[&str]) -> std::process::Output {
    let child = common::supervisor()
        .args(args)
        .env("RUST_BACKTRACE", "1")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    common::watchdog(child, Duration::from_secs(30))
}

#[test]
fn a_fifo_or_a_device_as_a_scenario_is_refused_at_once() {
    let dir = temp_dir("fifo-scenario");
    let fifo = dir.join("scenario.toml");
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap();
    assert!(made.success());
    for file in [fifo.to_str().unwrap(), "/dev/zero"] {
        let o = supervisor(&["scenario", "check", file]);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{file}: {stderr}");
        assert!(
            stderr.contains(&format!("{file}: cannot read: not a regular file")),
            "{stderr}"
        );
        assert!(!stderr.contains("stack backtrace"), "{stderr}");
    }
}

/// A scenario written before `[control.helm]` existed loads with the defaults of
/// `scenarios/section-defaults.toml`, and the user is told.
#[test]
fn an_old_scenario_without_later_tables_loads_with_a_notice() {
    let text = std::fs::read_to_string(common::root().join("scenarios/paper.toml")).unwrap();
    let start = text
        .find("[control.helm]")
        .expect("paper.toml has [control.helm]");
    let end = text[start + 1..]
        .find("\n[")
        .map_or(text.len(), |i| start + 1 + i);
    let old = format!("{}{}", &text[..start], &text[end..]);
    let dir = temp_dir("old-scenario");
    let path = dir.join("old.toml");
    // The ship beside it, as the scenario names it.
    std::fs::create_dir_all(dir.join("ships")).unwrap();
    std::fs::copy(
        common::root().join("scenarios/ships/tianjin.toml"),
        dir.join("ships/tianjin.toml"),
    )
    .unwrap();
    std::fs::write(&path, old).unwrap();
    let o = supervisor(&["scenario", "check", path.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    assert!(
        stderr.contains("no [control.helm] table (the file is older than it); using the defaults in scenarios/section-defaults.toml"),
        "{stderr}"
    );
}

#[test]
fn errors_are_one_plain_line_without_debug_text_or_backtrace() {
    let o = supervisor(&[
        "run",
        "--duration-s",
        "0.04",
        "--out",
        "/tmp/helmsman-never",
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert_eq!(
        stderr.trim(),
        "supervisor: error: --duration-s 0.04: expected at least one control period (0.1 s of ship time)"
    );
    let o = supervisor(&["run", "--bin-dir", "/nonexistent/bins", "--duration-s", "1"]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("--bin-dir /nonexistent/bins must hold plant-proc"),
        "{stderr}"
    );
    assert!(
        !stderr.contains("Error {") && !stderr.contains("backtrace"),
        "{stderr}"
    );
}
