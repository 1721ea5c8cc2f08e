//! The run's records written as it goes: `events.jsonl` and `trajectory.csv` are
//! appended and flushed a few times a second, so a crash, a `kill -9` or a full
//! disk keeps everything up to then. A write that fails is reported once and the
//! loop keeps running: steering the ship matters more than its record.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use anyhow::Context;
use scenario::trajectory::{write_row, CSV_HEADER};

use crate::run::watch::Watch;

/// The open records of one run.
pub struct Journal {
    events: BufWriter<File>,
    rows: BufWriter<File>,
    events_written: usize,
    rows_written: usize,
    /// The first write that failed.
    failed: Option<String>,
}

impl Journal {
    /// Creates `out/events.jsonl` and `out/trajectory.csv` (with its header).
    pub fn create(out: &Path) -> anyhow::Result<Journal> {
        let open = |name: &str| -> anyhow::Result<BufWriter<File>> {
            let p = out.join(name);
            Ok(BufWriter::new(
                File::create(&p).with_context(|| format!("creating {}", p.display()))?,
            ))
        };
        let mut rows = open("trajectory.csv")?;
        writeln!(rows, "{CSV_HEADER}").context("writing trajectory.csv")?;
        rows.flush().context("writing trajectory.csv")?;
        Ok(Journal {
            events: open("events.jsonl")?,
            rows,
            events_written: 0,
            rows_written: 0,
            failed: None,
        })
    }

    /// Appends the events and rows `w` has gained since the last call, and flushes.
    pub fn sync(&mut self, w: &Watch) {
        if self.failed.is_some() {
            return;
        }
        if let Err(e) = self.write_new(w) {
            let msg = format!("{e:#}");
            eprintln!("supervisor: warning: the run's records stop here: {msg}; the loop goes on");
            self.failed = Some(msg);
        }
    }

    fn write_new(&mut self, w: &Watch) -> anyhow::Result<()> {
        for e in &w.events[self.events_written..] {
            writeln!(self.events, "{}", serde_json::to_string(e)?)
                .context("writing events.jsonl")?;
        }
        self.events_written = w.events.len();
        for r in &w.samples.rows[self.rows_written..] {
            write_row(&mut self.rows, r).context("writing trajectory.csv")?;
        }
        self.rows_written = w.samples.rows.len();
        self.events.flush().context("writing events.jsonl")?;
        self.rows.flush().context("writing trajectory.csv")?;
        Ok(())
    }

    /// The last sync; an error if any write failed during the run.
    pub fn finish(mut self, w: &Watch) -> anyhow::Result<()> {
        self.sync(w);
        match self.failed {
            Some(e) => anyhow::bail!("the run's records are incomplete: {e}"),
            None => Ok(()),
        }
    }
}
