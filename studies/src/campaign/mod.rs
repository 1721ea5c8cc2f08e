//! `supervisor campaign`: every controller on thousands of voyages nobody tuned
//! for (issue 11). Each run's draw depends on (seed, run index) alone
//! ([`draw::draw`]), runs go in parallel over all cores, and a shard `I/N` runs the
//! indices congruent to I modulo N, so shards merged ([`rows::merge_files`]) are
//! exactly one campaign.

pub mod draw;
pub mod figures;
pub mod output;
pub mod rows;
pub mod select;
pub mod sensed;
pub mod summary;

use std::path::{Path, PathBuf};

use control_proc::ControllerKind;
use plant_proc::{Environment, Ship};
use rayon::prelude::*;
use scenario::closed_loop::{closed_loop, Sailing};
use scenario::{Row, Scenario};
use serde::{Deserialize, Serialize};

use crate::campaign::draw::{draw, CampaignFile, Draw};
use crate::track::measure::{Measured, PastTheEnd};

/// One row of `runs.csv`: one controller on one draw.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRow {
    /// The draw.
    pub draw: Draw,
    /// The controller's name.
    pub controller: String,
    /// What it did.
    pub measured: Measured,
    /// The route check of the draw's planned track, where its turns are arcs.
    #[serde(default)]
    pub route_check: Option<RouteVerdict>,
}

/// What the route check said of a draw's track (`guidance.turns`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RouteVerdict {
    /// The share of the rudder limit its most demanding turn needs.
    pub rudder_share: f64,
    /// Whether every turn is within the check's share.
    pub passed: bool,
}

/// The route check of `s`'s planned track on the draw's path.
fn verdict(s: &Scenario, path: Option<&helm_math::Path>) -> Option<RouteVerdict> {
    let (t, passed) = s.route_check_of(path?)?;
    Some(RouteVerdict {
        rudder_share: t.rudder_share,
        passed,
    })
}

/// A campaign to run.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The campaign file.
    pub file: CampaignFile,
    /// Where it was read from (the base scenario is relative to it).
    pub file_path: PathBuf,
    /// Seed.
    pub seed: u64,
    /// Runs in the whole campaign.
    pub runs: u64,
    /// This shard: (index, count).
    pub shard: (u64, u64),
    /// The controllers.
    pub controllers: Vec<ControllerKind>,
}

impl Plan {
    /// The run indices of this shard.
    pub fn indices(&self) -> Vec<u64> {
        let (i, n) = self.shard;
        (0..self.runs).filter(|k| k % n == i).collect()
    }

    /// The base scenario's path.
    pub fn base_scenario(&self) -> PathBuf {
        self.file_path
            .parent()
            .unwrap_or(Path::new("."))
            .join(&self.file.base_scenario)
    }
}

/// An error of one run: the draw it came from, and why.
#[derive(Debug, thiserror::Error)]
#[error("run {index}: {message}")]
pub struct RunError {
    /// Run index.
    pub index: u64,
    /// What went wrong.
    pub message: String,
}

/// The base scenario changed to sail draw `d`, with the plant's mismatch.
pub fn scenario_of(plan: &Plan, base_ship: &[f64; 5], d: &Draw) -> Result<Scenario, RunError> {
    let err = |message: String| RunError {
        index: d.index,
        message,
    };
    let path = plan.base_scenario();
    let set: Vec<String> = plan
        .file
        .base_set
        .iter()
        .cloned()
        .chain(d.scenario_overrides(&plan.file))
        .collect();
    let mut s = Scenario::load_with(&path, &set).map_err(|e| err(e.to_string()))?;
    // The ship the scenario resolved (beside it, or the shipped one of that name).
    s.ship = Ship::load(
        &s.ship_path,
        &d.ship_overrides(base_ship),
        s.file.rudder_variant.as_deref(),
    )
    .map_err(|e| err(e.to_string()))?;
    Ok(s)
}

/// The rows of controller `kind` sailing scenario `s` (of draw `index`) as
/// `sailing` says, until the ship has come within `window_m` of the last
/// waypoint and then passed it, or until the scenario's duration. Through the
/// sensors the rows hold the ship's true track ([`sensed::true_row`]).
pub fn rows_of(
    s: &Scenario,
    kind: ControllerKind,
    (index, window_m): (u64, f64),
    sailing: Sailing,
) -> Result<Vec<Row>, RunError> {
    let err = |message: String| RunError { index, message };
    let env =
        Environment::new(&s.file.environment, &s.ship, &s.path).map_err(|e| err(e.to_string()))?;
    rows_in(s, env, kind, (index, window_m), sailing)
}

