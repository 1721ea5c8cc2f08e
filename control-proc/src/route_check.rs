//! The route check applied to a route before it is steered: the rudder each
//! planned arc needs at the end of helm's ease onto it, on the design model at
//! the planned speed (`helm_math::route_check`), against the share of the
//! rudder limit the scenario allows (`guidance.turns.route_check_rudder_share`).

use helm_math::{Arc, NomotoModel, Path, TightestTurn};
use serde::{Deserialize, Serialize};

use crate::helm;

/// The speed turns are planned for and the largest share of the rudder limit a
/// turn may need.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RouteCheck {
    /// Planned speed (m/s).
    pub speed_mps: f64,
    /// The largest share of the rudder limit (0-1].
    pub rudder_share: f64,
}

impl RouteCheck {
    /// Whether a turn that needs `share` of the rudder limit passes.
    pub fn allows(&self, share: f64) -> bool {
        share <= self.rudder_share
    }

    /// The share of `rudder_limit_rad` arc `a` needs.
    pub fn share_of(&self, a: &Arc, model: &NomotoModel, rudder_limit_rad: f64) -> f64 {
        let ramp = helm::ramp_m(self.speed_mps, model);
        a.rudder_demand_rad(self.speed_mps, model, ramp) / rudder_limit_rad
    }

    /// The most demanding turn of `p`, if it has arcs.
    pub fn tightest(
        &self,
        p: &Path,
        model: &NomotoModel,
        rudder_limit_rad: f64,
    ) -> Option<TightestTurn> {
        let ramp = helm::ramp_m(self.speed_mps, model);
        p.tightest_turn(self.speed_mps, model, ramp, rudder_limit_rad)
    }

    /// The most demanding turn of `p` if it needs more than the check allows.
    pub fn failing(
        &self,
        p: &Path,
        model: &NomotoModel,
        rudder_limit_rad: f64,
    ) -> Option<TightestTurn> {
        self.tightest(p, model, rudder_limit_rad)
            .filter(|t| !self.allows(t.rudder_share))
    }
}
