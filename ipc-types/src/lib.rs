//! # ipc-types
//!
//! The bottom layer of helmsman: the fixed-layout samples the processes exchange
//! over iceoryx2 publish/subscribe, their service names, and the exit codes. No heap,
//! no pointers: every sample is `#[repr(C)]`, `Copy`, `ZeroCopySend`, with a pinned
//! type name that carries the layout version, so a process built against another
//! layout is refused when it opens the service (iceoryx2 compares name, size and
//! alignment). `tests/layout.rs` pins sizes, alignments and offsets.

#[cfg(feature = "zero-copy")]
use iceoryx2::prelude::ZeroCopySend;

/// Version of the sample layouts; bump it, and the type names, on any change.
pub const LAYOUT_VERSION: u32 = 10;

/// [`ShipState::late_command_sequence`] when no late command arrived.
pub const NO_LATE_COMMAND: u64 = u64::MAX;

/// Bit flags of [`ShipState::flags`].
pub mod state_flags {
    /// Position, heading and velocities are valid.
    pub const VALID: u32 = 1;
    /// The rudder command was saturated in the last period.
    pub const RUDDER_SATURATED: u32 = 2;
    /// The steering gear was rate-limited in the last period.
    pub const RUDDER_RATE_LIMITED: u32 = 4;
    /// The last period ran on a held command (the new one had not arrived).
    pub const COMMAND_HELD: u32 = 8;
    /// The state comes from sensors (the NMEA bridge), not from the simulation.
    pub const FROM_SENSORS: u32 = 16;
    /// The plant is in a safe state ordered by the supervisor (commands ignored).
    pub const SAFE_STATE: u32 = 32;
    /// The position is fresh (within its age limit; always, in simulation).
    pub const POSITION_FRESH: u32 = 64;
    /// The heading is fresh.
    pub const HEADING_FRESH: u32 = 128;
    /// Surge and sway (speed and course over ground with the heading) are fresh.
    pub const VELOCITY_FRESH: u32 = 256;
    /// The yaw rate is fresh (received, or fitted to a fresh heading).
    pub const YAW_RATE_FRESH: u32 = 512;
    /// The rudder angle is a fresh measurement (otherwise: the last order sent).
    pub const RUDDER_FRESH: u32 = 1024;
    /// The yaw rate was fitted to the heading history (no rate-of-turn sensor).
    pub const YAW_RATE_FROM_HEADING: u32 = 2048;
    /// A command for the last period arrived but was refused (not finite, beyond
    /// 90 deg, or of another layout); the last good one was held.
    pub const COMMAND_REJECTED: u32 = 4096;
    /// Everything the controller steers on; without all of it, it commands the
    /// safe rudder instead.
    pub const STEERING_INPUTS: u32 =
        POSITION_FRESH | HEADING_FRESH | VELOCITY_FRESH | YAW_RATE_FRESH;
    /// Every measurement fresh: what the simulated plant always publishes.
    pub const ALL_FRESH: u32 = STEERING_INPUTS | RUDDER_FRESH;
}

/// Ship state k, published by the plant (or the sensor bridge).
#[derive(Debug, Clone, Copy, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
#[cfg_attr(
    feature = "zero-copy",
    derive(ZeroCopySend),
    type_name("helmsman::ShipState::v10")
)]
#[repr(C)]
pub struct ShipState {
    /// Always [`LAYOUT_VERSION`].
    pub layout_version: u32,
    /// [`state_flags`].
    pub flags: u32,
    /// Step number k.
    pub sequence: u64,
    /// Monotonic clock at publication (ns).
    pub publish_stamp_ns: u64,
    /// Commands that had not arrived in time so far.
    pub deadline_misses: u64,
    /// Arrival at the plant of the command applied over the last period minus the
    /// publish stamp of the state it answered (ns); 0 if the command was held.
    pub command_latency_ns: u64,
    /// Wake-up lateness of the plant's last tick against its absolute deadline (ns).
    pub wake_lateness_ns: u64,
    /// A command that arrived after its deadline during the last period: the
    /// sequence of the state it answered ([`NO_LATE_COMMAND`] if none came).
    pub late_command_sequence: u64,
    /// That late command's arrival at the plant minus the publish stamp of its state
    /// (ns): the loop latency of the period that missed it.
    pub late_command_latency_ns: u64,
    /// Commands the plant has refused so far (not finite, beyond its limit, or of
    /// another layout): a count, so two refusals within one period are two.
    pub refused_commands: u64,
    /// Why the last of them was refused: a [`refusal`] code (0 if none was).
    pub last_refusal: u64,
    /// Ship time (s).
    pub t_s: f64,
    /// North (m).
    pub x_m: f64,
    /// East (m).
    pub y_m: f64,
    /// Heading, continuous (rad).
    pub heading_rad: f64,
    /// Surge over ground, body axes (m/s).
    pub u_ground_mps: f64,
    /// Sway over ground, body axes (m/s).
    pub v_ground_mps: f64,
    /// Yaw rate (rad/s).
    pub r_radps: f64,
    /// Yaw acceleration at this state (rad/s^2), for the true uncertainty.
    pub r_dot_radps2: f64,
    /// Applied rudder angle (rad).
    pub rudder_rad: f64,
    /// Surge through the water (m/s).
    pub u_water_mps: f64,
    /// Sway through the water (m/s).
    pub v_water_mps: f64,
    /// Sensor samples the bridge has refused so far as implausible (a position,
    /// heading, speed, course or rate of turn the ship cannot have reached since
    /// the last one taken); 0 in simulation.
    pub refused_sensor_samples: u64,
    /// What the last of them was: a [`sensor_refusal`] code (0 if none was).
    pub last_sensor_refusal: u64,
    /// Rudder orders the bridge has sent to the steering system so far (HTC/ROR
    /// sentences); 0 in simulation and when orders go nowhere.
    pub orders_sent: u64,
    /// Rudder orders the bridge could not send so far (the steering system's
    /// link refused or failed them); 0 in simulation.
    pub orders_failed: u64,
}

