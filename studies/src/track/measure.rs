//! One run's metrics, the same for every controller: the path error is the
//! distance to the planned track (the polyline, or its legs and arcs where the
//! turns are planned as arcs), not a controller's own cross-track error
//! (which is measured on whichever leg that controller has switched to, and
//! `helm` switches at its own wheel-over point).

use helm_math::Path;
use scenario::Row;
use serde::{Deserialize, Serialize};

pub use crate::track::{until_past_the_end, PastTheEnd};

/// What a track is measured with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// The extent of a turn ([`crate::track::turns`]) (m).
    pub turn_window_m: f64,
    /// A run that ends further than this from the path is lost (m).
    pub lost_distance_m: f64,
}

/// What one controller did on one draw.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Measured {
    /// RMS distance to the path over the run (m).
    pub rms_path_error_m: f64,
    /// Largest distance to the path (m).
    pub max_path_error_m: f64,
    /// Largest distance to the path during a turn ([`crate::track::turns`]: from
    /// `turn_window_m` before its waypoint on the leg in to as far along the leg
    /// out) (m); `None` with no interior waypoint, or none reached.
    pub max_near_turns_m: Option<f64>,
    /// Mean distance to the path over the second halves of the legs, short of
    /// the turn window of the leg's end (m).
    pub mean_second_halves_m: f64,
    /// Sum of |rudder change| between control steps (deg).
    pub rudder_total_variation_deg: f64,
    /// Time with the demand beyond the rudder limit (s).
    pub time_saturated_s: f64,
    /// Time the ship passed the last waypoint (s; [`crate::track::time_to_last_waypoint_s`]).
    pub time_to_last_waypoint_s: Option<f64>,
    /// Distance to the path at the end (m).
    pub final_path_error_m: f64,
    /// It ended further than the lost distance from the path, or a value
    /// was not finite.
    pub lost: bool,
}

/// The path errors of every run in `runs` on `waypoints`, as a Markdown table,
/// each run up to its passing the last waypoint: the comparison that does not
/// depend on where each controller switches legs.
///
/// Where the turns are planned as arcs, the distances are to the arcs, and two
/// more rows say the largest during the turns in ship lengths (`ship_length_m`)
/// and, as before arcs were planned, to the polyline.
pub fn markdown(
    runs: &[(&str, &[Row])],
    path: &Path,
    (dt_s, ship_length_m): (f64, f64),
    limits: &Limits,
) -> String {
    let waypoints = path.waypoints();
    let mut head = vec!["distance to the planned path".to_string()];
    head.extend(runs.iter().map(|(n, _)| n.to_string()));
    let mut t = helm_report::Table::new(head);
    let cut: Vec<&[Row]> = runs
        .iter()
        .map(|(_, rows)| until_past_the_end(rows, waypoints, limits.turn_window_m))
        .collect();
    let m: Vec<Measured> = cut
        .iter()
        .map(|rows| measure_on(rows, path, dt_s, limits))
        .collect();
    let line = |name: &str, f: &dyn Fn(&Measured) -> String| {
        std::iter::once(name.to_string())
            .chain(m.iter().map(f))
            .collect::<Vec<_>>()
    };
    let never = |v: Option<f64>| v.map_or("never near".into(), |v| format!("{v:.1}"));
    t.row(line("max during the turns (m)", &|x| {
        never(x.max_near_turns_m)
    }));
    // Each turn on its own: on the paper's path the start's offset rules WP2.
    let turns: Vec<Vec<Option<f64>>> = cut
        .iter()
        .map(|rows| max_per_turn(rows, path, limits.turn_window_m))
        .collect();
    for k in 0..waypoints.len().saturating_sub(2) {
        let mut cells = vec![format!("  of which the turn at WP{} (m)", k + 2)];
        cells.extend(turns.iter().map(|t| never(t.get(k).copied().flatten())));
        t.row(cells);
    }
    if path.has_arcs() {
        t.row(line("max during the turns (ship lengths)", &|x| {
            x.max_near_turns_m
                .map_or("never near".into(), |v| format!("{:.2}", v / ship_length_m))
        }));
        let corners = Path::new(waypoints).map_or(Vec::new(), |p| {
            cut.iter()
                .map(|rows| max_per_turn(rows, &p, limits.turn_window_m))
                .collect()
        });
        let mut cells = vec!["max during the turns, to the polyline (m)".to_string()];
        cells.extend(
            corners
                .iter()
                .map(|t| never(t.iter().flatten().copied().reduce(f64::max))),
        );
        t.row(cells);
    }
    t.row(line("mean on the legs' second halves (m)", &|x| {
        format!("{:.1}", x.mean_second_halves_m)
    }));
    t.row(line("RMS (m)", &|x| format!("{:.1}", x.rms_path_error_m)));
    t.row(line("max (m)", &|x| format!("{:.1}", x.max_path_error_m)));
    t.row(line("rudder total variation (deg)", &|x| {
        format!("{:.0}", x.rudder_total_variation_deg)
    }));
    t.row(line("time saturated (s)", &|x| {
        format!("{:.0}", x.time_saturated_s)
    }));
    t.row(line("time to the last waypoint (s)", &|x| {
        x.time_to_last_waypoint_s
            .map_or("never".into(), |v| format!("{v:.0}"))
    }));
    t.markdown()
}

