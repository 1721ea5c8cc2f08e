#![allow(clippy::disallowed_methods, clippy::expect_used, clippy::unwrap_used)] // tests keep their own time and may panic on broken fixtures
//! `supervisor run --record FILE.rrd` with real processes, read back by
//! Rerun's own command line (`rerun rrd verify` and `rerun rrd print`, from
//! `pip install rerun-sdk==0.36.3`, which `scripts/setup --record` puts in
//! `.venv-rerun/`). Built only with `--features record`: `scripts/check-record`
//! runs it; the default test run has the refusal test below instead.

mod common;

#[cfg(not(feature = "record"))]
#[test]
fn without_the_feature_record_is_refused_before_the_run_and_says_how_to_build_it() {
    let out = common::temp_dir("record-refused");
    let o = common::supervisor()
        .args(["run", "--duration-s", "5", "--record"])
        .arg(out.join("run.rrd"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{err}");
    assert!(err.contains("--features record"), "{err}");
    assert!(!out.join("summary.json").exists(), "a run started: {err}");
}

#[cfg(feature = "record")]
mod recorded {
    use std::path::PathBuf;
    use std::process::Command;
    use std::time::Duration;

    use super::common::{finish_ok, prefix, root, start_run, temp_dir};

    /// Rerun's command line: `$RERUN`, else the one `scripts/setup --record` installs.
    fn rerun_cli() -> Option<PathBuf> {
        let p = std::env::var_os("RERUN")
            .map(PathBuf::from)
            .unwrap_or_else(|| root().join(".venv-rerun/bin/rerun"));
        p.is_file().then_some(p)
    }

    #[test]
    fn a_recorded_run_opens_in_rerun_with_its_track_rudder_errors_and_alarms() {
        let out = temp_dir("record-run");
        let file = out.join("pilot.rrd");
        let scenario = root().join("scenarios/north-sea-pilot.toml");
        let args = format!(
            "--scenario {} --duration-s 300 --realtime-factor 20 --record {}",
            scenario.display(),
            file.display()
        );
        let run = start_run(&args.split(' ').collect::<Vec<_>>(), &out, &prefix("rec"));
        finish_ok(run, Duration::from_secs(120));
        let log = std::fs::read_to_string(out.join("record.log")).unwrap();
        assert!(log.contains("states written"), "{log}");
        let bytes = std::fs::read(&file).unwrap();
        assert!(bytes.starts_with(b"RRF2"), "not a Rerun recording");
        let Some(cli) = rerun_cli() else {
            eprintln!("record: skipped reading it back: no rerun command (scripts/setup --record installs it, or set RERUN)");
            return;
        };
        let rerun = |args: &[&str]| {
            let o = Command::new(&cli)
                .args(args)
                .env("RERUN_ANALYTICS", "false")
                .output()
                .unwrap();
            assert!(
                o.status.success(),
                "rerun {args:?}: {}",
                String::from_utf8_lossy(&o.stderr)
            );
            String::from_utf8_lossy(&o.stdout).into_owned()
        };
        let f = file.to_str().unwrap();
        rerun(&["rrd", "verify", f]);
        let printed = rerun(&["rrd", "print", f]);
        // 300 s of ship time at 10 states a second, less what the idle tap missed.
        let rows = |entity: &str| -> u64 {
            printed
                .lines()
                .filter(|l| l.contains(&format!(" - /{entity} - ")))
                .filter_map(|l| {
                    l.split(" with ")
                        .nth(1)?
                        .split(' ')
                        .next()?
                        .parse::<u64>()
                        .ok()
                })
                .sum()
        };
        for entity in [
            "track/ship",
            "rudder/ordered_deg",
            "rudder/applied_deg",
            "errors/cross_track_m",
            "heading_deg",
        ] {
            let n = rows(entity);
            assert!(n >= 2000, "{entity}: {n} rows\n{printed}");
        }
        assert!(rows("track/route") == 1, "{printed}");
        assert!(rows("alarms") >= 1, "{printed}");
        assert!(rows("run/summary") == 1, "{printed}");
    }
}