/// Rudder command k, published by the controller in answer to state k.
#[derive(Debug, Clone, Copy, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
#[cfg_attr(
    feature = "zero-copy",
    derive(ZeroCopySend),
    type_name("helmsman::RudderCommand::v10")
)]
#[repr(C)]
pub struct RudderCommand {
    /// Always [`LAYOUT_VERSION`].
    pub layout_version: u32,
    /// [`command_flags`].
    pub flags: u32,
    /// The state sequence this answers.
    pub state_sequence: u64,
    /// That state's publish stamp (ns), echoed for the loop latency.
    pub state_stamp_ns: u64,
    /// Monotonic clock at publication (ns).
    pub publish_stamp_ns: u64,
    /// Time the control step took (ns).
    pub compute_ns: u64,
    /// When the controller received the state (ns).
    pub state_received_ns: u64,
    /// Active segment.
    pub segment: u64,
    /// Rudder command after saturation (rad).
    pub command_rad: f64,
    /// Unsaturated demand (rad).
    pub demand_rad: f64,
    /// s (rad).
    pub s: f64,
    /// A (rad/s).
    pub a: f64,
    /// A of the previous step on the active segment (rad/s).
    pub a_previous: f64,
    /// B (1/s).
    pub b: f64,
    /// s increment since the previous step, one segment (rad).
    pub s_increment: f64,
    /// h or h_hat (rad/s).
    pub h_hat: f64,
    /// rho or rho_hat (rad/s).
    pub rho_hat: f64,
    /// Delta_hat subtracted (rad/s): 0 unless AF-SMC + FTDO.
    pub delta_hat_used: f64,
    /// The observer estimate the controller had at this step (rad/s).
    pub delta_hat_input: f64,
    /// Cross-track error (m).
    pub e_y_m: f64,
    /// Heading error (rad).
    pub e_psi_rad: f64,
    /// Along-track distance on the active segment (m).
    pub along_m: f64,
    /// h_hat after this step's adaptation, so a restarted controller resumes exactly.
    pub h_hat_next: f64,
    /// States this controller process has refused so far (a sequence that went
    /// back, a stamp older than its predecessor's or from the future).
    pub refused_states: u64,
    /// helm: the integral LOS state after this step (m), for a restart.
    pub integral_m: f64,
    /// helm: the filtered crab angle after this step (rad), for a restart.
    pub crab_rad: f64,
    /// helm: the desired heading (rad; NaN for the paper's controllers).
    pub heading_desired_rad: f64,
    /// The track-control system's mode after this step: a [`pilot_mode`] code
    /// ([`pilot_mode::NONE`] when the scenario has no `[pilot]`).
    pub pilot_mode: u32,
    /// The alarms active after this step, one bit each (bit i: the alarm of
    /// `ALR` number 101 + i).
    pub alarms_active: u32,
    /// The alarms shown and not yet acknowledged, bits as `alarms_active`.
    pub alarms_unacknowledged: u32,
    /// Unused, zero.
    pub reserved: u32,
    /// The set heading of heading control (rad; NaN in the other modes).
    pub set_heading_rad: f64,
    /// Pilot events published so far ([`PilotEvent::sequence`] of the last).
    pub pilot_events: u64,
    /// The route waiting for the operator's acceptance ([`RouteOffer::id`]; 0:
    /// none).
    pub route_offered: u64,
    /// The route in force ([`RouteOffer::id`]; 0: the scenario's).
    pub route: u64,
}

