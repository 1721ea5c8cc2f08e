//! The offline closed loop: plant, controller and observer libraries stepped in
//! the same order as the lockstep process set (issue 4), one row per control step.
//!
//! Order within control period k: the controller reads state k and the estimate
//! the observer produced at k-1; the observer takes the controller's s increment,
//! A, B and the applied rudder at k and produces the estimate for k+1; the plant
//! then runs the period with command k.

use control_proc::{ControlInput, Controller, ControllerKind};
use helm_math::Path;
use observer_proc::{Ftdo, ObserverInput};
use plant_proc::{BodyVelocity, Environment, IntegrationSettings, MmgModel, Plant, PlantState};
use serde::Serialize;

use crate::scenario::Scenario;

/// One control step, as written to `trajectory.csv`.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Row {
    /// Time (s).
    pub t_s: f64,
    /// North (m).
    pub x_m: f64,
    /// East (m).
    pub y_m: f64,
    /// Heading wrapped to (-180, 180] (deg).
    pub psi_deg: f64,
    /// Surge over ground (m/s).
    pub u_mps: f64,
    /// Sway over ground (m/s).
    pub v_mps: f64,
    /// Yaw rate (deg/s).
    pub r_dps: f64,
    /// Rudder command after saturation (deg).
    pub rudder_cmd_deg: f64,
    /// Rudder angle applied (deg).
    pub rudder_deg: f64,
    /// Cross-track error (m).
    pub e_y_m: f64,
    /// Heading error (deg).
    pub e_psi_deg: f64,
    /// Sliding variable (rad).
    pub s: f64,
    /// h (fixed for SMC) (rad/s).
    pub h_hat: f64,
    /// rho (fixed for SMC) (rad/s).
    pub rho_hat: f64,
    /// Observer estimate available at this step (rad/s); subtracted only by afsmc-ftdo.
    pub delta_hat: f64,
    /// The plant's true matched uncertainty s_dot - A - B delta_applied (rad/s).
    pub delta_true: f64,
    /// Active segment (0 = WP1 -> WP2).
    pub segment: usize,
    /// Unsaturated rudder demand (deg).
    pub rudder_demand_deg: f64,
    /// The demand was beyond the rudder limit.
    pub saturated: bool,
    /// The gear's rate limit acted during the period.
    pub rate_limited: bool,
    /// Along-track distance on the active segment (m).
    pub along_m: f64,
}

/// Why a simulation could not start.
#[derive(Debug, thiserror::Error)]
pub enum SimulateError {
    /// The path is invalid.
    #[error("{0}: guidance.waypoints_m: {1}")]
    Path(std::path::PathBuf, String),
}

/// Everything that evolves in a closed loop: save it, rebuild, `set_state`, and the
/// run continues bit for bit (what a restarted process set must do).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopState {
    /// Plant.
    pub plant: PlantState,
    /// Controller.
    pub controller: control_proc::ControllerState,
    /// Observer.
    pub observer: observer_proc::FtdoState,
    /// The estimate waiting for the controller's next step.
    pub delta_hat: f64,
}

/// The three libraries wired together for one scenario and controller.
#[derive(Debug, Clone)]
pub struct ClosedLoop {
    /// The plant.
    pub plant: Plant,
    /// The controller.
    pub controller: Controller,
    /// The observer.
    pub observer: Ftdo,
    delta_hat: f64,
    substeps: usize,
    period_s: f64,
    surface: helm_math::SlidingSurface,
    design: helm_math::NomotoModel,
}

impl ClosedLoop {
    /// Builds plant, controller and observer from `scenario`.
    pub fn new(
        scenario: &Scenario,
        kind: ControllerKind,
        environment: Environment,
    ) -> Result<Self, SimulateError> {
        let f = &scenario.file;
        let path = Path::new(&f.guidance.waypoints_m)
            .map_err(|e| SimulateError::Path(scenario.path.clone(), e.to_string()))?;
        let model = MmgModel::new(scenario.ship.clone(), f.timing.speed_floor_mps);
        let i = &f.initial;
        let state = PlantState {
            t_s: 0.0,
            x_m: i.x_m,
            y_m: i.y_m,
            heading_rad: i.heading_deg.to_radians(),
            velocity: BodyVelocity {
                u_mps: i.u_mps,
                v_mps: i.v_mps,
                r_radps: i.r_dps.to_radians(),
            },
            rudder_rad: i.rudder_deg.to_radians(),
        };
        let settings = IntegrationSettings {
            step_s: f.timing.plant_step_s,
            speed_floor_mps: f.timing.speed_floor_mps,
        };
        let plant = Plant::new(model, environment, settings, i.propeller_rpm / 60.0, state);
        let limit = plant.gear().max_angle_rad();
        Ok(ClosedLoop {
            controller: Controller::new(kind, scenario.control, path, f.guidance.switching, limit),
            observer: Ftdo::new(f.observer),
            delta_hat: f.observer.initial_estimate,
            substeps: scenario.plant_steps_per_period(),
            period_s: f.timing.control_period_s,
            surface: scenario.control.surface,
            design: scenario.control.design_model,
            plant,
        })
    }

