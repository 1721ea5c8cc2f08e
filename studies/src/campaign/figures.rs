//! The campaign's pictures: each metric's distribution per controller (CDFs),
//! two metrics against the sea state and the current, and the worst draw of
//! each controller sailed again and drawn.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use scenario::closed_loop::Sailing;

use helm_report::{PlotError, PlotResult};

use crate::campaign::rows::{controllers, Rows};
use crate::campaign::summary::METRICS;
use crate::campaign::{select, sensed, RunRow};
use crate::track::figures::{legend, Entry, COLOURS, LEGEND_PX};

/// The colour of the campaign's `i`-th controller: the fifth to the eighth (the
/// four sailed through the sensors) take the first four's hues, paler, so each
/// pair reads as one controller seen two ways.
fn colour(i: usize) -> RGBColor {
    let c = COLOURS[i % COLOURS.len()];
    if i < COLOURS.len() {
        return c;
    }
    let pale = |v: u8| ((u16::from(v) + 2 * 255) / 3) as u8;
    RGBColor(pale(c.0), pale(c.1), pale(c.2))
}

/// Points on each CDF curve: at a panel's 700 pixels, as the step curve of
/// every value would be drawn, and the same memory whatever the draws.
const CDF_POINTS: usize = 1000;

/// Each metric's CDF per controller: the x axis's end and, per controller, the
/// fraction of its finite values at or below each of [`CDF_POINTS`] + 1 evenly
/// spaced x. The x axis ends at 1.5 times the largest 95th percentile, so the
/// tails beyond it are cut (the summary has them).
type Curves = Vec<(f64, Vec<Vec<(f64, f64)>>)>;

fn cdf_curves(rows: &dyn Rows, names: &[String]) -> anyhow::Result<Curves> {
    let (nm, nc) = (METRICS.len(), names.len());
    let finite = |r: &RunRow, emit: &mut dyn FnMut(usize, f64)| {
        if let Some(c) = names.iter().position(|n| *n == r.controller) {
            for (m, (_, get)) in METRICS.iter().enumerate() {
                let x = get(r);
                if x.is_finite() {
                    emit(m * nc + c, x);
                }
            }
        }
    };
    let queries: Vec<(usize, f64)> = (0..nm * nc).map(|g| (g, 0.95)).collect();
    let p95 = select::quantiles(rows, nm * nc, &queries, &finite)?;
    let x_max: Vec<f64> = (0..nm)
        .map(|m| {
            p95[m * nc..(m + 1) * nc]
                .iter()
                .map(|p| 1.5 * p)
                .filter(|x| x.is_finite())
                .fold(1e-9, f64::max)
        })
        .collect();
    let mut counts = vec![vec![0u64; CDF_POINTS + 1]; nm * nc];
    let mut n = vec![0u64; nm * nc];
    rows.each(&mut |r| {
        finite(r, &mut |g, x| {
            n[g] += 1;
            let top = x_max[g / nc];
            if x <= top {
                let k = (x.max(0.0) / top * CDF_POINTS as f64).ceil() as usize;
                counts[g][k.min(CDF_POINTS)] += 1;
            }
        });
        Ok(())
    })?;
    Ok((0..nm)
        .map(|m| {
            let top = x_max[m];
            let curves = (0..nc)
                .map(|c| {
                    let g = m * nc + c;
                    let total = n[g].max(1) as f64;
                    let mut below = 0;
                    (0..=CDF_POINTS)
                        .map(|k| {
                            below += counts[g][k];
                            (top * k as f64 / CDF_POINTS as f64, below as f64 / total)
                        })
                        .collect()
                })
                .collect();
            (top, curves)
        })
        .collect())
}

/// One empirical CDF panel of metric `key`.
fn cdf_panel(
    area: &DrawingArea<BitMapBackend, Shift>,
    key: &str,
    (x_max, curves): &(f64, Vec<Vec<(f64, f64)>>),
) -> PlotResult {
    let mut chart = ChartBuilder::on(area)
        .margin(10)
        .caption(key, ("sans-serif", 18))
        .x_label_area_size(30)
        .y_label_area_size(45)
        .build_cartesian_2d(0.0..*x_max, 0.0..1.0)?;
    chart.configure_mesh().y_desc("fraction of draws").draw()?;
    for (i, pts) in curves.iter().enumerate() {
        let c = colour(i);
        chart.draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))?;
    }
    Ok(())
}

/// One legend entry per controller, in the order and colours of the panels.
fn entries(names: &[String], width: u32) -> Vec<Entry> {
    names
        .iter()
        .enumerate()
        .map(|(i, name)| (name.clone(), colour(i), width))
        .collect()
}

/// `cdf.png`: every metric's CDF per controller.
pub fn cdfs(file: &Path, rows: &dyn Rows) -> anyhow::Result<()> {
    let names = controllers(rows)?;
    let curves = cdf_curves(rows, &names)?;
    let root = BitMapBackend::new(file, (1500, 1300)).into_drawing_area();
    root.fill(&WHITE).map_err(PlotError::from)?;
    let root = root
        .titled(
            "campaign: distribution of each metric (lower is better)",
            ("sans-serif", 24),
        )
        .map_err(PlotError::from)?;
    let areas = root.split_evenly((4, 2));
    for ((area, (key, _)), c) in areas.iter().zip(METRICS).zip(&curves) {
        cdf_panel(area, key, c)?;
    }
    // The one legend, in the panel the metrics leave free, off every curve.
    if let Some(free) = areas.get(METRICS.len()) {
        legend(free, &entries(&names, 2))?;
    }
    root.present().map_err(PlotError::from)?;
    Ok(())
}

