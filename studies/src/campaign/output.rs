//! `runs.csv` written and read back exactly (Rust prints an f64 with the fewest
//! digits that read back to the same bits), so that shards merge into exactly
//! the file of one campaign ([`crate::campaign::rows::merge_files`]).

use std::path::Path;

use anyhow::{bail, Context};

use crate::campaign::draw::{Draw, SensorDraw};
use crate::campaign::{RouteVerdict, RunRow};
use crate::track::measure::Measured;

/// The columns of `runs.csv`, in order; the four sensor columns are empty for
/// a run on the exact state, the route check's two where the turns are corners.
pub const COLUMNS: [&str; 32] = [
    "run",
    "controller",
    "waypoints",
    "path_length_m",
    "start_cross_m",
    "start_heading_error_deg",
    "beaufort",
    "wind_from_deg",
    "waves_from_deg",
    "current_mps",
    "current_to_deg",
    "hull_y_v_factor",
    "hull_y_r_factor",
    "hull_n_v_factor",
    "hull_n_r_factor",
    "rudder_area_factor",
    "environment_seed",
    "rms_path_error_m",
    "max_path_error_m",
    "max_near_turns_m",
    "mean_second_halves_m",
    "rudder_total_variation_deg",
    "time_saturated_s",
    "time_to_last_waypoint_s",
    "final_path_error_m",
    "lost",
    "sensor_noise_factor",
    "sensor_latency_ms",
    "sensor_dropout_probability",
    "sensor_seed",
    "route_check_rudder_share",
    "route_check_passed",
];

/// The columns before the campaign could sail through the sensors: such a file
/// still reads, its runs on the exact state.
const COLUMNS_BEFORE_SENSORS: usize = 26;

/// The columns before the route check: such a file reads without one.
const COLUMNS_BEFORE_ROUTE_CHECK: usize = 30;

fn waypoints_text(w: &[[f64; 2]]) -> String {
    w.iter()
        .map(|[x, y]| format!("{x} {y}"))
        .collect::<Vec<_>>()
        .join(";")
}

/// One row of `runs.csv` (no newline).
pub fn csv_line(r: &RunRow) -> String {
    let d = &r.draw;
    let m = &r.measured;
    let opt = |x: Option<f64>| x.map_or(String::new(), |v| v.to_string());
    [
        d.index.to_string(),
        r.controller.clone(),
        waypoints_text(&d.waypoints_m),
        d.path_length_m().to_string(),
        d.cross_m.to_string(),
        d.heading_error_deg.to_string(),
        d.beaufort.to_string(),
        d.wind_from_deg.to_string(),
        d.waves_from_deg.to_string(),
        d.current_mps.to_string(),
        d.current_to_deg.to_string(),
        d.hull_factors[0].to_string(),
        d.hull_factors[1].to_string(),
        d.hull_factors[2].to_string(),
        d.hull_factors[3].to_string(),
        d.rudder_area_factor.to_string(),
        d.environment_seed.to_string(),
        m.rms_path_error_m.to_string(),
        m.max_path_error_m.to_string(),
        opt(m.max_near_turns_m),
        m.mean_second_halves_m.to_string(),
        m.rudder_total_variation_deg.to_string(),
        m.time_saturated_s.to_string(),
        opt(m.time_to_last_waypoint_s),
        m.final_path_error_m.to_string(),
        m.lost.to_string(),
        opt(d.sensors.map(|s| s.noise_factor)),
        opt(d.sensors.map(|s| s.latency_ms)),
        opt(d.sensors.map(|s| s.dropout_probability)),
        d.sensors.map_or(String::new(), |s| s.seed.to_string()),
        opt(r.route_check.map(|v| v.rudder_share)),
        r.route_check
            .map_or(String::new(), |v| v.passed.to_string()),
    ]
    .join(",")
}

