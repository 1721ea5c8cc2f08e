//! The recording's writer: the `rerun` crate's file sink. Entities, each on
//! the `ship_time` timeline (seconds of ship time):
//!
//! | entity | what |
//! |---|---|
//! | `track/route` | the waypoints and the legs between them (static) |
//! | `track/ship` | the ship's position, a point per state (east right, north up) |
//! | `heading_deg` | heading, deg from north |
//! | `rudder/ordered_deg`, `rudder/applied_deg` | the rudder ordered by the controller, and at the plant |
//! | `errors/cross_track_m`, `errors/heading_deg` | the controller's errors |
//! | `loop/latency_us` | state publish to command at the plant |
//! | `alarms` | each change of the alarms, one line per alarm shown (warning) |
//! | `pilot/events` | the pilot's answers and events |
//! | `run/summary` | the run's summary.json, at its end |

use std::path::Path;

use ipc_types::{RudderCommand, ShipState};
use rerun::{Color, LineStrips2D, Points2D, RecordingStream, Scalars, TextLog};

use super::Sink;
use crate::watch::state::RunFacts;

/// The timeline every sample is on.
const TIMELINE: &str = "ship_time";

/// A recording being written.
pub(super) struct Rrd {
    rec: RecordingStream,
    /// Log calls the stream refused (kept going: a recording with a gap beats none).
    errors: u64,
    first_error: Option<String>,
}

/// (east, north) in the viewer's 2-D space, whose y axis points down.
fn point(north_m: f64, east_m: f64) -> (f32, f32) {
    (east_m as f32, -north_m as f32)
}

impl Rrd {
    /// A new recording in `file`, named after the run.
    pub(super) fn create(file: &Path, title: &str) -> anyhow::Result<Rrd> {
        let name = if title.is_empty() {
            "helmsman run"
        } else {
            title
        };
        let rec = rerun::RecordingStreamBuilder::new("helmsman")
            .recording_name(name)
            .save(file)
            .map_err(|e| anyhow::anyhow!("creating {}: {e}", file.display()))?;
        Ok(Rrd {
            rec,
            errors: 0,
            first_error: None,
        })
    }

    fn logged<E: std::fmt::Display>(&mut self, r: Result<(), E>) {
        if let Err(e) = r {
            self.errors += 1;
            self.first_error.get_or_insert_with(|| e.to_string());
        }
    }

    fn scalar(&mut self, path: &str, v: f64) {
        if v.is_finite() {
            let r = self.rec.log(path, &Scalars::single(v));
            self.logged(r);
        }
    }
}

impl Sink for Rrd {
    fn facts(&mut self, f: &RunFacts) {
        if f.waypoints.is_empty() {
            return;
        }
        let pts: Vec<(f32, f32)> = f.waypoints.iter().map(|[n, e]| point(*n, *e)).collect();
        let labels: Vec<String> = (0..pts.len()).map(|i| format!("WP{i}")).collect();
        let grey = Color::from_rgb(150, 150, 150);
        let r = self.rec.log_static(
            "track/route",
            &LineStrips2D::new([pts.clone()]).with_colors([grey]),
        );
        self.logged(r);
        let r = self.rec.log_static(
            "track/waypoints",
            &Points2D::new(pts).with_labels(labels).with_colors([grey]),
        );
        self.logged(r);
    }

    fn state(&mut self, s: &ShipState) {
        self.rec.set_duration_secs(TIMELINE, s.t_s);
        let r = self.rec.log(
            "track/ship",
            &Points2D::new([point(s.x_m, s.y_m)]).with_colors([Color::from_rgb(31, 119, 180)]),
        );
        self.logged(r);
        self.scalar("heading_deg", s.heading_rad.to_degrees().rem_euclid(360.0));
        self.scalar("rudder/applied_deg", s.rudder_rad.to_degrees());
        if s.command_latency_ns > 0 {
            self.scalar("loop/latency_us", s.command_latency_ns as f64 / 1e3);
        }
    }

    fn command(&mut self, c: &RudderCommand) {
        self.scalar("rudder/ordered_deg", c.command_rad.to_degrees());
        self.scalar("errors/cross_track_m", c.e_y_m);
        self.scalar("errors/heading_deg", c.e_psi_rad.to_degrees());
    }

    fn alarms(&mut self, lines: &[String]) {
        let text = if lines.is_empty() {
            "no alarm".to_string()
        } else {
            lines.join("\n")
        };
        let level = if lines.is_empty() { "INFO" } else { "WARN" };
        let r = self
            .rec
            .log("alarms", &TextLog::new(text).with_level(level));
        self.logged(r);
    }

    fn event(&mut self, words: &str) {
        let r = self.rec.log("pilot/events", &TextLog::new(words));
        self.logged(r);
    }

    fn summary(&mut self, text: &str) {
        let r = self.rec.log("run/summary", &TextLog::new(text));
        self.logged(r);
    }

    fn finish(&mut self) -> anyhow::Result<()> {
        self.rec
            .flush_blocking()
            .map_err(|e| anyhow::anyhow!("flushing the recording: {e}"))?;
        if let Some(e) = &self.first_error {
            eprintln!(
                "record: warning: {} samples not recorded (the first: {e})",
                self.errors
            );
        }
        Ok(())
    }
}
