#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic on broken fixtures
//! Each NMEA 2000 capture format through the real binary (`plant-proc bridge
//! --replay FILE --format F --speed max --dump-csv OUT`), on real captures: the
//! states carry what the capture carries, and a capture whose clock stands still
//! is refused with what to do, not dumped as one state.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn real(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../sensor-bridge/tests/data/real")
        .join(name)
}

fn out_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("helmsman-n2k-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Bridge settings with a magnetic variation: these boats' compasses send a
/// magnetic heading without one, which the bridge does not take for a true
/// heading (any value serves here; on a boat, the chart's). One file per dump,
/// beside its CSV: one shared file rewritten by the tests running in parallel
/// was read empty by another's bridge now and then (CI on 93d4b28: no heading).
fn settings(csv: &Path) -> PathBuf {
    let p = csv.with_extension("settings.toml");
    std::fs::write(&p, "magnetic_variation_deg = -1.0\n").unwrap();
    p
}

fn dump(capture: &Path, format: &str, csv: &Path, extra: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_plant-proc"))
        .args(["bridge", "--speed", "max", "--format", format, "--replay"])
        .arg(capture)
        .arg("--settings")
        .arg(settings(csv))
        .arg("--dump-csv")
        .arg(csv)
        .args(extra)
        .output()
        .unwrap()
}

/// For each named column, whether any row has a value in it.
fn filled(csv: &Path, columns: &[&str]) -> Vec<(String, bool)> {
    let text = std::fs::read_to_string(csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    columns
        .iter()
        .map(|c| {
            let i = header.iter().position(|h| h == c).unwrap();
            (c.to_string(), rows.iter().any(|r| !r[i].is_empty()))
        })
        .collect()
}

#[test]
fn every_capture_format_gives_the_states_its_capture_carries() {
    let cases: [(&str, &str, &[&str]); 5] = [
        (
            "furuno-fap7011c-maneuvers.n2k-plain",
            "n2k-plain",
            &["lat_deg", "heading_deg", "rot_dps"],
        ),
        (
            "candump-sample3.candump",
            "candump",
            &["lat_deg", "heading_deg", "rot_dps", "rudder_deg"],
        ),
        (
            "merrimac-2020.ydwg",
            "ydwg",
            &["lat_deg", "heading_deg", "rot_dps"],
        ),
        // Four lines, one fix: too few for the plausibility gate to take a
        // position (it wants three in a row), so only the decoding is checked.
        ("actisense-format.actisense-ascii", "actisense-ascii", &[]),
        (
            "aava.n2k-plain",
            "n2k-plain",
            &["lat_deg", "heading_deg", "sog_mps"],
        ),
    ];
    let d = out_dir("formats");
    for (name, format, columns) in cases {
        let csv = d.join(format!("{name}.csv"));
        let o = dump(&real(name), format, &csv, &[]);
        let stdout = String::from_utf8_lossy(&o.stdout);
        assert!(
            o.status.success(),
            "{name}: {stdout}{}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(!stdout.contains(" 0 used"), "{name}: {stdout}");
        for (column, any) in filled(&csv, columns) {
            assert!(any, "{name}: no {column} in any state\n{stdout}");
        }
        if format != "actisense-ascii" && name != "aava.n2k-plain" {
            assert!(stdout.contains("fast packets: "), "{name}: {stdout}");
        }
    }
}

#[test]
fn a_capture_whose_clock_stands_still_is_refused_then_paced_by_line() {
    let d = out_dir("clock");
    let csv = d.join("raymarine.csv");
    let log = real("raymarine-ev1.n2k-plain");
    let o = dump(&log, "n2k-plain", &csv, &[]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("clock is broken") && stderr.contains("--pace-lines-hz"),
        "{stderr}"
    );
    assert!(!csv.exists(), "no dump of a squeezed log is left behind");
    let o = dump(&log, "n2k-plain", &csv, &["--pace-lines-hz", "1000"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // 5,000 lines at 1,000 a second: 5 s, one state every 0.1 s.
    let rows = std::fs::read_to_string(&csv).unwrap().lines().count() - 1;
    assert!((49..=52).contains(&rows), "{rows}");
    for (column, any) in filled(
        &csv,
        &["heading_deg", "rot_dps", "rudder_deg", "rudder_order_deg"],
    ) {
        assert!(any, "no {column}");
    }
    let bad = dump(&log, "n2k-plain", &csv, &["--pace-lines-hz", "0"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--pace-lines-hz 0"));
}
