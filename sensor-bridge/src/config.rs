//! The bridge's settings: `scenarios/bridge-defaults.toml` (compiled in), with a
//! scenario's `[bridge]` table or a `--config` file over it.

use std::path::Path;

use helm_config::{ConfigError, Validator};
use serde::{Deserialize, Serialize};

use super::endpoints::{Input, Output, Speed};
use super::gate::GateConfig;
use super::navfilter::FilterConfig;

/// The defaults, with their units and meaning, as shipped.
pub const DEFAULTS_TOML: &str = include_str!("../../scenarios/bridge-defaults.toml");

/// Half a day bounds a clock step: beyond it, midnight is ambiguous.
const DAY_S: f64 = 86_400.0;

/// Input format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum LogFormat {
    /// NMEA 0183 sentences.
    Nmea0183,
    /// canboat PLAIN/FAST NMEA 2000 lines.
    N2kPlain,
    /// NMEA 2000 CAN frames as `candump -L` logs them (SocketCAN).
    Candump,
    /// NMEA 2000 CAN frames as a Yacht Devices YDWG-02 gateway sends them (raw).
    Ydwg,
    /// NMEA 2000 messages in Actisense's N2K ASCII.
    ActisenseAscii,
}

/// A rudder-order sentence.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
pub enum OrderSentence {
    /// Heading/track control command, steering mode R (direct rudder).
    #[serde(rename = "HTC")]
    Htc,
    /// Rudder order.
    #[serde(rename = "ROR")]
    Ror,
}

/// The `[bridge]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BridgeConfig {
    /// `udp:PORT`, `tcp:HOST:PORT`, `serial:DEVICE@BAUD` or `replay:FILE`.
    #[schemars(with = "String")]
    pub input: Input,
    /// Input format.
    pub format: LogFormat,
    /// `realtime`, `max` or a speed-up factor.
    #[schemars(with = "String")]
    pub replay_speed: Speed,
    /// Pacing of untimed logs (baud, 10 bits per character).
    pub untimed_baud: u32,
    /// A step of a log's time of day larger than this is a broken clock, taken as
    /// one second on (s).
    pub max_clock_step_s: f64,
    /// More lines than this within one second of a log's own time is a broken
    /// clock (lines/s).
    pub max_lines_per_log_s: f64,
    /// 0: a replay keeps its log's times; above 0: every line of it this rate
    /// apart, its times ignored, for a log whose clock is broken (lines/s).
    pub pace_lines_hz: f64,
    /// `udp:HOST:PORT`, `tcp:HOST:PORT` or `none`.
    #[schemars(with = "String")]
    pub output: Output,
    /// Talker ID of the orders (two letters).
    pub talker: String,
    /// Sentences per order.
    pub order_sentences: Vec<OrderSentence>,
    /// An alarm's `ALR` goes again this often while it is active or
    /// unacknowledged (s).
    pub alarm_repeat_s: f64,
    /// +1 or -1: the sign of a starboard rudder angle in the input.
    pub rudder_sign: f64,
    /// A position older than this is stale (s).
    pub position_stale_s: f64,
    /// A heading older than this is stale (s).
    pub heading_stale_s: f64,
    /// A speed or course over ground older than this is stale (s).
    pub velocity_stale_s: f64,
    /// A rate of turn older than this is stale (s).
    pub yaw_rate_stale_s: f64,
    /// A rudder angle older than this is stale (s).
    pub rudder_stale_s: f64,
    /// Heading history the yaw rate is fitted over when no ROT arrives (s).
    pub yaw_rate_window_s: f64,
    /// Below this speed over ground the course is noise: drift is taken as zero (m/s).
    pub min_sog_for_cog_mps: f64,
    /// Variation for magnetic headings that carry none (deg, east positive); without
    /// it, the variation last sent by the GNSS (RMC) is used.
    #[serde(default)]
    pub magnetic_variation_deg: Option<f64>,
    /// The address a `udp:PORT` input listens on: loopback unless the data really
    /// comes from another machine (then that interface's address, or 0.0.0.0).
    pub listen_address: String,
    /// Senders whose datagrams a `udp:PORT` input takes (IP addresses); empty:
    /// every sender that reaches the listening address.
    #[serde(default)]
    pub allowed_senders: Vec<String>,
    /// A line sent after each TCP connect, for servers that talk only when asked
    /// (gpsd: `?WATCH={"enable":true,"nmea":true}`).
    #[serde(default)]
    pub tcp_greeting: Option<String>,
    /// Origin latitude (deg).
    #[serde(default)]
    pub origin_lat_deg: Option<f64>,
    /// Origin longitude (deg).
    #[serde(default)]
    pub origin_lon_deg: Option<f64>,
    /// What the ship can physically do, against which every sample is judged
    /// (`[bridge.plausibility]`).
    pub plausibility: GateConfig,
    /// The navigation filter (`[bridge.filter]`).
    pub filter: FilterConfig,
}

