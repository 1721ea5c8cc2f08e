//! `supervisor record`: a running loop written to a recording that Rerun's
//! viewer opens (`.rrd`), from the same taps as `supervisor watch` and the
//! telemetry (one more subscriber without a listener, at idle priority). The
//! track, the rudder ordered and applied, the errors, the heading, the loop's
//! latency, the alarms and the pilot's events go in on the ship-time
//! timeline; the run's summary at the end. `supervisor run --record FILE.rrd`
//! starts it with the loop.
//!
//! The writer is the `rerun` crate behind the `record` feature, so the
//! default build does not carry its 400 crates; this module's logic (what
//! goes in, in which order, when an alarm changed) is the same with or
//! without it and is tested through [`Sink`].

#[cfg(feature = "record")]
mod rrd;

use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::Context;
use ipc_types::{service, PilotEvent, RudderCommand, ShipState};
use rt_shell::ipc::{termination_requested, Tap};

use crate::watch::state::RunFacts;
use crate::watch::{in_order, Tapped};

/// The Rerun version the recording is written for: its viewer opens it.
pub const RERUN_VERSION: &str = "0.36.3";

/// `supervisor record` options.
#[derive(clap::Args, Debug, Clone)]
pub struct RecordArgs {
    /// The recording to write (`.rrd`).
    #[arg(long, value_name = "FILE.rrd")]
    pub out: PathBuf,
    /// The run's iceoryx2 prefix (default: the one live run).
    #[arg(long)]
    pub prefix: Option<String>,
    /// The run's summary, put into the recording when it is told to end.
    #[arg(long)]
    pub summary: Option<PathBuf>,
    /// Seconds to wait for a run to appear.
    #[arg(long, default_value_t = 10.0)]
    pub wait_s: f64,
    /// The supervisor's pid, when it starts the recorder itself.
    #[arg(long, hide = true)]
    pub supervisor_pid: Option<i32>,
}

/// Where a recording goes: the writer behind the feature, or a test's.
pub trait Sink {
    /// The run: its title and route, once.
    fn facts(&mut self, facts: &RunFacts);
    /// A state, which moves the timeline to its ship time.
    fn state(&mut self, s: &ShipState);
    /// The command answering the last state.
    fn command(&mut self, c: &RudderCommand);
    /// The alarms, each time they change: one line per alarm shown.
    fn alarms(&mut self, lines: &[String]);
    /// A pilot event, in words.
    fn event(&mut self, words: &str);
    /// The run's summary, at the end.
    fn summary(&mut self, text: &str);
    /// Writes out what is buffered.
    fn finish(&mut self) -> anyhow::Result<()>;
}

/// Whether this program can write recordings.
pub fn available() -> bool {
    cfg!(feature = "record")
}

/// Why `--record` is refused in a build without the feature.
pub fn not_built() -> String {
    format!(
        "this supervisor was built without recordings: build it with `cargo build --release -p supervisor --features record` (the rerun crate {RERUN_VERSION}, about 400 more crates and 15 minutes on 2 cores)"
    )
}

/// Checks a recording's path before anything starts.
pub fn check_path(file: &Path) -> anyhow::Result<()> {
    anyhow::ensure!(available(), "--record: {}", not_built());
    anyhow::ensure!(
        file.extension().is_some_and(|e| e == "rrd"),
        "--record {}: expected a file name ending in .rrd (Rerun's recordings)",
        file.display()
    );
    let dir = file.parent().filter(|d| !d.as_os_str().is_empty());
    if let Some(d) = dir {
        anyhow::ensure!(
            d.is_dir(),
            "--record {}: no folder {}",
            file.display(),
            d.display()
        );
    }
    Ok(())
}

#[cfg(feature = "record")]
fn open(file: &Path, title: &str) -> anyhow::Result<Box<dyn Sink>> {
    Ok(Box::new(rrd::Rrd::create(file, title)?))
}

#[cfg(not(feature = "record"))]
fn open(_file: &Path, _title: &str) -> anyhow::Result<Box<dyn Sink>> {
    anyhow::bail!("record: {}", not_built())
}

/// What passes from the taps into a sink, and what it counted.
pub struct Recorder {
    sink: Box<dyn Sink>,
    masks: Option<(u32, u32)>,
    last_sequence: Option<u64>,
    /// States written.
    pub states: u64,
    /// States the tap lost (gaps in the loop's sequence).
    pub missed: u64,
}

impl Recorder {
    /// Records into `sink`.
    pub fn new(sink: Box<dyn Sink>) -> Recorder {
        Recorder {
            sink,
            masks: None,
            last_sequence: None,
            states: 0,
            missed: 0,
        }
    }

    /// One tapped sample.
    pub fn take(&mut self, t: Tapped) {
        match t {
            Tapped::State(s) => {
                if let Some(last) = self.last_sequence {
                    self.missed += s.sequence.saturating_sub(last + 1);
                }
                self.last_sequence = Some(s.sequence);
                self.states += 1;
                self.sink.state(&s);
            }
            Tapped::Command(c) => {
                self.sink.command(&c);
                let masks = (c.alarms_active, c.alarms_unacknowledged);
                if self.masks != Some(masks) {
                    self.masks = Some(masks);
                    self.sink.alarms(&crate::watch::pilot::alarm_lines(&c));
                }
            }
        }
    }

