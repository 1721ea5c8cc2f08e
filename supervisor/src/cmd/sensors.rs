//! `supervisor sensors`: every controller through the scenario's sensors (the
//! offline twin of its hardware-in-the-loop run) against its exact-state run.

use std::path::PathBuf;

use control_proc::ControllerKind;
use studies::sensors::{self, Variant};

use super::{found, with_overrides, DocsPage};

/// Its arguments.
#[derive(clap::Args)]
pub(crate) struct Args {
    /// A scenario with an `[nmea_ship]` and a bridge.
    #[arg(long, default_value = "scenarios/paper-hil.toml")]
    scenario: PathBuf,
    /// The ship times to measure over (s), one table each; `0`: the scenario's
    /// whole duration.
    #[arg(long, value_delimiter = ',', default_value = "300,0")]
    durations_s: Vec<f64>,
    /// The rudder filter's corner over each law's own rate in the last variant
    /// (the others run without it).
    #[arg(long, default_value_t = 2.0)]
    rudder_filter_corner: f64,
    /// Override a scenario value (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
    #[command(flatten)]
    docs: DocsPage,
}

impl Args {
    /// Sails every controller on every variant; prints one table per duration.
    pub(crate) fn run(&self) -> anyhow::Result<()> {
        let page = self.docs.start();
        let path = found(&self.scenario)?;
        let mut body = String::new();
        for &d in &self.durations_s {
            let mut o = self.overrides.clone();
            if d > 0.0 {
                o.push(format!("duration_s={d}"));
            }
            let mut runs = Vec::new();
            for kind in ControllerKind::ALL {
                for v in Variant::ALL {
                    runs.push(sensors::sail(
                        &path,
                        &o,
                        kind,
                        v,
                        self.rudder_filter_corner,
                    )?);
                }
            }
            let title = if d > 0.0 {
                format!("## The first {d:.0} s\n\n")
            } else {
                "## The whole run\n\n".to_string()
            };
            let table = format!("{title}{}\n", sensors::markdown(&runs));
            println!("{table}");
            body.push_str(&table);
        }
        if let Some(p) = page {
            let title = format!(
                "Every controller through the sensors of {}{}",
                self.scenario.display(),
                with_overrides(&self.overrides)
            );
            p.write(&title, body.trim_end())?;
        }
        Ok(())
    }
}
