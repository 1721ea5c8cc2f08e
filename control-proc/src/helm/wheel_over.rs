//! The wheel-over point of a turn not planned as an arc: where the design
//! model's own turn at `turn_rudder_deg` ends on the next leg.
//!
//! Computing it integrates the model's turn, a few hundred sines and
//! exponentials, and helm asks at every step within a turn's run whether the
//! ship has reached it. The integration's advance and transfer are sums of
//! terms each proportional to the speed, so the distance at any speed is the
//! speed times the distance at 1 m/s, up to rounding. [`WheelOvers`] keeps
//! that unit distance per turn with a bound on the rounding, and the question
//! is answered from it whenever the ship is clearly before or past the point;
//! only within the bound (once a turn, at the crossing) is the exact distance
//! computed. The answer is therefore always the exact computation's, to the
//! bit, at a fraction of its cost.

use helm_math::{wrap_pi, NomotoModel, Path, MAX_WAYPOINTS};

use super::HelmConfig;

/// The time step of the turn's integration (s): a numerical choice, not a
/// property of the ship (a VLCC turns over minutes).
const TURN_STEP_S: f64 = 1.0;

/// Advance and transfer (m) of the design model T r_dot + r = K delta turning
/// through `turn_rad` at `speed_mps` from straight running, the rudder put to
/// `rudder_rad` at once: the heading is psi(t) = K delta (t - T (1 - e^(-t/T))),
/// and the track its integral (steps of `TURN_STEP_S`, midpoint heading).
pub fn advance_transfer(
    speed_mps: f64,
    model: &NomotoModel,
    rudder_rad: f64,
    turn_rad: f64,
) -> (f64, f64) {
    let rate = model.k_per_s * rudder_rad.abs();
    let psi = |t: f64| rate * (t - model.t_s * (1.0 - (-t / model.t_s).exp()));
    let (mut x, mut y, mut t) = (0.0, 0.0, 0.0);
    // psi(t) >= rate (t - T): the turn is over by turn / rate + T at the latest.
    let end_s = turn_rad / rate + model.t_s + TURN_STEP_S;
    while psi(t) < turn_rad && t < end_s {
        let (s, c) = psi(t + 0.5 * TURN_STEP_S).sin_cos();
        x += speed_mps * TURN_STEP_S * c;
        y += speed_mps * TURN_STEP_S * s;
        t += TURN_STEP_S;
    }
    (x, y)
}

/// Distance before the end of segment `i` at which to put the rudder over for
/// segment `i + 1` (m): from the design model's advance a and transfer r through
/// the turn angle theta at `turn_rudder_deg`, the point from which the turn ends
/// on the new leg, a - r / tan(theta). At most half of either leg, so that a
/// short leg is not skipped.
pub fn wheel_over_m(
    path: &Path,
    i: usize,
    speed_mps: f64,
    model: &NomotoModel,
    cfg: &HelmConfig,
) -> f64 {
    if i + 1 >= path.segments() {
        return 0.0;
    }
    let here = path.errors(i, 0.0, 0.0, 0.0);
    let next = path.errors(i + 1, 0.0, 0.0, 0.0);
    let turn = wrap_pi(next.direction_rad - here.direction_rad).abs();
    if turn < 1e-6 {
        return 0.0;
    }
    let (advance, transfer) =
        advance_transfer(speed_mps, model, cfg.turn_rudder_deg.to_radians(), turn);
    let d = advance - transfer / turn.tan();
    d.clamp(0.0, here.segment_length_m / 2.0)
        .min(next.segment_length_m / 2.0)
}

/// An upper bound of [`wheel_over_m`] that costs nothing: the whole turn's run.
fn wheel_over_bound_m(speed_mps: f64, model: &NomotoModel, cfg: &HelmConfig) -> f64 {
    let rate = model.k_per_s * cfg.turn_rudder_deg.to_radians();
    speed_mps * (std::f64::consts::PI / rate + model.t_s + TURN_STEP_S)
}

