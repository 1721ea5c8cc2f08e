//! The plant as a process: its configuration file (written by the supervisor from
//! a scenario), those of the other processes that can fill the plant's slot (the
//! sensor bridge, the NMEA ship), and the conversion of its state into the
//! [`ipc_types::ShipState`] sample. The offline closed loop uses the same functions, so both paths produce
//! the same samples bit for bit.

use std::path::PathBuf;

use ipc_types::{refusal, state_flags, RudderCommand, ShipState, LAYOUT_VERSION};
use serde::{Deserialize, Serialize};

use crate::{
    ConfigError, Environment, EnvironmentConfig, IntegrationSettings, MmgModel, Plant, PlantState,
    Ship,
};

/// Configuration of the plant process.
#[derive(Debug, Clone, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PlantProcessConfig {
    /// Ship file.
    pub ship_file: PathBuf,
    /// Rudder variant (None = the default rudder).
    pub rudder_variant: Option<String>,
    /// Environment.
    pub environment: EnvironmentConfig,
    /// Integration settings.
    pub integration: IntegrationSettings,
    /// Initial state.
    pub initial: PlantState,
    /// Propeller revolutions, held (rev/s).
    pub propeller_rps: f64,
    /// Plant steps per control period.
    pub steps_per_period: u32,
    /// Its place in the run (`initial` is state `slot.start_sequence`).
    pub slot: PlantSlot,
}

/// What any process in the plant's slot (the simulated plant or the sensor
/// bridge) is told about its place in the run: one table, `[slot]`, in both
/// configuration files, so a restart is prepared the same way for either.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PlantSlot {
    /// Control periods to run.
    pub periods: u64,
    /// First state sequence (0, or the state a restarted process resumes from).
    #[serde(default)]
    pub start_sequence: u64,
    /// The publish stamp state `start_sequence` had before a restart (ns): a
    /// command answering that publication is still an answer.
    #[serde(default)]
    pub resumed_state_stamp_ns: Option<u64>,
    /// What the process does on its own when commands stop coming.
    #[serde(default)]
    pub command_age: CommandAgeLimit,
    /// A safe state in force before a restart: the rudder it holds (rad). The
    /// restarted process keeps it to the run's end and ignores every command.
    #[serde(default)]
    pub safe_rudder_rad: Option<f64>,
}

impl PlantSlot {
    /// A fresh start of a run of `periods` periods.
    pub fn fresh(periods: u64, command_age: CommandAgeLimit) -> PlantSlot {
        PlantSlot {
            periods,
            start_sequence: 0,
            resumed_state_stamp_ns: None,
            command_age,
            safe_rudder_rad: None,
        }
    }

    /// A restart after state `last`, the last the process published, with the
    /// safe state in force (if any).
    pub fn resuming(self, last: Option<&ShipState>, safe_rudder_rad: Option<f64>) -> PlantSlot {
        PlantSlot {
            start_sequence: last.map_or(self.start_sequence, |s| s.sequence),
            resumed_state_stamp_ns: last
                .map(|s| s.publish_stamp_ns)
                .or(self.resumed_state_stamp_ns),
            safe_rudder_rad,
            ..self
        }
    }
}

/// What a plant (simulated or the bridge) does on its own, whatever the
/// supervisor does, when commands stop coming: after `limit_periods` periods in a
/// row on a held command it takes `action` and keeps it to the run's end, as a
/// safe state ordered by the supervisor would be kept. A frozen controller with a
/// stopped supervisor then holds the rudder `limit_periods` periods, not for ever.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CommandAgeLimit {
    /// Periods in a row without a command before the plant acts (0: never).
    pub limit_periods: u32,
    /// What it does then.
    pub action: CommandAgeAction,
}

impl Default for CommandAgeLimit {
    /// 50 periods (5 s of ship time at the scenarios' 0.1 s), then midships: what
    /// the supervisor does by default at its consecutive-miss limit.
    fn default() -> Self {
        CommandAgeLimit {
            limit_periods: 50,
            action: CommandAgeAction::Midships,
        }
    }
}

/// The plant's own safe state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum CommandAgeAction {
    /// Rudder midships.
    Midships,
    /// Keep the last command.
    Hold,
}

