//! The paper's closed loop: simulate every controller, metrics, figures, and the
//! observer convergence experiment.

pub mod convergence;
pub mod figures;
pub mod metrics;
pub mod simulate;
