//! # studies
//!
//! The offline studies, by subject. They link the process libraries and the
//! [`scenario`] crate directly and never the runtime: the crate builds without
//! iceoryx2.
//!
//! - [`ship`]: the plant on its own: standard manoeuvres, validation against
//!   free-running tests, the coefficient sensitivity study, Nomoto identification.
//! - [`paper`]: the closed loop of Li, Bao & Guo (2025): every controller on one
//!   scenario, the paper's metrics and figures 6-12, and the observer's settling
//!   time against its initial error.
//! - [`sensors`]: every controller through a scenario's sensors (the offline
//!   twin of its hardware-in-the-loop run) against its exact-state run.
//! - [`track`]: the measures of a track that both use, defined once (a turn's
//!   extent, the passing of the last waypoint).

pub mod campaign;
pub mod paper;
pub mod sensors;
pub mod ship;
pub mod track;