impl BridgeConfig {
    /// The shipped defaults.
    pub fn defaults() -> BridgeConfig {
        // The file is part of the binary and tested (`defaults_parse`).
        toml::from_str(DEFAULTS_TOML).unwrap_or_else(|e| panic!("bridge-defaults.toml: {e}"))
    }

    /// The defaults with `table` (a `[bridge]` table) over them; `origin` names the
    /// file in errors.
    pub fn with_table(
        table: Option<&toml::Table>,
        origin: &Path,
    ) -> Result<BridgeConfig, ConfigError> {
        let mut merged: toml::Table =
            DEFAULTS_TOML
                .parse()
                .map_err(|e: toml::de::Error| ConfigError::Parse {
                    path: origin.to_path_buf(),
                    message: e.to_string(),
                })?;
        merge(&mut merged, table.into_iter().flatten());
        check_forms(&merged, origin)?;
        let cfg: BridgeConfig =
            merged
                .try_into()
                .map_err(|e: toml::de::Error| ConfigError::Parse {
                    path: origin.to_path_buf(),
                    message: format!("[bridge] {}", e.message()),
                })?;
        cfg.validate(origin)?;
        Ok(cfg)
    }

    /// Reads a file holding a `[bridge]` table (a scenario) or the keys at its top.
    pub fn load(path: &Path) -> Result<BridgeConfig, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|e| ConfigError::Io {
            path: path.to_path_buf(),
            source: e,
        })?;
        let doc: toml::Table = text
            .parse()
            .map_err(|e: toml::de::Error| ConfigError::Parse {
                path: path.to_path_buf(),
                message: e.to_string(),
            })?;
        match doc.get("bridge") {
            Some(toml::Value::Table(t)) => Self::with_table(Some(t), path),
            _ => Self::with_table(Some(&doc), path),
        }
    }

    /// Checks every value against its range and every address against its form.
    pub fn validate(&self, origin: &Path) -> Result<(), ConfigError> {
        let v = Validator { path: origin };
        for (key, value, hi) in [
            ("bridge.position_stale_s", self.position_stale_s, 600.0),
            ("bridge.heading_stale_s", self.heading_stale_s, 600.0),
            ("bridge.velocity_stale_s", self.velocity_stale_s, 600.0),
            ("bridge.yaw_rate_stale_s", self.yaw_rate_stale_s, 600.0),
            ("bridge.rudder_stale_s", self.rudder_stale_s, 600.0),
            ("bridge.yaw_rate_window_s", self.yaw_rate_window_s, 60.0),
            ("bridge.alarm_repeat_s", self.alarm_repeat_s, 3600.0),
            (
                "bridge.max_clock_step_s",
                self.max_clock_step_s,
                DAY_S / 2.0,
            ),
        ] {
            v.positive(key, value, hi)?;
        }
        v.range(
            "bridge.min_sog_for_cog_mps",
            self.min_sog_for_cog_mps,
            0.0,
            10.0,
        )?;
        if self.rudder_sign != 1.0 && self.rudder_sign != -1.0 {
            return Err(v.expected("bridge.rudder_sign", "1.0 or -1.0", self.rudder_sign));
        }
        if let Some(m) = self.magnetic_variation_deg {
            v.range("bridge.magnetic_variation_deg", m, -180.0, 180.0)?;
        }
        match (self.origin_lat_deg, self.origin_lon_deg) {
            (Some(a), Some(o)) => {
                v.range("bridge.origin_lat_deg", a, -90.0, 90.0)?;
                v.range("bridge.origin_lon_deg", o, -180.0, 180.0)?;
            }
            (None, None) => {}
            _ => {
                return Err(v.expected(
                    "bridge.origin_lat_deg",
                    "both origin_lat_deg and origin_lon_deg, or neither",
                    "one of them",
                ))
            }
        }
        if self.talker.len() != 2 || !self.talker.bytes().all(|b| b.is_ascii_uppercase()) {
            return Err(v.expected(
                "bridge.talker",
                "two upper-case letters such as AG",
                &self.talker,
            ));
        }
        v.positive("bridge.untimed_baud", f64::from(self.untimed_baud), 1.0e7)?;
        v.positive(
            "bridge.max_lines_per_log_s",
            self.max_lines_per_log_s,
            1.0e7,
        )?;
        v.range("bridge.pace_lines_hz", self.pace_lines_hz, 0.0, 1.0e6)?;
        self.plausibility.validate(&v)?;
        self.validate_filter(&v)?;
        self.validate_addresses(&v)
    }

    fn validate_filter(&self, v: &Validator) -> Result<(), ConfigError> {
        let f = &self.filter;
        for (key, value, hi) in [
            ("bridge.filter.position_noise_m", f.position_noise_m, 1.0e4),
            ("bridge.filter.heading_noise_deg", f.heading_noise_deg, 90.0),
            ("bridge.filter.rot_noise_dps", f.rot_noise_dps, 90.0),
            ("bridge.filter.sog_noise_mps", f.sog_noise_mps, 100.0),
            ("bridge.filter.cog_noise_deg", f.cog_noise_deg, 180.0),
            (
                "bridge.filter.yaw_acceleration_noise_dps2",
                f.yaw_acceleration_noise_dps2,
                100.0,
            ),
            (
                "bridge.filter.acceleration_noise_mps2",
                f.acceleration_noise_mps2,
                100.0,
            ),
            ("bridge.filter.nomoto_t_s", f.nomoto_t_s, 1.0e5),
            ("bridge.filter.outlier_nis", f.outlier_nis, 1.0e6),
            (
                "bridge.filter.initial_yaw_rate_sigma_dps",
                f.initial_yaw_rate_sigma_dps,
                90.0,
            ),
            (
                "bridge.filter.initial_speed_sigma_mps",
                f.initial_speed_sigma_mps,
                100.0,
            ),
            ("bridge.filter.max_prediction_s", f.max_prediction_s, 600.0),
        ] {
            v.positive(key, value, hi)?;
        }
        v.range("bridge.filter.nomoto_k_per_s", f.nomoto_k_per_s, 0.0, 10.0)?;
        let l = &f.latency;
        for (key, value) in [
            ("bridge.filter.latency.position_s", l.position_s),
            ("bridge.filter.latency.heading_s", l.heading_s),
            ("bridge.filter.latency.rate_of_turn_s", l.rate_of_turn_s),
            ("bridge.filter.latency.velocity_s", l.velocity_s),
        ] {
            // Compensated to first order: beyond a few seconds the ship has
            // turned too far for a straight extrapolation back.
            v.range(key, value, 0.0, 5.0)?;
        }
        v.positive(
            "bridge.filter.restart_after_refusals",
            f64::from(f.restart_after_refusals),
            1.0e6,
        )
    }

    /// Checks the listening address and the allowed senders against their forms
    /// (the input, the output and the replay speed are typed when they load).
    fn validate_addresses(&self, v: &Validator) -> Result<(), ConfigError> {
        self.listen()
            .map_err(|e| v.expected("bridge.listen_address", &e, &self.listen_address))?;
        self.senders().map_err(|e| {
            v.expected(
                "bridge.allowed_senders",
                &e,
                self.allowed_senders.join(", "),
            )
        })?;
        Ok(())
    }

    /// The listening address, parsed.
    pub fn listen(&self) -> Result<std::net::IpAddr, String> {
        self.listen_address
            .parse()
            .map_err(|_| "an IP address such as 127.0.0.1 or 0.0.0.0".to_string())
    }

    /// The allowed senders, parsed.
    pub fn senders(&self) -> Result<Vec<std::net::IpAddr>, String> {
        self.allowed_senders
            .iter()
            .map(|a| {
                a.parse()
                    .map_err(|_| format!("IP addresses such as 127.0.0.1 (not {a:?})"))
            })
            .collect()
    }

    /// A `replay:FILE` input names a non-empty regular file: a missing, empty or
    /// folder replay would otherwise start a loop that never has data. `origin`
    /// names the scenario in the error.
    pub fn check_replay(&self, origin: &Path) -> Result<(), ConfigError> {
        let Input::Replay(p) = &self.input else {
            return Ok(());
        };
        let problem = match std::fs::metadata(p) {
            Err(e) => format!("cannot be read ({e})"),
            Ok(m) if !m.is_file() => "is not a regular file".to_string(),
            Ok(m) if m.len() == 0 => "is empty".to_string(),
            Ok(_) => return Ok(()),
        };
        Err(ConfigError::Invalid {
            path: origin.to_path_buf(),
            key: "bridge.input".into(),
            value: self.input.to_string(),
            expected: format!("a recorded log to replay: {} {problem}", p.display()),
        })
    }

    /// A relative replay path made relative to `base` (the folder of the file that
    /// named it), so a scenario works from any directory.
    pub fn resolve_paths(&mut self, base: &Path) {
        if let Input::Replay(p) = &mut self.input {
            if p.is_relative() {
                *p = base.join(&*p);
            }
        }
    }
}

