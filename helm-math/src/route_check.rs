//! The route check a voyage-planning station makes before a route is sailed:
//! whether each planned turn is one the ship can follow. On the design model
//! T r_dot + r = K delta, a ship eased onto an arc of radius R at speed U over a
//! ramp of a either side of the tangent point (its rate of turn rising from 0 to
//! U / R over 2 a / U seconds) needs, at the end of the ramp,
//! K delta = U / R + T U^2 / (2 a R) = (U / (K R)) (1 + U T / (2 a)) K:
//! the steady turn's rudder times (1 + U T / (2 a)), 1.5 with helm's ramp
//! a = U T. A turn whose radius had to be cut to fit between short legs asks
//! more, and past the rudder limit the ship cannot be held on its arc.

use crate::{Arc, NomotoModel, Path};

impl Arc {
    /// The ramp actually used either side of this arc's tangent points for a
    /// wanted `ramp_m`: at most the tangent distance and half the arc.
    pub fn eased_ramp_m(&self, ramp_m: f64) -> f64 {
        ramp_m
            .min(self.tangent_m)
            .min(0.5 * self.radius_m * self.turn_rad.abs())
            .max(0.0)
    }

    /// The rudder (rad, unsigned) the design model needs at the end of the
    /// ease onto this arc at `speed_mps`, the curvature ramped over `ramp_m`.
    pub fn rudder_demand_rad(&self, speed_mps: f64, model: &NomotoModel, ramp_m: f64) -> f64 {
        let steady = speed_mps / (model.k_per_s * self.radius_m);
        let a = self.eased_ramp_m(ramp_m);
        if a > 0.0 {
            steady * (1.0 + speed_mps * model.t_s / (2.0 * a))
        } else {
            f64::INFINITY
        }
    }
}

/// The most demanding turn of a route.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TightestTurn {
    /// Its waypoint (0-based).
    pub waypoint: usize,
    /// The rudder it needs at its peak over the rudder limit.
    pub rudder_share: f64,
}

impl Path {
    /// The arc that needs the largest share of `rudder_limit_rad` at
    /// `speed_mps` ([`Arc::rudder_demand_rad`], the ramp `ramp_m`); `None`
    /// for a route without arcs.
    pub fn tightest_turn(
        &self,
        speed_mps: f64,
        model: &NomotoModel,
        ramp_m: f64,
        rudder_limit_rad: f64,
    ) -> Option<TightestTurn> {
        (1..self.len.saturating_sub(1))
            .filter_map(|w| {
                let a = self.arc(w)?;
                Some(TightestTurn {
                    waypoint: w,
                    rudder_share: a.rudder_demand_rad(speed_mps, model, ramp_m) / rudder_limit_rad,
                })
            })
            .max_by(|a, b| a.rudder_share.total_cmp(&b.rudder_share))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MODEL: NomotoModel = NomotoModel {
        k_per_s: 0.05,
        t_s: 100.0,
    };

    fn square(leg_m: f64, radius_m: f64) -> Path {
        Path::new(&[[0.0, 0.0], [leg_m, 0.0], [leg_m, leg_m], [0.0, leg_m]])
            .unwrap()
            .with_turn_radii(&[0.0, radius_m, radius_m, 0.0])
    }

    #[test]
    fn a_turn_eased_over_the_ships_own_run_asks_one_and_a_half_times_its_steady_rudder() {
        // U = 5 m/s, R = 2,000 m: steady K delta = U / R, delta = 0.05 rad.
        let p = square(20_000.0, 2_000.0);
        let a = p.arc(1).unwrap();
        let d = a.rudder_demand_rad(5.0, &MODEL, 5.0 * MODEL.t_s);
        assert!((d - 1.5 * 0.05).abs() < 1e-12, "{d}");
    }

    #[test]
    fn a_radius_cut_between_short_legs_makes_the_turn_tighter_and_is_named() {
        // Legs of 2 km leave room for R = 1,000 m at a right angle, not 2,000 m.
        let roomy = square(20_000.0, 2_000.0).tightest_turn(5.0, &MODEL, 500.0, 0.6);
        let cut = square(2_000.0, 2_000.0).tightest_turn(5.0, &MODEL, 500.0, 0.6);
        let (roomy, cut) = (roomy.unwrap(), cut.unwrap());
        assert!((roomy.rudder_share - 0.075 / 0.6).abs() < 1e-12);
        assert!((cut.rudder_share - 2.0 * roomy.rudder_share).abs() < 1e-9);
        assert!([1, 2].contains(&cut.waypoint));
    }

    #[test]
    fn a_ramp_cut_to_a_short_arc_asks_more_and_corners_ask_nothing() {
        // A 10 deg turn of 2,000 m: the arc is 349 m long, so the ramp is 175 m.
        let p = Path::new(&[[0.0, 0.0], [10_000.0, 0.0], [20_000.0, 1_763.0]])
            .unwrap()
            .with_turn_radii(&[0.0, 2_000.0, 0.0]);
        let a = p.arc(1).unwrap();
        assert!(a.eased_ramp_m(500.0) < 176.0);
        assert!(a.rudder_demand_rad(5.0, &MODEL, 500.0) > 0.05 * 2.0);
        let corners = Path::new(&[[0.0, 0.0], [1_000.0, 0.0], [1_000.0, 1_000.0]]).unwrap();
        assert_eq!(corners.tightest_turn(5.0, &MODEL, 500.0, 0.6), None);
    }
}