/// What the bridge refused as implausible: values of
/// [`ShipState::last_sensor_refusal`].
pub mod sensor_refusal {
    /// A position fix.
    pub const POSITION: u64 = 1;
    /// A heading.
    pub const HEADING: u64 = 2;
    /// A speed over ground.
    pub const SPEED: u64 = 3;
    /// A course over ground.
    pub const COURSE: u64 = 4;
    /// A rate of turn.
    pub const RATE_OF_TURN: u64 = 5;

    /// The quantity in words, for the supervisor's events.
    pub fn describe(code: u64) -> &'static str {
        match code {
            POSITION => "a position fix",
            HEADING => "a heading",
            SPEED => "a speed over ground",
            COURSE => "a course over ground",
            RATE_OF_TURN => "a rate of turn",
            _ => "an unknown quantity",
        }
    }
}

/// Why the plant refused a command: values of [`ShipState::last_refusal`].
pub mod refusal {
    /// The command or its demand is not a finite number.
    pub const NOT_FINITE: u64 = 1;
    /// The command is beyond 90 deg.
    pub const BEYOND_LIMIT: u64 = 2;
    /// The sample has another layout version.
    pub const LAYOUT: u64 = 3;
    /// It answers a state that has not been published yet.
    pub const FUTURE_STATE: u64 = 4;
    /// It answers the current state but carries another state's stamp.
    pub const WRONG_STAMP: u64 = 5;
    /// A second command for the same state (the first one stands).
    pub const DUPLICATE: u64 = 6;

    /// The reason in words, for the supervisor's events.
    pub fn describe(code: u64) -> &'static str {
        match code {
            NOT_FINITE => "not a finite number",
            BEYOND_LIMIT => "beyond 90 deg",
            LAYOUT => "of another layout",
            FUTURE_STATE => "for a state not yet published",
            WRONG_STAMP => "with a stamp that is not its state's",
            DUPLICATE => "a second command for the same state",
            _ => "for an unknown reason",
        }
    }
}

/// Flags of [`RudderCommand::flags`].
pub mod command_flags {
    /// The demand exceeded the rudder limit.
    pub const SATURATED: u32 = 1;
    /// `s_increment` and `a_previous` are valid.
    pub const HAS_INCREMENT: u32 = 2;
    /// The state lacked a fresh steering input: this is the safe rudder, not a
    /// control step.
    pub const STALE_INPUT: u32 = 4;
    /// Not a track-control step (the pilot is in standby or heading control):
    /// the surface terms are not valid, and the observer holds its estimate.
    pub const NOT_TRACKING: u32 = 8;
    /// Standby: the autopilot gives no rudder order (the operator steers); a
    /// bridge sends none, a simulated plant applies `command_rad` (midships) as
    /// a helmsman holding the wheel there would.
    pub const STANDBY: u32 = 16;
}

/// Observer estimate after command k, for the controller's step k+1.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[cfg_attr(
    feature = "zero-copy",
    derive(ZeroCopySend),
    type_name("helmsman::ObserverEstimate::v10")
)]
#[repr(C)]
pub struct ObserverEstimate {
    /// Always [`LAYOUT_VERSION`].
    pub layout_version: u32,
    /// Unused, zero.
    pub flags: u32,
    /// The command sequence this update consumed.
    pub command_sequence: u64,
    /// Monotonic clock at publication (ns).
    pub publish_stamp_ns: u64,
    /// Time the update took (ns).
    pub compute_ns: u64,
    /// When the observer received the command (ns).
    pub command_received_ns: u64,
    /// Delta_hat (rad/s).
    pub delta_hat: f64,
    /// The integral sliding manifold q = n z_dot + a z after this update.
    pub manifold: f64,
    /// z = s - mu, the surface's error against the known dynamics (rad).
    pub surface_error_rad: f64,
    /// The super-twisting law's integral state w.
    pub twisting_integral: f64,
}

/// Which process a heartbeat comes from.
pub mod process_id {
    /// The plant (or sensor bridge).
    pub const PLANT: u32 = 1;
    /// The controller.
    pub const CONTROLLER: u32 = 2;
    /// The observer.
    pub const OBSERVER: u32 = 3;
}

