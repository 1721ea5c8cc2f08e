//! # ipc-types
//!
//! The bottom layer of helmsman: fixed-layout samples the processes exchange, the
//! service names and the exit codes. Depends on nothing of ours.
//!
//! The iceoryx2 samples themselves (`#[repr(C)]`, `ZeroCopySend`, pinned type
//! names, layout tests) arrive with issue 4; what is here is what the offline
//! tools already share.

/// Version of the sample layouts; bump on any change to a `#[repr(C)]` sample.
pub const LAYOUT_VERSION: u32 = 0;

/// Process exit codes shared by the shells and the supervisor.
pub mod exit_code {
    /// Normal end.
    pub const OK: i32 = 0;
    /// Bad configuration (file, key or value).
    pub const CONFIG: i32 = 2;
}
