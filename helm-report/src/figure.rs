//! PNG figures: the one error type, axis helpers every figure uses, and the
//! HdrHistogram percentile plot (log-scaled, the way HdrHistogram's own plotter
//! draws it) that latency reports share.

use std::path::Path;

use hdrhistogram::Histogram;
use plotters::drawing::DrawingAreaErrorKind;
use plotters::prelude::*;

/// A figure could not be drawn or written.
#[derive(Debug, thiserror::Error)]
#[error("drawing failed: {0}")]
pub struct PlotError(pub String);

impl<E: std::error::Error + Send + Sync> From<DrawingAreaErrorKind<E>> for PlotError {
    fn from(e: DrawingAreaErrorKind<E>) -> Self {
        PlotError(e.to_string())
    }
}

/// What every drawing function returns.
pub type PlotResult = Result<(), PlotError>;

/// The finite values' range padded by 5 % (at least 1e-9), or (-1, 1) if there are none.
pub fn padded_bounds(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-9);
    (lo - pad, hi + pad)
}

/// The values' range, widened by 1 around 0 where it is empty or a single point.
pub fn range_or_unit(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if lo.is_finite() && hi > lo {
        (lo, hi)
    } else {
        (lo.min(0.0) - 1.0, hi.max(0.0) + 1.0)
    }
}

/// Histograms of nanoseconds drawn as percentile distributions (latency in us
/// against 1/(1-percentile), both log-scaled, as HdrHistogram's plotter draws
/// them), with an optional horizontal limit line such as the period.
pub struct PercentilePlot<'a> {
    /// Each distribution with its legend entry.
    pub series: Vec<(String, &'a Histogram<u64>)>,
    /// The figure's caption.
    pub caption: String,
    /// The limit line (us) and its legend entry.
    pub limit_us: Option<(f64, String)>,
}

const SERIES_COLOURS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(23, 190, 207),
];

fn quantile_points(h: &Histogram<u64>) -> Vec<(f64, f64)> {
    h.iter_quantiles(5)
        .map(|v| {
            (
                1.0 / (1.0 - v.quantile_iterated_to()).max(1e-7),
                v.value_iterated_to() as f64 / 1e3,
            )
        })
        .collect()
}

impl PercentilePlot<'_> {
    /// Writes the figure to `path` (1100 x 650 px).
    pub fn write(&self, path: &Path) -> PlotResult {
        let root = BitMapBackend::new(path, (1100, 650)).into_drawing_area();
        root.fill(&WHITE)?;
        let curves: Vec<Vec<(f64, f64)>> = self
            .series
            .iter()
            .map(|(_, h)| quantile_points(h))
            .collect();
        let values = || curves.iter().flatten().map(|p| p.1);
        let limit = self.limit_us.as_ref().map(|l| l.0);
        let y_max = values().chain(limit).fold(1.0, f64::max) * 2.0;
        let y_min = values().chain(limit).fold(f64::INFINITY, f64::min);
        let y_min = if y_min.is_finite() {
            y_min.max(0.1) / 2.0
        } else {
            0.1
        };
        let x_max = curves.iter().flatten().map(|p| p.0).fold(10.0, f64::max) * 1.5;
        let mut chart = ChartBuilder::on(&root)
            .margin(15)
            .caption(&self.caption, ("sans-serif", 18))
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d((1.0..x_max).log_scale(), (y_min..y_max).log_scale())?;
        chart
            .configure_mesh()
            .x_desc("1 / (1 - percentile): 10 = p90, 100 = p99, 1000 = p99.9")
            .y_desc("latency (us)")
            .draw()?;
        for (i, ((label, _), pts)) in self.series.iter().zip(&curves).enumerate() {
            let colour = SERIES_COLOURS[i % SERIES_COLOURS.len()];
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), colour.stroke_width(2)))?
                .label(label.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                });
        }
        if let Some((limit_us, label)) = &self.limit_us {
            chart
                .draw_series(LineSeries::new(
                    vec![(1.0, *limit_us), (x_max, *limit_us)],
                    RED.stroke_width(2),
                ))?
                .label(label.as_str())
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED.stroke_width(2)));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()?;
        root.present()?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_of_nothing_are_the_unit_interval() {
        assert_eq!(padded_bounds(std::iter::empty()), (-1.0, 1.0));
        assert_eq!(range_or_unit(std::iter::once(2.0)), (-1.0, 3.0));
    }

    #[test]
    fn an_empty_histogram_still_draws() {
        let dir = std::env::temp_dir().join(format!("helm-report-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let h = Histogram::<u64>::new_with_bounds(1, 10_000_000_000, 3).unwrap();
        let plot = PercentilePlot {
            series: vec![("loop".into(), &h)],
            caption: "empty".into(),
            limit_us: Some((2000.0, "period".into())),
        };
        plot.write(&dir.join("empty.png")).unwrap();
        assert!(dir.join("empty.png").is_file());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
