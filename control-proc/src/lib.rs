//! # control-proc
//!
//! Path guidance and the three controllers of Li, Bao & Guo (2025): SMC, AF-SMC
//! (adaptive switching gain + Mamdani fuzzy smoothing gain) and AF-SMC + FTDO;
//! and helmsman's own, `helm` (integral LOS on the course, turn anticipation,
//! pole placement on the design model).
//! Pure: `Controller::step(input, dt)` with all state in a `Copy` struct. The
//! shared maths (angles, path errors, sliding surface) is in `helm-math`.

pub mod controller;
pub mod fuzzy;
pub mod helm;
pub mod pilot_wire;
pub mod process;
pub mod route_check;
pub mod rudder_filter;
pub mod steering;

pub use controller::{
    AdaptiveGain, ControlInput, ControlOutput, Controller, ControllerConfig, ControllerKind,
    ControllerState, ReachingLaw, SmcGains,
};
pub use fuzzy::FuzzyConfig;
pub use helm::{HelmConfig, ShipFacts};
pub use route_check::RouteCheck;
pub use rudder_filter::RudderFilter;
pub use steering::Steering;