/// No rudder turns beyond a right angle: a command past it is not a command.
pub const MAX_RUDDER_COMMAND_RAD: f64 = std::f64::consts::FRAC_PI_2;

/// Whether a plant may apply command `c` for what it says: of this layout, finite,
/// within a right angle (the steering gear then limits it to the ship's own
/// maximum). A command that is not is refused and the last good one held, as if it
/// had not come.
pub fn command_acceptable(c: &RudderCommand) -> bool {
    value_fault(c).is_none()
}

fn value_fault(c: &RudderCommand) -> Option<u64> {
    if c.layout_version != LAYOUT_VERSION {
        Some(refusal::LAYOUT)
    } else if !c.command_rad.is_finite() {
        Some(refusal::NOT_FINITE)
    } else if c.command_rad.abs() > MAX_RUDDER_COMMAND_RAD {
        Some(refusal::BEYOND_LIMIT)
    } else {
        None
    }
}

/// Published stamps a plant keeps to check late commands against: 64 periods.
pub const STAMPS_KEPT: usize = 64;

/// The states a plant has published, as far as its commands must match them:
/// the one being answered and the stamps of the last [`STAMPS_KEPT`].
#[derive(Debug, Clone)]
pub struct Published {
    /// The latest state's sequence, if one was published.
    latest: Option<u64>,
    /// The first sequence this plant published.
    first: u64,
    /// Publish stamps (ns) by sequence modulo [`STAMPS_KEPT`].
    stamps: [u64; STAMPS_KEPT],
    /// The stamp the first state had when a plant before a restart published it:
    /// the controller may have answered that publication.
    earlier_stamp_ns: Option<u64>,
    /// The latest state has been answered.
    answered: bool,
}

impl Default for Published {
    fn default() -> Published {
        Published::resuming(None)
    }
}

impl Published {
    /// Nothing published yet; `earlier_stamp_ns` as for the field of that name.
    pub fn resuming(earlier_stamp_ns: Option<u64>) -> Published {
        Published {
            latest: None,
            first: 0,
            stamps: [0; STAMPS_KEPT],
            earlier_stamp_ns,
            answered: false,
        }
    }

    /// State `sequence` was published at `stamp_ns`.
    pub fn publish(&mut self, sequence: u64, stamp_ns: u64) {
        if self.latest.is_none() {
            self.first = sequence;
        }
        self.latest = Some(sequence);
        self.stamps[(sequence % STAMPS_KEPT as u64) as usize] = stamp_ns;
        self.answered = false;
    }

    /// The latest state has its command.
    pub fn answer(&mut self) {
        self.answered = true;
    }

    /// Whether `stamp_ns` is one state `k` was published with, or `None` when
    /// `k` is too old to tell.
    fn stamp_matches(&self, k: u64, stamp_ns: u64) -> Option<bool> {
        let latest = self.latest?;
        if k < self.first || latest - k >= STAMPS_KEPT as u64 {
            return None;
        }
        let earlier = k == self.first && self.earlier_stamp_ns == Some(stamp_ns);
        Some(earlier || self.stamps[(k % STAMPS_KEPT as u64) as usize] == stamp_ns)
    }

    /// Why command `c` must not be applied ([`refusal`] code), or `None`. A
    /// command for an earlier state is never applied (it came late, and only
    /// its latency counts), but it must still be an answer to that state.
    pub fn fault(&self, c: &RudderCommand) -> Option<u64> {
        if let Some(code) = value_fault(c) {
            return Some(code);
        }
        let Some(latest) = self.latest else {
            return Some(refusal::FUTURE_STATE);
        };
        if c.state_sequence > latest {
            return Some(refusal::FUTURE_STATE);
        }
        if self.stamp_matches(c.state_sequence, c.state_stamp_ns) == Some(false) {
            Some(refusal::WRONG_STAMP)
        } else if c.state_sequence == latest && self.answered {
            Some(refusal::DUPLICATE)
        } else {
            None
        }
    }
}

