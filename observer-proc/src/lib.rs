//! # observer-proc
//!
//! The fixed-time disturbance observer (docs/design/controller.md): an integral
//! sliding-mode observer with a non-singular terminal super-twisting law,
//! estimating the total matched uncertainty Delta in s_dot = A + B delta + Delta.
//!
//! It works on *increments* of s supplied by the controller (taken on one segment
//! with wrapped heading differences, so waypoint switches and +-180 deg crossings
//! inject nothing), and on the *applied* rudder angle. Pure: `Ftdo::step(input)`
//! with all state in a `Copy` struct.

pub mod convergence;
pub mod ftdo;
pub mod process;

pub use ftdo::{Discretisation, Ftdo, FtdoConfig, FtdoState, ObserverInput, ObserverOutput};