    /// The sink, for what is not a sample.
    pub fn sink(&mut self) -> &mut dyn Sink {
        self.sink.as_mut()
    }
}

/// Records until the run ends or the recorder is told to stop.
pub fn serve(a: &RecordArgs) -> anyhow::Result<()> {
    check_path(&a.out).map_err(|e| anyhow::anyhow!("record: {e:#}"))?;
    let (prefix, pid) =
        crate::watch::companion_of("record", a.supervisor_pid, a.prefix.as_deref(), a.wait_s)?;
    let (n, states, commands) = crate::watch::attach(&prefix, pid, a.wait_s, "record")?;
    let events = Tap::<PilotEvent>::open_shallow(&n, service::PILOT_EVENT).ok();
    let facts = pid.and_then(crate::watch::run_facts).unwrap_or_default();
    let mut r = Recorder::new(open(&a.out, &facts.title)?);
    r.sink().facts(&facts);
    eprintln!(
        "record: the run under prefix {prefix} into {} (Rerun {RERUN_VERSION})",
        a.out.display()
    );
    let mut end = crate::watch::End::new(pid);
    let drain = |r: &mut Recorder| {
        for t in in_order(&states, &commands) {
            r.take(t);
        }
        if let Some(ev) = &events {
            ev.drain(|e| r.sink().event(&crate::watch::pilot::answer_words(&e)));
        }
    };
    while !end.over(r.states) && !termination_requested(&n) {
        drain(&mut r);
        std::thread::sleep(Duration::from_millis(20));
    }
    drain(&mut r);
    if let Some(file) = &a.summary {
        match std::fs::read_to_string(file) {
            Ok(text) => r.sink().summary(&text),
            Err(e) => eprintln!(
                "record: warning: no summary in the recording: {}: {e}",
                file.display()
            ),
        }
    }
    r.sink()
        .finish()
        .with_context(|| format!("writing {}", a.out.display()))?;
    eprintln!(
        "record: ended: {} states written, {} missed by the tap",
        r.states, r.missed
    );
    drop((states, commands, events));
    drop(n);
    crate::watch::clean_up_after(&prefix, pid);
    Ok(())
}

#[cfg(test)]
mod tests {
    #![allow(clippy::disallowed_methods, clippy::expect_used, clippy::unwrap_used)]
    use super::*;
    use std::sync::{Arc, Mutex};

    /// A sink that writes down what it is given.
    #[derive(Clone, Default)]
    struct Notes(Arc<Mutex<Vec<String>>>);

    impl Sink for Notes {
        fn facts(&mut self, f: &RunFacts) {
            self.0.lock().unwrap().push(format!("facts {}", f.title));
        }
        fn state(&mut self, s: &ShipState) {
            self.0.lock().unwrap().push(format!("state {}", s.sequence));
        }
        fn command(&mut self, c: &RudderCommand) {
            self.0
                .lock()
                .unwrap()
                .push(format!("command {}", c.state_sequence));
        }
        fn alarms(&mut self, lines: &[String]) {
            self.0
                .lock()
                .unwrap()
                .push(format!("alarms {}", lines.len()));
        }
        fn event(&mut self, w: &str) {
            self.0.lock().unwrap().push(format!("event {w}"));
        }
        fn summary(&mut self, _: &str) {}
        fn finish(&mut self) -> anyhow::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn states_and_commands_go_in_with_the_gaps_counted_and_alarms_only_when_they_change() {
        let notes = Notes::default();
        let mut r = Recorder::new(Box::new(notes.clone()));
        let state = |sequence| {
            Tapped::State(ShipState {
                sequence,
                ..Default::default()
            })
        };
        let command = |state_sequence, alarms_active| {
            Tapped::Command(RudderCommand {
                state_sequence,
                alarms_active,
                ..Default::default()
            })
        };
        for t in [
            state(1),
            command(1, 0),
            state(2),
            command(2, 0),
            state(5),
            command(5, 1),
        ] {
            r.take(t);
        }
        assert_eq!((r.states, r.missed), (3, 2));
        let n = notes.0.lock().unwrap().clone();
        let alarms: Vec<&String> = n.iter().filter(|l| l.starts_with("alarms")).collect();
        // The first command says there is none; the third that one is active.
        assert_eq!(alarms, ["alarms 0", "alarms 1"]);
        assert_eq!(n[0], "state 1");
        assert_eq!(n[1], "command 1");
    }

    #[test]
    fn a_recording_path_is_checked_before_the_run() {
        let e = check_path(Path::new("/nonexistent-folder/x.rrd"))
            .unwrap_err()
            .to_string();
        if available() {
            assert!(e.contains("no folder /nonexistent-folder"), "{e}");
            let e = check_path(Path::new("x.csv")).unwrap_err().to_string();
            assert!(e.contains("ending in .rrd"), "{e}");
        } else {
            assert!(e.contains("--features record"), "{e}");
        }
    }
}
