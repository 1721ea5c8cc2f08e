//! Latency recording with HdrHistogram: one histogram per measured quantity, a
//! percentile distribution file per histogram, and one interval log for all.

use std::io::Write as _;
use std::path::Path;

use hdrhistogram::serialization::interval_log::{IntervalLogWriterBuilder, Tag};
use hdrhistogram::serialization::V2DeflateSerializer;
use hdrhistogram::Histogram;
use serde::Serialize;

/// Highest value recorded (ns): 10 s. Larger values saturate there.
const HIGHEST_NS: u64 = 10_000_000_000;

/// One measured quantity.
pub struct Recorder {
    /// File-safe name, e.g. `loop`.
    pub name: &'static str,
    /// What it measures.
    pub description: &'static str,
    /// The whole run.
    pub total: Histogram<u64>,
    interval: Histogram<u64>,
    intervals: Vec<(f64, f64, Histogram<u64>)>,
}

/// Percentiles in microseconds, for `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct Percentiles {
    /// What it measures.
    pub description: &'static str,
    /// Samples.
    pub count: u64,
    /// Median (us).
    pub p50_us: f64,
    /// 90th percentile (us).
    pub p90_us: f64,
    /// 99th percentile (us).
    pub p99_us: f64,
    /// 99.9th percentile (us).
    pub p99_9_us: f64,
    /// 99.99th percentile (us).
    pub p99_99_us: f64,
    /// Maximum (us).
    pub max_us: f64,
}

fn histogram() -> Histogram<u64> {
    // 3 significant digits from 1 ns to 10 s: bounds are constants, so this cannot fail.
    Histogram::new_with_bounds(1, HIGHEST_NS, 3)
        .unwrap_or_else(|_| Histogram::new(3).unwrap_or_else(|_| unreachable!()))
}

impl Recorder {
    /// A new recorder.
    pub fn new(name: &'static str, description: &'static str) -> Self {
        Recorder {
            name,
            description,
            total: histogram(),
            interval: histogram(),
            intervals: Vec::new(),
        }
    }

    /// Records one value (ns); 0 is recorded as 1 ns.
    pub fn record(&mut self, ns: u64) {
        let v = ns.clamp(1, HIGHEST_NS);
        self.total.saturating_record(v);
        self.interval.saturating_record(v);
    }

    /// Closes the current interval [start, end) (seconds since the run began).
    pub fn close_interval(&mut self, start_s: f64, end_s: f64) {
        let h = std::mem::replace(&mut self.interval, histogram());
        self.intervals.push((start_s, end_s, h));
    }

    /// Percentiles of the whole run.
    pub fn percentiles(&self) -> Percentiles {
        let q = |x: f64| self.total.value_at_quantile(x) as f64 / 1e3;
        Percentiles {
            description: self.description,
            count: self.total.len(),
            p50_us: q(0.5),
            p90_us: q(0.9),
            p99_us: q(0.99),
            p99_9_us: q(0.999),
            p99_99_us: q(0.9999),
            max_us: self.total.max() as f64 / 1e3,
        }
    }

    /// Writes `dir/<name>.hgrm`: the percentile distribution in HdrHistogram's text
    /// format (values in microseconds).
    pub fn write_hgrm(&self, dir: &Path) -> std::io::Result<()> {
        let mut f = std::io::BufWriter::new(std::fs::File::create(
            dir.join(format!("{}.hgrm", self.name)),
        )?);
        writeln!(f, "# {} (microseconds)", self.description)?;
        writeln!(
            f,
            "{:>12} {:>14} {:>10} {:>14}",
            "Value", "Percentile", "TotalCount", "1/(1-Percentile)"
        )?;
        for v in self.total.iter_quantiles(5) {
            let p = v.quantile_iterated_to();
            let inv = if p < 1.0 {
                1.0 / (1.0 - p)
            } else {
                f64::INFINITY
            };
            writeln!(
                f,
                "{:>12.3} {:>14.12} {:>10} {:>14.2}",
                v.value_iterated_to() as f64 / 1e3,
                p,
                v.count_since_last_iteration(),
                inv
            )?;
        }
        let p = self.percentiles();
        writeln!(f, "#[Max = {:.3}, Total count = {}]", p.max_us, p.count)?;
        f.flush()
    }
}

/// Writes every recorder's intervals into one HdrHistogram interval log (values
/// in ns, tagged by recorder name).
pub fn write_interval_log(path: &Path, recorders: &[&Recorder]) -> std::io::Result<()> {
    let mut out = Vec::new();
    {
        let mut ser = V2DeflateSerializer::new();
        let mut builder = IntervalLogWriterBuilder::new();
        builder.add_comment("helmsman loop latencies, values in nanoseconds");
        let mut log = builder.begin_log_with(&mut out, &mut ser)?;
        for r in recorders {
            for (start, end, h) in &r.intervals {
                let tag = Tag::new(r.name);
                log.write_histogram(
                    h,
                    std::time::Duration::from_secs_f64(*start),
                    std::time::Duration::from_secs_f64((end - start).max(0.0)),
                    tag,
                )
                .map_err(|e| std::io::Error::other(format!("{e:?}")))?;
            }
        }
    }
    std::fs::write(path, out)
}
