//! A campaign's rows as something read again as often as needed (the rows of
//! a campaign just sailed, or a `runs.csv` on disk read a line at a time), and
//! the merge of shards' files into one, a row at a time: what the summary and
//! the figures hold never grows with the number of draws.

use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::fs::File;
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};

use anyhow::{bail, Context};

use crate::campaign::output::{check_header, csv_line, parse_line, COLUMNS};
use crate::campaign::RunRow;

/// A callback on each row; an error stops the pass.
pub type Each<'a> = &'a mut dyn FnMut(&RunRow) -> anyhow::Result<()>;

/// Rows in the campaign's order (by run, then the controllers' order), which
/// every pass sees the same.
pub trait Rows {
    /// Calls `f` on each row in order.
    fn each(&self, f: Each<'_>) -> anyhow::Result<()>;
}

impl Rows for Vec<RunRow> {
    fn each(&self, f: Each<'_>) -> anyhow::Result<()> {
        self.iter().try_for_each(f)
    }
}

/// A `runs.csv` read a line at a time at each pass.
pub struct CsvRows {
    path: PathBuf,
}

impl CsvRows {
    /// The rows of the file at `path`.
    pub fn new(path: &Path) -> CsvRows {
        CsvRows {
            path: path.to_path_buf(),
        }
    }
}

impl Rows for CsvRows {
    fn each(&self, f: Each<'_>) -> anyhow::Result<()> {
        let mut s = Stream::open(&self.path)?;
        while let Some(r) = s.next_row()? {
            f(&r)?;
        }
        Ok(())
    }
}

/// One file read a row at a time; errors name the file and the line.
struct Stream {
    path: PathBuf,
    reader: BufReader<File>,
    text: String,
    line: usize,
}

impl Stream {
    fn open(path: &Path) -> anyhow::Result<Stream> {
        let file = File::open(path).with_context(|| format!("reading {}", path.display()))?;
        let mut s = Stream {
            path: path.to_path_buf(),
            reader: BufReader::new(file),
            text: String::new(),
            line: 0,
        };
        let header = s.next_line()?.unwrap_or_default();
        check_header(path, &header)?;
        Ok(s)
    }

    fn next_line(&mut self) -> anyhow::Result<Option<String>> {
        self.text.clear();
        let n = self
            .reader
            .read_line(&mut self.text)
            .with_context(|| format!("reading {}", self.path.display()))?;
        self.line += 1;
        Ok((n > 0).then(|| self.text.trim_end_matches(['\n', '\r']).to_string()))
    }

    fn next_row(&mut self) -> anyhow::Result<Option<RunRow>> {
        let Some(text) = self.next_line()? else {
            return Ok(None);
        };
        parse_line(&text)
            .map(Some)
            .with_context(|| format!("{}: line {}", self.path.display(), self.line))
    }
}

/// The controllers of `rows`, in the order they first appear (the campaign's).
pub fn controllers(rows: &dyn Rows) -> anyhow::Result<Vec<String>> {
    let mut names: Vec<String> = Vec::new();
    rows.each(&mut |r| {
        if !names.contains(&r.controller) {
            names.push(r.controller.clone());
        }
        Ok(())
    })?;
    Ok(names)
}

/// What a merge wrote.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Merged {
    /// Rows.
    pub rows: u64,
    /// Distinct draws.
    pub draws: u64,
}

/// One shard in the merge: its stream, the row at its head, and the key of the
/// row before it (each shard's file is in the campaign's order).
struct Shard {
    stream: Stream,
    head: Option<RunRow>,
    last: Option<(u64, usize)>,
}

