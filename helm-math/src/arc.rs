//! Turns planned as arcs (docs/design/controller.md, section 9): at an interior
//! waypoint with turn angle theta, an arc of radius R tangent to both legs, its
//! tangent points d = R tan(|theta| / 2) before and after the waypoint, its centre
//! R from either tangent point on the side the ship turns to. The planned track
//! is then the legs shortened by those d, joined by the arcs: what a track-control
//! system plans for a radius turn, and what its deviation is measured against.
//!
//! On an arc with centre C, the ship at distance rho from C at bearing beta from
//! it: the track's direction is beta + sign(theta) pi / 2, its cross-track error
//! (positive to starboard, as on a leg) sign(theta) (R - rho), and its curvature
//! sign(theta) / R, so the course along it turns at U / R.

use crate::{wrap_pi, Path, PathErrors};

/// The arc planned at one waypoint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arc {
    /// Centre [north, east] (m).
    pub centre_m: [f64; 2],
    /// Radius (m), after fitting it between the legs.
    pub radius_m: f64,
    /// Turn angle, positive to starboard (rad).
    pub turn_rad: f64,
    /// Distance from the waypoint to each tangent point (m).
    pub tangent_m: f64,
    /// Direction of the leg in (rad).
    pub direction_in_rad: f64,
}

impl Arc {
    /// The bearing from the centre to the first tangent point (rad): the leg in's
    /// direction less sign(theta) pi / 2. The arc sweeps |theta| from it, towards
    /// the side of the turn.
    pub fn start_bearing_rad(&self) -> f64 {
        self.direction_in_rad - self.turn_rad.signum() * std::f64::consts::FRAC_PI_2
    }
}

/// The errors to the planned track (a leg or an arc) and its curvature.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackErrors {
    /// The errors, with `direction_rad`, `cross_m` and `heading_error_rad` those
    /// to the arc where the ship is on one; `segment`, `along_m` and
    /// `segment_length_m` always those of the leg.
    pub errors: PathErrors,
    /// Signed curvature of the track where the ship is (1/m, positive turning to
    /// starboard; 0 on a leg).
    pub curvature_per_m: f64,
    /// The waypoint of the arc the ship is on, if it is on one.
    pub arc_at: Option<usize>,
}

/// Turns smaller than this have no arc: the legs are one line (rad).
const STRAIGHT_RAD: f64 = 1e-6;

impl Path {
    /// This path with a turn of radius `radii_m[i]` planned at each interior
    /// waypoint i (entries 0 and last, zero and non-finite ones: no arc). A radius
    /// whose tangent points would not fit within half of each adjacent leg is
    /// reduced until they do, so that consecutive arcs never overlap.
    pub fn with_turn_radii(mut self, radii_m: &[f64]) -> Path {
        self.arcs = [None; crate::path::MAX_WAYPOINTS];
        for i in 1..self.len - 1 {
            let r = radii_m.get(i).copied().unwrap_or(0.0);
            self.radii[i] = 0.0;
            let turn = self.turn_rad(i).abs();
            if !(r.is_finite() && r > 0.0) || turn < STRAIGHT_RAD {
                continue;
            }
            let room = 0.5 * self.leg_length_m(i - 1).min(self.leg_length_m(i));
            let half = (0.5 * turn).tan();
            self.radii[i] = r.min(room / half);
        }
        for i in 1..self.len - 1 {
            self.arcs[i] = self.planned_arc(i);
        }
        self
    }

    /// Whether any turn is planned as an arc.
    pub fn has_arcs(&self) -> bool {
        self.radii.iter().any(|r| *r > 0.0)
    }

    fn leg_length_m(&self, i: usize) -> f64 {
        self.errors(i, 0.0, 0.0, 0.0).segment_length_m
    }

    /// The turn angle at interior waypoint `i`, positive to starboard (rad).
    pub fn turn_rad(&self, i: usize) -> f64 {
        if i == 0 || i + 1 >= self.len {
            return 0.0;
        }
        let a = self.errors(i - 1, 0.0, 0.0, 0.0).direction_rad;
        let b = self.errors(i, 0.0, 0.0, 0.0).direction_rad;
        wrap_pi(b - a)
    }

    /// The arc planned at waypoint `i`, if there is one.
    pub fn arc(&self, i: usize) -> Option<Arc> {
        self.arcs.get(i).copied().flatten()
    }

