//! The plant: MMG model + steering gear + environment, advanced by fixed-step RK4.

use std::cell::Cell;

use serde::{Deserialize, Serialize};

use crate::environment::{Environment, EnvironmentLoads};
use crate::mmg::{BodyVelocity, MmgForces, MmgModel};
use crate::steering::{GearStep, SteeringGear};

/// Numerical settings of the integration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct IntegrationSettings {
    /// Fixed RK4 step (s). 0.5 s reproduces 0.1 s results at full scale (docs/design/ship-model.md).
    pub step_s: f64,
    /// Guard for U -> 0 in the non-dimensional velocities (m/s).
    pub speed_floor_mps: f64,
}

/// The full plant state: everything needed to resume a run exactly.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct PlantState {
    /// Simulated time (s).
    pub t_s: f64,
    /// Midship position north (m).
    pub x_m: f64,
    /// Midship position east (m).
    pub y_m: f64,
    /// Heading, clockwise from North, *continuous* (not wrapped) so that turning
    /// manoeuvres can count full circles (rad).
    pub heading_rad: f64,
    /// Velocities through the water at midship.
    pub velocity: BodyVelocity,
    /// Actual rudder angle, positive = starboard turn (rad).
    pub rudder_rad: f64,
}

/// What happened in one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepReport {
    /// State at the end of the step.
    pub state: PlantState,
    /// Steering gear outcome of the step.
    pub gear: GearStep,
    /// Calm-water forces at the start of the step.
    pub forces: MmgForces,
    /// Environmental loads at the start of the step.
    pub environment: EnvironmentLoads,
    /// Accelerations (u_dot, v_dot, r_dot) at the start of the step.
    pub acceleration: BodyVelocity,
}

/// A ship in its environment.
#[derive(Debug, Clone)]
pub struct Plant {
    model: MmgModel,
    gear: SteeringGear,
    environment: Environment,
    settings: IntegrationSettings,
    propeller_rps: f64,
    state: PlantState,
    /// The wind speed at the end of the last step, by the bits of its time: the
    /// next step starts at that very time, and the state sample's acceleration is
    /// taken there too, so each gust sum is computed once (it is a pure function
    /// of time, so a hit is the same value to the bit).
    wind_at_end: Option<(u64, f64)>,
    /// The derivative at the current state, once asked for: the state sample's
    /// acceleration is exactly the next step's first stage (same time, state,
    /// rudder and wind), so that stage is computed once. Cleared whenever the
    /// state changes.
    first_stage: Cell<Option<Stage>>,
    /// The current's earth-frame velocity, a constant of the run.
    current_earth_mps: (f64, f64),
}

type Vec6 = [f64; 6];

fn vec6(s: &PlantState) -> Vec6 {
    [
        s.x_m,
        s.y_m,
        s.heading_rad,
        s.velocity.u_mps,
        s.velocity.v_mps,
        s.velocity.r_radps,
    ]
}

/// One evaluation of the derivative and what it found on the way.
type Stage = (Vec6, MmgForces, EnvironmentLoads, BodyVelocity);

impl Plant {
    /// A plant at `state` with propeller revolutions `propeller_rps` held constant.
    pub fn new(
        model: MmgModel,
        environment: Environment,
        settings: IntegrationSettings,
        propeller_rps: f64,
        state: PlantState,
    ) -> Self {
        let gear = SteeringGear::new(&model.ship().file.steering_gear);
        let current_earth_mps = environment.current.earth_velocity();
        Plant {
            model,
            gear,
            environment,
            settings,
            propeller_rps,
            state,
            wind_at_end: None,
            first_stage: Cell::new(None),
            current_earth_mps,
        }
    }

    /// A plant heading `heading_rad` at `speed_mps` through the water, with the
    /// propeller set to the calm-water straight-running equilibrium at that speed.
    pub fn at_equilibrium(
        model: MmgModel,
        environment: Environment,
        settings: IntegrationSettings,
        speed_mps: f64,
        heading_rad: f64,
    ) -> Self {
        let rps = model.equilibrium_rps(speed_mps);
        let state = PlantState {
            heading_rad,
            velocity: BodyVelocity {
                u_mps: speed_mps,
                ..BodyVelocity::default()
            },
            ..PlantState::default()
        };
        Plant::new(model, environment, settings, rps, state)
    }

    /// Current state.
    pub fn state(&self) -> &PlantState {
        &self.state
    }

    /// Replaces the state (restore after a restart).
    pub fn set_state(&mut self, state: PlantState) {
        self.state = state;
        self.first_stage.set(None);
    }

    /// The force model.
    pub fn model(&self) -> &MmgModel {
        &self.model
    }

    /// The steering gear.
    pub fn gear(&self) -> &SteeringGear {
        &self.gear
    }

    /// The environment.
    pub fn environment(&self) -> &Environment {
        &self.environment
    }

    /// Propeller revolutions (rev/s).
    pub fn propeller_rps(&self) -> f64 {
        self.propeller_rps
    }

