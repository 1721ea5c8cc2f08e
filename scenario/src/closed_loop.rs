//! The offline closed loop: plant, controller and observer libraries stepped in
//! the order of the lockstep process set, exchanging the very samples the
//! processes exchange (built by the same `process` functions), one row per
//! control step.
//!
//! Order within control period k: the controller reads state k and the estimate
//! the observer produced at k-1; the observer takes command k and state k and
//! produces the estimate for k+1; the plant then runs the period with command k.

use control_proc::{ControllerKind, Steering};
use helm_math::{GuidedSurface, NomotoModel};
use observer_proc::process as obs;
use observer_proc::Ftdo;
use plant_proc::process::{self as plant, PeriodOutcome};
use plant_proc::{Environment, Plant, PlantState};

use ipc_types::{PilotEvent, ShipState};

use crate::sensed::Sensing;
use crate::trajectory::{assemble_row, Row};
use crate::Scenario;

/// Why a simulation could not start.
#[derive(Debug, thiserror::Error)]
pub enum SimulateError {
    /// The path is invalid.
    #[error("{0}: guidance.waypoints_m: {1}")]
    Path(std::path::PathBuf, String),
    /// The scenario has no sensors to sail through.
    #[error("{0}: {1}")]
    Sensing(std::path::PathBuf, String),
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
    /// Outcome of the last period (reported by the next state sample).
    pub last: PeriodOutcome,
}

/// The three libraries wired together for one scenario and controller.
#[derive(Debug, Clone)]
pub struct ClosedLoop {
    /// The plant.
    pub plant: Plant,
    /// The controller and its track-control system.
    pub controller: Steering,
    /// The observer.
    pub observer: Ftdo,
    delta_hat: f64,
    sequence: u64,
    last: PeriodOutcome,
    steps: u32,
    period_s: f64,
    /// Whether the observer is stepped ([`ClosedLoop::without_observer`]).
    observe: bool,
    surface: GuidedSurface,
    design: NomotoModel,
    /// What the pilot did, in order (none without a `[pilot]`).
    pub pilot_events: Vec<PilotEvent>,
    /// The sensors and the bridge between plant and controller, in a twin of a
    /// hardware-in-the-loop run ([`ClosedLoop::through_sensors`]).
    sensing: Option<Box<Sensing>>,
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
        let controller = Steering::new(&cc)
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
            observe: true,
            surface: cc.control.surface_for(kind),
            design: cc.control.design_model,
            pilot_events: Vec::new(),
            sensing: None,
        })
    }

    /// The loop sailed through `sensing`: the controller and the observer see the
    /// bridge's states, the plant follows the orders the bridge sends. The saved
    /// [`LoopState`] then covers plant, controller and observer only.
    pub fn through_sensors(mut self, sensing: Sensing) -> Self {
        self.sensing = Some(Box::new(sensing));
        self
    }

    /// The plant's true state now, as a state sample: in a twin, what the
    /// sensors measure and the rows do not show.
    pub fn truth(&self) -> ShipState {
        plant::state_sample(&self.plant, self.sequence, self.last)
    }

    /// The loop without its observer, for a controller that does not use the
    /// estimate when only the track matters (the campaign): its track is the
    /// same to the bit, and a sixth of the time is saved; Delta_hat stays at its
    /// initial value in the rows.
    pub fn without_observer(mut self) -> Self {
        self.observe = false;
        self
    }

    /// The evolving state.
    pub fn state(&self) -> LoopState {
        LoopState {
            plant: *self.plant.state(),
            controller: self.controller.controller().state(),
            observer: self.observer.state(),
            delta_hat: self.delta_hat,
            sequence: self.sequence,
            last: self.last,
        }
    }

    /// Restores a saved state.
    pub fn set_state(&mut self, s: LoopState) {
        self.plant.set_state(s.plant);
        self.controller.controller_mut().set_state(s.controller);
        self.observer.set_state(s.observer);
        self.delta_hat = s.delta_hat;
        self.sequence = s.sequence;
        self.last = s.last;
    }

    /// One control period; returns the row for the state at its start (in a
    /// twin, the state the bridge published).
    pub fn step(&mut self) -> Row {
        let t_s = self.sequence as f64 * self.period_s;
        let state = match &self.sensing {
            Some(s) => s.tick(t_s, self.sequence),
            None => self.truth(),
        };
        // As the controller process: the pilot's actions and step, then the
        // rudder of its mode (no step on a state without fresh inputs).
        let events = &mut self.pilot_events;
        let command = self
            .controller
            .answer(&state, self.delta_hat, &mut |e| events.push(e));
        if self.observe && obs::command_usable(&command) {
            let estimate = self
                .observer
                .step(&obs::input_from(&command, &state), self.period_s);
            self.delta_hat = estimate.delta_hat;
        }
        let rate_limited = match self.sensing.take() {
            None => {
                self.last = plant::run_period(&mut self.plant, command.command_rad, self.steps);
                self.last.rate_limited
            }
            Some(mut s) => {
                let limited = self.sail_sensed(&mut s, t_s);
                s.send_order(t_s + self.period_s, command.command_rad);
                self.sensing = Some(s);
                limited
            }
        };
        self.sequence += 1;
        assemble_row(&state, &command, rate_limited, &self.surface, &self.design)
    }

    /// The plant's steps of the period starting at `t_s`, each on the order the
    /// ship has then, its sensors measuring at every step; whether the gear's
    /// rate limit acted in any of them.
    fn sail_sensed(&mut self, sensing: &mut Sensing, t_s: f64) -> bool {
        let dt = self.period_s / f64::from(self.steps);
        let mut limited = false;
        for j in 0..self.steps {
            let order = sensing.ship_step(t_s + f64::from(j) * dt, &self.truth());
            self.last = plant::run_period(&mut self.plant, order, 1);
            limited |= self.last.rate_limited;
        }
        limited
    }
}

/// What the controller steers on in an offline run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Sailing {
    /// The plant's exact state.
    #[default]
    Exact,
    /// The scenario's NMEA ship's sensors read by its bridge ([`Sensing`]): the
    /// offline twin of its hardware-in-the-loop run.
    ThroughSensors,
}

/// The loop for `scenario` and `kind`, sailing as `sailing` says.
pub fn closed_loop(
    scenario: &Scenario,
    kind: ControllerKind,
    environment: Environment,
    sailing: Sailing,
) -> Result<ClosedLoop, SimulateError> {
    let lp = ClosedLoop::new(scenario, kind, environment)?;
    Ok(match sailing {
        Sailing::Exact => lp,
        Sailing::ThroughSensors => lp.through_sensors(
            scenario
                .sensing()
                .map_err(|e| SimulateError::Sensing(scenario.path.clone(), e))?,
        ),
    })
}

/// Sails `scenario` with controller `kind` for its whole duration and returns one
/// row per control period; `progress(fraction)` is called every 1 % of the run.
pub fn simulate(
    scenario: &Scenario,
    kind: ControllerKind,
    environment: Environment,
    sailing: Sailing,
    mut progress: impl FnMut(f64),
) -> Result<Vec<Row>, SimulateError> {
    let mut lp = closed_loop(scenario, kind, environment, sailing)?;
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
