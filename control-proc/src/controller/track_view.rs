//! What the track-control system needs to know of the track where the ship is:
//! how far off it, how far off its course, how long to the next wheel-over
//! point and to the end of the route; and where a ship that sailed off it in
//! another mode takes it up again.

use helm_math::SwitchRule;

use super::{Controller, ControllerKind};
use crate::helm;

/// The track as the pilot sees it from one pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackView {
    /// Cross-track error to the planned track, arcs included (m).
    pub cross_m: f64,
    /// Heading less the track's course there (rad, wrapped).
    pub course_difference_rad: f64,
    /// Time to the next wheel-over point (s; at most 0 while a turn is under
    /// way: from the wheel-over point to as far past the waypoint); `None` with
    /// no turn ahead.
    pub to_wheel_over_s: Option<f64>,
    /// Time to the last waypoint along the route (s).
    pub to_end_s: f64,
    /// The last waypoint is passed.
    pub end_reached: bool,
}

/// The least speed over ground times ahead are computed for (m/s).
const MAKING_WAY_MPS: f64 = 0.1;

impl Controller {
    /// The distance before waypoint `j` at which the turn there begins (m): the
    /// arc's tangent point where one is planned, else where this controller
    /// changes leg (helm's wheel-over point, the switching rule's distance).
    pub fn wheel_over_distance_m(&self, j: usize, speed_mps: f64) -> f64 {
        if j == 0 || j >= self.path.segments() {
            return 0.0;
        }
        if let Some(a) = self.path.arc(j) {
            return a.tangent_m;
        }
        if self.kind == ControllerKind::Helm {
            let c = &self.config;
            return helm::wheel_over_m(&self.path, j - 1, speed_mps, &c.design_model, &c.helm);
        }
        match self.switching {
            SwitchRule::AlongTrack { switch_distance_m } => switch_distance_m.max(0.0),
            SwitchRule::Circle { radius_m } => radius_m.max(0.0),
        }
    }

    /// The view from (x, y, psi) at `speed_mps`, steering leg `segment`.
    pub fn track_view(&self, segment: usize, pose: (f64, f64, f64), speed_mps: f64) -> TrackView {
        let (x, y, psi) = pose;
        let p = &self.path;
        let n = p.segments();
        let i = segment.min(n - 1);
        let t = p.track_errors(i, x, y, psi);
        let e = t.errors;
        // Below a crawl no time ahead means anything; a floor keeps it finite.
        let time = |d: f64| d / speed_mps.max(MAKING_WAY_MPS);
        let ahead_m = (i + 1 < n)
            .then(|| e.segment_length_m - self.wheel_over_distance_m(i + 1, speed_mps) - e.along_m);
        let behind_m = (i >= 1).then(|| self.wheel_over_distance_m(i, speed_mps) - e.along_m);
        let to_wheel_over_s = match (behind_m, ahead_m) {
            // Still in the turn at the leg's start: as far past the waypoint as
            // it began before it.
            (Some(b), _) if b > 0.0 => Some(-time(b)),
            (_, a) => a.map(time),
        };
        let rest: f64 = (i + 1..n)
            .map(|k| p.errors(k, 0.0, 0.0, 0.0).segment_length_m)
            .sum();
        let left_m = (e.segment_length_m - e.along_m).max(0.0) + rest;
        TrackView {
            cross_m: e.cross_m,
            course_difference_rad: e.heading_error_rad,
            to_wheel_over_s,
            to_end_s: time(left_m),
            end_reached: i + 1 == n && e.along_m >= e.segment_length_m,
        }
    }

    /// The leg a ship at (x, y) takes the track up again on: the nearest one
    /// from the leg it left onwards (a route is not sailed backwards).
    pub fn rejoin_segment(&self, x_m: f64, y_m: f64) -> usize {
        let p = &self.path;
        let from = self.state.segment.min(p.segments() - 1);
        let off = |k: usize| {
            let e = p.errors(k, x_m, y_m, 0.0);
            let along = e.along_m.clamp(0.0, e.segment_length_m);
            (e.along_m - along).hypot(e.cross_m)
        };
        (from..p.segments()).fold(from, |best, k| if off(k) < off(best) { k } else { best })
    }

    /// The same controller on another track (a route the operator accepted),
    /// from its start: the learnt adaptive gain kept, everything the old track
    /// meant (leg, integral, previous sample) left behind.
    pub fn with_path(&self, path: helm_math::Path) -> Controller {
        let mut c = Controller::new(
            self.kind,
            self.config,
            path,
            self.switching,
            self.rudder_limit_rad,
            self.ship,
        );
        c.state.h_hat = self.state.h_hat;
        c
    }

    /// Takes the track up again at (x, y) after steering in another mode: the
    /// nearest leg, the integral emptied (it stood for a drift across the track
    /// it was steering, not this one), no previous sample to difference against.
    pub fn rejoin(&mut self, x_m: f64, y_m: f64) {
        self.state.segment = self.rejoin_segment(x_m, y_m);
        self.state.integral_m = 0.0;
        self.state.has_previous = false;
    }
}
