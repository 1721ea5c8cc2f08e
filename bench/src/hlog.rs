//! Reads back a run's HdrHistogram interval log, so the sweep plots the very
//! histograms the supervisor recorded.

use std::path::Path;

use base64::Engine as _;
use hdrhistogram::serialization::interval_log::{IntervalLogIterator, LogEntry};
use hdrhistogram::serialization::Deserializer;
use hdrhistogram::Histogram;

/// Every interval of `tag` in the log at `path`, merged.
pub fn merged(path: &Path, tag: &str) -> Result<Histogram<u64>, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut total = helm_report::hgrm::histogram();
    let mut de = Deserializer::new();
    for entry in IntervalLogIterator::new(&bytes) {
        let entry = entry.map_err(|e| format!("{}: {e:?}", path.display()))?;
        let LogEntry::Interval(i) = entry else {
            continue;
        };
        if i.tag().map(|t| t.as_str()) != Some(tag) {
            continue;
        }
        let raw = base64::engine::general_purpose::STANDARD
            .decode(i.encoded_histogram())
            .map_err(|e| format!("{}: base64: {e}", path.display()))?;
        let h: Histogram<u64> = de
            .deserialize(&mut raw.as_slice())
            .map_err(|e| format!("{}: {e:?}", path.display()))?;
        total
            .add(&h)
            .map_err(|e| format!("{}: {e:?}", path.display()))?;
    }
    Ok(total)
}
