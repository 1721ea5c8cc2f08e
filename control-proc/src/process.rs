//! The controller as a process: its configuration file and the conversions
//! between samples and the controller's input and output.

use helm_math::{Path, PathError, SwitchRule};
use ipc_types::{command_flags, state_flags, RudderCommand, ShipState, LAYOUT_VERSION};
use serde::{Deserialize, Serialize};

use crate::{
    ControlInput, ControlOutput, Controller, ControllerConfig, ControllerKind, ControllerState,
    ShipFacts,
};

/// Configuration of the controller process.
#[derive(Debug, Clone, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ControllerProcessConfig {
    /// Which controller.
    pub kind: ControllerKind,
    /// Gains and design model.
    pub control: ControllerConfig,
    /// Waypoints [north, east] (m).
    pub waypoints_m: Vec<[f64; 2]>,
    /// The radius of the turn planned at each waypoint (m; 0 or absent: a corner).
    #[serde(default)]
    pub turn_radii_m: Vec<f64>,
    /// Switching rule.
    pub switching: SwitchRule,
    /// Rudder limit (rad).
    pub rudder_limit_rad: f64,
    /// The ship's length and rudder rate (for `helm`).
    pub ship: ShipFacts,
    /// The rudder ordered instead of a control step while the state lacks a fresh
    /// position, heading, velocity or yaw rate (rad).
    pub stale_input_rudder_rad: f64,
    /// Control period (s).
    pub period_s: f64,
    /// Control periods to run.
    pub periods: u64,
    /// The estimate to use before the observer's first one (its Delta_hat(0)).
    pub initial_delta_hat: f64,
    /// First state sequence to answer (0, or where a restarted controller resumes).
    #[serde(default)]
    pub start_sequence: u64,
    /// State to resume from after a restart.
    #[serde(default)]
    pub resume: Option<ControllerState>,
    /// The track-control system (`[pilot]`); none: the route is steered from
    /// the start, as before there was one.
    #[serde(default)]
    pub pilot: Option<pilot::PilotSetup>,
    /// The pilot's mode to resume in after a restart.
    #[serde(default)]
    pub resume_pilot_mode: Option<pilot::Mode>,
    /// The pilot's events published before a restart, so that the numbering
    /// goes on (a gap in it is events lost).
    #[serde(default)]
    pub resume_pilot_events: u64,
    /// The route accepted while the loop ran, to resume on after a restart.
    #[serde(default)]
    pub resume_route: Option<ResumedRoute>,
    /// The number of the route in force before a restart (0: the scenario's):
    /// a scripted route (`pilot.routes`) is found again by it.
    #[serde(default)]
    pub resume_route_id: u64,
    /// The radius planned at each turn of a route offered while the loop runs
    /// (m; 0: its corners), by the scenario's `[guidance.turns]`.
    #[serde(default)]
    pub live_route_turn_radius_m: f64,
    /// The route check a route offered while the loop runs must pass to be
    /// accepted (none: corners, nothing to check).
    #[serde(default)]
    pub live_route_check: Option<crate::RouteCheck>,
}

impl ControllerProcessConfig {
    /// Builds the controller.
    pub fn build(&self) -> Result<Controller, PathError> {
        let mut c = Controller::new(
            self.kind,
            self.control,
            Path::new(&self.waypoints_m)?.with_turn_radii(&self.turn_radii_m),
            self.switching,
            self.rudder_limit_rad,
            self.ship,
        );
        if let Some(s) = self.resume {
            c.set_state(s);
        }
        Ok(c)
    }

    /// The controller's state after answering state `s` with command `c`, rebuilt
    /// from the two samples: what a restarted controller resumes from.
    pub fn state_after(s: &ShipState, c: &RudderCommand) -> ControllerState {
        ControllerState {
            segment: c.segment as usize,
            h_hat: c.h_hat_next,
            has_previous: true,
            previous: [
                s.x_m,
                s.y_m,
                s.heading_rad,
                s.r_radps,
                s.u_ground_mps,
                s.v_ground_mps,
            ],
            steps: s.sequence + 1,
            integral_m: c.integral_m,
            crab_rad: c.crab_rad,
            command_rad: c.command_rad,
        }
    }
}

/// A route accepted while the loop ran, as a restarted controller takes it up.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ResumedRoute {
    /// Its number ([`ipc_types::RouteOffer::id`]).
    pub id: u64,
    /// Its waypoints [north, east] in the loop's frame (m).
    pub waypoints_m: Vec<[f64; 2]>,
}

impl ResumedRoute {
    /// The route of an offer.
    pub fn of(o: &ipc_types::RouteOffer) -> ResumedRoute {
        let n = (o.count as usize).min(o.waypoints_m.len());
        ResumedRoute {
            id: o.id,
            waypoints_m: o.waypoints_m[..n].to_vec(),
        }
    }

    /// As the offer it was.
    pub fn offer(&self) -> ipc_types::RouteOffer {
        route_offer(self.id, &self.waypoints_m)
    }
}

