//! # control-proc
//!
//! Path guidance and the three controllers of Li, Bao & Guo (2025): SMC, AF-SMC
//! and AF-SMC + FTDO. Not built yet: this is issue 3. The crate exists so the
//! workspace has its final shape and dependency direction.
