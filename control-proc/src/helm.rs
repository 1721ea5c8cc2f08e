//! `helm`: helmsman's own track controller (issue 11), built from what the
//! reproduction found (docs/beyond-the-paper.md):
//! - guidance is integral line-of-sight on the **course** (Borhaug, Pavlov &
//!   Pettersen 2008, with the crab angle measured from the velocity over ground),
//!   so a current or a wind drift leaves no steady cross-track offset: the crab
//!   angle turns the bow into the drift at once, and the integral takes the rest;
//! - a turn planned as an arc is followed along it, with the turn rate U / R as
//!   the heading loop's feed-forward and the cross-track error to the arc;
//! - the wheel-over point of each other turn comes from the design model's own turning
//!   (its advance and transfer through the turn at `turn_rudder_deg`), so the ship
//!   enters the next leg instead of overshooting it;
//! - the heading loop places the poles of the design model T r_dot + r = K delta
//!   at a natural frequency tied to the guidance's own (`heading_speed_ratio`
//!   times U / lookahead), so no gain is tuned to one path;
//! - the command respects the rudder's limit and rate, and the integral stops
//!   while either is reached (anti-windup).
//!
//! Pure functions of `Copy` data, called by [`crate::Controller::step`].

use helm_math::{wrap_pi, NomotoModel};

mod wheel_over;
use serde::{Deserialize, Serialize};
pub use wheel_over::{advance, advance_transfer, wheel_over_m, WheelOvers};

/// The `[control.helm]` table of a scenario.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct HelmConfig {
    /// Line-of-sight lookahead Delta, in ship lengths.
    pub lookahead_ship_lengths: f64,
    /// Integral gain sigma of the integral LOS (dimensionless; 0: plain LOS); the
    /// cross-track loop's damping is 1 / (2 sqrt(sigma)).
    pub integral_gain: f64,
    /// Largest |sigma y_int| (m): the integral's bound; it also integrates only
    /// while |e_y| is within it.
    pub integral_limit_m: f64,
    /// The heading loop's natural frequency over the guidance's, U / Delta.
    pub heading_speed_ratio: f64,
    /// Damping ratio of the heading loop.
    pub heading_damping: f64,
    /// Time constant of the low-pass on the measured crab angle (s).
    pub crab_filter_s: f64,
    /// Rudder angle the wheel-over point is computed for (deg).
    pub turn_rudder_deg: f64,
    /// Whether the heading loop's feed-forward includes the crab angle's rate
    /// (the desired heading is the course less the crab, so its rate is the
    /// course's less the crab's). Off by default: the published results were made
    /// without it; a turn planned as an arc needs it (docs/design/controller.md,
    /// section 9).
    #[serde(default)]
    pub crab_rate_feed_forward: bool,
}

/// What `helm` needs to know of the ship besides its design model.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ShipFacts {
    /// Length between perpendiculars (m), the unit of the lookahead.
    pub length_m: f64,
    /// The steering gear's rate limit (rad/s).
    pub rudder_rate_limit_radps: f64,
}

/// What the helm law keeps from step to step (in [`crate::ControllerState`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HelmMemory {
    /// The integral LOS state y_int (m).
    pub integral_m: f64,
    /// The filtered crab angle (rad).
    pub crab_rad: f64,
}

/// One step of the helm law before the rudder's limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HelmDemand {
    /// Rudder demand (rad).
    pub demand_rad: f64,
    /// The heading loop's natural frequency omega (rad/s): the law's rate.
    pub loop_rate_per_s: f64,
    /// Desired heading (rad).
    pub heading_desired_rad: f64,
    /// The memory after this step if the integral runs.
    pub next: HelmMemory,
    /// The memory after this step if it is frozen (anti-windup).
    pub frozen: HelmMemory,
}

/// The ship as the helm law sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Seen {
    /// Cross-track error to the planned track (m).
    pub cross_m: f64,
    /// Direction of the planned track where the ship is (rad).
    pub direction_rad: f64,
    /// Signed curvature of the track there (1/m; positive turning to starboard,
    /// 0 on a leg).
    pub curvature_per_m: f64,
    /// Heading (rad).
    pub heading_rad: f64,
    /// Surge and sway over ground (m/s).
    pub u_mps: f64,
    /// Sway over ground (m/s).
    pub v_mps: f64,
    /// Yaw rate (rad/s).
    pub r_radps: f64,
}

/// How far either side of an arc's tangent points its curvature is eased in and
/// out (m): the run over the design model's time constant T, U T, so the rate of
/// turn changes from 0 to U / R over 2 T. On T r_dot + r = K delta that asks for
/// K delta = r + T r_dot <= (1 + 1/2) U / R: at most 1.5 times the arc's steady
/// rudder (`helm_math::Path::eased_errors`; docs/design/controller.md, section 9).
pub fn ramp_m(speed_mps: f64, model: &NomotoModel) -> f64 {
    speed_mps * model.t_s
}

