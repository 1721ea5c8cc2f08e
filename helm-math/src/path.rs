//! Waypoint path, path errors and segment switching (docs/design/controller.md,
//! section 1).

use serde::{Deserialize, Serialize};

use crate::wrap_pi;

/// Most waypoints a path can hold (fixed so a path is `Copy` and heap-free).
pub const MAX_WAYPOINTS: usize = 32;

/// When to move from segment i -> i+1 to the next one.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "rule", rename_all = "kebab-case", deny_unknown_fields)]
pub enum SwitchRule {
    /// Switch when the along-track distance left on the segment falls below
    /// `switch_distance_m` (0 = at the segment end); works when a circle is missed.
    AlongTrack {
        /// Distance before the segment end at which to switch (m).
        switch_distance_m: f64,
    },
    /// Switch when the ship enters a circle of `radius_m` around the next waypoint.
    Circle {
        /// Circle of acceptance radius (m).
        radius_m: f64,
    },
}

/// A polyline of waypoints in the earth frame (x North, y East), in metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Path {
    pub(crate) points: [[f64; 2]; MAX_WAYPOINTS],
    pub(crate) len: usize,
    /// The radius of the turn planned at each interior waypoint (m); 0: none, the
    /// polyline's corner (see `arc.rs`).
    pub(crate) radii: [f64; MAX_WAYPOINTS],
    /// Each leg's direction, its sine and cosine and its length, computed once:
    /// every controller and every metric asks for them at every step, and a
    /// value computed once is the same to the bit as one computed each time.
    legs: [Leg; MAX_WAYPOINTS],
    /// The arc planned at each waypoint, computed once its radius is known.
    pub(crate) arcs: [Option<crate::Arc>; MAX_WAYPOINTS],
}

/// One leg's constants.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Leg {
    direction_rad: f64,
    sin: f64,
    cos: f64,
    length_m: f64,
}

impl Leg {
    fn between([x0, y0]: [f64; 2], [x1, y1]: [f64; 2]) -> Leg {
        let direction_rad = (y1 - y0).atan2(x1 - x0);
        let (sin, cos) = direction_rad.sin_cos();
        Leg {
            direction_rad,
            sin,
            cos,
            length_m: (x1 - x0).hypot(y1 - y0),
        }
    }
}

/// The ship's errors relative to one segment.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, schemars::JsonSchema)]
pub struct PathErrors {
    /// Segment index (0 = from waypoint 0 to waypoint 1).
    pub segment: usize,
    /// Segment direction phi_i (rad, clockwise from North).
    pub direction_rad: f64,
    /// Along-track distance from the segment start (m).
    pub along_m: f64,
    /// Cross-track error e_y, positive with the ship to starboard of the path (m).
    pub cross_m: f64,
    /// Heading error e_psi = wrap(psi - phi_i) (rad).
    pub heading_error_rad: f64,
    /// Segment length (m).
    pub segment_length_m: f64,
}

/// Why a path could not be built.
#[derive(Debug, Clone, PartialEq)]
pub enum PathError {
    /// Fewer than two or more than [`MAX_WAYPOINTS`] waypoints.
    Count(usize),
    /// Two consecutive waypoints coincide (index of the second).
    ZeroLength(usize),
    /// A coordinate is not finite (index).
    NotFinite(usize),
}

impl std::fmt::Display for PathError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PathError::Count(n) => write!(f, "{n} waypoints: expected 2 to {MAX_WAYPOINTS}"),
            PathError::ZeroLength(i) => write!(f, "waypoint {i} coincides with waypoint {}", i - 1),
            PathError::NotFinite(i) => write!(f, "waypoint {i} is not finite"),
        }
    }
}

impl Path {
    /// Builds a path from `waypoints` ([north, east] in metres).
    pub fn new(waypoints: &[[f64; 2]]) -> Result<Path, PathError> {
        if waypoints.len() < 2 || waypoints.len() > MAX_WAYPOINTS {
            return Err(PathError::Count(waypoints.len()));
        }
        let mut points = [[0.0; 2]; MAX_WAYPOINTS];
        for (i, p) in waypoints.iter().enumerate() {
            if !(p[0].is_finite() && p[1].is_finite()) {
                return Err(PathError::NotFinite(i));
            }
            if i > 0 && (p[0] - points[i - 1][0]).hypot(p[1] - points[i - 1][1]) == 0.0 {
                return Err(PathError::ZeroLength(i));
            }
            points[i] = *p;
        }
        let mut legs = [Leg::default(); MAX_WAYPOINTS];
        for (i, leg) in legs.iter_mut().enumerate().take(waypoints.len() - 1) {
            *leg = Leg::between(points[i], points[i + 1]);
        }
        Ok(Path {
            points,
            len: waypoints.len(),
            radii: [0.0; MAX_WAYPOINTS],
            legs,
            arcs: [None; MAX_WAYPOINTS],
        })
    }

    /// Number of segments.
    pub fn segments(&self) -> usize {
        self.len - 1
    }

    /// The waypoints, first to last.
    pub fn waypoints(&self) -> &[[f64; 2]] {
        &self.points[..self.len]
    }

