//! The offline closed loop: plant, controller and observer libraries stepped in
//! the order of the lockstep process set, exchanging the very samples the
//! processes exchange (built by the same `process` functions), one row per
//! control step.
//!
//! Order within control period k: the controller reads state k and the estimate
//! the observer produced at k-1; the observer takes command k and state k and
//! produces the estimate for k+1; the plant then runs the period with command k.

use control_proc::process as ctl;
use control_proc::{Controller, ControllerKind};
use helm_math::{NomotoModel, SlidingSurface};
use ipc_types::{command_flags, RudderCommand, ShipState};
use observer_proc::process as obs;
use observer_proc::Ftdo;
use plant_proc::process::{self as plant, PeriodOutcome};
use plant_proc::{Environment, Plant, PlantState};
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

/// Builds row k from state k, command k, and whether the gear was rate-limited
/// during period k (reported by state k+1). Shared by `simulate` and `run`.
pub fn assemble_row(
    s: &ShipState,
    c: &RudderCommand,
    rate_limited: bool,
    surface: &SlidingSurface,
    design: &NomotoModel,
) -> Row {
    // The truth, from the plant's own derivatives at state k.
    let e_y_dot = s.u_mps * c.e_psi_rad.sin() + s.v_mps * c.e_psi_rad.cos();
    let s_dot = surface.lambda1_per_m * e_y_dot
        + surface.lambda2 * s.r_radps
        + surface.lambda3_s * s.r_dot_radps2;
    let delta_true = s_dot - c.a - surface.b_term(design) * s.rudder_rad;
    Row {
        t_s: s.t_s,
        x_m: s.x_m,
        y_m: s.y_m,
        psi_deg: helm_math::wrap_pi(s.heading_rad).to_degrees(),
        u_mps: s.u_mps,
        v_mps: s.v_mps,
        r_dps: s.r_radps.to_degrees(),
        rudder_cmd_deg: c.command_rad.to_degrees(),
        rudder_deg: s.rudder_rad.to_degrees(),
        e_y_m: c.e_y_m,
        e_psi_deg: c.e_psi_rad.to_degrees(),
        s: c.s,
        h_hat: c.h_hat,
        rho_hat: c.rho_hat,
        delta_hat: c.delta_hat_input,
        delta_true,
        segment: c.segment as usize,
        rudder_demand_deg: c.demand_rad.to_degrees(),
        saturated: c.flags & command_flags::SATURATED != 0,
        rate_limited,
        along_m: c.along_m,
    }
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
    /// Step number.
    pub sequence: u64,
    /// Outcome of the last period.
    pub last: (bool, bool),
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
    sequence: u64,
    last: PeriodOutcome,
    steps: u32,
    period_s: f64,
    surface: SlidingSurface,
    design: NomotoModel,
}

impl ClosedLoop {
    /// Builds plant, controller and observer from `scenario`'s process configs.
    pub fn new(
        scenario: &Scenario,
        kind: ControllerKind,
        environment: Environment,
    ) -> Result<Self, SimulateError> {
        let pc = scenario.plant_config(0);
        let cc = scenario.controller_config(kind, 0);
        let oc = scenario.observer_config(0);
        let model =
            plant_proc::MmgModel::new(scenario.ship.clone(), pc.integration.speed_floor_mps);
        let plant = Plant::new(
            model,
            environment,
            pc.integration,
            pc.propeller_rps,
            pc.initial,
        );
        let controller = cc
            .build()
            .map_err(|e| SimulateError::Path(scenario.path.clone(), e.to_string()))?;
        Ok(ClosedLoop {
            plant,
            controller,
            observer: Ftdo::new(oc.observer),
            delta_hat: oc.observer.initial_estimate,
            sequence: 0,
            last: PeriodOutcome::default(),
            steps: pc.steps_per_period,
            period_s: cc.period_s,
            surface: cc.control.surface,
            design: cc.control.design_model,
        })
    }

    /// The evolving state.
    pub fn state(&self) -> LoopState {
        LoopState {
            plant: *self.plant.state(),
            controller: self.controller.state(),
            observer: self.observer.state(),
            delta_hat: self.delta_hat,
            sequence: self.sequence,
            last: (self.last.saturated, self.last.rate_limited),
        }
    }

    /// Restores a saved state.
    pub fn set_state(&mut self, s: LoopState) {
        self.plant.set_state(s.plant);
        self.controller.set_state(s.controller);
        self.observer.set_state(s.observer);
        self.delta_hat = s.delta_hat;
        self.sequence = s.sequence;
        self.last = PeriodOutcome {
            saturated: s.last.0,
            rate_limited: s.last.1,
        };
    }

    /// One control period; returns the row for the state at its start.
    pub fn step(&mut self) -> Row {
        let state = plant::state_sample(&self.plant, self.sequence, self.last);
        let out = self
            .controller
            .step(&ctl::input_from(&state, self.delta_hat), self.period_s);
        let command = ctl::command_sample(&out, &state, self.delta_hat);
        let estimate = self
            .observer
            .step(&obs::input_from(&command, &state), self.period_s);
        self.last = plant::run_period(&mut self.plant, command.command_rad, self.steps);
        self.delta_hat = estimate.delta_hat;
        self.sequence += 1;
        assemble_row(
            &state,
            &command,
            self.last.rate_limited,
            &self.surface,
            &self.design,
        )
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
    let steps = scenario.periods(scenario.file.duration_s) as usize;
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
