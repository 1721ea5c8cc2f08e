#![allow(clippy::disallowed_methods, clippy::expect_used, clippy::unwrap_used)] // tests keep their own time and may panic on broken fixtures
//! The deterministic pages of `docs/results/` are what their own commands write
//! today: each page's command is run again (into a temporary page) and must give
//! the same tables, so a change that moves a result cannot land without its page
//! rewritten. The loop's pages are latencies of one machine at one moment and
//! the campaign takes minutes; they are held by the header test only.

mod common;

use std::path::Path;

use common::{root, supervisor, temp_dir};

/// The pages whose tables follow from the code alone.
const DETERMINISTIC: [&str; 23] = [
    "paper.md",
    "paper-retuned.md",
    "beyond-paper-retuned.md",
    "beyond-sharp-turns.md",
    "guidance-los-paper-retuned.md",
    "guidance-ilos-paper-retuned.md",
    "guidance-los-sharp-turns.md",
    "guidance-ilos-sharp-turns.md",
    "ftdo-convergence.md",
    "ship-validation.md",
    "ship-sensitivity.md",
    "tianjin-rudders.md",
    "nomoto-kvlcc2.md",
    "nomoto-tianjin.md",
    "nomoto-tianjin-paper-rudder.md",
    "sensors-paper-hil.md",
    "sensors-paper-hil-radius.md",
    "radius-turns-north-sea.md",
    "radius-turns-sharp-turns.md",
    // Listed so that a page removed or renamed fails here, not silently.
    "campaign.md",
    "campaign-ilos.md",
    "campaign-radius.md",
    "campaign-sensors.md",
];

/// A page's command line (the program name left out) and its body: what comes
/// after the header's machine line.
fn command_and_body(page: &str) -> (Vec<String>, String) {
    let command = page
        .lines()
        .find_map(|l| l.strip_prefix("- command: `supervisor "))
        .and_then(|l| l.strip_suffix('`'))
        .expect("a `- command:` line of supervisor's");
    let (_, body) = page.split_once("\n- machine: ").unwrap();
    let body = body.split_once('\n').unwrap().1;
    (shell_words::split(command).unwrap(), body.to_string())
}

/// `args` with the values of `--out` and `--write-docs` pointed into `dir`.
fn into(dir: &Path, mut args: Vec<String>) -> Vec<String> {
    for i in 1..args.len() {
        match args[i - 1].as_str() {
            "--out" => args[i] = dir.join("out").display().to_string(),
            "--write-docs" => args[i] = dir.join("page.md").display().to_string(),
            _ => {}
        }
    }
    args
}

#[test]
fn every_deterministic_results_page_is_what_its_command_writes_today() {
    let pages = root().join("docs/results");
    for name in DETERMINISTIC {
        let path = pages.join(name);
        assert!(path.is_file(), "{} is missing", path.display());
        if name.starts_with("campaign") {
            continue;
        }
        let (args, body) = command_and_body(&std::fs::read_to_string(&path).unwrap());
        let dir = temp_dir(&format!("page-{}", name.trim_end_matches(".md")));
        let o = supervisor().args(into(&dir, args)).output().unwrap();
        assert!(
            o.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let (_, today) = command_and_body(&std::fs::read_to_string(dir.join("page.md")).unwrap());
        assert!(
            today == body,
            "docs/results/{name} is not what its command writes today: rerun it \
             (scripts/results rewrites every page)\n--- page\n{body}\n--- today\n{today}"
        );
    }
}
