//! # supervisor
//!
//! Launches and watches the real-time loop (issue 4), and hosts the offline tools
//! that link the process libraries directly: standard manoeuvres, Nomoto
//! identification and the coefficient sensitivity study.

pub mod manoeuvre;
pub mod nomoto;
pub mod plot;
pub mod report;
pub mod sensitivity;
pub mod validation;
