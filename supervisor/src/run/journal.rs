//! The run's records and its progress lines, written off the supervising thread.
//!
//! Supervision must never wait on a terminal, a pipe or a disk: a terminal that
//! stops output (Ctrl-S, a stalled ssh session), an unread pipe or a slow disk
//! would otherwise stop the fault handling with it. So the supervising thread only
//! hands work over:
//! - progress lines go to a thread of their own through a short queue, and a line
//!   that finds the queue full is dropped and counted: a stale progress line is
//!   worth nothing;
//! - `events.jsonl` and `trajectory.csv` go to the records thread through a
//!   bounded queue too, but nothing is dropped: what does not fit now is handed
//!   over at a later sync, and the thread appends each batch with one write per
//!   file, so a crash, a `kill -9` or a full disk keeps everything up to then;
//!   what a full disk took of a batch is cut back, so no file ends in half a
//!   line. A write that fails is reported once and the loop keeps running:
//!   steering the ship matters more than its record.

use std::fs::File;
use std::io::Write;
use std::path::Path;
use std::sync::mpsc::{sync_channel, Receiver, SyncSender, TrySendError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use anyhow::Context;
use scenario::trajectory::{csv_header, write_row};
use scenario::Row;

use crate::run::faults::Event;
use crate::run::ledger::Ledger;

/// Progress lines waiting for the terminal: 2 s of the live line; older ones
/// would say nothing true any more.
const STATUS_QUEUE: usize = 8;
/// Batches of records waiting for the disk: 16 s of syncs at 4 a second.
const RECORDS_QUEUE: usize = 64;
/// How long the end of a run waits for the records to reach the disk.
const FINISH_WAIT: Duration = Duration::from_secs(30);

/// One batch of records.
type Batch = (Vec<Event>, Vec<Row>);

/// The run's records and progress lines, handed to their threads.
pub struct Journal {
    records: Option<SyncSender<Batch>>,
    written: JoinHandle<Result<(), String>>,
    status: SyncSender<String>,
    events_sent: usize,
    rows_sent: usize,
    status_dropped: u64,
}

impl Journal {
    /// Creates `out/events.jsonl` and `out/trajectory.csv` (with its header) and
    /// starts the two threads.
    pub fn create(out: &Path) -> anyhow::Result<Journal> {
        let open = |name: &str| -> anyhow::Result<File> {
            let p = out.join(name);
            File::create(&p).with_context(|| format!("creating {}", p.display()))
        };
        let mut rows = open("trajectory.csv")?;
        writeln!(rows, "{}", csv_header()).context("writing trajectory.csv")?;
        let events = open("events.jsonl")?;
        let (records, batches) = sync_channel::<Batch>(RECORDS_QUEUE);
        let written = std::thread::Builder::new()
            .name("records".into())
            .spawn(move || write_records(batches, events, rows))
            .context("starting the records thread")?;
        let (status, lines) = sync_channel::<String>(STATUS_QUEUE);
        std::thread::Builder::new()
            .name("status".into())
            .spawn(move || write_status(lines))
            .context("starting the status thread")?;
        Ok(Journal {
            records: Some(records),
            written,
            status,
            events_sent: 0,
            rows_sent: 0,
            status_dropped: 0,
        })
    }

    /// Hands over the events and rows `w` has gained since the last call; what
    /// the queue cannot take now waits for the next call.
    pub fn sync(&mut self, w: &Ledger) {
        let Some(tx) = &self.records else { return };
        let batch = (
            w.events[self.events_sent..].to_vec(),
            w.samples.rows[self.rows_sent..].to_vec(),
        );
        if batch.0.is_empty() && batch.1.is_empty() {
            return;
        }
        match tx.try_send(batch) {
            Ok(()) => {
                self.events_sent = w.events.len();
                self.rows_sent = w.samples.rows.len();
            }
            Err(TrySendError::Full(_)) => {}
            // The thread has ended on a failed write it has already reported.
            Err(TrySendError::Disconnected(_)) => self.records = None,
        }
    }

    /// A progress line for stderr (`text` as written, newline included or not),
    /// dropped and counted when the terminal is not keeping up.
    pub fn status(&mut self, text: String) {
        if self.status.try_send(text).is_err() {
            self.status_dropped += 1;
        }
    }

    /// Progress lines dropped so far because stderr was not taking them.
    pub fn status_dropped(&self) -> u64 {
        self.status_dropped
    }

    /// The last records, then waits (at most `FINISH_WAIT`, 30 s) for them to reach
    /// the disk; an error if any write failed or the disk did not take them.
    pub fn finish(mut self, w: &Ledger) -> anyhow::Result<()> {
        let deadline = Instant::now() + FINISH_WAIT;
        while self.records.is_some()
            && (self.events_sent < w.events.len() || self.rows_sent < w.samples.rows.len())
        {
            self.sync(w);
            if Instant::now() > deadline {
                anyhow::bail!(
                    "the run's records are incomplete: the disk took no more within {} s",
                    FINISH_WAIT.as_secs()
                );
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        drop(self.records.take());
        while !self.written.is_finished() {
            if Instant::now() > deadline {
                anyhow::bail!("the run's records may be incomplete: the disk did not finish writing within {} s", FINISH_WAIT.as_secs());
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        match self.written.join() {
            Ok(Ok(())) => Ok(()),
            Ok(Err(e)) => anyhow::bail!("the run's records are incomplete: {e}"),
            Err(_) => {
                anyhow::bail!("the run's records are incomplete: the records thread panicked")
            }
        }
    }
}

/// A record file written a batch at a time, that never keeps part of a line: a
/// write that fails (a full disk) is cut back to the end of the last whole batch.
struct Record {
    file: File,
    name: &'static str,
    whole_len: u64,
}

impl Record {
    fn append(&mut self, bytes: &[u8]) -> anyhow::Result<()> {
        if bytes.is_empty() {
            return Ok(());
        }
        match self.file.write_all(bytes) {
            Ok(()) => {
                self.whole_len += bytes.len() as u64;
                Ok(())
            }
            Err(e) => {
                // What the disk took of this batch is cut: no half a row.
                let _ = self.file.set_len(self.whole_len);
                Err(e).with_context(|| format!("writing {}", self.name))
            }
        }
    }
}

/// The records thread: appends each batch until the queue closes; after a
/// failed write it reports once and takes no more.
fn write_records(batches: Receiver<Batch>, events: File, rows: File) -> Result<(), String> {
    let open = |file: File, name| -> Result<Record, String> {
        let whole_len = file.metadata().map_err(|e| format!("{name}: {e}"))?.len();
        Ok(Record {
            file,
            name,
            whole_len,
        })
    };
    let (mut events, mut rows) = (open(events, "events.jsonl")?, open(rows, "trajectory.csv")?);
    let mut append = |(ev, rw): Batch| -> anyhow::Result<()> {
        let mut text = Vec::new();
        for e in &ev {
            writeln!(text, "{}", serde_json::to_string(e)?)?;
        }
        events.append(&text)?;
        text.clear();
        for r in &rw {
            write_row(&mut text, r)?;
        }
        rows.append(&text)
    };
    for batch in batches {
        if let Err(e) = append(batch) {
            let msg = format!("{e:#}");
            eprintln!("supervisor: warning: the run's records stop here: {msg}; the loop goes on");
            return Err(msg);
        }
    }
    Ok(())
}

/// The status thread: writes each line to stderr; it may block there for ever
/// (a stopped terminal) without stopping anything else.
fn write_status(lines: Receiver<String>) {
    let mut err = std::io::stderr();
    for l in lines {
        let _ = err.write_all(l.as_bytes());
        let _ = err.flush();
    }
}