    fn planned_arc(&self, i: usize) -> Option<Arc> {
        let radius_m = *self.radii.get(i).filter(|r| **r > 0.0)?;
        let turn_rad = self.turn_rad(i);
        let phi = self.errors(i - 1, 0.0, 0.0, 0.0).direction_rad;
        let tangent_m = radius_m * (0.5 * turn_rad.abs()).tan();
        let [x, y] = self.points[i];
        let (s, c) = phi.sin_cos();
        let side = turn_rad.signum();
        // From the tangent point on the leg in, R along the normal to the turn's side.
        let (tx, ty) = (x - tangent_m * c, y - tangent_m * s);
        Some(Arc {
            centre_m: [tx - side * radius_m * s, ty + side * radius_m * c],
            radius_m,
            turn_rad,
            tangent_m,
            direction_in_rad: phi,
        })
    }

    /// The errors of a ship steering leg `segment` to the planned track: to the
    /// arc at the leg's end once past its first tangent point, to the arc at its
    /// start before the last one, to the leg between.
    pub fn track_errors(&self, segment: usize, x_m: f64, y_m: f64, psi_rad: f64) -> TrackErrors {
        let e = self.errors(segment, x_m, y_m, psi_rad);
        let i = e.segment;
        let on = |w: usize| self.arc(w).map(|a| (w, a));
        let arc = match (on(i), on(i + 1)) {
            (_, Some((w, a))) if e.along_m > e.segment_length_m - a.tangent_m => Some((w, a)),
            (Some((w, a)), _) if e.along_m < a.tangent_m => Some((w, a)),
            _ => None,
        };
        let Some((w, a)) = arc else {
            return TrackErrors {
                errors: e,
                curvature_per_m: 0.0,
                arc_at: None,
            };
        };
        let (dx, dy) = (x_m - a.centre_m[0], y_m - a.centre_m[1]);
        let side = a.turn_rad.signum();
        let direction = wrap_pi(dy.atan2(dx) + side * std::f64::consts::FRAC_PI_2);
        TrackErrors {
            errors: PathErrors {
                direction_rad: direction,
                cross_m: side * (a.radius_m - dx.hypot(dy)),
                heading_error_rad: wrap_pi(psi_rad - direction),
                ..e
            },
            curvature_per_m: side / a.radius_m,
            arc_at: Some(w),
        }
    }

    /// The track to steer along as a ship can turn onto it: [`Path::track_errors`]
    /// with the direction and curvature of the arcs eased in and out. A ship
    /// cannot change its rate of turn at once, so instead of stepping from 0 to
    /// 1 / R at a tangent point the curvature ramps linearly over `ramp_m` either
    /// side of it (a transition curve, as a clothoid is). The ramp turns the
    /// track through the same angle as the step, so past the ramp the direction is
    /// the arc's own; within it the eased track lies at most `ramp_m^2 / (6 R)`
    /// inside the arc. `ramp_m` is cut to the tangent distance and half the arc.
    pub fn eased_errors(
        &self,
        segment: usize,
        (x_m, y_m, psi_rad): (f64, f64, f64),
        ramp_m: f64,
    ) -> TrackErrors {
        let mut t = self.track_errors(segment, x_m, y_m, psi_rad);
        let e = t.errors;
        let i = e.segment;
        // Distance along the track from the arc's first tangent point (u), for the
        // arc at the end of this leg or at its start, whichever is near.
        let near = |w: usize, a: &Arc, ramp: f64| {
            let len = a.radius_m * a.turn_rad.abs();
            let u = if t.arc_at == Some(w) {
                let start = a.start_bearing_rad();
                let (dx, dy) = (x_m - a.centre_m[0], y_m - a.centre_m[1]);
                (a.turn_rad.signum() * wrap_pi(dy.atan2(dx) - start) * a.radius_m).clamp(0.0, len)
            } else if w == i + 1 {
                e.along_m - (e.segment_length_m - a.tangent_m)
            } else {
                len + e.along_m - a.tangent_m
            };
            (u > -ramp && u < len + ramp).then_some((u, len))
        };
        let pick = [i + 1, i].into_iter().find_map(|w| {
            let a = self.arc(w)?;
            let ramp = a.eased_ramp_m(ramp_m);
            near(w, &a, ramp).map(|(u, len)| (a, u, len, ramp))
        });
        let Some((a, u, len, ramp)) = pick else {
            return t;
        };
        // The integral of the ramp clamp((u + l) / 2l, 0, 1) from far before.
        let f = |u: f64| {
            if ramp <= 0.0 {
                u.max(0.0)
            } else if u <= -ramp {
                0.0
            } else if u >= ramp {
                u
            } else {
                (u + ramp).powi(2) / (4.0 * ramp)
            }
        };
        let df = |u: f64| {
            if ramp <= 0.0 {
                f64::from(u > 0.0)
            } else {
                ((u + ramp) / (2.0 * ramp)).clamp(0.0, 1.0)
            }
        };
        let side = a.turn_rad.signum();
        let direction = wrap_pi(a.direction_in_rad + side * (f(u) - f(u - len)) / a.radius_m);
        t.errors.direction_rad = direction;
        t.errors.heading_error_rad = wrap_pi(psi_rad - direction);
        t.curvature_per_m = side * (df(u) - df(u - len)) / a.radius_m;
        t
    }

