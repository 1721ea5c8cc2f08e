#![allow(clippy::expect_used, clippy::unwrap_used)] // tests may panic on broken fixtures
//! The campaign is a function of its seed: the same seed gives the same rows, a
//! draw does not depend on which others are drawn, shards merged are exactly one
//! campaign, and runs.csv reads back to the very rows that were written.

use std::path::{Path, PathBuf};

use control_proc::ControllerKind;
use studies::campaign::draw::{draw, CampaignFile};
use studies::campaign::{output, rows, run, summary, Plan};

/// A small campaign: short paths, so that a test sails in seconds.
fn small_file(dir: &Path) -> PathBuf {
    let base = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/campaign.toml");
    let text = std::fs::read_to_string(base)
        .unwrap()
        .replace(
            "base_scenario = \"paper-retuned.toml\"",
            &format!(
                "base_scenario = \"{}\"",
                Path::new(env!("CARGO_MANIFEST_DIR"))
                    .join("../scenarios/paper-retuned.toml")
                    .display()
            ),
        )
        .replace("waypoints = [3, 6]", "waypoints = [3, 3]")
        .replace("leg_m = [1500.0, 5000.0]", "leg_m = [1500.0, 1800.0]");
    let p = dir.join("campaign.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn plan(file: &Path, runs: u64, shard: (u64, u64)) -> Plan {
    Plan {
        file: CampaignFile::load(file).unwrap_or_else(|e| panic!("{e}")),
        file_path: file.to_path_buf(),
        seed: 7,
        runs,
        shard,
        controllers: vec![ControllerKind::Smc, ControllerKind::Helm],
    }
}

fn temp(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("helmsman-campaign-{}-{tag}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn a_draw_depends_on_the_seed_and_its_index_only() {
    let f = CampaignFile::load(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/campaign.toml"),
    )
    .unwrap();
    assert_eq!(draw(&f, 3, 17), draw(&f, 3, 17));
    assert_ne!(draw(&f, 3, 17), draw(&f, 3, 18));
    assert_ne!(draw(&f, 3, 17), draw(&f, 4, 17));
    for k in 0..200 {
        let d = draw(&f, 1, k);
        let n = d.waypoints_m.len();
        assert!((3..=6).contains(&n), "{d:?}");
        assert!(
            (0.0..=1.5).contains(&d.current_mps) && d.beaufort <= 8,
            "{d:?}"
        );
        for w in d.waypoints_m.windows(2) {
            let leg = (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
            assert!((1500.0..=5000.0).contains(&leg), "{leg}");
        }
    }
}

#[test]
fn the_same_seed_gives_the_same_rows_and_shards_merge_into_one_campaign() {
    let dir = temp("shards");
    let file = small_file(&dir);
    let whole = run(&plan(&file, 4, (0, 1)), &|| {}).unwrap();
    assert_eq!(whole.len(), 8);
    assert_eq!(whole, run(&plan(&file, 4, (0, 1)), &|| {}).unwrap());
    let a = run(&plan(&file, 4, (0, 2)), &|| {}).unwrap();
    let b = run(&plan(&file, 4, (1, 2)), &|| {}).unwrap();
    assert_eq!(a.len(), 4);
    // Through the files, as a batch engine's shards would come back.
    let (pa, pb) = (dir.join("a.csv"), dir.join("b.csv"));
    output::write_csv(&pa, &a).unwrap();
    output::write_csv(&pb, &b).unwrap();
    let merged = dir.join("merged.csv");
    let made = rows::merge_files(&[pb.clone(), pa.clone()], &merged).unwrap();
    assert_eq!((made.rows, made.draws), (8, 4));
    // Merge keeps the first shard's controller order; both are smc then helm.
    assert_eq!(output::read_csv(&merged).unwrap(), whole);
    let one = dir.join("whole.csv");
    output::write_csv(&one, &whole).unwrap();
    assert_eq!(
        std::fs::read(&merged).unwrap(),
        std::fs::read(&one).unwrap(),
        "byte for byte"
    );
    // A shard given twice is refused, and so is one whose rows were reordered.
    let err = rows::merge_files(&[pa.clone(), pa.clone()], &merged).unwrap_err();
    assert!(format!("{err:#}").contains("in two shards"), "{err:#}");
    let mut shuffled = a.clone();
    shuffled.reverse();
    output::write_csv(&pb, &shuffled).unwrap();
    let err = rows::merge_files(&[pb], &merged).unwrap_err();
    assert!(format!("{err:#}").contains("campaign's order"), "{err:#}");
}

/// The summary's medians and 95th percentiles, found a digit at a time over
/// rows read again, are those of sorting every value; and the same from the
/// file as from the rows in memory.
#[test]
fn the_summary_read_a_row_at_a_time_is_that_of_all_the_values_sorted() {
    let dir = temp("summary");
    let file = small_file(&dir);
    let all = run(&plan(&file, 6, (0, 1)), &|| {}).unwrap();
    let s = summary::summarise(7, &all).unwrap();
    for c in &s.controllers {
        let mine: Vec<_> = all
            .iter()
            .filter(|r| r.controller == c.controller)
            .collect();
        for (key, get) in summary::METRICS {
            let v: Vec<f64> = mine.iter().map(|r| get(r)).collect();
            let m = &c.metrics[key];
            assert_eq!(
                m.median.to_bits(),
                summary::quantile(&v, 0.5).to_bits(),
                "{key}"
            );
            assert_eq!(
                m.p95.to_bits(),
                summary::quantile(&v, 0.95).to_bits(),
                "{key}"
            );
            // A win: the best of its draw (both controllers see the exact state).
            let wins = (0..6)
                .filter(|&k| {
                    let draw: Vec<_> = all.iter().filter(|r| r.draw.index == k).collect();
                    let best = draw.iter().map(|r| get(r)).fold(f64::INFINITY, f64::min);
                    draw.iter()
                        .any(|r| r.controller == c.controller && get(r) == best)
                })
                .count();
            assert_eq!(m.wins, wins, "{key}");
        }
    }
    let csv = dir.join("runs.csv");
    output::write_csv(&csv, &all).unwrap();
    let from_file = summary::summarise(7, &rows::CsvRows::new(&csv)).unwrap();
    assert_eq!(
        serde_json::to_string(&from_file).unwrap(),
        serde_json::to_string(&s).unwrap()
    );
}

/// With its turns planned as arcs, every draw's track is route-checked: the
/// verdict goes into `runs.csv` and back, the summary sets the draws that
/// fail apart, and a file from before the check still reads.
#[test]
fn a_campaign_with_arcs_route_checks_every_draw_and_says_which_fail() {
    let dir = temp("routecheck");
    let file = small_file(&dir);
    let mut p = plan(&file, 8, (0, 1));
    p.file
        .base_set
        .push("guidance.turns.plan = \"radius\"".into());
    let rows = run(&p, &|| {}).unwrap();
    assert!(rows.iter().all(|r| r.route_check.is_some()));
    // Legs of 1.5-1.8 km leave no room for the radius of a sharp turn.
    let failing: Vec<u64> = rows
        .iter()
        .filter(|r| r.controller == "helm" && !r.route_check.unwrap().passed)
        .map(|r| r.draw.index)
        .collect();
    assert!(!failing.is_empty() && failing.len() < 8, "{failing:?}");
    let s = summary::summarise(7, &rows).unwrap();
    let rc = s.route_check.as_ref().unwrap();
    assert_eq!(rc.failing_draws, failing);
    assert_eq!(rc.passing.draws, 8 - failing.len());
    let md = summary::markdown(&s);
    assert!(md.contains("draws that pass the route check"), "{md}");
    let csv = dir.join("runs.csv");
    output::write_csv(&csv, &rows).unwrap();
    assert_eq!(output::read_csv(&csv).unwrap(), rows);
    // The file as the campaign wrote it before the route check.
    let old: String = std::fs::read_to_string(&csv)
        .unwrap()
        .lines()
        .map(|l| l.split(',').take(30).collect::<Vec<_>>().join(",") + "\n")
        .collect();
    std::fs::write(&csv, old).unwrap();
    let back = output::read_csv(&csv).unwrap();
    assert!(back.iter().all(|r| r.route_check.is_none()));
    assert_eq!(back.len(), rows.len());
}
