//! HdrHistogram files and figures of latency, shared by the runtime and the
//! benchmarks: one histogram shape (1 ns to 10 s, 3 significant digits), the
//! percentile distribution text HdrHistogram prints, and the percentiles summary.

use hdrhistogram::Histogram;
use serde::Serialize;

/// Highest value recorded (ns): 10 s. Larger values saturate there.
pub const HIGHEST_NS: u64 = 10_000_000_000;

/// An empty histogram of nanoseconds, 1 ns to 10 s at 3 significant digits.
pub fn histogram() -> Histogram<u64> {
    // The bounds are constants inside what the crate accepts, so this cannot fail.
    Histogram::new_with_bounds(1, HIGHEST_NS, 3)
        .unwrap_or_else(|_| Histogram::new(3).unwrap_or_else(|_| unreachable!()))
}

/// Percentiles of a histogram of nanoseconds, in microseconds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PercentilesUs {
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

impl PercentilesUs {
    /// The percentiles of `h` (values in ns).
    pub fn of(h: &Histogram<u64>) -> Self {
        let q = |x: f64| h.value_at_quantile(x) as f64 / 1e3;
        PercentilesUs {
            count: h.len(),
            p50_us: q(0.5),
            p90_us: q(0.9),
            p99_us: q(0.99),
            p99_9_us: q(0.999),
            p99_99_us: q(0.9999),
            max_us: h.max() as f64 / 1e3,
        }
    }

    /// The count and the six values (us, one decimal) as table cells, in the order
    /// n, p50, p90, p99, p99.9, p99.99, max.
    pub fn cells(&self) -> [String; 7] {
        let us = |x: f64| format!("{x:.1}");
        [
            self.count.to_string(),
            us(self.p50_us),
            us(self.p90_us),
            us(self.p99_us),
            us(self.p99_9_us),
            us(self.p99_99_us),
            us(self.max_us),
        ]
    }
}

/// HdrHistogram's percentile distribution text of `h`, values divided by `scale`.
pub fn percentile_distribution(h: &Histogram<u64>, scale: f64) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let _ = write!(
        s,
        "{:>12} {:>14} {:>10} {:>14}\n\n",
        "Value", "Percentile", "TotalCount", "1/(1-Percentile)"
    );
    let mut cumulative = 0u64;
    for v in h.iter_quantiles(5) {
        cumulative += v.count_since_last_iteration();
        let value = v.value_iterated_to() as f64 / scale;
        let p = v.quantile_iterated_to();
        if p < 1.0 {
            let _ = writeln!(
                s,
                "{value:12.3} {p:2.12} {cumulative:10} {:14.2}",
                1.0 / (1.0 - p)
            );
        } else {
            let _ = writeln!(s, "{value:12.3} {p:2.12} {cumulative:10}");
        }
    }
    // HdrHistogram's sub-bucket count: the power of two above 2 * 10^digits.
    let sub_buckets = (2.0 * 10f64.powi(i32::from(h.sigfig())))
        .log2()
        .ceil()
        .exp2();
    let _ = writeln!(
        s,
        "#[Mean    = {:12.3}, StdDeviation   = {:12.3}]",
        h.mean() / scale,
        h.stdev() / scale
    );
    let _ = writeln!(
        s,
        "#[Max     = {:12.3}, Total count    = {:12}]",
        h.max() as f64 / scale,
        h.len()
    );
    let _ = writeln!(
        s,
        "#[Buckets = {:12}, SubBuckets     = {:12}]",
        h.buckets(),
        sub_buckets
    );
    s
}
