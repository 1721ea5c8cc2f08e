//! # scenario
//!
//! What a helmsman run is, for both the offline tools and the real-time runtime:
//! the scenario file and its checks ([`Scenario`]), the three process
//! configurations it makes, the offline closed loop ([`ClosedLoop`]) that steps
//! the process libraries in the order of the lockstep process set, and the
//! trajectory rows both paths build from the very same samples ([`trajectory`]).
//!
//! No IPC and no plotting: the crate builds without iceoryx2 or plotters, so the
//! offline studies and the benches take it without the runtime.

pub mod closed_loop;
pub mod file;
mod pilot;
pub mod reference;
pub mod route;
mod scenario;
pub mod sensed;
pub mod telemetry;
pub mod trajectory;
pub mod turns;

pub use closed_loop::{ClosedLoop, LoopState, Sailing, SimulateError};
pub use file::ScenarioFile;
pub use scenario::Scenario;
pub use sensed::Sensing;
pub use trajectory::{assemble_row, Row};