    /// Whether (x, y) is past the middle of the arc at the end of leg `segment`
    /// (the line through the waypoint and the arc's centre): where a ship
    /// following the arcs moves on to the next leg. False where that waypoint has
    /// no arc.
    pub fn past_arc_middle(&self, segment: usize, x_m: f64, y_m: f64) -> bool {
        let w = segment + 1;
        if self.arc(w).is_none() {
            return false;
        }
        let a = self.errors(segment, 0.0, 0.0, 0.0).direction_rad;
        let b = self.errors(w, 0.0, 0.0, 0.0).direction_rad;
        let [px, py] = self.points[w];
        (x_m - px) * (a.cos() + b.cos()) + (y_m - py) * (a.sin() + b.sin()) >= 0.0
    }

    /// Distance from (x, y) to the planned track (m): the polyline's
    /// [`Path::distance_m`] where no turn has an arc; else the nearest of the
    /// shortened legs and the arcs.
    pub fn track_distance_m(&self, x_m: f64, y_m: f64) -> f64 {
        if !self.has_arcs() {
            return self.distance_m(x_m, y_m);
        }
        let cut = |w: usize| self.arc(w).map_or(0.0, |a| a.tangent_m);
        let legs = (0..self.segments()).map(|i| {
            let e = self.errors(i, x_m, y_m, 0.0);
            // Two arcs that each take half of this leg meet in its middle; rounding
            // can put one end a hair past the other.
            let (lo, hi) = (cut(i), e.segment_length_m - cut(i + 1));
            let along = e.along_m.clamp(lo, hi.max(lo));
            (e.along_m - along).hypot(e.cross_m)
        });
        let arcs = (1..self.len - 1).filter_map(|w| self.arc(w)).map(|a| {
            let (dx, dy) = (x_m - a.centre_m[0], y_m - a.centre_m[1]);
            if Self::within_arc(&a, dx, dy) {
                (dx.hypot(dy) - a.radius_m).abs()
            } else {
                f64::INFINITY
            }
        });
        legs.chain(arcs).fold(f64::INFINITY, f64::min)
    }

