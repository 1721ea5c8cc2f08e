//! The observer as a process: its configuration file and the conversions between
//! samples and the observer's input and output.

use ipc_types::{command_flags, ObserverEstimate, RudderCommand, ShipState, LAYOUT_VERSION};
use serde::{Deserialize, Serialize};

use crate::{FtdoConfig, FtdoState, ObserverInput, ObserverOutput};

/// Configuration of the observer process.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObserverProcessConfig {
    /// Observer gains.
    pub observer: FtdoConfig,
    /// Control period (s).
    pub period_s: f64,
    /// Control periods to run.
    pub periods: u64,
    /// First command sequence to consume (0, or where a restart resumes).
    #[serde(default)]
    pub start_sequence: u64,
    /// State to resume from after a restart.
    #[serde(default)]
    pub resume: Option<FtdoState>,
    /// After a restart: the applied rudder of state `start_sequence` (rad), the one
    /// thing the first command's update needs from its state. In lockstep the plant
    /// is waiting on the next state by then and republishes only that one, so
    /// without this a restarted observer never sees the state it needs.
    #[serde(default)]
    pub first_state_rudder_rad: Option<f64>,
}

/// The observer's state after consuming command k, rebuilt from its estimate k and
/// state k: what a restarted observer resumes from.
pub fn state_after(e: &ObserverEstimate, s: &ShipState) -> FtdoState {
    FtdoState {
        z: e.z,
        delta_hat: e.delta_hat,
        w: e.w,
        rudder_previous_rad: s.rudder_rad,
        has_previous: true,
        q: e.q,
    }
}

/// The observer's input from command k and state k (for the applied rudder).
pub fn input_from(c: &RudderCommand, s: &ShipState) -> ObserverInput {
    ObserverInput {
        s_increment: c.s_increment,
        has_increment: c.flags & command_flags::HAS_INCREMENT != 0,
        a: c.a,
        a_previous: c.a_previous,
        b: c.b,
        rudder_applied_rad: s.rudder_rad,
    }
}

/// The estimate sample after consuming command `c`; stamps are the shell's.
pub fn estimate_sample(out: &ObserverOutput, c: &RudderCommand) -> ObserverEstimate {
    ObserverEstimate {
        layout_version: LAYOUT_VERSION,
        command_sequence: c.state_sequence,
        delta_hat: out.delta_hat,
        q: out.q,
        z: out.z,
        w: out.w,
        ..ObserverEstimate::default()
    }
}
