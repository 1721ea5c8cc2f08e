//! `supervisor simulate`: every requested controller on one scenario, with the
//! trajectory CSVs, the metrics and the figures written into one folder.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use control_proc::ControllerKind;
use plant_proc::Environment;

use crate::metrics::{self, Metrics};
use crate::scenario::Scenario;
use crate::simulate::{self, Row};

/// Which controller(s) a command runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ControllerChoice {
    /// Plain SMC.
    Smc,
    /// AF-SMC.
    Afsmc,
    /// AF-SMC + FTDO.
    AfsmcFtdo,
    /// All three.
    All,
}

impl ControllerChoice {
    /// The controllers chosen.
    pub fn kinds(self) -> Vec<ControllerKind> {
        match self {
            ControllerChoice::Smc => vec![ControllerKind::Smc],
            ControllerChoice::Afsmc => vec![ControllerKind::Afsmc],
            ControllerChoice::AfsmcFtdo => vec![ControllerKind::AfsmcFtdo],
            ControllerChoice::All => ControllerKind::ALL.to_vec(),
        }
    }
}

/// Column order of `trajectory.csv`.
pub const CSV_HEADER: &str = "t_s,x_m,y_m,psi_deg,u_mps,v_mps,r_dps,rudder_cmd_deg,rudder_deg,e_y_m,e_psi_deg,s,h_hat,rho_hat,delta_hat,delta_true,segment,rudder_demand_deg,saturated,rate_limited";

/// Writes rows as CSV (full precision, so runs can be compared bit for bit).
pub fn write_trajectory(path: &Path, rows: &[Row]) -> std::io::Result<()> {
    let mut f = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(f, "{CSV_HEADER}")?;
    for r in rows {
        writeln!(
            f,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            r.t_s,
            r.x_m,
            r.y_m,
            r.psi_deg,
            r.u_mps,
            r.v_mps,
            r.r_dps,
            r.rudder_cmd_deg,
            r.rudder_deg,
            r.e_y_m,
            r.e_psi_deg,
            r.s,
            r.h_hat,
            r.rho_hat,
            r.delta_hat,
            r.delta_true,
            r.segment,
            r.rudder_demand_deg,
            u8::from(r.saturated),
            u8::from(r.rate_limited)
        )?;
    }
    f.flush()
}

/// Runs `kinds` on `scenario`, writes `out/<controller>/trajectory.csv`,
/// `out/metrics.json`, `out/metrics.md` and the figures; returns the metrics.
/// `progress(controller, fraction)` reports how far each run is.
pub fn simulate_all(
    scenario: &Scenario,
    kinds: &[ControllerKind],
    out: &Path,
    mut progress: impl FnMut(&str, f64),
) -> anyhow::Result<Vec<Metrics>> {
    use anyhow::Context;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let env = Environment::new(&scenario.file.environment, &scenario.ship, &scenario.path)?;
    let mut runs: Vec<(ControllerKind, Vec<Row>)> = Vec::new();
    for &kind in kinds {
        let rows = simulate::run(scenario, kind, env.clone(), |f| progress(kind.name(), f))?;
        let dir: PathBuf = out.join(kind.name());
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        let csv = dir.join("trajectory.csv");
        write_trajectory(&csv, &rows).with_context(|| format!("writing {}", csv.display()))?;
        runs.push((kind, rows));
    }
    let all: Vec<Metrics> = runs
        .iter()
        .map(|(k, rows)| metrics::compute(scenario, k.name(), rows))
        .collect();
    let json = serde_json::json!({
        "scenario": scenario.file.name,
        "scenario_file": scenario.path,
        "scenario_hash": scenario.hash,
        "switching_rule": scenario.file.guidance.switching,
        "controllers": all,
    });
    std::fs::write(
        out.join("metrics.json"),
        serde_json::to_string_pretty(&json)?,
    )
    .context("writing metrics.json")?;
    std::fs::write(out.join("metrics.md"), metrics::markdown(scenario, &all))
        .context("writing metrics.md")?;
    let named: Vec<(&str, &[Row])> = runs.iter().map(|(k, r)| (k.name(), r.as_slice())).collect();
    crate::figures::write_all(
        out,
        &scenario.file.name,
        &named,
        &scenario.file.guidance.waypoints_m,
        scenario.file.metrics.turn_window_m,
    )
    .map_err(|e| anyhow::anyhow!("drawing the figures in {}: {e}", out.display()))?;
    Ok(all)
}