/// `over` on top of `base`, table by table: a scenario's `[bridge.plausibility]`
/// that sets one key keeps the defaults of the others.
/// The keys typed when they load, checked first so that a wrong one is an error
/// naming the file, the key and the form expected.
fn check_forms(merged: &toml::Table, origin: &Path) -> Result<(), ConfigError> {
    let v = Validator { path: origin };
    let form = |key: &str, parse: &dyn Fn(&str) -> Result<(), String>| match merged
        .get(key)
        .and_then(toml::Value::as_str)
    {
        Some(s) => parse(s).map_err(|e| v.expected(&format!("bridge.{key}"), &e, s)),
        None => Ok(()),
    };
    form("input", &|s| s.parse::<Input>().map(drop))?;
    form("output", &|s| s.parse::<Output>().map(drop))?;
    form("replay_speed", &|s| s.parse::<Speed>().map(drop))
}

fn merge<'a>(base: &mut toml::Table, over: impl Iterator<Item = (&'a String, &'a toml::Value)>) {
    for (k, v) in over {
        match (base.get_mut(k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o.iter()),
            _ => {
                base.insert(k.clone(), v.clone());
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_parse_and_validate() {
        let d = BridgeConfig::defaults();
        d.validate(Path::new("bridge-defaults.toml")).unwrap();
        assert_eq!(d.input, Input::Udp(10110));
        assert_eq!(d.output, Output::None);
    }

    #[test]
    fn bad_values_name_the_key_and_what_was_expected() {
        let mut t = toml::Table::new();
        t.insert("input".into(), "serial:/dev/ttyUSB0".into());
        let e = BridgeConfig::with_table(Some(&t), Path::new("s.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("s.toml") && e.contains("bridge.input") && e.contains("DEVICE@BAUD"),
            "{e}"
        );
        let mut t = toml::Table::new();
        t.insert("heading_stale_s".into(), toml::Value::Float(-1.0));
        let e = BridgeConfig::with_table(Some(&t), Path::new("s.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("bridge.heading_stale_s"), "{e}");
        let mut t = toml::Table::new();
        t.insert("headng_stale_s".into(), toml::Value::Float(1.0));
        let e = BridgeConfig::with_table(Some(&t), Path::new("s.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("headng_stale_s"), "{e}");
    }
}