/// [`rows_of`] in a given environment (a clone of one its draw's other runs
/// share).
fn rows_in(
    s: &Scenario,
    env: Environment,
    kind: ControllerKind,
    (index, window_m): (u64, f64),
    sailing: Sailing,
) -> Result<Vec<Row>, RunError> {
    let err = |message: String| RunError { index, message };
    let mut lp = closed_loop(s, kind, env, sailing).map_err(|e| err(e.to_string()))?;
    if kind != ControllerKind::AfsmcFtdo {
        lp = lp.without_observer();
    }
    let mut end = PastTheEnd::new(&s.file.guidance.waypoints_m, window_m)
        .ok_or_else(|| err("the scenario's waypoints make no path".into()))?;
    let steps = s.periods(s.file.duration_s) as usize;
    let mut rows = Vec::with_capacity(steps);
    for _ in 0..steps {
        // The truth is the row's own on the exact state.
        let truth = (sailing == Sailing::ThroughSensors).then(|| lp.truth());
        let mut r = lp.step();
        if let Some(t) = truth {
            r = sensed::true_row(&r, &t);
        }
        let passed = end.passed(&r);
        rows.push(r);
        if passed {
            break;
        }
    }
    Ok(rows)
}

/// Sails every controller of `plan` on draw `d`: on the exact state, and when
/// the campaign has sensors, through them too.
pub fn sail(plan: &Plan, base_ship: &[f64; 5], d: &Draw) -> Result<Vec<RunRow>, RunError> {
    let s = scenario_of(plan, base_ship, d)?;
    let mut ways = vec![(s, Sailing::Exact)];
    if let Some(sd) = &d.sensors {
        let mut sensed = ways[0].0.clone();
        sensed::apply(&mut sensed, sd).map_err(|message| RunError {
            index: d.index,
            message,
        })?;
        ways.push((sensed, Sailing::ThroughSensors));
    }
    let window = plan.file.judge.turn_window_m;
    let mut out = Vec::new();
    for (s, sailing) in &ways {
        let env = shared_environment(s).map_err(|message| RunError {
            index: d.index,
            message,
        })?;
        for &kind in &plan.controllers {
            let rows = rows_in(s, env.clone(), kind, (d.index, window), *sailing)?;
            let dt = s.file.timing.control_period_s;
            out.push(RunRow {
                draw: d.clone(),
                controller: match sailing {
                    Sailing::Exact => kind.name().to_string(),
                    Sailing::ThroughSensors => sensed::sensed_name(kind),
                },
                measured: measured(&rows, d, s, dt, &plan.file.judge.limits()),
                route_check: verdict(s, planned(d, s).as_ref()),
            });
        }
    }
    Ok(out)
}

/// The environment of a draw's runs, its wind speed kept once computed: every
/// controller sails through the same gusts at the same times, so the gust sum,
/// a fifth of a run's time, is computed once a draw instead of once a run.
fn shared_environment(s: &Scenario) -> Result<Environment, String> {
    let env = Environment::new(&s.file.environment, &s.ship, &s.path).map_err(|e| e.to_string())?;
    let step_s = s.file.timing.plant_step_s;
    let steps = (s.file.duration_s / step_s).ceil() as usize + 1;
    Ok(env.with_wind_tabulated(plant_proc::Plant::wind_times(0.0, step_s, steps)))
}

/// A run measured on its draw's path (as drawn, not as rounded into the
/// scenario), with the turns the scenario plans: arcs where the base plans them.
fn measured(
    rows: &[scenario::Row],
    d: &Draw,
    s: &Scenario,
    dt_s: f64,
    limits: &crate::track::measure::Limits,
) -> Measured {
    crate::track::measure::measure_planned(rows, &d.waypoints_m, &s.turn_radii_m, dt_s, limits)
}

/// The draw's path (as drawn, not as rounded into the scenario) with the turns
/// the scenario plans.
fn planned(d: &Draw, s: &Scenario) -> Option<helm_math::Path> {
    helm_math::Path::new(&d.waypoints_m)
        .ok()
        .map(|p| p.with_turn_radii(&s.turn_radii_m))
}

/// The unperturbed values of the keys the mismatch changes, from the base
/// scenario's ship file.
pub fn base_ship_values(plan: &Plan) -> Result<[f64; 5], RunError> {
    let err = |message: String| RunError { index: 0, message };
    let s = Scenario::load_with(&plan.base_scenario(), &plan.file.base_set)
        .map_err(|e| err(e.to_string()))?;
    let h = &s.ship.file.hull;
    Ok([h.y_v, h.y_r, h.n_v, h.n_r, s.ship.file.rudder.area_m2])
}

/// [`run`] on `threads` threads of its own (a batch engine's share of a node)
/// instead of one per core; the rows are the same whatever the number.
pub fn run_on_threads(
    plan: &Plan,
    threads: usize,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<RunRow>, RunError> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .build()
        .map_err(|e| RunError {
            index: 0,
            message: format!("starting {threads} threads: {e}"),
        })?;
    pool.install(|| run(plan, progress))
}

/// Runs this shard of `plan` in parallel; `progress` is called after each draw.
/// Rows come sorted by run index, then in the order of `plan.controllers`.
pub fn run(plan: &Plan, progress: &(dyn Fn() + Sync)) -> Result<Vec<RunRow>, RunError> {
    let base = base_ship_values(plan)?;
    let per_draw: Vec<Vec<RunRow>> = plan
        .indices()
        .par_iter()
        .map(|&k| {
            let rows = sail(plan, &base, &draw(&plan.file, plan.seed, k));
            progress();
            rows
        })
        .collect::<Result<_, _>>()?;
    Ok(per_draw.into_iter().flatten().collect())
}
