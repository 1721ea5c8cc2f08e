#![allow(clippy::disallowed_methods, clippy::expect_used, clippy::unwrap_used)] // tests keep their own time and may panic on broken fixtures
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

/// A replay log that is missing, empty or a folder is refused by `scenario check`
/// and `run` before anything starts, naming the key and the file.
#[test]
fn a_missing_empty_or_folder_replay_is_refused_before_the_run() {
    let dir = temp_dir("bad-replays");
    let empty = dir.join("empty.log");
    std::fs::write(&empty, b"").unwrap();
    let cases = [
        (dir.join("missing.log"), "cannot be read"),
        (empty, "is empty"),
        (dir.clone(), "is not a regular file"),
    ];
    for (log, why) in cases {
        let set = format!("bridge.input=\"replay:{}\"", log.display());
        for cmd in [
            vec![
                "scenario",
                "check",
                "scenarios/bridge-replay.toml",
                "--set",
                &set,
            ],
            vec![
                "run",
                "--scenario",
                "scenarios/bridge-replay.toml",
                "--set",
                &set,
                "--out",
            ],
        ] {
            let mut args = cmd.clone();
            let out = dir.join("out");
            let out = out.to_str().unwrap();
            if args.last() == Some(&"--out") {
                args.push(out);
            }
            let o = supervisor(&args);
            let stderr = String::from_utf8_lossy(&o.stderr);
            assert_eq!(o.status.code(), Some(1), "{args:?}: {stderr}");
            assert!(
                stderr.contains("bridge.input")
                    && stderr.contains(&format!("{} {why}", log.display())),
                "{args:?}: {stderr}"
            );
        }
    }
}

/// A bridge whose log has a compass but never a position never steers: the run
/// says so and exits 7 instead of "completed".
#[test]
fn a_bridge_that_never_had_data_does_not_exit_0() {
    let dir = temp_dir("no-data");
    let log = dir.join("compass-only.log");
    let hdg: String = (0..200).map(|_| "$SDHDG,229.8,,,1.3,E*36\n").collect();
    std::fs::write(&log, hdg).unwrap();
    let out = dir.join("out");
    let set = format!("bridge.input=\"replay:{}\"", log.display());
    let child = common::start_run(
        &[
            "--scenario",
            "scenarios/bridge-replay.toml",
            "--duration-s",
            "2",
            "--set",
            &set,
        ],
        &out,
        &common::prefix("nodata"),
    );
    let o = common::watchdog(child, Duration::from_secs(60));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        o.status.code(),
        Some(7),
        "{stdout}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        stdout.starts_with("NOT COMPLETED, exit 7: no sensor data"),
        "{stdout}"
    );
    assert_eq!(
        common::summary(&out)["stop_reason"]["reason"],
        "no_sensor_data"
    );
}

/// `--set` can give an optional key the file leaves out; a misspelt key is still
/// refused, by name.
#[test]
fn set_adds_an_optional_key_and_refuses_a_misspelt_one() {
    let o = supervisor(&[
        "scenario",
        "check",
        "scenarios/paper-hil.toml",
        "--set",
        "bridge.magnetic_variation_deg=1.3",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = supervisor(&[
        "scenario",
        "check",
        "scenarios/paper-hil.toml",
        "--set",
        "bridge.magnetic_variaton_deg=1.3",
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("magnetic_variaton_deg"), "{stderr}");
}

/// A run says at once which IPC prefix it runs under (what `watch --prefix`
/// needs), and the summary records the same one; `watch` then names the run it
/// attached to.
#[test]
fn a_run_names_its_prefix_and_the_watch_names_the_run() {
    let out = temp_dir("names-prefix");
    let child = common::start_run(&["--duration-s", "400"], &out, &common::prefix("names"));
    let given = common::prefix("names");
    let pid = common::pid_when_running("plant-proc", &given);
    // The watch ends with the run.
    let watch = supervisor(&["watch", "--prefix", &given, "--plain"]);
    let o = common::finish_ok(child, Duration::from_secs(60));
    let stderr = String::from_utf8_lossy(&o.stderr);
    let line = format!("supervisor: run {given} into {}", out.display());
    assert!(
        stderr.lines().next().is_some_and(|l| l.starts_with(&line)),
        "{stderr}"
    );
    assert_eq!(common::summary(&out)["prefix"], given.as_str());
    let said = String::from_utf8_lossy(&watch.stderr).to_string()
        + &String::from_utf8_lossy(&watch.stdout);
    assert!(said.contains(&given), "pid {pid}: {said}");
}

/// Spinning receivers under SCHED_FIFO starved the loop into a process fault on 2
/// cores (`docs/results/loop-default.md`, row `2ms-event-spin-rt`): the combination
/// is refused before anything starts, saying why and what to use. Needs no
/// privilege: the refusal comes before any is asked for.
#[test]
fn spinning_receivers_under_fifo_are_refused_before_the_run() {
    let out = common::temp_dir("spinfifo");
    let o = supervisor(&[
        "run",
        "--wait",
        "spin",
        "--rt",
        "--duration-s",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("--wait spin with SCHED_FIFO") && stderr.contains("--wait hybrid"),
        "{stderr}"
    );
    assert!(!out.join("summary.json").exists(), "a run was started");
}
