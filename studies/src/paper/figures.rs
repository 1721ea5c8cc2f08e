//! The paper's figures 6-12 for a set of closed-loop runs.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use helm_report::figure::padded_bounds;
use helm_report::PlotResult;
use scenario::Row;

/// One panel of a time-series figure: title, y label, the value to plot.
type Panel<'a> = (&'a str, &'a str, &'a dyn Fn(&Row) -> f64);

/// A run to draw: its name and rows.
pub type Run<'a> = (&'a str, &'a [Row]);

/// One colour per run, in order.
pub const COLOURS: [RGBColor; 4] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
];

fn bounds(values: impl Iterator<Item = f64>) -> (f64, f64) {
    padded_bounds(values)
}

/// Width of the legend column beside the plots (px): legends never cover data.
pub const LEGEND_PX: u32 = 230;

/// A legend entry: its text and its line's colour and width.
pub type Entry = (String, RGBColor, u32);

/// The entries of `runs`, in their colours.
fn run_entries(runs: &[Run]) -> Vec<Entry> {
    runs.iter()
        .enumerate()
        .map(|(i, (name, _))| (name.to_string(), COLOURS[i % COLOURS.len()], 2))
        .collect()
}

/// The legend as a list down `area`, from its top.
pub fn legend(area: &DrawingArea<BitMapBackend, Shift>, entries: &[Entry]) -> PlotResult {
    let font = ("sans-serif", 15).into_font();
    for (k, (text, colour, width)) in entries.iter().enumerate() {
        let y = 20 + 24 * k as i32;
        area.draw(&PathElement::new(
            vec![(8, y), (36, y)],
            colour.stroke_width(*width),
        ))?;
        area.draw(&Text::new(text.clone(), (44, y - 8), font.clone()))?;
    }
    Ok(())
}

/// One time-series panel: every run's `value` against time.
fn panel(
    area: &DrawingArea<BitMapBackend, Shift>,
    title: &str,
    y_label: &str,
    (runs, first): (&[Run], usize),
    value: &dyn Fn(&Row) -> f64,
    extra: &[(&str, Vec<(f64, f64)>)],
) -> PlotResult {
    let t_end = runs
        .iter()
        .filter_map(|(_, r)| r.last())
        .map(|r| r.t_s)
        .fold(1.0, f64::max);
    let (lo, hi) = bounds(
        runs.iter()
            .flat_map(|(_, rows)| rows.iter().map(value))
            .chain(extra.iter().flat_map(|(_, p)| p.iter().map(|q| q.1))),
    );
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .caption(title, ("sans-serif", 20))
        .x_label_area_size(35)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..t_end, lo..hi)?;
    chart
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc(y_label)
        .draw()?;
    for (i, (_, rows)) in runs.iter().enumerate() {
        // `first`: the run's place in the figure's legend, whose colour it takes.
        let c = COLOURS[(first + i) % COLOURS.len()];
        chart.draw_series(LineSeries::new(
            rows.iter().map(|r| (r.t_s, value(r))),
            c.stroke_width(2),
        ))?;
    }
    for (_, pts) in extra {
        chart.draw_series(LineSeries::new(pts.iter().copied(), BLACK.stroke_width(1)))?;
    }
    Ok(())
}

fn series_figure(path: &Path, title: &str, panels: &[Panel], runs: &[Run]) -> PlotResult {
    let root = BitMapBackend::new(path, (1200 + LEGEND_PX, 380 * panels.len() as u32 + 40))
        .into_drawing_area();
    root.fill(&WHITE)?;
    let root = root.titled(title, ("sans-serif", 24))?;
    let (plots, key) = root.split_horizontally(1200);
    legend(&key, &run_entries(runs))?;
    for (area, (t, y, f)) in plots.split_evenly((panels.len(), 1)).iter().zip(panels) {
        panel(area, t, y, (runs, 0), *f, &[])?;
    }
    root.present()?;
    Ok(())
}

