//! The manoeuvre figure: track, and heading and rudder against time.

use std::path::Path;

use plotters::prelude::*;

use crate::ship::manoeuvre::Sample;

use helm_report::figure::range_or_unit as range;
use helm_report::PlotResult;

/// Track (East/North in ship lengths, equal scale) and heading/rudder against time.
pub fn manoeuvre(path: &Path, title: &str, log: &[Sample], length_m: f64) -> PlotResult {
    let root = BitMapBackend::new(path, (1400, 640)).into_drawing_area();
    root.fill(&WHITE)?;
    let root = root.titled(title, ("sans-serif", 24))?;
    let (left, right) = root.split_horizontally(640);

    let (x0, x1) = range(log.iter().map(|s| s.y_m / length_m));
    let (y0, y1) = range(log.iter().map(|s| s.x_m / length_m));
    let half = 0.5 * (x1 - x0).max(y1 - y0) * 1.08;
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let mut track = ChartBuilder::on(&left)
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .caption("track of midship", ("sans-serif", 18))
        .build_cartesian_2d((cx - half)..(cx + half), (cy - half)..(cy + half))?;
    track
        .configure_mesh()
        .x_desc("East / L_pp")
        .y_desc("North / L_pp")
        .draw()?;
    track.draw_series(LineSeries::new(
        log.iter().map(|s| (s.y_m / length_m, s.x_m / length_m)),
        BLUE.stroke_width(2),
    ))?;
    track.draw_series(std::iter::once(Circle::new((0.0, 0.0), 5, RED.filled())))?;

    let t_end = log.last().map_or(1.0, |s| s.t_s).max(1.0);
    let (h0, h1) = range(log.iter().flat_map(|s| [s.heading_deg, s.rudder_deg]));
    let mut series = ChartBuilder::on(&right)
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .caption("heading change and rudder", ("sans-serif", 18))
        .build_cartesian_2d(0.0..t_end, (h0 - 2.0)..(h1 + 2.0))?;
    series
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc("deg")
        .draw()?;
    series
        .draw_series(LineSeries::new(
            log.iter().map(|s| (s.t_s, s.heading_deg)),
            BLUE.stroke_width(2),
        ))?
        .label("heading change")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE.stroke_width(2)));
    series
        .draw_series(LineSeries::new(
            log.iter().map(|s| (s.t_s, s.rudder_deg)),
            RED.stroke_width(2),
        ))?
        .label("rudder")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED.stroke_width(2)));
    series
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}