/// The offer numbered `id` of `waypoints_m` (at most the sample's 32 of them).
pub fn route_offer(id: u64, waypoints_m: &[[f64; 2]]) -> ipc_types::RouteOffer {
    let mut o = ipc_types::RouteOffer {
        layout_version: LAYOUT_VERSION,
        count: waypoints_m.len().min(ipc_types::MAX_ROUTE_WAYPOINTS) as u32,
        id,
        ..ipc_types::RouteOffer::default()
    };
    for (slot, w) in o.waypoints_m.iter_mut().zip(waypoints_m) {
        *slot = *w;
    }
    o
}

/// The controller's input from state sample `s` and the latest estimate.
pub fn input_from(s: &ShipState, delta_hat: f64) -> ControlInput {
    ControlInput {
        x_m: s.x_m,
        y_m: s.y_m,
        heading_rad: s.heading_rad,
        u_mps: s.u_ground_mps,
        v_mps: s.v_ground_mps,
        r_radps: s.r_radps,
        delta_hat,
    }
}

/// Whether state `s` has everything the controller steers on: a fresh position,
/// heading, velocity and yaw rate. Simulated states always do; a sensor bridge's
/// may not.
pub fn steerable(s: &ShipState) -> bool {
    // A state of another layout or with a field that is not a number is no state
    // to steer on, whatever its flags say.
    let finite = [
        s.x_m,
        s.y_m,
        s.heading_rad,
        s.u_ground_mps,
        s.v_ground_mps,
        s.r_radps,
    ]
    .iter()
    .all(|v| v.is_finite());
    s.layout_version == LAYOUT_VERSION
        && finite
        && s.flags & state_flags::STEERING_INPUTS == state_flags::STEERING_INPUTS
}

/// The last state a controller took in, to check the next one against.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LastSeen {
    /// Its sequence.
    pub sequence: u64,
    /// Its publish stamp (ns).
    pub stamp_ns: u64,
}

/// Whether state `s`, received at `now_ns` after `last`, is in order: its
/// sequence not behind the last one's (a restarted plant publishes its first
/// state again, so equal is in order), its stamp not older, and not from the
/// future (the plant and the controller read the same monotonic clock). A jump
/// forward is in order: it is how a loop that stalled catches up, and the plant
/// counts the periods it missed.
pub fn state_in_order(s: &ShipState, last: Option<LastSeen>, now_ns: u64) -> bool {
    let after_last =
        last.is_none_or(|l| s.sequence >= l.sequence && s.publish_stamp_ns >= l.stamp_ns);
    after_last && s.publish_stamp_ns <= now_ns
}

/// The command answering a state the controller will not steer on: the safe
/// rudder, flagged, with the controller's state `held` unchanged (no step was
/// taken, so nothing adapts on stale data and a restart resumes from it).
pub fn refusal_sample(
    s: &ShipState,
    held: &ControllerState,
    safe_rudder_rad: f64,
    delta_hat_input: f64,
) -> RudderCommand {
    RudderCommand {
        layout_version: LAYOUT_VERSION,
        flags: command_flags::STALE_INPUT,
        state_sequence: s.sequence,
        state_stamp_ns: s.publish_stamp_ns,
        segment: held.segment as u64,
        command_rad: safe_rudder_rad,
        demand_rad: safe_rudder_rad,
        delta_hat_input,
        h_hat: held.h_hat,
        h_hat_next: held.h_hat,
        integral_m: held.integral_m,
        crab_rad: held.crab_rad,
        heading_desired_rad: f64::NAN,
        ..RudderCommand::default()
    }
}

/// The command sample answering state `s`; stamps are the shell's.
pub fn command_sample(out: &ControlOutput, s: &ShipState, delta_hat_input: f64) -> RudderCommand {
    let mut flags = 0;
    if out.saturated {
        flags |= command_flags::SATURATED;
    }
    if out.has_increment {
        flags |= command_flags::HAS_INCREMENT;
    }
    RudderCommand {
        layout_version: LAYOUT_VERSION,
        flags,
        state_sequence: s.sequence,
        state_stamp_ns: s.publish_stamp_ns,
        segment: out.errors.segment as u64,
        command_rad: out.command_rad,
        demand_rad: out.demand_rad,
        s: out.s,
        a: out.a,
        a_previous: out.a_previous,
        b: out.b,
        s_increment: out.s_increment,
        h_hat: out.h,
        rho_hat: out.rho,
        delta_hat_used: out.delta_hat_used,
        delta_hat_input,
        e_y_m: out.errors.cross_m,
        e_psi_rad: out.errors.heading_error_rad,
        along_m: out.errors.along_m,
        h_hat_next: out.h_next,
        heading_desired_rad: out.heading_desired_rad,
        integral_m: out.integral_m,
        crab_rad: out.crab_rad,
        ..RudderCommand::default()
    }
}