/// The segment to steer on: moves on while the distance left on the current one
/// is below its wheel-over distance. The last segment is never left.
pub fn advance(
    (path, table): (&Path, &WheelOvers),
    segment: usize,
    (x_m, y_m): (f64, f64),
    speed_mps: f64,
    model: &NomotoModel,
    cfg: &HelmConfig,
) -> usize {
    let mut i = segment.min(path.segments() - 1);
    while i + 1 < path.segments() {
        // A turn planned as an arc is steered along it: the leg changes at the
        // arc's middle, where the errors to either leg's arc are the same.
        if path.arc(i + 1).is_some() {
            if !path.past_arc_middle(i, x_m, y_m) {
                break;
            }
            i += 1;
            continue;
        }
        let e = path.errors(i, x_m, y_m, 0.0);
        let left = e.segment_length_m - e.along_m;
        // The turn's own run bounds the wheel-over distance: the model's turn is
        // computed only when the ship is within it.
        if left >= wheel_over_bound_m(speed_mps, model, cfg)
            || table
                .reached_before(left, i, speed_mps)
                .unwrap_or_else(|| left >= wheel_over_m(path, i, speed_mps, model, cfg))
        {
            break;
        }
        i += 1;
    }
    i
}

/// The wheel-over distance of each turn at 1 m/s, with its rounding bound.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelOvers {
    turns: [Option<UnitTurn>; MAX_WAYPOINTS],
}

/// One turn's wheel-over distance before its clamp, per m/s of speed.
#[derive(Debug, Clone, Copy, PartialEq)]
struct UnitTurn {
    /// a - r / tan(theta) at 1 m/s (s, i.e. m per m/s).
    distance_s: f64,
    /// A bound on |D(U) - U distance_s| per m/s, D(U) the exact computation's
    /// a - r / tan(theta) at U (s).
    slack_s: f64,
    /// The clamp: at most half of either leg (m).
    cap_m: f64,
}

impl WheelOvers {
    /// The table for `path`'s turns (none: every question asks the exact
    /// computation).
    pub fn new(path: &Path, model: &NomotoModel, cfg: &HelmConfig) -> WheelOvers {
        let mut turns = [None; MAX_WAYPOINTS];
        for (i, t) in turns.iter_mut().enumerate().take(path.segments()) {
            *t = UnitTurn::of(path, i, model, cfg);
        }
        WheelOvers { turns }
    }

    /// A table that knows no turn.
    pub fn none() -> WheelOvers {
        WheelOvers {
            turns: [None; MAX_WAYPOINTS],
        }
    }

    /// Whether `left_m` before the end of segment `i` is still before the
    /// wheel-over point at `speed_mps` (`left >= wheel_over_m(..)`), when the
    /// rounding bound decides it; `None` when only the exact distance can.
    pub fn reached_before(&self, left_m: f64, i: usize, speed_mps: f64) -> Option<bool> {
        let t = (*self.turns.get(i)?)?;
        // The clamp is monotone in D, so bounds on D bound the clamped distance.
        let clamp = |d: f64| d.clamp(0.0, t.cap_m);
        let (centre, slack) = (speed_mps * t.distance_s, speed_mps * t.slack_s);
        if left_m >= clamp(centre + slack) {
            Some(true)
        } else if left_m < clamp(centre - slack) {
            Some(false)
        } else {
            None
        }
    }
}

impl UnitTurn {
    fn of(path: &Path, i: usize, model: &NomotoModel, cfg: &HelmConfig) -> Option<UnitTurn> {
        if i + 1 >= path.segments() {
            return None;
        }
        let here = path.errors(i, 0.0, 0.0, 0.0);
        let next = path.errors(i + 1, 0.0, 0.0, 0.0);
        let turn = wrap_pi(next.direction_rad - here.direction_rad).abs();
        if turn < 1e-6 {
            return None;
        }
        let rudder = cfg.turn_rudder_deg.to_radians();
        let (advance, transfer) = advance_transfer(1.0, model, rudder, turn);
        let (abs_advance, abs_transfer, steps) = turn_magnitudes(model, rudder, turn);
        let tan = turn.tan();
        // Each sum of n terms is within (n + 2) u of its terms' magnitudes at
        // any speed (u = EPSILON / 2), the quotient and the difference add a
        // rounding each, and so does the product with the speed: twice over
        // for the two sides compared, 4 (n + 8) EPSILON is a bound with room.
        let magnitude = abs_advance + abs_transfer / tan.abs();
        let slack_s = 4.0 * (steps + 8.0) * f64::EPSILON * magnitude;
        let distance_s = advance - transfer / tan;
        let cap_m = (here.segment_length_m / 2.0).min(next.segment_length_m / 2.0);
        (distance_s.is_finite() && slack_s.is_finite()).then_some(UnitTurn {
            distance_s,
            slack_s,
            cap_m,
        })
    }
}