/// The track in the (East, North) plane with the path, on `area`, within bounds.
fn track(
    area: &DrawingArea<BitMapBackend, Shift>,
    title: &str,
    runs: &[Run],
    waypoints: &[[f64; 2]],
    east: (f64, f64),
    north: (f64, f64),
) -> PlotResult {
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .caption(title, ("sans-serif", 18))
        .x_label_area_size(35)
        .y_label_area_size(60)
        .build_cartesian_2d(east.0..east.1, north.0..north.1)?;
    chart
        .configure_mesh()
        .x_desc("East (m)")
        .y_desc("North (m)")
        .draw()?;
    // plotters clamps what lies outside the axes onto their border: each leg is
    // clipped to the window first, and only the waypoints inside it are drawn, so
    // a zoom shows no leg at a false angle and no false waypoint in a corner.
    let legs: Vec<Vec<(f64, f64)>> = waypoints
        .windows(2)
        .filter_map(|w| clip((w[0][1], w[0][0]), (w[1][1], w[1][0]), east, north))
        .map(|(a, b)| vec![a, b])
        .collect();
    for leg in legs {
        chart.draw_series(LineSeries::new(leg, BLACK.stroke_width(1)))?;
    }
    let inside_window =
        |e: f64, n: f64| (east.0..=east.1).contains(&e) && (north.0..=north.1).contains(&n);
    chart.draw_series(
        waypoints
            .iter()
            .filter(|w| inside_window(w[1], w[0]))
            .map(|w| Circle::new((w[1], w[0]), 4, BLACK.filled())),
    )?;
    let inside =
        |r: &Row| (east.0..=east.1).contains(&r.y_m) && (north.0..=north.1).contains(&r.x_m);
    for (i, (_, rows)) in runs.iter().enumerate() {
        let c = COLOURS[i % COLOURS.len()];
        // plotters clamps points outside the axes onto the border instead of clipping,
        // so draw only the runs of consecutive points inside the window.
        for piece in rows.split(|r| !inside(r)).filter(|p| p.len() > 1) {
            chart.draw_series(LineSeries::new(
                piece.iter().map(|r| (r.y_m, r.x_m)),
                c.stroke_width(2),
            ))?;
        }
    }
    Ok(())
}

/// The part of segment a-b inside the window `x` by `y` (Liang-Barsky), if any.
fn clip(
    a: (f64, f64),
    b: (f64, f64),
    x: (f64, f64),
    y: (f64, f64),
) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a.0 - x.0),
        (dx, x.1 - a.0),
        (-dy, a.1 - y.0),
        (dy, y.1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    (t0 <= t1).then_some((
        (a.0 + t0 * dx, a.1 + t0 * dy),
        (a.0 + t1 * dx, a.1 + t1 * dy),
    ))
}

/// Writes fig06..fig12 into `dir`. `zoom_m` is the half-size of the turn zooms.
pub fn write_all(
    dir: &Path,
    scenario_name: &str,
    runs: &[Run],
    waypoints: &[[f64; 2]],
    zoom_m: f64,
) -> PlotResult {
    path_figure(dir, scenario_name, runs, waypoints, zoom_m)?;
    series_figure(
        &dir.join("fig07_cross_track.png"),
        &format!("Fig. 7  cross-track error - {scenario_name}"),
        &[(
            "cross-track error e_y",
            "e_y (m), + starboard of the path",
            &|r: &Row| r.e_y_m,
        )],
        runs,
    )?;
    series_figure(
        &dir.join("fig08_heading.png"),
        &format!("Fig. 8  heading - {scenario_name}"),
        &[
            (
                "heading psi",
                "psi (deg), from North, + clockwise",
                &|r: &Row| r.psi_deg,
            ),
            (
                "heading error e_psi = psi - leg course",
                "e_psi (deg), + starboard",
                &|r: &Row| r.e_psi_deg,
            ),
        ],
        runs,
    )?;
    series_figure(
        &dir.join("fig09_rudder.png"),
        &format!("Fig. 9  rudder - {scenario_name}"),
        &[
            (
                "rudder command (after the limit)",
                "deg, + starboard",
                &|r: &Row| r.rudder_cmd_deg,
            ),
            ("applied rudder", "deg, + starboard", &|r: &Row| {
                r.rudder_deg
            }),
            (
                "unsaturated demand (clipped to +-100 deg for display)",
                "deg, + starboard",
                &|r: &Row| r.rudder_demand_deg.clamp(-100.0, 100.0),
            ),
        ],
        runs,
    )?;
    series_figure(
        &dir.join("fig10_velocities.png"),
        &format!("Fig. 10  u, v, r - {scenario_name}"),
        &[
            ("surge u over ground", "m/s, + ahead", &|r: &Row| {
                r.u_ground_mps
            }),
            ("sway v over ground", "m/s, + to starboard", &|r: &Row| {
                r.v_ground_mps
            }),
            ("yaw rate r", "deg/s, + to starboard", &|r: &Row| r.r_dps),
        ],
        runs,
    )?;
    series_figure(
        &dir.join("fig11_gains.png"),
        &format!("Fig. 11  h_hat and rho_hat - {scenario_name}"),
        &[
            ("h (adaptive h_hat; fixed for SMC)", "rad/s", &|r: &Row| {
                r.h_hat_radps
            }),
            ("rho (fuzzy rho_hat; fixed for SMC)", "rad/s", &|r: &Row| {
                r.rho_hat_radps
            }),
        ],
        runs,
    )?;
    observer_figure(dir, scenario_name, runs)
}

