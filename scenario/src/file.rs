//! The scenario file as written (`scenarios/*.toml`): ship, initial state, path,
//! every gain, environment and timing of one closed-loop run. Every table refuses
//! unknown keys.

use std::collections::BTreeMap;
use std::path::PathBuf;

use control_proc::{
    AdaptiveGain, ControllerKind, FuzzyConfig, HelmConfig, ReachingLaw, RudderFilter, SmcGains,
};
use helm_math::{NomotoModel, SlidingSurface, SwitchRule};
use observer_proc::FtdoConfig;
use plant_proc::EnvironmentConfig;
use serde::{Deserialize, Serialize};

/// A scenario file as written.
#[derive(Debug, Clone, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// Short name.
    pub name: String,
    /// What the scenario is for.
    pub description: String,
    /// Ship file, relative to the scenario file.
    pub ship: PathBuf,
    /// Rudder variant of the ship (default: its `[rudder]`).
    #[serde(default)]
    pub rudder_variant: Option<String>,
    /// Controller that `supervisor run` uses.
    pub controller: ControllerKind,
    /// Simulated duration (s).
    pub duration_s: f64,
    /// Time steps.
    pub timing: Timing,
    /// Initial state.
    pub initial: Initial,
    /// Path and switching rule.
    pub guidance: Guidance,
    /// Name of the design model in use, a key of `design_models`.
    pub design_model: String,
    /// Nomoto design models by name (`identified` from the plant, `paper`, ...).
    pub design_models: BTreeMap<String, NomotoModel>,
    /// Controller gains.
    pub control: ControlSection,
    /// Observer gains.
    pub observer: FtdoConfig,
    /// How the metrics are computed.
    pub metrics: MetricsConfig,
    /// Wind, waves, current.
    #[serde(default)]
    pub environment: EnvironmentConfig,
    /// Real-time privileges for `supervisor run` (`--rt` asks for all of them).
    #[serde(default)]
    pub realtime: RealtimeConfig,
    /// What the plant is; without the table, the simulation.
    #[serde(default)]
    pub plant: Option<PlantSection>,
    /// The sensor bridge's settings, over `scenarios/bridge-defaults.toml` (read
    /// when `plant.source = "bridge"`).
    #[serde(default)]
    #[schemars(with = "Option<sensor_bridge::BridgeConfig>")]
    pub bridge: Option<toml::Table>,
    /// A simulated ship that speaks NMEA (`plant-proc nmea-ship`), started before
    /// the loop for the bridge to steer: a hardware-in-the-loop run.
    #[serde(default)]
    pub nmea_ship: Option<NmeaShipSection>,
    /// The track-control system: its limits and the operator's scripted
    /// actions. Without it the loop steers the route from the start.
    #[serde(default)]
    pub pilot: Option<pilot::PilotSetup>,
    /// The loop told to the shore over zenoh (none: no telemetry unless
    /// `supervisor run --telemetry` asks for it).
    #[serde(default)]
    pub telemetry: Option<crate::telemetry::TelemetrySection>,
}

/// The `[nmea_ship]` table.
#[derive(Debug, Clone, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct NmeaShipSection {
    /// `tcp:HOST:PORT` (serve clients) or `udp:HOST:PORT` (send there).
    pub serve: String,
    /// With `udp`: the port the rudder orders arrive on.
    #[serde(default)]
    pub orders_udp_port: Option<u16>,
    /// The sensors.
    pub sensors: sensor_bridge::sensors::SensorConfig,
}

/// Where the ship state comes from.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "lowercase")]
pub enum PlantSource {
    /// The MMG model (`plant-proc run`).
    #[default]
    Sim,
    /// A real ship's sensors through the NMEA bridge (`plant-proc run --bridge`).
    Bridge,
}

/// The `[plant]` table.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PlantSection {
    /// The simulation or the bridge.
    pub source: PlantSource,
    /// What the controller orders while a steering input (position, heading,
    /// velocity, yaw rate) is stale (deg, starboard positive).
    pub stale_input_rudder_deg: f64,
}

/// Real-time privileges the processes ask for (each falls back with a warning).
#[derive(Debug, Clone, Copy, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RealtimeConfig {
    /// SCHED_FIFO priority (1-99); none = the default scheduler.
    #[serde(default)]
    pub fifo_priority: Option<u8>,
    /// Pin plant and controller to CPU 0 and the observer to CPU 1.
    #[serde(default)]
    pub pin: bool,
    /// mlockall.
    #[serde(default)]
    pub mlockall: bool,
    /// Hold /dev/cpu_dma_latency at 0.
    #[serde(default)]
    pub dma_latency_zero: bool,
    /// Timer slack of every loop thread (ns); none = the kernel's default (50 us
    /// for normal threads).
    #[serde(default)]
    pub timer_slack_ns: Option<u64>,
    /// How the processes' receivers wait for a sample (`--wait` overrides).
    #[serde(default)]
    pub wait: WaitChoice,
    /// With `wait = "hybrid"`: how long to spin before sleeping on the event (us).
    #[serde(default = "default_spin_us")]
    pub hybrid_spin_us: u64,
    /// How each loop waits for its period's deadlines (`--tick` overrides).
    #[serde(default)]
    pub tick: TickChoice,
}

fn default_spin_us() -> u64 {
    50
}

impl Default for RealtimeConfig {
    fn default() -> Self {
        RealtimeConfig {
            fifo_priority: None,
            pin: false,
            mlockall: false,
            dma_latency_zero: false,
            timer_slack_ns: None,
            wait: WaitChoice::default(),
            hybrid_spin_us: default_spin_us(),
            tick: TickChoice::default(),
        }
    }
}

