//! # supervisor
//!
//! Launches and watches the real-time loop (`run`), and hosts the offline tools
//! that link the process libraries directly: standard manoeuvres, Nomoto
//! identification and the coefficient sensitivity study.

pub mod convergence;
pub mod figures;
pub mod latency;
pub mod manoeuvre;
pub mod metrics;
pub mod nomoto;
pub mod offline;
pub mod plot;
pub mod report;
pub mod run;
pub mod scenario;
pub mod sensitivity;
pub mod simulate;
pub mod validation;