/// Heartbeat, one per loop iteration of every process.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[cfg_attr(
    feature = "zero-copy",
    derive(ZeroCopySend),
    type_name("helmsman::Heartbeat::v10")
)]
#[repr(C)]
pub struct Heartbeat {
    /// Always [`LAYOUT_VERSION`].
    pub layout_version: u32,
    /// [`process_id`].
    pub process: u32,
    /// Iterations so far.
    pub sequence: u64,
    /// Monotonic clock at publication (ns).
    pub stamp_ns: u64,
    /// Compute time of the last step (ns).
    pub last_compute_ns: u64,
    /// How late the last wake-up was against its absolute deadline (ns).
    pub last_wake_lateness_ns: u64,
    /// [`heartbeat_state`].
    pub state: u32,
    /// Real-time privileges in force: [`rt_flags`].
    pub rt_flags: u32,
}

/// Values of [`Heartbeat::state`].
pub mod heartbeat_state {
    /// The process has just taken a step (compute time and lateness are valid).
    pub const STEPPED: u32 = 1;
    /// The process has finished its run.
    pub const FINISHED: u32 = 2;
    /// The process is waiting on a peer (no step, so no compute time).
    pub const WAITING: u32 = 3;
}

/// Bits of [`Heartbeat::rt_flags`].
pub mod rt_flags {
    /// SCHED_FIFO.
    pub const FIFO: u32 = 1;
    /// Pinned to a CPU.
    pub const PINNED: u32 = 2;
    /// mlockall.
    pub const MLOCKALL: u32 = 4;
    /// /dev/cpu_dma_latency held at 0.
    pub const DMA_LATENCY_ZERO: u32 = 8;
    /// Timer slack set.
    pub const TIMER_SLACK: u32 = 16;
}

/// A request from the supervisor to every process.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[cfg_attr(
    feature = "zero-copy",
    derive(ZeroCopySend),
    type_name("helmsman::SupervisorRequest::v10")
)]
#[repr(C)]
pub struct SupervisorRequest {
    /// Always [`LAYOUT_VERSION`].
    pub layout_version: u32,
    /// [`request`].
    pub request: u32,
    /// Monotonic clock at publication (ns).
    pub stamp_ns: u64,
    /// For [`request::RESTART_GRACE`]: the periods of grace (0 otherwise).
    pub periods: u64,
}

/// Values of [`SupervisorRequest::request`].
pub mod request {
    /// Finish the current step and exit.
    pub const STOP: u32 = 1;
    /// Safe state: the plant puts the rudder midships and ignores commands from now on.
    pub const SAFE_MIDSHIPS: u32 = 2;
    /// Safe state: the plant holds the last command it had and ignores new ones.
    pub const SAFE_HOLD: u32 = 3;
    /// The supervisor is restarting the controller: the plant holds the last
    /// command for up to [`super::SupervisorRequest::periods`] periods (or until a
    /// command comes) before its command age limit counts again, because a
    /// process start takes longer than the limit at a fast real-time factor.
    pub const RESTART_GRACE: u32 = 4;
}

/// Service names, all under one root so a prefix isolates a whole run.
pub mod service {
    /// Ship state samples (publish/subscribe and its event).
    pub const SHIP_STATE: &str = "helmsman/ship_state";
    /// Rudder command samples.
    pub const RUDDER_COMMAND: &str = "helmsman/rudder_command";
    /// Observer estimates.
    pub const OBSERVER_ESTIMATE: &str = "helmsman/observer_estimate";
    /// Heartbeats of all processes.
    pub const HEARTBEAT: &str = "helmsman/heartbeat";
    /// Supervisor requests.
    pub const SUPERVISOR: &str = "helmsman/supervisor";
    /// Operator commands to the track-control system.
    pub const PILOT_COMMAND: &str = "helmsman/pilot_command";
    /// What the track-control system did: mode changes, replies, alarms.
    pub const PILOT_EVENT: &str = "helmsman/pilot_event";
    /// Routes offered to the running loop.
    pub const ROUTE_OFFER: &str = "helmsman/route_offer";
}

mod pilot;
pub use pilot::{
    pilot_command, pilot_event, pilot_mode, PilotCommand, PilotEvent, RouteOffer,
    MAX_ROUTE_WAYPOINTS,
};

/// Process exit codes shared by the shells and the supervisor.
pub mod exit_code {
    /// Normal end.
    pub const OK: i32 = 0;
    /// Stopped by a signal or a supervisor request before the end of the run.
    pub const STOPPED: i32 = 1;
    /// Bad configuration (file, key or value).
    pub const CONFIG: i32 = 2;
    /// IPC could not be set up (service open/create failed).
    pub const IPC: i32 = 3;
    /// A peer vanished or a wait timed out.
    pub const PEER_LOST: i32 = 4;
}
