#![allow(clippy::expect_used, clippy::unwrap_used)] // tests may panic on broken fixtures
//! A real run with a lying controller in the controller's place (the test-only
//! fixture `liar-controller`): its NaN, absurd and foreign-layout commands are
//! refused by the plant, each recorded, the last good command held, and the ship
//! keeps a finite state with its rudder inside the gear's limit.

mod common;

use std::path::Path;
use std::time::Duration;

use common::{prefix, supervisor, temp_dir, watchdog};

#[test]
fn a_lying_controller_is_refused_and_the_ship_comes_to_no_harm() {
    let real = Path::new(env!("CARGO_BIN_EXE_supervisor"))
        .parent()
        .unwrap();
    let liar = real.join("liar-controller");
    assert!(
        liar.is_file(),
        "{} is missing: run the tests with `cargo test --workspace`",
        liar.display()
    );
    let bins = temp_dir("liar-bins");
    for (name, target) in [
        ("plant-proc", real.join("plant-proc")),
        ("observer-proc", real.join("observer-proc")),
        ("control-proc", liar),
    ] {
        std::os::unix::fs::symlink(target, bins.join(name)).unwrap();
    }
    let out = temp_dir("liar");
    let run = supervisor()
        .args(["run", "--duration-s", "60", "--bin-dir"])
        .arg(&bins)
        .arg("--out")
        .arg(&out)
        .args(["--prefix", &prefix("liar")])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let o = watchdog(run, Duration::from_secs(60));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // The fixture lies about these commands (see its source).
    let lies = (0..600u64)
        .filter(|k| k % 7 == 3 || k % 11 == 5 || k % 13 == 6)
        .count();
    let events = std::fs::read_to_string(out.join("events.jsonl")).unwrap();
    let refused = events
        .lines()
        .filter(|l| l.contains("\"bad_command\""))
        .count();
    assert_eq!(refused, lies, "one refusal recorded per lie");
    let s = common::summary(&out);
    assert_eq!(
        s["faults"]["bad_commands"].as_u64().unwrap() as usize,
        lies,
        "{s}"
    );
    let text = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    let mut rows = 0;
    for line in text.lines().skip(1) {
        let c: Vec<f64> = line
            .split(',')
            .map(|v| v.parse().unwrap_or(f64::NAN))
            .collect();
        // x, y, heading and the applied rudder (column 8): finite, and the rudder
        // within the Tianjin's 35 deg.
        assert!(
            c[1].is_finite() && c[2].is_finite() && c[3].is_finite(),
            "{line}"
        );
        assert!(c[8].abs() <= 35.0 + 1e-9, "{line}");
        rows += 1;
    }
    assert_eq!(rows, 600);
}