/// The metrics of `rows` on the path `waypoints` with control period `dt_s`.
pub fn measure(rows: &[Row], waypoints: &[[f64; 2]], dt_s: f64, limits: &Limits) -> Measured {
    match Path::new(waypoints) {
        Ok(path) => measure_on(rows, &path, dt_s, limits),
        Err(_) => lost(),
    }
}

/// [`measure`] on the track planned with `turn_radii_m` at the waypoints (a
/// scenario's `turn_radii_m`: arcs where its turns are planned so, else the
/// polyline).
pub fn measure_planned(
    rows: &[Row],
    waypoints: &[[f64; 2]],
    turn_radii_m: &[f64],
    dt_s: f64,
    limits: &Limits,
) -> Measured {
    match Path::new(waypoints) {
        Ok(path) => measure_on(rows, &path.with_turn_radii(turn_radii_m), dt_s, limits),
        Err(_) => lost(),
    }
}

/// The metrics of `rows` on the planned track `path` (its arcs included).
pub fn measure_on(rows: &[Row], path: &Path, dt_s: f64, limits: &Limits) -> Measured {
    let waypoints = path.waypoints();
    let error: Vec<f64> = rows
        .iter()
        .map(|r| path.track_distance_m(r.x_m, r.y_m))
        .collect();
    let finite = rows
        .iter()
        .all(|r| r.x_m.is_finite() && r.y_m.is_finite() && r.rudder_deg.is_finite());
    if rows.is_empty() || !finite {
        return lost();
    }
    let n = error.len() as f64;
    let max_near_turns_m = max_per_turn(rows, path, limits.turn_window_m)
        .into_iter()
        .flatten()
        .reduce(f64::max);
    let halves: Vec<f64> = rows
        .iter()
        .zip(&error)
        .filter(|(r, _)| in_a_second_half(path, r, limits.turn_window_m))
        .map(|(_, e)| *e)
        .collect();
    let final_path_error_m = *error.last().unwrap_or(&f64::INFINITY);
    Measured {
        rms_path_error_m: (error.iter().map(|e| e * e).sum::<f64>() / n).sqrt(),
        max_path_error_m: error.iter().copied().fold(0.0, f64::max),
        max_near_turns_m,
        mean_second_halves_m: if halves.is_empty() {
            f64::NAN
        } else {
            halves.iter().sum::<f64>() / halves.len() as f64
        },
        rudder_total_variation_deg: rows
            .windows(2)
            .map(|w| (w[1].rudder_deg - w[0].rudder_deg).abs())
            .sum(),
        time_saturated_s: rows.iter().filter(|r| r.saturated).count() as f64 * dt_s,
        time_to_last_waypoint_s: crate::track::time_to_last_waypoint_s(
            rows,
            waypoints,
            limits.turn_window_m,
        ),
        final_path_error_m,
        lost: final_path_error_m > limits.lost_distance_m,
    }
}

/// The largest distance to the path during each turn (`None`: never reached).
fn max_per_turn(rows: &[Row], path: &Path, window_m: f64) -> Vec<Option<f64>> {
    crate::track::turns(rows, path, window_m)
        .into_iter()
        .map(|t| {
            t.map(|t| {
                rows[t]
                    .iter()
                    .map(|r| path.track_distance_m(r.x_m, r.y_m))
                    .fold(0.0, f64::max)
            })
        })
        .collect()
}

/// Whether `r` is on the second half of some leg, short of the turn window of
/// that leg's end (the last leg's end included): along its own leg, within the
/// leg's corridor of the lost distance, not of any other.
fn in_a_second_half(path: &Path, r: &Row, window_m: f64) -> bool {
    (0..path.segments()).any(|i| {
        let e = path.errors(i, r.x_m, r.y_m, 0.0);
        let along = e.along_m;
        along >= e.segment_length_m / 2.0
            && along <= e.segment_length_m - window_m
            && e.cross_m.abs() <= window_m
    })
}

fn lost() -> Measured {
    Measured {
        rms_path_error_m: f64::INFINITY,
        max_path_error_m: f64::INFINITY,
        max_near_turns_m: Some(f64::INFINITY),
        mean_second_halves_m: f64::INFINITY,
        rudder_total_variation_deg: f64::INFINITY,
        time_saturated_s: f64::INFINITY,
        time_to_last_waypoint_s: None,
        final_path_error_m: f64::INFINITY,
        lost: true,
    }
}