/// The plant state in a state sample: what a restarted plant resumes from.
pub fn state_from_sample(s: &ShipState) -> PlantState {
    PlantState {
        t_s: s.t_s,
        x_m: s.x_m,
        y_m: s.y_m,
        heading_rad: s.heading_rad,
        velocity: crate::BodyVelocity {
            u_mps: s.u_water_mps,
            v_mps: s.v_water_mps,
            r_radps: s.r_radps,
        },
        rudder_rad: s.rudder_rad,
    }
}

impl PlantProcessConfig {
    /// Builds the plant. `origin` names the file in errors.
    pub fn build(&self, origin: &std::path::Path) -> Result<Plant, ConfigError> {
        let ship = Ship::load(&self.ship_file, &[], self.rudder_variant.as_deref())?;
        let env = Environment::new(&self.environment, &ship, origin)?;
        let model = MmgModel::new(ship, self.integration.speed_floor_mps);
        Ok(Plant::new(
            model,
            env,
            self.integration,
            self.propeller_rps,
            self.initial,
        ))
    }
}

/// What happened over one control period.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PeriodOutcome {
    /// The command was beyond the gear's limit.
    pub saturated: bool,
    /// The gear was rate-limited in at least one step.
    pub rate_limited: bool,
}

/// Runs one control period of `steps` plant steps with `command_rad`.
pub fn run_period(plant: &mut Plant, command_rad: f64, steps: u32) -> PeriodOutcome {
    let mut o = PeriodOutcome::default();
    for _ in 0..steps {
        let rep = plant.step(command_rad);
        o.saturated |= rep.gear.saturated;
        o.rate_limited |= rep.gear.rate_limited;
    }
    o
}

/// The state sample for step `sequence`; stamps and latencies are the shell's.
pub fn state_sample(plant: &Plant, sequence: u64, last: PeriodOutcome) -> ShipState {
    let s = plant.state();
    let (u_g, v_g) = plant.ground_velocity();
    let mut flags = state_flags::VALID | state_flags::ALL_FRESH;
    if last.saturated {
        flags |= state_flags::RUDDER_SATURATED;
    }
    if last.rate_limited {
        flags |= state_flags::RUDDER_RATE_LIMITED;
    }
    ShipState {
        layout_version: LAYOUT_VERSION,
        flags,
        sequence,
        t_s: s.t_s,
        x_m: s.x_m,
        y_m: s.y_m,
        heading_rad: s.heading_rad,
        u_ground_mps: u_g,
        v_ground_mps: v_g,
        r_radps: s.velocity.r_radps,
        r_dot_radps2: plant.acceleration_now().r_radps,
        rudder_rad: s.rudder_rad,
        u_water_mps: s.velocity.u_mps,
        v_water_mps: s.velocity.v_mps,
        late_command_sequence: ipc_types::NO_LATE_COMMAND,
        ..ShipState::default()
    }
}

/// The configuration file of the bridge in a loop (written by the supervisor).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BridgeProcessConfig {
    /// The `[bridge]` table, complete.
    pub bridge: sensor_bridge::BridgeConfig,
    /// The rudder order before the controller's first command (rad).
    pub initial_order_rad: f64,
    /// The last order, sent when the bridge stops for any reason (the end of the
    /// run, a stop, a SIGTERM, the supervisor's death): the loop no longer steers
    /// (rad).
    pub safe_order_rad: f64,
    /// Its place in the run.
    pub slot: PlantSlot,
}

/// The configuration file of `plant-proc nmea-ship` (written by the supervisor
/// from a scenario's `[nmea_ship]` table).
#[derive(Debug, Clone, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct NmeaShipConfig {
    /// The simulated ship, as the plant process would run it.
    pub plant: PlantProcessConfig,
    /// Its sensors.
    pub sensors: sensor_bridge::sensors::SensorConfig,
    /// `tcp:HOST:PORT`: serve every client that connects (sentences out, rudder
    /// orders in); or `udp:HOST:PORT`: send the sentences there.
    pub serve: String,
    /// With `udp` serving: the UDP port the rudder orders arrive on.
    #[serde(default)]
    pub orders_udp_port: Option<u16>,
    /// Ship time to run (s); none: until a signal ends it.
    #[serde(default)]
    pub duration_s: Option<f64>,
}
