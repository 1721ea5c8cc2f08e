//! `supervisor ftdo-convergence`: settling time of the FTDO against the initial
//! error (the paper claims a bound independent of it), as a table and a figure.

use std::path::Path;

use observer_proc::convergence::{Experiment, Settling};
use observer_proc::FtdoConfig;
use plotters::prelude::*;

use helm_report::{PlotResult, Table};

/// Initial errors tried (rad/s), both signs.
pub const ERRORS: [f64; 9] = [1e-3, 1e-2, 1e-1, 1.0, 1e1, 1e2, 1e3, 1e4, 1e6];

/// Rows for a constant (2e-3 rad/s) and a slowly varying disturbance.
pub fn settling_table(
    config: FtdoConfig,
    dt_s: f64,
    tolerance: f64,
) -> Vec<(f64, Settling, Settling)> {
    let e = Experiment {
        config,
        dt_s,
        horizon_s: 400.0,
        tolerance,
    };
    ERRORS
        .iter()
        .map(|&e0| {
            (
                e0,
                e.settle(|_| 2e-3, e0),
                e.settle(|t| 2e-3 * (0.01 * t).sin() + 1e-3, e0),
            )
        })
        .collect()
}

/// The rows as Markdown.
pub fn markdown(rows: &[(f64, Settling, Settling)], tolerance: f64) -> String {
    let f = |s: &Settling| {
        s.time_s
            .map_or("did not settle".to_string(), |t| format!("{t:.1}"))
    };
    let mut t = Table::new([
        "initial error (rad/s)",
        "settling time, constant Delta (s)",
        "settling time, varying Delta (s)",
    ]);
    for (e0, c, v) in rows {
        t.row([format!("{e0:e}"), f(c), f(v)]);
    }
    t.markdown() + &format!("\nsettled = |Delta_hat - Delta| stays below {tolerance:e} rad/s\n")
}

/// Settling time against initial error on a log axis.
pub fn plot(path: &Path, rows: &[(f64, Settling, Settling)]) -> PlotResult {
    let root = BitMapBackend::new(path, (1000, 600)).into_drawing_area();
    root.fill(&WHITE)?;
    let t_max = rows
        .iter()
        .flat_map(|(_, c, v)| [c.time_s, v.time_s])
        .flatten()
        .fold(10.0, f64::max)
        * 1.2;
    let mut chart = ChartBuilder::on(&root)
        .margin(15)
        .caption(
            "FTDO settling time against initial error (paper's gains, 10 sub-steps per 0.1 s)",
            ("sans-serif", 20),
        )
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d((1e-4f64..1e7f64).log_scale(), 0.0..t_max)?;
    chart
        .configure_mesh()
        .x_desc("initial error |Delta(0) - Delta_hat(0)| (rad/s)")
        .y_desc("settling time (s)")
        .draw()?;
    for (i, name) in ["constant Delta", "slowly varying Delta"]
        .iter()
        .enumerate()
    {
        let c = [BLUE, RED][i];
        let pts: Vec<(f64, f64)> = rows
            .iter()
            .filter_map(|(e0, a, b)| [a, b][i].time_s.map(|t| (*e0, t)))
            .collect();
        chart
            .draw_series(LineSeries::new(pts.clone(), c.stroke_width(2)))?
            .label(*name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
        chart.draw_series(pts.iter().map(|p| Circle::new(*p, 5, c.filled())))?;
    }
    let diverged: Vec<f64> = rows
        .iter()
        .filter(|(_, c, _)| c.time_s.is_none())
        .map(|(e0, _, _)| *e0)
        .collect();
    chart
        .draw_series(
            diverged
                .iter()
                .map(|e0| Cross::new((*e0, 0.95 * t_max), 8, BLACK.stroke_width(2))),
        )?
        .label("did not settle (x)")
        .legend(|(x, y)| Cross::new((x + 10, y), 6, BLACK.stroke_width(2)));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}
