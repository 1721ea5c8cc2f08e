//! # plant-proc
//!
//! The ship: a 3-DOF MMG manoeuvring model (Yasukawa & Yoshimura 2015) of a VLCC
//! with wind, waves, current and a steering gear, integrated with fixed-step RK4.
//!
//! Pure and deterministic: no clocks, no IPC, no threads, no allocation in
//! [`Plant::step`]. The real-time process (`main.rs`) and the supervisor's offline
//! tools run this same code.
//!
//! Conventions (docs/design/ship-model.md): earth frame x North, y East; body frame at
//! midship, x forward, y starboard; heading and yaw rate positive clockwise; a
//! positive rudder angle turns the ship to starboard.

pub mod bridge;
pub mod environment;
pub mod mmg;
pub mod plant;
pub mod process;
pub mod sensors;
pub mod ship;
pub mod steering;

pub use environment::{Environment, EnvironmentConfig};
pub use helm_config::ConfigError;
pub use mmg::{BodyVelocity, Forces, MmgModel};
pub use plant::{IntegrationSettings, Plant, PlantState, StepReport};
pub use ship::Ship;
pub use steering::{GearStep, SteeringGear};
