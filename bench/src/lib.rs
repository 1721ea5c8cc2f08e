//! # bench
//!
//! Criterion benchmarks (`benches/`): one plant step with the full environment,
//! one control step of each controller, one FTDO update, and the whole offline
//! paper scenario for all three controllers. `cargo bench -p bench`.
//!
//! Latency binaries (`src/bin/`, plain clap programs as iceoryx2's own benchmarks
//! are), each with `--quick` for CI and a full mode for `bench/README.md`:
//! - `ipc-pingpong`: round trips between two processes over iceoryx2 (polling,
//!   event with `ppoll`, WaitSet), Unix datagram sockets and UDP on loopback;
//! - `timer-floor`: the wake-up lateness of an absolute-deadline periodic thread
//!   (the cyclictest measurement), beside cyclictest itself where installed;
//! - `loop-sweep`: the real three-process loop over periods, schedules, privileges
//!   and CPU load, with the timer floor measured in the same conditions;
//! - `watch-effect`: the loop without and with `supervisor watch` attached.
#![allow(clippy::disallowed_methods)] // benchmarks time things

pub mod harness;
pub mod hlog;
pub mod load;
pub mod pingpong;
pub mod rt;
pub mod timer;