/// The helm law for one step of `dt_s`.
pub fn demand(
    seen: &Seen,
    memory: &HelmMemory,
    model: &NomotoModel,
    cfg: &HelmConfig,
    ship: &ShipFacts,
    dt_s: f64,
) -> HelmDemand {
    let lookahead = cfg.lookahead_ship_lengths * ship.length_m;
    let speed = seen.u_mps.hypot(seen.v_mps);
    // The crab angle over ground: the bow's offset from the course that current
    // and wind drift impose. Filtered, so that sensor noise does not steer.
    let crab = seen.v_mps.atan2(seen.u_mps);
    let alpha = dt_s / (cfg.crab_filter_s + dt_s);
    let crab_next = memory.crab_rad + alpha * wrap_pi(crab - memory.crab_rad);
    // Integral LOS on the course.
    let sigma = cfg.integral_gain;
    let z = seen.cross_m + sigma * memory.integral_m;
    let course_desired = seen.direction_rad - (z / lookahead).atan();
    // y_int in metres: near the path the course loop is e_y' = -U (e_y + sigma
    // y_int) / Delta with y_int' = U e_y / Delta, a PI whose damping is
    // 1 / (2 sqrt(sigma)) whatever the speed and the lookahead.
    let integral_rate = speed * lookahead * seen.cross_m / (z * z + lookahead * lookahead);
    let bound = if sigma > 0.0 {
        cfg.integral_limit_m / sigma
    } else {
        0.0
    };
    // Integrating only near the path: the integral is for the small steady bias,
    // and a turn's large transient error would wind it up and overshoot the leg.
    let near = seen.cross_m.abs() <= cfg.integral_limit_m;
    let integral_next = if near {
        (memory.integral_m + integral_rate * dt_s).clamp(-bound, bound)
    } else {
        memory.integral_m
    };
    // The desired course turns as the cross-track error changes; its rate is the
    // heading loop's feed-forward.
    let course = seen.heading_rad + crab_next;
    let cross_rate = speed * (course - seen.direction_rad).sin();
    // On an arc the track's own direction turns at kappa U cos(course - direction):
    // the turn rate r = U / R is the feed-forward.
    let track_rate = seen.curvature_per_m * speed * (course - seen.direction_rad).cos();
    let course_rate = track_rate
        - lookahead * (cross_rate + sigma * integral_rate) / (z * z + lookahead * lookahead);
    let heading_desired = course_desired - crab_next;
    // Poles of T r_dot + r = K delta at omega, zeta: r_dot = -2 zeta omega r~ -
    // omega^2 e~ gives delta = (r - T (2 zeta omega r~ + omega^2 e~)) / K.
    let omega = cfg.heading_speed_ratio * speed / lookahead;
    let e = wrap_pi(seen.heading_rad - heading_desired);
    // The desired heading is the desired course less the crab angle, so its rate
    // is the course's less the crab's: a ship turning onto an arc builds a drift
    // angle of several degrees, and without its rate the heading lags behind it.
    let crab_rate = if cfg.crab_rate_feed_forward {
        (crab_next - memory.crab_rad) / dt_s
    } else {
        0.0
    };
    let r_err = seen.r_radps - (course_rate - crab_rate);
    let demand = (seen.r_radps
        - model.t_s * (2.0 * cfg.heading_damping * omega * r_err + omega * omega * e))
        / model.k_per_s;
    HelmDemand {
        demand_rad: demand,
        loop_rate_per_s: omega,
        heading_desired_rad: heading_desired,
        next: HelmMemory {
            integral_m: integral_next,
            crab_rad: crab_next,
        },
        frozen: HelmMemory {
            integral_m: memory.integral_m,
            crab_rad: crab_next,
        },
    }
}

/// The command after the rudder's limit and the gear's rate over `dt_s` from
/// `previous_rad` (none on the first step), and whether either was reached.
pub fn limit(
    demand_rad: f64,
    previous_rad: Option<f64>,
    limit_rad: f64,
    ship: &ShipFacts,
    dt_s: f64,
) -> (f64, bool) {
    let clipped = demand_rad.clamp(-limit_rad, limit_rad);
    let Some(p) = previous_rad else {
        return (clipped, clipped != demand_rad);
    };
    let step = ship.rudder_rate_limit_radps * dt_s;
    let command = clipped.clamp(p - step, p + step);
    (command, command != demand_rad)
}

/// Heading control: the heading loop of [`demand`] alone, on a set heading
/// instead of the track's (no guidance, no feed-forward): (the rudder demand,
/// the loop's natural frequency). The same poles as on a track, so the ship
/// turns onto a new set heading as it would onto a new leg.
pub fn hold(
    heading_rad: f64,
    set_rad: f64,
    (speed_mps, r_radps): (f64, f64),
    model: &NomotoModel,
    cfg: &HelmConfig,
    ship: &ShipFacts,
) -> (f64, f64) {
    let omega = cfg.heading_speed_ratio * speed_mps / (cfg.lookahead_ship_lengths * ship.length_m);
    let e = wrap_pi(heading_rad - set_rad);
    let demand = (r_radps
        - model.t_s * (2.0 * cfg.heading_damping * omega * r_radps + omega * omega * e))
        / model.k_per_s;
    (demand, omega)
}
