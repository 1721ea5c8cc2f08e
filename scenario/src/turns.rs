//! `[guidance.turns]`: how each turn of the path is planned. `polyline` (the
//! default) keeps the path's corners, as the paper does, and helm computes a
//! wheel-over point for each; `radius` plans every turn as an arc
//! (`helm_math::arc`), which helm follows with the turn rate U / R as
//! feed-forward, and which the path errors are then measured against.
//!
//! The radius of a turn is the route's own where it gives one (RTZ), else
//! `radius_m`, else the one that turns at `rate_of_turn_dpm` at the planned
//! speed, R = U / ROT; and never below what the design model turns in steady state
//! on `rudder_share` of the rudder limit, R >= U / (K share delta_max), so that
//! the rest of the rudder is left to correct. A turn whose legs are too short for
//! its radius gets the largest that fits, and the scenario says so.

use std::path::Path;

use helm_config::{ConfigError, Validator};
use plant_proc::Ship;
use serde::{Deserialize, Serialize};

use crate::file::ScenarioFile;
use crate::route::LoadedRoute;

/// The shape the turns are planned with.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "kebab-case")]
pub enum TurnShape {
    /// The path's corners (the paper's path; helm's wheel-over points).
    #[default]
    Polyline,
    /// An arc of a radius at every turn.
    Radius,
}

/// The `[guidance.turns]` table.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TurnPlan {
    /// `polyline` or `radius`.
    #[serde(default)]
    pub plan: TurnShape,
    /// The radius of every turn the route gives none for (m); 0: from
    /// `rate_of_turn_dpm`.
    #[serde(default)]
    pub radius_m: f64,
    /// The rate of turn a turn without a radius is planned for (deg/min, the unit
    /// of a ship's rate-of-turn indicator): R = U / ROT.
    #[serde(default = "default_rate")]
    pub rate_of_turn_dpm: f64,
    /// The speed the turns are planned for (m/s); 0: the initial surge speed.
    #[serde(default)]
    pub planned_speed_mps: f64,
    /// The largest share of the rudder limit a planned turn may need in steady
    /// state on the design model (0-1]: R >= U / (K share delta_max).
    #[serde(default = "default_share")]
    pub rudder_share: f64,
}

fn default_rate() -> f64 {
    30.0
}

fn default_share() -> f64 {
    0.4
}

impl Default for TurnPlan {
    fn default() -> Self {
        TurnPlan {
            plan: TurnShape::Polyline,
            radius_m: 0.0,
            rate_of_turn_dpm: default_rate(),
            planned_speed_mps: 0.0,
            rudder_share: default_share(),
        }
    }
}

/// What planning needs of the ship and the scenario.
#[derive(Debug, Clone, Copy)]
pub struct TurnInputs {
    /// Planned speed (m/s).
    pub speed_mps: f64,
    /// Design model gain K (1/s).
    pub k_per_s: f64,
    /// Rudder limit (rad).
    pub rudder_limit_rad: f64,
}

impl TurnPlan {
    /// The smallest radius the plan allows (m).
    pub fn min_radius_m(&self, i: &TurnInputs) -> f64 {
        i.speed_mps / (i.k_per_s * self.rudder_share * i.rudder_limit_rad)
    }

    /// The radius planned at each waypoint (m; 0 at the ends, and everywhere for
    /// `polyline`), from the route's own radii where given.
    pub fn radii_m(&self, route: &[Option<f64>], waypoints: usize, i: &TurnInputs) -> Vec<f64> {
        let mut out = vec![0.0; waypoints];
        if self.plan == TurnShape::Polyline {
            return out;
        }
        let from_rate = i.speed_mps / (self.rate_of_turn_dpm.to_radians() / 60.0);
        let fallback = if self.radius_m > 0.0 {
            self.radius_m
        } else {
            from_rate
        };
        for (w, r) in out
            .iter_mut()
            .enumerate()
            .take(waypoints.saturating_sub(1))
            .skip(1)
        {
            let wanted = route.get(w).copied().flatten().unwrap_or(fallback);
            *r = wanted.max(self.min_radius_m(i));
        }
        out
    }
}

/// The radius planned at each waypoint, a notice for each turn whose legs are
/// too short for it, and the radius of a turn of a route offered while the
/// loop runs (which gives none of its own).
pub(crate) fn plan(
    path: &Path,
    file: &ScenarioFile,
    route: &Option<LoadedRoute>,
    ship: &Ship,
    model: &helm_math::NomotoModel,
) -> Result<(Vec<f64>, Vec<String>, f64), ConfigError> {
    let t = &file.guidance.turns;
    let v = Validator { path };
    v.range("guidance.turns.radius_m", t.radius_m, 0.0, 1e5)?;
    v.range(
        "guidance.turns.rate_of_turn_dpm",
        t.rate_of_turn_dpm,
        1.0,
        600.0,
    )?;
    v.range(
        "guidance.turns.planned_speed_mps",
        t.planned_speed_mps,
        0.0,
        20.0,
    )?;
    v.range("guidance.turns.rudder_share", t.rudder_share, 0.05, 1.0)?;
    let speed = if t.planned_speed_mps > 0.0 {
        t.planned_speed_mps
    } else {
        file.initial.u_mps
    };
    let wps = &file.guidance.waypoints_m;
    if t.plan == TurnShape::Polyline {
        return Ok((vec![0.0; wps.len()], Vec::new(), 0.0));
    }
    v.require(
        speed > 0.0,
        "guidance.turns.planned_speed_mps",
        t.planned_speed_mps,
        "a speed above 0 (the initial surge speed is 0, so the turns cannot be planned from it)",
    )?;
    let inputs = TurnInputs {
        speed_mps: speed,
        k_per_s: model.k_per_s,
        rudder_limit_rad: ship.file.steering_gear.max_angle_deg.to_radians(),
    };
    let given = route
        .as_ref()
        .map(|r| r.route.turn_radii_m())
        .unwrap_or_default();
    let radii = t.radii_m(&given, wps.len(), &inputs);
    let planned = helm_math::Path::new(wps).map(|p| p.with_turn_radii(&radii));
    let notices = planned.map_or(Vec::new(), |p| {
        (1..wps.len().saturating_sub(1))
            .filter_map(|w| {
                let fitted = p.arc(w)?.radius_m;
                (fitted < radii[w] - 1e-6).then(|| {
                    format!(
                        "{}: the turn at WP{} is planned with radius {fitted:.0} m, not {:.0} m: its legs are too short (the plan's least radius is {:.0} m)",
                        path.display(),
                        w + 1,
                        radii[w],
                        t.min_radius_m(&inputs)
                    )
                })
            })
            .collect()
    });
    let live = t.radii_m(&[], 3, &inputs)[1];
    Ok((radii, notices, live))
}