/// Fig. 6: the path, whole and zoomed at each interior waypoint.
fn path_figure(
    dir: &Path,
    scenario_name: &str,
    runs: &[Run],
    waypoints: &[[f64; 2]],
    zoom_m: f64,
) -> PlotResult {
    track_figure(
        &dir.join("fig06_path.png"),
        &format!("Fig. 6  path following - {scenario_name}"),
        runs,
        waypoints,
        zoom_m,
    )
}

/// The track of `runs` over `waypoints`, with a zoom of half-size `zoom_m` at
/// each interior waypoint, in `file`.
pub fn track_figure(
    file: &Path,
    title: &str,
    runs: &[Run],
    waypoints: &[[f64; 2]],
    zoom_m: f64,
) -> PlotResult {
    let root = BitMapBackend::new(file, (1500, 900)).into_drawing_area();
    root.fill(&WHITE)?;
    let root = root.titled(title, ("sans-serif", 24))?;
    let (main, side) = root.split_horizontally(950);
    // The legend heads the zoom column, off every panel's data.
    let rows_px = 24 * (runs.len() as u32 + 1) + 16;
    let (key, side) = side.split_vertically(rows_px);
    let mut entries = vec![("planned path, waypoints".to_string(), BLACK, 1)];
    entries.extend(run_entries(runs));
    legend(&key, &entries)?;
    let (e0, e1) = bounds(
        runs.iter()
            .flat_map(|(_, r)| r.iter().map(|x| x.y_m))
            .chain(waypoints.iter().map(|w| w[1])),
    );
    let (n0, n1) = bounds(
        runs.iter()
            .flat_map(|(_, r)| r.iter().map(|x| x.x_m))
            .chain(waypoints.iter().map(|w| w[0])),
    );
    let half = 0.5 * (e1 - e0).max(n1 - n0);
    let (ce, cn) = (0.5 * (e0 + e1), 0.5 * (n0 + n1));
    track(
        &main,
        "track",
        runs,
        waypoints,
        (ce - half, ce + half),
        (cn - half, cn + half),
    )?;
    let interior: Vec<[f64; 2]> = waypoints
        .iter()
        .skip(1)
        .take(waypoints.len().saturating_sub(2))
        .copied()
        .collect();
    let zooms = side.split_evenly((interior.len().max(1), 1));
    for (k, (area, w)) in zooms.iter().zip(&interior).enumerate() {
        track(
            area,
            &format!("zoom at WP{}", k + 2),
            runs,
            waypoints,
            (w[1] - zoom_m, w[1] + zoom_m),
            (w[0] - zoom_m, w[0] + zoom_m),
        )?;
    }
    root.present()?;
    Ok(())
}

/// Fig. 12: the estimate of the run that uses it, against the truth.
fn observer_figure(dir: &Path, scenario_name: &str, runs: &[Run]) -> PlotResult {
    let file = dir.join("fig12_observer.png");
    let root = BitMapBackend::new(&file, (1200 + LEGEND_PX, 800)).into_drawing_area();
    root.fill(&WHITE)?;
    let root = root.titled(
        &format!("Fig. 12  FTDO estimate against the true Delta - {scenario_name}"),
        ("sans-serif", 24),
    )?;
    let (plots, key) = root.split_horizontally(1200);
    let mut entries = run_entries(runs);
    entries.push(("true Delta".to_string(), BLACK, 1));
    legend(&key, &entries)?;
    let areas = plots.split_evenly((runs.len().max(1), 1));
    for (k, ((name, rows), area)) in runs.iter().zip(areas.iter()).enumerate() {
        let truth: Vec<(f64, f64)> = rows.iter().map(|r| (r.t_s, r.delta_true_radps)).collect();
        panel(
            area,
            &format!("{name}: Delta_hat (colour) and true Delta (black)"),
            "rad/s",
            (&[(name, rows)], k),
            &|r: &Row| r.delta_hat_radps,
            &[("true Delta", truth)],
        )?;
    }
    root.present()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::clip;

    #[test]
    fn a_leg_is_clipped_to_the_window_and_one_outside_is_dropped() {
        let w = ((0.0, 10.0), (0.0, 10.0));
        // Through the window diagonally: cut at its edges, the angle kept.
        let (a, b) = clip((-5.0, -5.0), (15.0, 15.0), w.0, w.1).unwrap();
        assert_eq!((a, b), ((0.0, 0.0), (10.0, 10.0)));
        // Entering from the left at y = 5.
        let (a, _) = clip((-10.0, 0.0), (10.0, 10.0), w.0, w.1).unwrap();
        assert!(
            (a.0 - 0.0).abs() < 1e-12 && (a.1 - 5.0).abs() < 1e-12,
            "{a:?}"
        );
        // Wholly outside.
        assert!(clip((20.0, 0.0), (30.0, 10.0), w.0, w.1).is_none());
        assert!(clip((-5.0, 11.0), (15.0, 12.0), w.0, w.1).is_none());
    }
}
