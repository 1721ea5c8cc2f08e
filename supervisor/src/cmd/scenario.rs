//! `supervisor scenario`: check a scenario without running it, write a new one
//! from a shipped one, and write the reference page of every key.

use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::Subcommand;
use helm_config::shipped;
use scenario::Scenario;

use scenario::reference::SHIPPED_SCENARIOS as REFERENCE_SCENARIOS;

/// What `supervisor scenario` does.
#[derive(Subcommand)]
pub(crate) enum ScenarioCmd {
    /// Load and check a scenario and its ship, start nothing, and say what it is.
    Check {
        /// Scenario file (or a shipped name such as `sharp-turns`).
        file: PathBuf,
        /// Override a scenario value (repeatable), checked as `run` would.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        overrides: Vec<String>,
    },
    /// Write a new scenario from a shipped one, with a header saying where each
    /// key is documented; refuses to overwrite.
    New {
        /// File to write (`.toml` is added when missing).
        name: PathBuf,
        /// Shipped scenario to start from.
        #[arg(long, default_value = "paper-retuned")]
        from: String,
    },
    /// Write the reference page and the JSON Schemas (docs/ in a checkout).
    Reference {
        /// Folder for scenario-reference.md, scenario.schema.json, ship.schema.json.
        #[arg(long, default_value = "docs")]
        out: PathBuf,
    },
}

/// Runs one `scenario` subcommand.
pub(crate) fn scenario_cmd(cmd: &ScenarioCmd) -> anyhow::Result<()> {
    match cmd {
        ScenarioCmd::Check { file, overrides } => {
            let path = shipped::locate(file)?;
            println!("{}", check(&path, overrides)?);
            Ok(())
        }
        ScenarioCmd::New { name, from } => new(name, from),
        ScenarioCmd::Reference { out } => reference(out),
    }
}

/// The checks, and a summary of what the scenario is.
pub(crate) fn check(path: &Path, overrides: &[String]) -> anyhow::Result<String> {
    let s = Scenario::load_with(path, overrides)?;
    s.check_for_run()?;
    for n in &s.notices {
        eprintln!("supervisor: notice: {n}");
    }
    let f = &s.file;
    let plant = match f.plant.map(|p| p.source) {
        Some(scenario::file::PlantSource::Bridge) => "the sensor bridge",
        _ => "the simulated ship",
    };
    Ok(format!(
        "{}: ok\n  {} - {}\n  ship {} ({}), plant: {plant}\n  controller {}, design model {}\n  {} waypoints, {} s of ship time = {} control periods of {} s, plant step {} s",
        path.display(),
        f.name,
        f.description.trim(),
        s.ship.name,
        s.ship_path.display(),
        f.controller.name(),
        f.design_model,
        f.guidance.waypoints_m.len(),
        f.duration_s,
        s.periods(f.duration_s),
        f.timing.control_period_s,
        f.timing.plant_step_s,
    ))
}

fn new(name: &Path, from: &str) -> anyhow::Result<()> {
    let key = shipped::key_of(Path::new(from))
        .filter(|k| REFERENCE_SCENARIOS.contains(k))
        .with_context(|| {
            format!(
                "--from {from}: expected a shipped scenario: {}",
                REFERENCE_SCENARIOS
                    .map(|k| k.trim_end_matches(".toml"))
                    .join(", ")
            )
        })?;
    let mut path = name.to_path_buf();
    if path.extension().is_none() {
        path.set_extension("toml");
    }
    anyhow::ensure!(
        !path.exists(),
        "{}: exists; give another name or remove it first",
        path.display()
    );
    let text = shipped::text_of(key).unwrap_or_default();
    let header = format!(
        "# Written by `supervisor scenario new --from {}` (helmsman {}).\n\
         # Every key, its unit, default and accepted values: docs/scenario-reference.md\n\
         # (or `supervisor scenario reference --out DIR`). `ship` is relative to this\n\
         # file's folder; a shipped name such as ships/kvlcc2.toml works from anywhere.\n\
         # Check it with `supervisor scenario check {}`, run it with\n\
         # `supervisor run --scenario {}`.\n\n",
        key.trim_end_matches(".toml"),
        env!("CARGO_PKG_VERSION"),
        path.display(),
        path.display()
    );
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    std::fs::write(&path, header + text).with_context(|| format!("writing {}", path.display()))?;
    println!("wrote {}\n{}", path.display(), check(&path, &[])?);
    Ok(())
}

fn reference(out: &Path) -> anyhow::Result<()> {
    let paths = REFERENCE_SCENARIOS
        .iter()
        .map(|k| shipped::locate(&Path::new("scenarios").join(k)))
        .collect::<Result<Vec<_>, _>>()?;
    let refs: Vec<&Path> = paths.iter().map(PathBuf::as_path).collect();
    let r = scenario::reference::generate(&refs)?;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    for (file, text) in [
        ("scenario-reference.md", &r.markdown),
        ("scenario.schema.json", &r.scenario_schema),
        ("ship.schema.json", &r.ship_schema),
    ] {
        let p = out.join(file);
        std::fs::write(&p, text).with_context(|| format!("writing {}", p.display()))?;
        println!("wrote {}", p.display());
    }
    Ok(())
}
