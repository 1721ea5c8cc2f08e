//! Latency recording with HdrHistogram: one histogram per measured quantity, a
//! percentile distribution file per histogram, and one interval log for all.

use std::io::Write as _;
use std::path::Path;

use hdrhistogram::serialization::interval_log::{IntervalLogWriterBuilder, Tag};
use hdrhistogram::serialization::{Deserializer, Serializer as _, V2DeflateSerializer};
use hdrhistogram::Histogram;
use serde::Serialize;

use crate::run::process::PerProcess;

use helm_report::hgrm::{PercentilesUs, HIGHEST_NS};

/// One measured quantity.
pub struct Recorder {
    /// File-safe name, e.g. `loop`.
    pub name: &'static str,
    /// What it measures.
    pub description: &'static str,
    /// The whole run.
    pub total: Histogram<u64>,
    interval: Histogram<u64>,
    /// The closed intervals, each kept compressed as the interval log stores it
    /// (V2 + deflate, some hundred bytes): kept whole, nine recorders' second-long
    /// intervals grew the supervisor to 3.3 GB in a 30-minute soak.
    intervals: Vec<(f64, f64, Vec<u8>)>,
}

/// Percentiles in microseconds with what they measure, for `summary.json` (the
/// values flattened beside the description, as before).
#[derive(Debug, Clone, Serialize)]
pub struct Percentiles {
    /// What it measures.
    pub description: &'static str,
    /// The values.
    #[serde(flatten)]
    pub values: PercentilesUs,
}

fn histogram() -> Histogram<u64> {
    helm_report::hgrm::histogram()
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
        let mut bytes = Vec::new();
        // Serialising into memory cannot fail but for a histogram too large for the
        // format, which these are not; a failure drops the interval, not the run.
        if V2DeflateSerializer::new().serialize(&h, &mut bytes).is_ok() {
            self.intervals.push((start_s, end_s, bytes));
        }
    }

    /// Percentiles of the whole run.
    pub fn percentiles(&self) -> Percentiles {
        Percentiles {
            description: self.description,
            values: PercentilesUs::of(&self.total),
        }
    }

    /// Writes `dir/<name>.hgrm`: the percentile distribution exactly as
    /// HdrHistogram's `outputPercentileDistribution` prints it (values in
    /// microseconds, cumulative TotalCount, 5 ticks per half-distance, the three
    /// footer lines), so HdrHistogram's own plotters read it.
    pub fn write_hgrm(&self, dir: &Path) -> std::io::Result<()> {
        let path = dir.join(format!("{}.hgrm", self.name));
        let mut f = std::io::BufWriter::new(std::fs::File::create(path)?);
        f.write_all(helm_report::hgrm::percentile_distribution(&self.total, 1e3).as_bytes())?;
        f.flush()
    }
}

/// Writes every recorder's intervals into one HdrHistogram interval log (values
/// in ns, tagged by recorder name), in time order: all tags of an interval before
/// the next interval, so a reader that stops at a time has every tag up to it.
pub fn write_interval_log(path: &Path, recorders: &[&Recorder]) -> std::io::Result<()> {
    let mut out = Vec::new();
    {
        let mut ser = V2DeflateSerializer::new();
        let mut builder = IntervalLogWriterBuilder::new();
        builder.add_comment("helmsman loop latencies, values in nanoseconds");
        let mut log = builder.begin_log_with(&mut out, &mut ser)?;
        let n = recorders
            .iter()
            .map(|r| r.intervals.len())
            .max()
            .unwrap_or(0);
        for i in 0..n {
            for r in recorders {
                let Some((start, end, bytes)) = r.intervals.get(i) else {
                    continue;
                };
                let h: Histogram<u64> = Deserializer::new()
                    .deserialize(&mut bytes.as_slice())
                    .map_err(|e| std::io::Error::other(format!("{e:?}")))?;
                log.write_histogram(
                    &h,
                    std::time::Duration::from_secs_f64(*start),
                    std::time::Duration::from_secs_f64((end - start).max(0.0)),
                    Tag::new(r.name),
                )
                .map_err(|e| std::io::Error::other(format!("{e:?}")))?;
            }
        }
    }
    std::fs::write(path, out)
}