/// Merges the shards' `runs.csv` files into `out` as one campaign: sorted by
/// run and, within a run, in the controllers' order of the first shard, as one
/// unsharded run writes it. A run found twice is an error (overlapping shards),
/// and so are a controller the first shard does not have and a shard not in
/// the campaign's order. `out` should be a new file (a name beside the real
/// one, renamed once the merge is judged whole), not one of the shards.
pub fn merge_files(shards: &[PathBuf], out: &Path) -> anyhow::Result<Merged> {
    let Some(first) = shards.first() else {
        bail!("no shard given")
    };
    let order = controllers(&CsvRows::new(first))?;
    let rank = |r: &RunRow, s: &Stream| {
        order
            .iter()
            .position(|n| *n == r.controller)
            .with_context(|| {
                format!(
                    "{}: line {}: run {}: controller {} is not in the first shard",
                    s.path.display(),
                    s.line,
                    r.draw.index,
                    r.controller
                )
            })
    };
    let mut open = Vec::with_capacity(shards.len());
    let mut heap = BinaryHeap::new();
    for (i, p) in shards.iter().enumerate() {
        let mut sh = Shard {
            stream: Stream::open(p)?,
            head: None,
            last: None,
        };
        if let Some(r) = sh.stream.next_row()? {
            let k = (r.draw.index, rank(&r, &sh.stream)?);
            heap.push(Reverse((k, i)));
            sh.last = Some(k);
            sh.head = Some(r);
        }
        open.push(sh);
    }
    let file = File::create(out).with_context(|| format!("creating {}", out.display()))?;
    let mut w = BufWriter::new(file);
    writeln!(w, "{}", COLUMNS.join(","))?;
    let mut made = Merged { rows: 0, draws: 0 };
    let mut before: Option<(u64, usize)> = None;
    while let Some(Reverse((k, i))) = heap.pop() {
        let sh = &mut open[i];
        let Some(row) = sh.head.take() else { continue };
        if before == Some(k) {
            bail!("run {} of {} is in two shards", k.0, row.controller);
        }
        if before.is_none_or(|b| b.0 != k.0) {
            made.draws += 1;
        }
        before = Some(k);
        writeln!(w, "{}", csv_line(&row))?;
        made.rows += 1;
        if let Some(r) = sh.stream.next_row()? {
            let next = (r.draw.index, rank(&r, &sh.stream)?);
            if sh.last.is_some_and(|l| next < l) {
                bail!(
                    "{}: line {}: run {} comes after run {}: a shard's runs.csv is in the campaign's order (was it edited?)",
                    sh.stream.path.display(),
                    sh.stream.line,
                    next.0,
                    k.0
                );
            }
            sh.last = Some(next);
            sh.head = Some(r);
            heap.push(Reverse((next, i)));
        }
    }
    w.into_inner()
        .map_err(|e| anyhow::anyhow!("writing {}: {}", out.display(), e.error()))?
        .sync_all()?;
    Ok(made)
}

#[cfg(test)]
pub(crate) mod tests {
    use crate::campaign::draw::Draw;
    use crate::campaign::RunRow;
    use crate::track::measure::Measured;

    /// A row with every field set, for tests that need one.
    pub(crate) fn a_row() -> RunRow {
        RunRow {
            draw: Draw {
                index: 0,
                waypoints_m: vec![[0.0, 0.0], [2000.0, 0.0], [3000.0, 1500.0]],
                cross_m: 10.0,
                heading_error_deg: -5.0,
                beaufort: 4,
                wind_from_deg: 30.0,
                waves_from_deg: 40.0,
                current_mps: 0.5,
                current_to_deg: 90.0,
                hull_factors: [1.0, 1.1, 0.9, 1.05],
                rudder_area_factor: 0.95,
                environment_seed: 11,
                sensors: None,
            },
            controller: "helm".into(),
            measured: Measured {
                rms_path_error_m: 12.0,
                max_path_error_m: 40.0,
                max_near_turns_m: Some(35.0),
                mean_second_halves_m: 4.0,
                rudder_total_variation_deg: 300.0,
                time_saturated_s: 2.0,
                time_to_last_waypoint_s: Some(900.0),
                final_path_error_m: 3.0,
                lost: false,
            },
            route_check: None,
        }
    }
}
