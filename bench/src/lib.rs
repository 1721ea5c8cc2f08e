//! # bench
//!
//! Benchmarks: criterion benches of the step functions (`benches/`), and later
//! the transport latency binaries (issue 4).