    /// Whether the bearing (dx, dy) from an arc's centre lies within its sweep;
    /// outside it the nearest point of the arc is an end, which the legs' nearest
    /// points already cover.
    fn within_arc(a: &Arc, dx: f64, dy: f64) -> bool {
        let swept = a.turn_rad.signum() * wrap_pi(dy.atan2(dx) - a.start_bearing_rad());
        (0.0..=a.turn_rad.abs()).contains(&swept)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// North 1 km, then a 90 deg turn to starboard onto an East-going leg.
    fn corner(radius_m: f64) -> Path {
        Path::new(&[[0.0, 0.0], [1000.0, 0.0], [1000.0, 1000.0]])
            .unwrap_or_else(|e| panic!("{e}"))
            .with_turn_radii(&[0.0, radius_m, 0.0])
    }

    #[test]
    fn the_arc_is_tangent_to_both_legs() {
        let a = corner(200.0).arc(1).unwrap_or_else(|| panic!("no arc"));
        assert!((a.tangent_m - 200.0).abs() < 1e-9);
        assert!((a.centre_m[0] - 800.0).abs() < 1e-9 && (a.centre_m[1] - 200.0).abs() < 1e-9);
        assert!((a.turn_rad - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    }

    #[test]
    fn errors_on_the_arc_follow_its_tangent() {
        let p = corner(200.0);
        let h = std::f64::consts::FRAC_1_SQRT_2 * 200.0;
        // The arc's middle, and 10 m outside it (to port of a starboard turn).
        let mid = p.track_errors(0, 800.0 + h, 200.0 - h, 0.0);
        assert_eq!(mid.arc_at, Some(1));
        assert!(mid.errors.cross_m.abs() < 1e-9);
        assert!((mid.errors.direction_rad - std::f64::consts::FRAC_PI_4).abs() < 1e-12);
        assert!((mid.curvature_per_m - 1.0 / 200.0).abs() < 1e-15);
        let out = p.track_errors(0, 800.0 + h * 1.05, 200.0 - h * 1.05, 0.0);
        assert!(
            (out.errors.cross_m + 10.0).abs() < 1e-9,
            "{}",
            out.errors.cross_m
        );
        // On the leg before the tangent point: the leg's own errors.
        let leg = p.track_errors(0, 500.0, 20.0, 0.1);
        assert_eq!(
            (leg.arc_at, leg.errors),
            (None, p.errors(0, 500.0, 20.0, 0.1))
        );
        // The next leg, before its first tangent point: still the arc.
        assert_eq!(p.track_errors(1, 990.0, 150.0, 0.0).arc_at, Some(1));
    }

    #[test]
    fn a_port_turn_mirrors_the_signs() {
        let p = Path::new(&[[0.0, 0.0], [1000.0, 0.0], [1000.0, -1000.0]])
            .unwrap_or_else(|e| panic!("{e}"))
            .with_turn_radii(&[0.0, 200.0, 0.0]);
        let a = p.arc(1).unwrap_or_else(|| panic!("no arc"));
        assert!((a.centre_m[1] + 200.0).abs() < 1e-9);
        let h = std::f64::consts::FRAC_1_SQRT_2 * 210.0;
        // 10 m outside a port turn is to starboard.
        let out = p.track_errors(0, 800.0 + h, -200.0 + h, 0.0);
        assert!(
            (out.errors.cross_m - 10.0).abs() < 1e-9,
            "{}",
            out.errors.cross_m
        );
        assert!(out.curvature_per_m < 0.0);
    }

    #[test]
    fn the_leg_changes_at_the_arcs_middle() {
        let p = corner(200.0);
        assert!(!p.past_arc_middle(0, 930.0, 50.0));
        assert!(p.past_arc_middle(0, 960.0, 70.0));
        assert!(!Path::new(&[[0.0, 0.0], [1000.0, 0.0], [1000.0, 1000.0]])
            .unwrap_or_else(|e| panic!("{e}"))
            .past_arc_middle(0, 2000.0, 2000.0));
    }

    #[test]
    fn distance_to_the_track_cuts_the_corner() {
        let p = corner(200.0);
        let h = std::f64::consts::FRAC_1_SQRT_2 * 200.0;
        assert!(p.track_distance_m(800.0 + h, 200.0 - h) < 1e-9);
        // The corner itself is (200 sqrt 2 - 200) m outside the arc.
        assert!((p.track_distance_m(1000.0, 0.0) - 82.842_712).abs() < 1e-6);
        assert!((p.track_distance_m(400.0, -30.0) - 30.0).abs() < 1e-9);
        // Without arcs, exactly the polyline's distance.
        let plain = corner(0.0);
        for (x, y) in [
            (1000.0, 0.0),
            (400.0, -30.0),
            (1200.0, 1300.0),
            (900.0, 100.0),
        ] {
            assert_eq!(plain.track_distance_m(x, y), plain.distance_m(x, y));
        }
    }

    #[test]
    fn two_arcs_that_meet_in_the_middle_of_a_leg_are_measured() {
        // Zig-zags whose turns are given far more radius than fits: both arcs take
        // half of the middle leg and meet there, where rounding once put one end
        // past the other.
        for k in 1..40 {
            let turn = (4.0 * k as f64).to_radians();
            let leg = 700.0 + 37.0 * k as f64;
            let (s, c) = turn.sin_cos();
            let b = [leg, 0.0];
            let cc = [leg + leg * c, leg * s];
            let d = [cc[0] + leg, cc[1]];
            let p = Path::new(&[[0.0, 0.0], b, cc, d])
                .unwrap_or_else(|e| panic!("{e}"))
                .with_turn_radii(&[0.0, 1e6, 1e6, 0.0]);
            for f in 0..=20 {
                let t = f as f64 / 20.0;
                let (x, y) = (b[0] + t * (cc[0] - b[0]), b[1] + t * (cc[1] - b[1]));
                assert!(p.track_distance_m(x, y).is_finite(), "turn {k}: ({x}, {y})");
            }
        }
    }

    #[test]
    fn a_radius_too_large_for_its_legs_is_reduced() {
        // Half the shorter leg is 500 m: tan(45 deg) R <= 500.
        let a = corner(5000.0).arc(1).unwrap_or_else(|| panic!("no arc"));
        assert!((a.radius_m - 500.0).abs() < 1e-9 && (a.tangent_m - 500.0).abs() < 1e-9);
        assert!(!corner(0.0).has_arcs() && corner(1.0).has_arcs());
    }
}