    /// Waypoint `i`.
    pub fn waypoint(&self, i: usize) -> [f64; 2] {
        self.points[i.min(self.len - 1)]
    }

    /// Length of the shortest segment (m).
    pub fn shortest_segment_m(&self) -> f64 {
        (0..self.segments())
            .map(|i| {
                self.errors(i, self.points[i][0], self.points[i][1], 0.0)
                    .segment_length_m
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// Errors of a ship at (x, y) with heading `psi_rad` relative to `segment`
    /// (clamped to the last one, which continues past the last waypoint).
    pub fn errors(&self, segment: usize, x_m: f64, y_m: f64, psi_rad: f64) -> PathErrors {
        let i = segment.min(self.segments() - 1);
        let [x0, y0] = self.points[i];
        let Leg {
            direction_rad: phi,
            sin: s,
            cos: c,
            length_m,
        } = self.legs[i];
        let (dx, dy) = (x_m - x0, y_m - y0);
        PathErrors {
            segment: i,
            direction_rad: phi,
            along_m: c * dx + s * dy,
            cross_m: -s * dx + c * dy,
            heading_error_rad: wrap_pi(psi_rad - phi),
            segment_length_m: length_m,
        }
    }

    /// Distance from (x, y) to the nearest point of the polyline (m).
    pub fn distance_m(&self, x_m: f64, y_m: f64) -> f64 {
        (0..self.segments())
            .map(|i| {
                let [x0, y0] = self.points[i];
                let [x1, y1] = self.points[i + 1];
                let (dx, dy) = (x1 - x0, y1 - y0);
                let f = (((x_m - x0) * dx + (y_m - y0) * dy) / (dx * dx + dy * dy)).clamp(0.0, 1.0);
                (x_m - x0 - f * dx).hypot(y_m - y0 - f * dy)
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// The segment to steer on, given the current one: moves on (possibly over
    /// several segments at once) while `rule` says the current one is done. The last
    /// segment is never left.
    pub fn advance(&self, segment: usize, rule: SwitchRule, x_m: f64, y_m: f64) -> usize {
        let mut i = segment.min(self.segments() - 1);
        while i + 1 < self.segments() {
            let e = self.errors(i, x_m, y_m, 0.0);
            let done = match rule {
                SwitchRule::AlongTrack { switch_distance_m } => {
                    e.segment_length_m - e.along_m < switch_distance_m.max(0.0)
                        || e.along_m >= e.segment_length_m
                }
                SwitchRule::Circle { radius_m } => {
                    let [xn, yn] = self.points[i + 1];
                    (xn - x_m).hypot(yn - y_m) <= radius_m
                }
            };
            if !done {
                break;
            }
            i += 1;
        }
        i
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper() -> Path {
        Path::new(&[
            [0.0, 0.0],
            [1500.0, 500.0],
            [3000.0, 2000.0],
            [6000.0, 2000.0],
        ])
        .unwrap_or_else(|e| panic!("{e}"))
    }

    #[test]
    fn cross_track_is_positive_to_starboard() {
        let p = Path::new(&[[0.0, 0.0], [1000.0, 0.0]]).unwrap_or_else(|e| panic!("{e}"));
        let e = p.errors(0, 100.0, 20.0, 0.1);
        assert_eq!(e.along_m, 100.0);
        assert_eq!(e.cross_m, 20.0);
        assert!((e.heading_error_rad - 0.1).abs() < 1e-15);
    }

    #[test]
    fn paper_start_is_right_of_the_first_segment() {
        let e = paper().errors(0, 600.0, 500.0, 30f64.to_radians());
        assert!((e.cross_m - 284.6).abs() < 0.1, "{}", e.cross_m);
        assert!((e.heading_error_rad.to_degrees() - 11.57).abs() < 0.01);
    }

    #[test]
    fn along_track_switching() {
        let p = paper();
        let rule = SwitchRule::AlongTrack {
            switch_distance_m: 100.0,
        };
        assert_eq!(p.advance(0, rule, 1000.0, 330.0), 0);
        assert_eq!(p.advance(0, rule, 1450.0, 490.0), 1);
        // Far past everything: stays on the last segment, never beyond.
        assert_eq!(p.advance(0, rule, 9000.0, 2000.0), 2);
    }

    #[test]
    fn circle_switching() {
        let p = paper();
        let rule = SwitchRule::Circle { radius_m: 200.0 };
        assert_eq!(p.advance(0, rule, 1300.0, 400.0), 0);
        assert_eq!(p.advance(0, rule, 1400.0, 450.0), 1);
    }

    #[test]
    fn distance_to_the_polyline() {
        let p = paper();
        assert!((p.distance_m(600.0, 500.0) - 284.6).abs() < 0.1);
        assert_eq!(p.distance_m(3000.0, 2000.0), 0.0);
        // Beyond the last waypoint the distance is to the end point.
        assert_eq!(p.distance_m(6100.0, 2000.0), 100.0);
    }

    #[test]
    fn bad_paths_are_refused() {
        assert_eq!(Path::new(&[[0.0, 0.0]]), Err(PathError::Count(1)));
        assert_eq!(
            Path::new(&[[0.0, 0.0], [0.0, 0.0]]),
            Err(PathError::ZeroLength(1))
        );
    }
}