/// How a receiver waits (the shells' `--wait`; docs/real-time-loop.md, "Waiting strategies").
#[derive(
    Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "lowercase")]
pub enum WaitChoice {
    /// Sleep on the event until notified.
    #[default]
    Event,
    /// Poll without sleeping.
    Spin,
    /// Poll for `hybrid_spin_us`, then sleep on the event.
    Hybrid,
}

impl WaitChoice {
    /// The name on the shells' command line.
    pub fn name(self) -> &'static str {
        match self {
            WaitChoice::Event => "event",
            WaitChoice::Spin => "spin",
            WaitChoice::Hybrid => "hybrid",
        }
    }
}

/// How a loop keeps its period (the shells' `--tick`; docs/real-time-loop.md,
/// "Keeping the period").
#[derive(
    Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "lowercase")]
pub enum TickChoice {
    /// An absolute `clock_nanosleep` to each deadline.
    #[default]
    Sleep,
    /// A periodic absolute `timerfd`, read once a deadline.
    Timerfd,
}

impl TickChoice {
    /// The name on the shells' command line.
    pub fn name(self) -> &'static str {
        match self {
            TickChoice::Sleep => "sleep",
            TickChoice::Timerfd => "timerfd",
        }
    }
}

/// Controller gains (the design model is chosen by name, see `design_model`).
#[derive(Debug, Clone, Copy, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ControlSection {
    /// Sliding surface.
    pub surface: SlidingSurface,
    /// Reaching law.
    pub reaching: ReachingLaw,
    /// SMC gains.
    pub smc: SmcGains,
    /// Adaptive gain.
    pub adaptive: AdaptiveGain,
    /// Fuzzy smoothing gain.
    pub fuzzy: FuzzyConfig,
    /// helmsman's own controller.
    pub helm: HelmConfig,
    /// The rudder filter of all four controllers, for states from real sensors
    /// (absent: none).
    #[serde(default)]
    pub rudder_filter: RudderFilter,
}

/// Time steps.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Timing {
    /// Plant RK4 step (s).
    pub plant_step_s: f64,
    /// Control period (s), a whole multiple of the plant step.
    pub control_period_s: f64,
    /// U -> 0 guard of the plant (m/s).
    pub speed_floor_mps: f64,
}

/// Initial state and propulsion.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Initial {
    /// North (m).
    pub x_m: f64,
    /// East (m).
    pub y_m: f64,
    /// Heading (deg).
    pub heading_deg: f64,
    /// Surge through the water (m/s).
    pub u_mps: f64,
    /// Sway through the water (m/s).
    pub v_mps: f64,
    /// Yaw rate (deg/s).
    pub r_dps: f64,
    /// Rudder angle (deg).
    pub rudder_deg: f64,
    /// Propeller revolutions, held constant (rpm).
    pub propeller_rpm: f64,
}

/// Path.
#[derive(Debug, Clone, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Guidance {
    /// Waypoints [north, east] (m); or leave it out and name a `route_file`.
    #[serde(default)]
    pub waypoints_m: Vec<[f64; 2]>,
    /// A route from a chart plotter or ECDIS in place of `waypoints_m`: a GPX
    /// file, an RTZ file or NMEA 0183 WPL+RTE sentences (relative to the
    /// scenario's folder). Its waypoints are put in the loop's local frame.
    #[serde(default)]
    pub route_file: Option<PathBuf>,
    /// Latitude of the local frame's origin for `route_file` (deg); default: the
    /// bridge's origin, else the route's first waypoint.
    #[serde(default)]
    pub route_origin_lat_deg: Option<f64>,
    /// Longitude of the local frame's origin for `route_file` (deg).
    #[serde(default)]
    pub route_origin_lon_deg: Option<f64>,
    /// How each turn is planned (`[guidance.turns]`): the path's corners, or arcs.
    #[serde(default)]
    pub turns: crate::turns::TurnPlan,
    /// Segment switching rule.
    pub switching: SwitchRule,
    /// The guidance law of the paper's three controllers: `cross-track` (the
    /// paper's surface), `los` or `ilos` (line of sight; helm has its own).
    #[serde(default)]
    pub law: LawName,
    /// Line-of-sight lookahead Delta in ship lengths (`los`, `ilos`).
    #[serde(default)]
    pub lookahead_ship_lengths: Option<f64>,
    /// Integral gain sigma of `ilos` (dimensionless).
    #[serde(default)]
    pub integral_gain: Option<f64>,
    /// `ilos`: bound of |sigma y_int| and the |e_y| within which it integrates (m).
    #[serde(default)]
    pub integral_limit_m: Option<f64>,
}

/// The guidance law's name in a scenario.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "kebab-case")]
pub enum LawName {
    /// The paper's cross-track surface.
    #[default]
    CrossTrack,
    /// Line of sight.
    Los,
    /// Integral line of sight.
    Ilos,
}

/// Metric definitions.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MetricsConfig {
    /// The extent of a turn for its metrics (m): from this far before the
    /// waypoint, abeam on the leg in, to this far along the leg out, however far
    /// off the path the ship is meanwhile.
    pub turn_window_m: f64,
    /// |e_y| band that counts as settled onto the first segment (m).
    pub settle_band_m: f64,
    /// Half-width of the corridor the tests hold the retuned runs to (m).
    pub corridor_m: f64,
}
