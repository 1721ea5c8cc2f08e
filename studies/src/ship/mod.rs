//! The ship on its own: standard manoeuvres, validation, sensitivity, Nomoto.

pub mod figure;
pub mod imo;
pub mod manoeuvre;
pub mod nomoto;
pub mod report;
pub mod sensitivity;
pub mod validation;
