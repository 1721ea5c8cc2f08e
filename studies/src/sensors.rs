//! Every controller through a scenario's sensors: the offline twin of its
//! hardware-in-the-loop run ([`scenario::Sensing`]) against the exact-state run,
//! as the sensors come, through the navigation filter, and with the rudder
//! filter as well. The path error is measured on the ship's true track (the
//! twin knows it; the rows show what the bridge saw), the rudder on the command,
//! both up to the passing of the last waypoint.

use control_proc::ControllerKind;
use scenario::closed_loop::Sailing;
use scenario::{Row, Scenario};

use crate::campaign::rows_of;
use crate::track::measure::{measure_planned, Limits, Measured};

/// The goal set for a controller on real sensors: its command's total
/// variation at most this many times its exact-state run's...
pub const GOAL_TV_RATIO: f64 = 1.5;
/// ...and its RMS path error at most this many times.
pub const GOAL_RMS_RATIO: f64 = 1.1;

/// How one run sees the ship.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variant {
    /// The exact state, the laws as they are.
    Exact,
    /// The sensors as they come, the laws as they are.
    Raw,
    /// Through the navigation filter, the laws as they are.
    Filtered,
    /// Through the navigation filter, with the rudder filter.
    Smoothed,
}

impl Variant {
    /// All four, in the table's order.
    pub const ALL: [Variant; 4] = [
        Variant::Exact,
        Variant::Raw,
        Variant::Filtered,
        Variant::Smoothed,
    ];

    /// Its name in the table.
    pub fn label(self) -> &'static str {
        match self {
            Variant::Exact => "exact state",
            Variant::Raw => "sensors, raw",
            Variant::Filtered => "sensors, navigation filter",
            Variant::Smoothed => "sensors, navigation and rudder filters",
        }
    }

    /// The scenario overrides that make it, over the scenario's own values;
    /// `corner` is the rudder filter's where it is on.
    pub fn overrides(self, corner: f64) -> Vec<String> {
        let filter = |on: bool| format!("bridge.filter.enabled={on}");
        let rudder = |c: f64| format!("control.rudder_filter.corner_over_loop_rate={c}");
        match self {
            Variant::Exact | Variant::Raw => vec![filter(false), rudder(0.0)],
            Variant::Filtered => vec![filter(true), rudder(0.0)],
            Variant::Smoothed => vec![filter(true), rudder(corner)],
        }
    }
}

/// One controller on one variant.
#[derive(Debug, Clone)]
pub struct Sailed {
    /// The controller.
    pub kind: ControllerKind,
    /// How it saw the ship.
    pub variant: Variant,
    /// Sum of |command change| between control steps (deg).
    pub command_tv_deg: f64,
    /// The true track's measures.
    pub truth: Measured,
}

/// Sails `kind` on `variant` of the scenario at `path` with `overrides`, the
/// rudder filter's corner `corner` where the variant has it on.
pub fn sail(
    path: &std::path::Path,
    overrides: &[String],
    kind: ControllerKind,
    variant: Variant,
    corner: f64,
) -> anyhow::Result<Sailed> {
    let mut o = overrides.to_vec();
    o.extend(variant.overrides(corner));
    let s = Scenario::load_with(path, &o)?;
    let sailing = match variant {
        Variant::Exact => Sailing::Exact,
        _ => Sailing::ThroughSensors,
    };
    let limits = Limits {
        turn_window_m: s.file.metrics.turn_window_m,
        lost_distance_m: s.file.metrics.corridor_m,
    };
    // The campaign's runs: up to the passing of the last waypoint, the true
    // track through the sensors.
    let rows = rows_of(&s, kind, (0, limits.turn_window_m), sailing)?;
    let wp = &s.file.guidance.waypoints_m;
    let dt = s.file.timing.control_period_s;
    // To the planned track, its arcs included where the turns are planned so.
    let truth = measure_planned(&rows, wp, &s.turn_radii_m, dt, &limits);
    Ok(Sailed {
        kind,
        variant,
        command_tv_deg: command_tv_deg(&rows),
        truth,
    })
}

/// The commanded rudder's total variation over `rows` (deg): the sum of its
/// changes from step to step, what sensor noise shows as.
pub fn command_tv_deg(rows: &[Row]) -> f64 {
    rows.windows(2)
        .map(|w| (w[1].rudder_cmd_deg - w[0].rudder_cmd_deg).abs())
        .sum()
}

/// The RMS of the cross-track error the controller saw over `rows` (m).
pub fn rms_cross_track_m(rows: &[Row]) -> f64 {
    crate::paper::metrics::rms(rows.iter().map(|r| r.e_y_m))
}

/// The table of `runs` (each controller's exact run among them).
pub fn markdown(runs: &[Sailed]) -> String {
    let mut t = helm_report::Table::new([
        "controller",
        "the ship seen",
        "command total variation (deg)",
        "x exact",
        "true RMS path error (m)",
        "x exact",
        "true max near the turns (m)",
        "time saturated (s)",
        "goal: TV <= 1.5x, RMS <= 1.1x",
    ]);
    for r in runs {
        let exact = runs
            .iter()
            .find(|e| e.kind == r.kind && e.variant == Variant::Exact);
        let ratio = |v: f64, e: Option<f64>| e.map_or("".into(), |e| format!("{:.2}", v / e));
        let met = exact.filter(|_| r.variant != Variant::Exact).map(|e| {
            r.command_tv_deg <= GOAL_TV_RATIO * e.command_tv_deg
                && r.truth.rms_path_error_m <= GOAL_RMS_RATIO * e.truth.rms_path_error_m
        });
        t.row([
            r.kind.name().to_string(),
            r.variant.label().to_string(),
            format!("{:.0}", r.command_tv_deg),
            ratio(r.command_tv_deg, exact.map(|e| e.command_tv_deg)),
            format!("{:.1}", r.truth.rms_path_error_m),
            ratio(
                r.truth.rms_path_error_m,
                exact.map(|e| e.truth.rms_path_error_m),
            ),
            r.truth
                .max_near_turns_m
                .map_or("never near".into(), |m| format!("{m:.1}")),
            format!("{:.0}", r.truth.time_saturated_s),
            match met {
                None => "".into(),
                Some(true) => "met".into(),
                Some(false) => "**not met**".into(),
            },
        ]);
    }
    t.markdown()
}
