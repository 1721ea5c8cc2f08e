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
//!
//! The route check then asks of every arc what rudder the design model needs at
//! the end of helm's ease onto it (`helm_math::route_check`); a turn that needs
//! more than `route_check_rudder_share` of the limit is named in a notice, and a
//! route offered while the loop runs with such a turn cannot be accepted.

use std::path::Path;

use helm_config::{ConfigError, Validator};
use plant_proc::Ship;
use serde::{Deserialize, Serialize};

use control_proc::RouteCheck;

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
    /// The largest share of the rudder limit a planned turn may need at the end
    /// of the ease onto its arc, on the design model, to pass the route check
    /// (0-1]; the rest is what is left to correct for current, wind and the
    /// model's error.
    #[serde(default = "default_check_share")]
    pub route_check_rudder_share: f64,
}

fn default_rate() -> f64 {
    30.0
}

fn default_share() -> f64 {
    0.4
}

fn default_check_share() -> f64 {
    0.9
}

impl Default for TurnPlan {
    fn default() -> Self {
        TurnPlan {
            plan: TurnShape::Polyline,
            radius_m: 0.0,
            rate_of_turn_dpm: default_rate(),
            planned_speed_mps: 0.0,
            rudder_share: default_share(),
            route_check_rudder_share: default_check_share(),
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

/// What planning the turns gave.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Planned {
    /// The radius wanted at each waypoint (m; 0: a corner), before fitting.
    pub radii_m: Vec<f64>,
    /// A notice for each turn whose legs were too short for it or that fails
    /// the route check.
    pub notices: Vec<String>,
    /// The radius of a turn of a route offered while the loop runs.
    pub live_radius_m: f64,
    /// The route check applied to routes offered while the loop runs.
    pub live_check: Option<RouteCheck>,
}

/// The radius planned at each waypoint, the notices, and the route check of
/// the planned track and of routes offered while the loop runs.
pub(crate) fn plan(
    path: &Path,
    file: &ScenarioFile,
    route: &Option<LoadedRoute>,
    ship: &Ship,
    model: &helm_math::NomotoModel,
) -> Result<Planned, ConfigError> {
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
    v.range(
        "guidance.turns.route_check_rudder_share",
        t.route_check_rudder_share,
        0.05,
        1.0,
    )?;
    let speed = if t.planned_speed_mps > 0.0 {
        t.planned_speed_mps
    } else {
        file.initial.u_mps
    };
    let wps = &file.guidance.waypoints_m;
    if t.plan == TurnShape::Polyline {
        return Ok(Planned {
            radii_m: vec![0.0; wps.len()],
            notices: Vec::new(),
            live_radius_m: 0.0,
            live_check: None,
        });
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
    let check = RouteCheck {
        speed_mps: speed,
        rudder_share: t.route_check_rudder_share,
    };
    let planned = helm_math::Path::new(wps).map(|p| p.with_turn_radii(&radii));
    let notices = planned.map_or(Vec::new(), |p| {
        (1..wps.len().saturating_sub(1))
            .flat_map(|w| turn_notices(path, &p, w, radii[w], t, &inputs, model, &check))
            .collect()
    });
    Ok(Planned {
        live_radius_m: t.radii_m(&[], 3, &inputs)[1],
        radii_m: radii,
        notices,
        live_check: Some(check),
    })
}

impl crate::Scenario {
    /// The route check of `path`, its turns planned by this scenario: its most
    /// demanding turn and whether the check passes it; none where the turns
    /// are corners.
    pub fn route_check_of(
        &self,
        path: &helm_math::Path,
    ) -> Option<(helm_math::TightestTurn, bool)> {
        let check = self.live_route_check?;
        let limit = self.ship.file.steering_gear.max_angle_deg.to_radians();
        let t = check.tightest(path, &self.control.design_model, limit)?;
        Some((t, check.allows(t.rudder_share)))
    }

    /// The most demanding turn of the scenario's own planned track.
    pub fn tightest_turn(&self) -> Option<helm_math::TightestTurn> {
        let p = helm_math::Path::new(&self.file.guidance.waypoints_m).ok()?;
        self.route_check_of(&p.with_turn_radii(&self.turn_radii_m))
            .map(|(t, _)| t)
    }
}

/// What is to be said of the turn at waypoint `w`: its radius cut to fit, its
/// rudder beyond the route check's.
#[allow(clippy::too_many_arguments)]
fn turn_notices(
    path: &Path,
    p: &helm_math::Path,
    w: usize,
    wanted_m: f64,
    t: &TurnPlan,
    inputs: &TurnInputs,
    model: &helm_math::NomotoModel,
    check: &RouteCheck,
) -> Vec<String> {
    let Some(a) = p.arc(w) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    if a.radius_m < wanted_m - 1e-6 {
        out.push(format!(
            "{}: the turn at WP{} is planned with radius {:.0} m, not {wanted_m:.0} m: its legs are too short (the plan's least radius is {:.0} m)",
            path.display(),
            w + 1,
            a.radius_m,
            t.min_radius_m(inputs)
        ));
    }
    let share = check.share_of(&a, model, inputs.rudder_limit_rad);
    if !check.allows(share) {
        out.push(format!(
            "{}: route check: the turn at WP{} (radius {:.0} m at {:.1} m/s) needs {:.0} % of the rudder limit on the design model as the ship is eased onto it, more than guidance.turns.route_check_rudder_share = {}: the ship is unlikely to be held on its arc",
            path.display(),
            w + 1,
            a.radius_m,
            check.speed_mps,
            100.0 * share,
            check.rudder_share
        ));
    }
    out
}