/// Every latency the supervisor records in a run.
pub struct Latencies {
    /// State publish at the plant to the command's arrival at the plant.
    pub loop_latency: Recorder,
    /// State publish to its receipt by the controller.
    pub hop_state: Recorder,
    /// Command publish to its receipt by the observer.
    pub hop_command: Recorder,
    /// Each process's compute time per step.
    pub compute: PerProcess<Recorder>,
    /// Each process's wake-up lateness against its absolute deadline.
    pub lateness: PerProcess<Recorder>,
}

impl Latencies {
    /// Empty recorders with their names and descriptions.
    pub fn new() -> Self {
        Latencies {
            loop_latency: Recorder::new(
                "loop",
                "state publish at the plant to the command's arrival at the plant",
            ),
            hop_state: Recorder::new(
                "hop_state",
                "state publish to its receipt by the controller",
            ),
            hop_command: Recorder::new(
                "hop_command",
                "command publish to its receipt by the observer",
            ),
            compute: PerProcess([
                Recorder::new(
                    "compute_plant",
                    "plant: integrating one period and publishing the state",
                ),
                Recorder::new("compute_controller", "controller: one control step"),
                Recorder::new("compute_observer", "observer: one FTDO update"),
            ]),
            lateness: PerProcess([
                Recorder::new(
                    "wake_lateness_plant",
                    "plant wake-up lateness against its absolute deadline",
                ),
                Recorder::new(
                    "wake_lateness_controller",
                    "controller wake-up lateness (time schedule only)",
                ),
                Recorder::new(
                    "wake_lateness_observer",
                    "observer wake-up lateness (time schedule only)",
                ),
            ]),
        }
    }

    /// Every recorder, in the order of the files and the summary.
    pub fn all(&self) -> Vec<&Recorder> {
        let mut v = vec![&self.loop_latency, &self.hop_state, &self.hop_command];
        v.extend(self.compute.0.iter());
        v.extend(self.lateness.0.iter());
        v
    }

    /// Closes the current interval [start, end) of every recorder.
    pub fn close_intervals(&mut self, start_s: f64, end_s: f64) {
        let Latencies {
            loop_latency,
            hop_state,
            hop_command,
            compute,
            lateness,
        } = self;
        for r in [loop_latency, hop_state, hop_command]
            .into_iter()
            .chain(compute.0.iter_mut())
            .chain(lateness.0.iter_mut())
        {
            r.close_interval(start_s, end_s);
        }
    }
}

impl Default for Latencies {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_percentile_distribution_counts_cumulatively_and_ends_with_the_footer() {
        let mut r = Recorder::new("t", "test");
        for v in 1..=1000u64 {
            r.record(v * 1000);
        }
        let text = helm_report::hgrm::percentile_distribution(&r.total, 1e3);
        let rows: Vec<Vec<&str>> = text
            .lines()
            .skip(2)
            .take_while(|l| !l.starts_with('#'))
            .map(|l| l.split_whitespace().collect())
            .collect();
        let last = rows.last().unwrap();
        assert_eq!(last.len(), 3, "the 100 % row has no 1/(1-p) column");
        assert_eq!(last[1], "1.000000000000");
        assert_eq!(last[2], "1000");
        let footer: Vec<&str> = text.lines().filter(|l| l.starts_with("#[")).collect();
        assert_eq!(footer.len(), 3);
        assert!(
            footer[1].starts_with("#[Max     =     1000.447"),
            "{}",
            footer[1]
        );
        assert!(
            footer[2].ends_with("SubBuckets     =         2048]"),
            "{}",
            footer[2]
        );
    }
}
