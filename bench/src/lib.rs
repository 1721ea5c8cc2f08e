//! # bench
//!
//! Criterion benchmarks (`benches/`): one plant step with the full environment,
//! one control step of each controller, one FTDO update, and the whole offline
//! paper scenario for all three controllers. `cargo bench -p bench`.