/// The sums of |cos| and |sin| of the turn's headings at 1 m/s, and the number
/// of steps, as [`advance_transfer`] takes them.
fn turn_magnitudes(model: &NomotoModel, rudder_rad: f64, turn_rad: f64) -> (f64, f64, f64) {
    let rate = model.k_per_s * rudder_rad.abs();
    let psi = |t: f64| rate * (t - model.t_s * (1.0 - (-t / model.t_s).exp()));
    let (mut x, mut y, mut t, mut n) = (0.0, 0.0, 0.0, 0.0);
    let end_s = turn_rad / rate + model.t_s + TURN_STEP_S;
    while psi(t) < turn_rad && t < end_s {
        let (s, c) = psi(t + 0.5 * TURN_STEP_S).sin_cos();
        x += TURN_STEP_S * c.abs();
        y += TURN_STEP_S * s.abs();
        t += TURN_STEP_S;
        n += 1.0;
    }
    (x, y, n)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    const MODEL: NomotoModel = NomotoModel {
        k_per_s: 0.01922,
        t_s: 81.1,
    };

    fn cfg() -> HelmConfig {
        HelmConfig {
            lookahead_ship_lengths: 2.0,
            integral_gain: 0.25,
            integral_limit_m: 100.0,
            heading_speed_ratio: 4.0,
            heading_damping: 1.8,
            crab_filter_s: 10.0,
            turn_rudder_deg: 35.0,
            crab_rate_feed_forward: false,
        }
    }

    /// Turns of 20, 60, 90, 135 and 170 deg, to both sides, between long legs
    /// and short ones (where the clamp decides).
    fn path() -> Path {
        let mut p = vec![[0.0, 0.0]];
        let (mut x, mut y, mut heading) = (0.0f64, 0.0f64, 0.0f64);
        for (turn_deg, leg_m) in [
            (20.0, 6_000.0),
            (-60.0, 5_000.0),
            (90.0, 800.0),
            (-135.0, 7_000.0),
            (170.0, 6_000.0),
            (0.0, 6_000.0),
        ] {
            x += leg_m * heading.cos();
            y += leg_m * heading.sin();
            p.push([x, y]);
            heading += f64::to_radians(turn_deg);
        }
        Path::new(&p).unwrap()
    }

    /// Every answer the table gives is the exact computation's, at the very
    /// crossing and around it; and away from it the table does answer.
    #[test]
    fn the_table_answers_as_the_exact_computation_does() {
        let (p, c) = (path(), cfg());
        let table = WheelOvers::new(&p, &MODEL, &c);
        let (mut answered, mut asked) = (0, 0);
        for i in 0..p.segments() {
            for k in 0..200 {
                let speed = 0.05 + 0.0613 * f64::from(k);
                let w = wheel_over_m(&p, i, speed, &MODEL, &c);
                let near = [
                    w,
                    w.next_up(),
                    w.next_down(),
                    w + 1e-9,
                    w - 1e-9,
                    w * (1.0 + 1e-12),
                ];
                let far = [w + 1.0, w - 1.0, w + 100.0, 0.0, -5.0];
                for left in near.into_iter().chain(far) {
                    asked += 1;
                    if let Some(before) = table.reached_before(left, i, speed) {
                        answered += 1;
                        assert_eq!(before, left >= w, "segment {i}, {speed} m/s, left {left}");
                    }
                }
            }
        }
        // Away from the crossing (5 of every 11 questions) the table decides;
        // the last leg has no turn and asks the exact computation each time.
        assert!(
            answered * 11 >= asked * 5 * 5 / 6,
            "{answered} of {asked} answered"
        );
    }

    #[test]
    fn a_path_without_turns_has_none() {
        let p = Path::new(&[[0.0, 0.0], [1_000.0, 0.0], [2_000.0, 0.0]]).unwrap();
        let table = WheelOvers::new(&p, &MODEL, &cfg());
        assert_eq!(table, WheelOvers::none());
        assert_eq!(table.reached_before(10.0, 0, 7.0), None);
    }
}