/// How a scatter panel reads a row: axis label, value, and (for x) the shift
/// between controllers.
type Axis = (&'static str, fn(&RunRow) -> f64);

/// One scatter panel of `y` against `x`, one colour per controller, each shifted
/// by a little along x so that they do not hide each other; a pass per
/// controller, so each is drawn over the one before as ever.
fn scatter(
    area: &DrawingArea<BitMapBackend, Shift>,
    title: &str,
    ((x_label, x), shift): (Axis, f64),
    (y_label, y): Axis,
    (rows, names): (&dyn Rows, &[String]),
) -> anyhow::Result<()> {
    let mut x_max = 1e-9;
    rows.each(&mut |r| {
        if y(r).is_finite() {
            x_max = f64::max(x_max, x(r));
        }
        Ok(())
    })?;
    let x_max = x_max + shift * 4.0;
    let ys = |r: &RunRow, emit: &mut dyn FnMut(usize, f64)| {
        if y(r).is_finite() {
            emit(0, y(r));
        }
    };
    let y_max = 1.2 * select::quantiles(rows, 1, &[(0, 0.99)], &ys)?[0].max(1e-9);
    let mut chart = ChartBuilder::on(area)
        .margin(10)
        .caption(title, ("sans-serif", 18))
        .x_label_area_size(35)
        .y_label_area_size(55)
        .build_cartesian_2d(-shift..x_max, 0.0..y_max)
        .map_err(PlotError::from)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .draw()
        .map_err(PlotError::from)?;
    let plot = chart.plotting_area();
    for (i, name) in names.iter().enumerate() {
        let c = colour(i);
        let dx = shift * (i as f64 - 1.5);
        rows.each(&mut |r| {
            if r.controller == *name && y(r).is_finite() && y(r) <= y_max {
                plot.draw(&Circle::new((x(r) + dx, y(r)), 2, c.filled()))
                    .map_err(PlotError::from)?;
            }
            Ok(())
        })?;
    }
    Ok(())
}

/// `against_sea.png`: the turn error against the sea state, the straight-leg
/// error against the current.
pub fn against_sea(file: &Path, rows: &dyn Rows) -> anyhow::Result<()> {
    let names = controllers(rows)?;
    let root = BitMapBackend::new(file, (1500 + LEGEND_PX, 650)).into_drawing_area();
    root.fill(&WHITE).map_err(PlotError::from)?;
    let (plots, key) = root.split_horizontally(1500);
    legend(&key, &entries(&names, 6))?;
    let (a, b) = plots.split_horizontally(750);
    scatter(
        &a,
        "max path error near the turns against the sea state",
        (("Beaufort", |r| f64::from(r.draw.beaufort)), 0.08),
        ("max during the turns (m)", |r| {
            r.measured.max_near_turns_m.unwrap_or(f64::NAN)
        }),
        (rows, &names),
    )?;
    scatter(
        &b,
        "mean path error on the legs' second halves against the current",
        (("current (m/s)", |r| r.draw.current_mps), 0.01),
        ("mean second halves (m)", |r| {
            r.measured.mean_second_halves_m
        }),
        (rows, &names),
    )?;
    root.present().map_err(PlotError::from)?;
    Ok(())
}

/// Each controller's row with the largest path error (the last of equals, as
/// `max_by` keeps), in a pass.
fn worst_rows(rows: &dyn Rows) -> anyhow::Result<Vec<RunRow>> {
    let mut worst: Vec<RunRow> = Vec::new();
    rows.each(&mut |r| {
        let e = r.measured.max_path_error_m;
        match worst.iter_mut().find(|w| w.controller == r.controller) {
            Some(w) if e.total_cmp(&w.measured.max_path_error_m).is_ge() => *w = r.clone(),
            Some(_) => {}
            None => worst.push(r.clone()),
        }
        Ok(())
    })?;
    Ok(worst)
}

/// `worst_<controller>.png`: the draw with the largest path error of each
/// controller, sailed again by every controller of the campaign.
pub fn worst_draws(
    dir: &Path,
    plan: &crate::campaign::Plan,
    rows: &dyn Rows,
) -> anyhow::Result<()> {
    let base = crate::campaign::base_ship_values(plan)?;
    for worst in worst_rows(rows)? {
        let name = &worst.controller;
        let mut s = crate::campaign::scenario_of(plan, &base, &worst.draw)?;
        // A sensed controller's worst draw is sailed again through the sensors.
        let sailing = match worst
            .draw
            .sensors
            .filter(|_| name.ends_with(sensed::SENSED))
        {
            Some(d) => {
                sensed::apply(&mut s, &d).map_err(anyhow::Error::msg)?;
                Sailing::ThroughSensors
            }
            None => Sailing::Exact,
        };
        let mut runs = Vec::new();
        for kind in &plan.controllers {
            let at = (worst.draw.index, plan.file.judge.turn_window_m);
            runs.push((
                kind.name(),
                crate::campaign::rows_of(&s, *kind, at, sailing)?,
            ));
        }
        let view: Vec<(&str, &[scenario::Row])> =
            runs.iter().map(|(n, r)| (*n, r.as_slice())).collect();
        let title = format!(
            "worst draw of {name}: run {} (Beaufort {}, current {:.2} m/s), max path error {:.0} m",
            worst.draw.index,
            worst.draw.beaufort,
            worst.draw.current_mps,
            worst.measured.max_path_error_m
        );
        crate::track::figures::track_figure(
            &dir.join(format!("worst_{name}.png")),
            &title,
            &view,
            (&worst.draw.waypoints_m, &worst.draw.waypoints_m),
            1000.0,
        )?;
    }
    Ok(())
}
