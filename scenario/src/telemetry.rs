//! The `[telemetry]` table: the loop told to the shore over zenoh when a run
//! starts (`supervisor run`; `--telemetry` on its command line overrides the
//! endpoints), and whether the ship takes commands from shore at all. The
//! endpoints' syntax and the ship's name are checked by the supervisor, which
//! owns the link; here, what a file alone can say.

use std::path::{Path, PathBuf};

use helm_config::{ConfigError, Validator};
use serde::{Deserialize, Serialize};

/// The `[telemetry]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TelemetrySection {
    /// zenoh endpoints to listen on, e.g. `["tcp/0.0.0.0:7447"]`.
    #[serde(default)]
    pub listen: Vec<String>,
    /// zenoh endpoints to connect to: a zenoh router, or a shore view that
    /// listens (`supervisor watch --listen`).
    #[serde(default)]
    pub connect: Vec<String>,
    /// The ship's name in every key, `helmsman/<ship>/...` (default: the
    /// scenario file's name).
    #[serde(default)]
    pub ship: Option<String>,
    /// States sent a second (events and alarms go as they happen).
    #[serde(default = "default_rate_hz")]
    pub rate_hz: f64,
    /// Take commands from shore (`supervisor pilot --connect`) signed with the
    /// access key in this file, relative to the scenario's folder; only its
    /// owner may read it. Absent: every command from shore is refused.
    #[serde(default)]
    pub remote_command_key_file: Option<PathBuf>,
}

fn default_rate_hz() -> f64 {
    10.0
}

/// Checks `[telemetry]` of the scenario `path`.
pub(crate) fn validate(v: &Validator, t: &TelemetrySection) -> Result<(), ConfigError> {
    v.require(
        !t.listen.is_empty() || !t.connect.is_empty(),
        "telemetry.listen",
        "no endpoint",
        "at least one endpoint in telemetry.listen or telemetry.connect, e.g. [\"tcp/0.0.0.0:7447\"]",
    )?;
    v.range("telemetry.rate_hz", t.rate_hz, 0.1, 100.0)?;
    if let Some(f) = key_file(v.path, t) {
        v.require(
            f.is_file(),
            "telemetry.remote_command_key_file",
            f.display(),
            "a file that exists (the access key shore clients sign their commands with)",
        )?;
    }
    Ok(())
}

/// The access key's file, resolved against the scenario's folder.
pub fn key_file(scenario: &Path, t: &TelemetrySection) -> Option<PathBuf> {
    let f = t.remote_command_key_file.as_ref()?;
    Some(scenario.parent().unwrap_or(Path::new(".")).join(f))
}
