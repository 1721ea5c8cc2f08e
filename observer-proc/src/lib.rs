//! # observer-proc
//!
//! The fixed-time disturbance observer of Li, Bao & Guo (2025). Not built yet:
//! this is issue 3. The crate exists so the workspace has its final shape.