    /// The evolving state.
    pub fn state(&self) -> LoopState {
        LoopState {
            plant: *self.plant.state(),
            controller: self.controller.state(),
            observer: self.observer.state(),
            delta_hat: self.delta_hat,
        }
    }

    /// Restores a saved state.
    pub fn set_state(&mut self, s: LoopState) {
        self.plant.set_state(s.plant);
        self.controller.set_state(s.controller);
        self.observer.set_state(s.observer);
        self.delta_hat = s.delta_hat;
    }

    /// One control period; returns the row for the state at its start.
    pub fn step(&mut self) -> Row {
        let s0 = *self.plant.state();
        let (ug, vg) = self.plant.ground_velocity();
        let input = ControlInput {
            x_m: s0.x_m,
            y_m: s0.y_m,
            heading_rad: s0.heading_rad,
            u_mps: ug,
            v_mps: vg,
            r_radps: s0.velocity.r_radps,
            delta_hat: self.delta_hat,
        };
        let out = self.controller.step(&input, self.period_s);
        let est = self.observer.step(
            &ObserverInput {
                s_increment: out.s_increment,
                has_increment: out.has_increment,
                a: out.a,
                a_previous: out.a_previous,
                b: out.b,
                rudder_applied_rad: s0.rudder_rad,
            },
            self.period_s,
        );
        let mut rate_limited = false;
        let mut r_dot = 0.0;
        for k in 0..self.substeps {
            let rep = self.plant.step(out.command_rad);
            rate_limited |= rep.gear.rate_limited;
            if k == 0 {
                r_dot = rep.acceleration.r_radps;
            }
        }
        // The truth, from the plant's own derivatives at state k.
        let e = out.errors;
        let e_y_dot = ug * e.heading_error_rad.sin() + vg * e.heading_error_rad.cos();
        let surf = &self.surface;
        let s_dot = surf.lambda1_per_m * e_y_dot
            + surf.lambda2 * s0.velocity.r_radps
            + surf.lambda3_s * r_dot;
        let delta_true = s_dot - out.a - surf.b_term(&self.design) * s0.rudder_rad;
        let row = Row {
            t_s: s0.t_s,
            x_m: s0.x_m,
            y_m: s0.y_m,
            psi_deg: helm_math::wrap_pi(s0.heading_rad).to_degrees(),
            u_mps: ug,
            v_mps: vg,
            r_dps: s0.velocity.r_radps.to_degrees(),
            rudder_cmd_deg: out.command_rad.to_degrees(),
            rudder_deg: s0.rudder_rad.to_degrees(),
            e_y_m: e.cross_m,
            e_psi_deg: e.heading_error_rad.to_degrees(),
            s: out.s,
            h_hat: out.h,
            rho_hat: out.rho,
            delta_hat: input.delta_hat,
            delta_true,
            segment: e.segment,
            rudder_demand_deg: out.demand_rad.to_degrees(),
            saturated: out.saturated,
            rate_limited,
            along_m: e.along_m,
        };
        self.delta_hat = est.delta_hat;
        row
    }
}

/// Runs `scenario` with controller `kind` for its duration; `progress(fraction)` is
/// called every 1 % of the run.
pub fn run(
    scenario: &Scenario,
    kind: ControllerKind,
    environment: Environment,
    mut progress: impl FnMut(f64),
) -> Result<Vec<Row>, SimulateError> {
    let mut lp = ClosedLoop::new(scenario, kind, environment)?;
    let steps = (scenario.file.duration_s / scenario.file.timing.control_period_s).round() as usize;
    let every = (steps / 100).max(1);
    let mut rows = Vec::with_capacity(steps);
    for k in 0..steps {
        rows.push(lp.step());
        if k % every == 0 {
            progress(k as f64 / steps as f64);
        }
    }
    progress(1.0);
    Ok(rows)
}
