//! # plant-proc
//!
//! The ship: a 3-DOF MMG manoeuvring model (Yasukawa & Yoshimura 2015) of a VLCC
//! with wind, waves, current and a steering gear, integrated with fixed-step RK4.
//!
//! Pure and deterministic: no clocks, no IPC, no threads, no allocation in
//! [`Plant::step`]. The real-time process and the supervisor's offline tools run
//! this same code.
//!
//! - [`ship`]: the ship file and the dimensional parameters; [`mmg`]: hull,
//!   propeller and rudder forces; [`steering`]: the steering gear;
//!   [`environment`]: wind, waves and current; [`plant`]: all of them under RK4.
//! - [`process`]: the configuration files of the processes that can fill the
//!   plant's slot (the simulated plant, the sensor bridge, the NMEA ship) and the
//!   conversion of the plant's state into the state sample.
//!
//! The shell (`src/shell/`, feature `shell`) is one file per subcommand of the
//! `plant-proc` binary: `sim.rs` the simulated plant, `bridge/` the sensor bridge
//! as the loop's plant (input and order threads, monitor, replay), `nmea_ship.rs`
//! the simulated ship speaking only NMEA, `check.rs`. The bridge's pure part is
//! the `sensor-bridge` crate.
//!
//! Conventions (docs/design/ship-model.md): earth frame x North, y East; body frame at
//! midship, x forward, y starboard; heading and yaw rate positive clockwise; a
//! positive rudder angle turns the ship to starboard.

pub mod environment;
pub mod mmg;
pub mod plant;
pub mod process;
pub mod ship;
pub mod steering;

pub use environment::{Environment, EnvironmentConfig};
pub use helm_config::ConfigError;
pub use mmg::{BodyVelocity, Forces, MmgModel};
pub use plant::{IntegrationSettings, Plant, PlantState, StepReport};
pub use ship::Ship;
pub use steering::{GearStep, SteeringGear};
