#![allow(clippy::expect_used, clippy::unwrap_used)] // tests may panic on broken fixtures
//! A campaign through the sensors: every draw sailed on the exact state and
//! through the hardware-in-the-loop scenario's sensors, their quality drawn from
//! the seed; the rows read back from runs.csv, and an older runs.csv still reads.

use std::path::{Path, PathBuf};

use control_proc::ControllerKind;
use studies::campaign::draw::{draw, CampaignFile};
use studies::campaign::{output, run, Plan};

fn scenarios() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios")
}

/// campaign-sensors.toml on short paths, its base scenario `base`.
fn small_file(dir: &Path, base: &str) -> PathBuf {
    let text = std::fs::read_to_string(scenarios().join("campaign-sensors.toml"))
        .unwrap()
        .replace(
            "base_scenario = \"paper-hil.toml\"",
            &format!("base_scenario = \"{}\"", scenarios().join(base).display()),
        )
        .replace("waypoints = [3, 6]", "waypoints = [3, 3]")
        .replace("leg_m = [1500.0, 5000.0]", "leg_m = [1500.0, 1800.0]");
    let p = dir.join(format!("campaign-{base}"));
    std::fs::write(&p, text).unwrap();
    p
}

fn plan(file: &Path, runs: u64) -> Plan {
    Plan {
        file: CampaignFile::load(file).unwrap_or_else(|e| panic!("{e}")),
        file_path: file.to_path_buf(),
        seed: 7,
        runs,
        shard: (0, 1),
        controllers: vec![ControllerKind::Smc, ControllerKind::Helm],
    }
}

fn temp(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("helmsman-campaign-{}-{tag}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn each_draw_is_sailed_exact_and_through_its_drawn_sensors() {
    let dir = temp("sensors");
    let file = small_file(&dir, "paper-hil.toml");
    let rows = run(&plan(&file, 2), &|| {}).unwrap();
    let names: Vec<&str> = rows.iter().map(|r| r.controller.as_str()).collect();
    assert_eq!(
        names,
        ["smc", "helm", "smc-sensed", "helm-sensed"].repeat(2),
        "each draw: the exact runs, then the sensed ones"
    );
    for pair in [(0, 2), (1, 3), (4, 6), (5, 7)] {
        let (exact, sensed) = (&rows[pair.0], &rows[pair.1]);
        assert_eq!(exact.draw, sensed.draw);
        assert_ne!(
            exact.measured, sensed.measured,
            "the sensors change the run"
        );
        // Measured on the true track: through sensors of metres of noise the
        // ship still follows the path, as on the exact state.
        let (a, b) = (
            exact.measured.rms_path_error_m,
            sensed.measured.rms_path_error_m,
        );
        assert!((b - a).abs() < 0.2 * a + 5.0, "{a} {b}");
    }
    let s = rows[0].draw.sensors.unwrap();
    assert!((0.5..=3.0).contains(&s.noise_factor), "{s:?}");
    assert!((0.0..=500.0).contains(&s.latency_ms), "{s:?}");
    assert!((0.0..=0.05).contains(&s.dropout_probability), "{s:?}");
    assert_ne!(rows[0].draw.sensors, rows[4].draw.sensors);
    // The best on a draw is found among the runs that saw the ship the same way:
    // each way has a winner on each draw.
    let summary = studies::campaign::summary::summarise(7, &rows).unwrap();
    let wins = |sensed: bool| -> usize {
        summary
            .controllers
            .iter()
            .filter(|c| c.controller.ends_with("-sensed") == sensed)
            .map(|c| c.metrics["rms_path_error_m"].wins)
            .sum()
    };
    assert!(wins(false) >= 2 && wins(true) >= 2, "{summary:?}");
    // runs.csv reads back to the very rows.
    let p = dir.join("runs.csv");
    output::write_csv(&p, &rows).unwrap();
    assert_eq!(output::read_csv(&p).unwrap(), rows);
}

#[test]
fn sensors_are_drawn_after_everything_else_so_old_draws_stay_as_they_were() {
    let with = CampaignFile::load(&scenarios().join("campaign-sensors.toml")).unwrap();
    let without = CampaignFile::load(&scenarios().join("campaign.toml")).unwrap();
    for k in 0..20 {
        let (a, b) = (draw(&with, 1, k), draw(&without, 1, k));
        assert!(a.sensors.is_some() && b.sensors.is_none());
        assert_eq!(studies::campaign::draw::Draw { sensors: None, ..a }, b);
    }
}

#[test]
fn a_runs_csv_from_before_the_sensors_still_reads() {
    let dir = temp("oldcsv");
    let file = small_file(&dir, "paper-hil.toml");
    let mut rows = run(&plan(&file, 1), &|| {}).unwrap();
    rows.truncate(2);
    for r in &mut rows {
        r.draw.sensors = None;
    }
    let p = dir.join("runs.csv");
    output::write_csv(&p, &rows).unwrap();
    // The file as the campaign wrote it before: four columns fewer.
    let old: String = std::fs::read_to_string(&p)
        .unwrap()
        .lines()
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            c[..26].join(",") + "\n"
        })
        .collect();
    std::fs::write(&p, old).unwrap();
    assert_eq!(output::read_csv(&p).unwrap(), rows);
}

#[test]
fn a_base_scenario_without_sensors_is_refused_by_name() {
    let dir = temp("nosensors");
    let file = small_file(&dir, "paper-retuned.toml");
    let e = run(&plan(&file, 1), &|| {}).unwrap_err().to_string();
    assert!(
        e.contains("paper-retuned.toml") && e.contains("[nmea_ship]") && e.contains("paper-hil"),
        "{e}"
    );
}
