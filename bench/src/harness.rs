//! What every latency binary does with its measurements: HdrHistogram files, one
//! JSON summary with the conditions, a table on stdout and a percentile plot.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use anyhow::Context;
use hdrhistogram::Histogram;
use helm_report::hgrm::{percentile_distribution, PercentilesUs};
use helm_report::machine::Machine;
use helm_report::results::Page;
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

/// A latency binary's `--write-docs FILE`: the page, started before measuring.
pub fn page(program: &str, path: Option<&Path>, machine: &Machine) -> Option<Page> {
    path.map(|p| Page::start(program, p, machine))
}

/// A latency page's body: the measurement's conditions as a list, then `body`.
pub fn page_body(conditions: &serde_json::Value, body: &str) -> String {
    format!("{}\n\n{body}", conditions_list(conditions))
}

/// The conditions of a measurement as a Markdown list, one key a line.
fn conditions_list(conditions: &serde_json::Value) -> String {
    let Some(map) = conditions.as_object() else {
        return format!("Conditions: `{conditions}`");
    };
    // A list of records (each run's figures) is data, not a condition: the page's
    // body has it as a table where it matters.
    let lines: Vec<String> = map
        .iter()
        .filter(|(_, v)| !v.is_array())
        .map(|(k, v)| format!("- {k}: {}", condition_value(v)))
        .collect();
    format!("Conditions:\n\n{}", lines.join("\n"))
}

/// A condition's value in words: a string as it is, an object as its set keys
/// (`pin=true, fifo_priority=50`), anything else as JSON.
fn condition_value(v: &serde_json::Value) -> String {
    match v {
        serde_json::Value::String(s) => s.clone(),
        serde_json::Value::Null => "none".into(),
        serde_json::Value::Object(m) => {
            let set: Vec<String> = m
                .iter()
                .filter(|(_, v)| {
                    !matches!(v, serde_json::Value::Null | serde_json::Value::Bool(false))
                })
                .map(|(k, v)| match v {
                    serde_json::Value::String(s) => format!("{k}={s}"),
                    other => format!("{k}={other}"),
                })
                .collect();
            if set.is_empty() {
                "none".into()
            } else {
                format!("`{}`", set.join(", "))
            }
        }
        other => format!("`{other}`"),
    }
}

/// Writes `out/<name>.hgrm` per measured series, `out/summary.json` with
/// `conditions` and the `machine` (as it was when the measurement began),
/// `out/percentiles.png` (feature `plots`), and prints the table; gives the
/// table in Markdown (latencies in us) with a line for each series not measured.
pub fn report(
    out: &Path,
    title: &str,
    conditions: &serde_json::Value,
    series: &[Series],
    machine: Machine,
) -> anyhow::Result<String> {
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
    let notes: String = skipped.iter().map(|l| format!("\n- {l}")).collect();
    Ok(format!(
        "Latencies in microseconds.\n\n{}{notes}",
        table.markdown()
    ))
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

/// The supervisor binary the latency binaries run: `given`, or the one beside
/// this program (built first when cargo started it).
pub fn supervisor_binary(given: Option<&Path>, who: &str) -> anyhow::Result<PathBuf> {
    let supervisor = match given {
        Some(p) => p.to_path_buf(),
        None => {
            let exe = std::env::current_exe()?;
            build_loop_if_run_by_cargo(&exe, who)?;
            exe.with_file_name("supervisor")
        }
    };
    anyhow::ensure!(
        supervisor.is_file(),
        "{} not found: build it first (cargo build --release --workspace) or give --supervisor",
        supervisor.display()
    );
    Ok(supervisor)
}

/// When started by `cargo run -p bench`, cargo built only this binary: build the
/// supervisor and the three process binaries too, with the same profile, so the
/// sweep runs the current loop. Nothing happens when cargo did not start it.
fn build_loop_if_run_by_cargo(exe: &Path, who: &str) -> anyhow::Result<()> {
    let (Ok(cargo), Ok(manifest)) = (std::env::var("CARGO"), std::env::var("CARGO_MANIFEST_DIR"))
    else {
        return Ok(());
    };
    let profile = exe
        .parent()
        .and_then(|d| d.file_name())
        .and_then(|n| n.to_str())
        .unwrap_or("debug");
    let mut cmd = Command::new(cargo);
    cmd.arg("build")
        .arg("--manifest-path")
        .arg(Path::new(&manifest).join("../Cargo.toml"));
    match profile {
        "debug" => {}
        "release" => {
            cmd.arg("--release");
        }
        other => {
            cmd.args(["--profile", other]);
        }
    }
    for p in ["supervisor", "plant-proc", "control-proc", "observer-proc"] {
        cmd.args(["-p", p]);
    }
    eprintln!("{who}: building the supervisor and the process binaries");
    let status = cmd.stdin(Stdio::null()).status()?;
    anyhow::ensure!(
        status.success(),
        "cargo build of the loop's binaries failed"
    );
    Ok(())
}

/// The `summary.json` a `supervisor run` wrote in `dir`, or why there is none
/// (its exit code and stderr).
pub fn run_summary(dir: &Path, out: &std::process::Output) -> Result<serde_json::Value, String> {
    std::fs::read_to_string(dir.join("summary.json"))
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .ok_or_else(|| {
            format!(
                "no summary.json (exit {:?}): {}",
                out.status.code(),
                String::from_utf8_lossy(&out.stderr).trim()
            )
        })
}
