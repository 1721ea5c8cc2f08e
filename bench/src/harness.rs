//! What every latency binary does with its measurements: HdrHistogram files, one
//! JSON summary with the conditions, a table on stdout and a percentile plot.

use std::path::Path;

use anyhow::Context;
use hdrhistogram::Histogram;
use helm_report::hgrm::{percentile_distribution, PercentilesUs};
use helm_report::machine::Machine;
use helm_report::Table;
use serde::Serialize;

/// One measured series, or the reason it was not measured.
pub struct Series {
    /// File-safe name, e.g. `iox-poll-state`.
    pub name: String,
    /// The values (ns); `None` when the series could not be measured.
    pub histogram: Option<Histogram<u64>>,
    /// Why not, or a remark.
    pub note: Option<String>,
}

#[derive(Serialize)]
struct SeriesSummary<'a> {
    name: &'a str,
    percentiles: Option<PercentilesUs>,
    note: Option<&'a str>,
}

/// Writes `out/<name>.hgrm` per measured series, `out/summary.json` with
/// `conditions` and the `machine` (as it was when the measurement began), `out/percentiles.png` (feature `plots`), and prints the table.
pub fn report(
    out: &Path,
    title: &str,
    conditions: &serde_json::Value,
    series: &[Series],
    machine: Machine,
) -> anyhow::Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let mut table = Table::new([title, "n", "p50", "p90", "p99", "p99.9", "p99.99", "max"]);
    let mut summaries = Vec::new();
    let mut skipped = Vec::new();
    for s in series {
        let p = s.histogram.as_ref().map(PercentilesUs::of);
        if let Some(h) = &s.histogram {
            let path = out.join(format!("{}.hgrm", s.name));
            std::fs::write(&path, percentile_distribution(h, 1e3))
                .with_context(|| format!("writing {}", path.display()))?;
        }
        match p {
            Some(p) => table.row(std::iter::once(s.name.clone()).chain(p.cells())),
            None => {
                skipped.push(format!(
                    "{}: not measured: {}",
                    s.name,
                    s.note.as_deref().unwrap_or("")
                ));
                table.row([s.name.as_str(), "-", "-", "-", "-", "-", "-", "-"])
            }
        };
        summaries.push(SeriesSummary {
            name: &s.name,
            percentiles: p,
            note: s.note.as_deref(),
        });
    }
    let machine = machine.at_end();
    let json = serde_json::json!({
        "title": title,
        "values": "microseconds",
        "conditions": conditions,
        "machine": machine,
        "series": summaries,
    });
    let path = out.join("summary.json");
    std::fs::write(&path, serde_json::to_string_pretty(&json)?)
        .with_context(|| format!("writing {}", path.display()))?;
    println!("{} (us)\n{}", title, table.text());
    for line in &skipped {
        println!("  {line}");
    }
    plot(out, title, series)?;
    println!("wrote {}/summary.json and the .hgrm files", out.display());
    Ok(())
}

#[cfg(feature = "plots")]
fn plot(out: &Path, title: &str, series: &[Series]) -> anyhow::Result<()> {
    let drawn: Vec<(String, &Histogram<u64>)> = series
        .iter()
        .filter_map(|s| Some((s.name.clone(), s.histogram.as_ref()?)))
        .collect();
    // More curves than colours say nothing; the binary draws them by group then.
    if drawn.is_empty() || drawn.len() > 8 {
        return Ok(());
    }
    let path = out.join("percentiles.png");
    helm_report::figure::PercentilePlot {
        series: drawn,
        caption: title.to_string(),
        limit_us: None,
    }
    .write(&path)
    .with_context(|| format!("writing {}", path.display()))
}

/// Draws `series` as percentile distributions into `path` and says so.
#[cfg(feature = "plots")]
pub fn draw(
    path: &Path,
    caption: String,
    series: Vec<(String, &Histogram<u64>)>,
) -> anyhow::Result<()> {
    helm_report::figure::PercentilePlot {
        series,
        caption,
        limit_us: None,
    }
    .write(path)
    .with_context(|| format!("writing {}", path.display()))?;
    println!("wrote {}", path.display());
    Ok(())
}

#[cfg(not(feature = "plots"))]
fn plot(_: &Path, _: &str, _: &[Series]) -> anyhow::Result<()> {
    println!("(built without the `plots` feature: no percentiles.png)");
    Ok(())
}