/// Writes `rows` as `runs.csv` at `path`.
pub fn write_csv(path: &Path, rows: &[RunRow]) -> anyhow::Result<()> {
    let mut text = COLUMNS.join(",");
    text.push('\n');
    for r in rows {
        text.push_str(&csv_line(r));
        text.push('\n');
    }
    std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))
}

/// Reads a `runs.csv` back; an error names the file, the line and the column.
pub fn read_csv(path: &Path) -> anyhow::Result<Vec<RunRow>> {
    let mut rows = Vec::new();
    crate::campaign::rows::Rows::each(&crate::campaign::rows::CsvRows::new(path), &mut |r| {
        rows.push(r.clone());
        Ok(())
    })?;
    Ok(rows)
}

/// Checks the first line of `path`: the header of one of the file's versions.
pub(crate) fn check_header(path: &Path, header: &str) -> anyhow::Result<()> {
    let known = [
        COLUMNS_BEFORE_SENSORS,
        COLUMNS_BEFORE_ROUTE_CHECK,
        COLUMNS.len(),
    ];
    if !known.iter().any(|&n| header == COLUMNS[..n].join(",")) {
        bail!(
            "{}: line 1: not a campaign's runs.csv header",
            path.display()
        );
    }
    Ok(())
}

pub(crate) fn parse_line(line: &str) -> anyhow::Result<RunRow> {
    let mut c: Vec<&str> = line.split(',').collect();
    if [COLUMNS_BEFORE_SENSORS, COLUMNS_BEFORE_ROUTE_CHECK].contains(&c.len()) {
        c.resize(COLUMNS.len(), "");
    }
    if c.len() != COLUMNS.len() {
        bail!("{} columns, expected {}", c.len(), COLUMNS.len());
    }
    let f = |i: usize| -> anyhow::Result<f64> {
        c[i].parse()
            .with_context(|| format!("column {}: `{}` is not a number", COLUMNS[i], c[i]))
    };
    let waypoints_m = c[2]
        .split(';')
        .map(|p| {
            let (x, y) = p
                .split_once(' ')
                .context("column waypoints: expected `x y;x y;...`")?;
            Ok([x.parse()?, y.parse()?])
        })
        .collect::<anyhow::Result<Vec<[f64; 2]>>>()?;
    Ok(RunRow {
        draw: Draw {
            index: c[0].parse().context("column run")?,
            waypoints_m,
            cross_m: f(4)?,
            heading_error_deg: f(5)?,
            beaufort: c[6].parse().context("column beaufort")?,
            wind_from_deg: f(7)?,
            waves_from_deg: f(8)?,
            current_mps: f(9)?,
            current_to_deg: f(10)?,
            hull_factors: [f(11)?, f(12)?, f(13)?, f(14)?],
            rudder_area_factor: f(15)?,
            environment_seed: c[16].parse().context("column environment_seed")?,
            sensors: if c[26].is_empty() {
                None
            } else {
                Some(SensorDraw {
                    noise_factor: f(26)?,
                    latency_ms: f(27)?,
                    dropout_probability: f(28)?,
                    seed: c[29].parse().context("column sensor_seed")?,
                })
            },
        },
        controller: c[1].to_string(),
        measured: Measured {
            rms_path_error_m: f(17)?,
            max_path_error_m: f(18)?,
            max_near_turns_m: if c[19].is_empty() { None } else { Some(f(19)?) },
            mean_second_halves_m: f(20)?,
            rudder_total_variation_deg: f(21)?,
            time_saturated_s: f(22)?,
            time_to_last_waypoint_s: if c[23].is_empty() { None } else { Some(f(23)?) },
            final_path_error_m: f(24)?,
            lost: c[25].parse().context("column lost")?,
        },
        route_check: if c[30].is_empty() {
            None
        } else {
            Some(RouteVerdict {
                rudder_share: f(30)?,
                passed: c[31].parse().context("column route_check_passed")?,
            })
        },
    })
}