    /// Integration settings.
    pub fn settings(&self) -> &IntegrationSettings {
        &self.settings
    }

    /// Velocity over ground in body axes (u, v) for the current state.
    pub fn ground_velocity(&self) -> (f64, f64) {
        let (u_c, v_c) = self
            .environment
            .current
            .body_velocity(self.state.heading_rad);
        (
            self.state.velocity.u_mps + u_c,
            self.state.velocity.v_mps + v_c,
        )
    }

    fn derivative(&self, t_s: f64, wind_speed_mps: f64, y: &Vec6, rudder_rad: f64) -> Stage {
        let [x, yy, psi, u, v, r] = *y;
        let vel = BodyVelocity {
            u_mps: u,
            v_mps: v,
            r_radps: r,
        };
        let forces = self.model.forces(&vel, rudder_rad, self.propeller_rps);
        let current = &self.environment.current;
        let (u_c, v_c) = current.body_velocity(psi);
        let env = self
            .environment
            .loads(t_s, wind_speed_mps, x, yy, psi, u + u_c, v + v_c);
        let acc = self
            .model
            .accelerations(&vel, &(forces.total() + env.total()));
        let (c_north, c_east) = self.current_earth_mps;
        let (s, c) = psi.sin_cos();
        (
            [
                u * c - v * s + c_north,
                u * s + v * c + c_east,
                r,
                acc.u_mps,
                acc.v_mps,
                acc.r_radps,
            ],
            forces,
            env,
            acc,
        )
    }

    /// The wind speed at `t_s`, from the last step's end when it is that time.
    fn wind_speed_mps(&self, t_s: f64) -> f64 {
        match self.wind_at_end {
            Some((bits, w)) if bits == t_s.to_bits() => w,
            _ => self.environment.wind_speed_mps(t_s),
        }
    }

    /// The times, ascending, at which `steps` steps of `step_s` from `t0_s` ask
    /// for the wind: each step's start, middle and end, computed as
    /// [`Plant::step`] computes them.
    pub fn wind_times(t0_s: f64, step_s: f64, steps: usize) -> Vec<f64> {
        let mut times = Vec::with_capacity(2 * steps + 1);
        let mut t = t0_s;
        times.push(t);
        for _ in 0..steps {
            times.push(t + 0.5 * step_s);
            t += step_s;
            times.push(t);
        }
        times
    }

    /// Accelerations (u_dot, v_dot, r_dot) at the current state and rudder angle:
    /// exactly the first RK4 stage of the next step.
    pub fn acceleration_now(&self) -> BodyVelocity {
        self.stage_now().3
    }

    /// The derivative at the current state (the first RK4 stage), computed at
    /// most once per state.
    fn stage_now(&self) -> Stage {
        if let Some(stage) = self.first_stage.get() {
            return stage;
        }
        let s = &self.state;
        let stage = self.derivative(s.t_s, self.wind_speed_mps(s.t_s), &vec6(s), s.rudder_rad);
        self.first_stage.set(Some(stage));
        stage
    }

    /// Advances one step with rudder command `command_rad`. The gear moves the
    /// rudder over the step; RK4 sees the rudder interpolated linearly between its
    /// start and end angles, which is exact while the gear runs at a constant rate.
    pub fn step(&mut self, command_rad: f64) -> StepReport {
        let h = self.settings.step_s;
        let s0 = self.state;
        let gear = self.gear.step(s0.rudder_rad, command_rad, h);
        let (d0, d1) = (s0.rudder_rad, gear.rudder_rad);
        let y0 = vec6(&s0);
        let add = |y: &Vec6, k: &Vec6, f: f64| -> Vec6 { std::array::from_fn(|i| y[i] + f * k[i]) };
        let t = s0.t_s;
        let env = &self.environment;
        let (k1, forces, environment, acceleration) = self.stage_now();
        let (w_mid, w1) = (env.wind_speed_mps(t + 0.5 * h), env.wind_speed_mps(t + h));
        let mid = 0.5 * (d0 + d1);
        let k2 = self
            .derivative(t + 0.5 * h, w_mid, &add(&y0, &k1, 0.5 * h), mid)
            .0;
        let k3 = self
            .derivative(t + 0.5 * h, w_mid, &add(&y0, &k2, 0.5 * h), mid)
            .0;
        let k4 = self.derivative(t + h, w1, &add(&y0, &k3, h), d1).0;
        let y1: Vec6 =
            std::array::from_fn(|i| y0[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
        self.wind_at_end = Some(((t + h).to_bits(), w1));
        self.first_stage.set(None);
        self.state = PlantState {
            t_s: t + h,
            x_m: y1[0],
            y_m: y1[1],
            heading_rad: y1[2],
            velocity: BodyVelocity {
                u_mps: y1[3],
                v_mps: y1[4],
                r_radps: y1[5],
            },
            rudder_rad: d1,
        };
        StepReport {
            state: self.state,
            gear,
            forces,
            environment,
            acceleration,
        }
    }
}
