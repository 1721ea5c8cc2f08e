//! Recorded logs: every line decoded and counted, given a time, and replayed into
//! the fusion at the loop's fixed rate, as the log streams in: memory holds a
//! second's lines or so (the [`clock`]), not the log.
//!
//! Only some sentences carry a time (GGA, RMC, GLL, ZDA at 1 Hz); a compass sends
//! ten untimed HDG between two of them, so a line's time comes from its place
//! between timed ones ([`clock::LineClock`]). A canboat line carries its own time.

pub mod clock;

use std::collections::VecDeque;

use super::config::BridgeConfig;
use super::decoder::Decoder;
use super::fix::{Decoded, Fix, LineCounts, Reject};
use super::fusion::{FusedState, Fusion};
use super::lines::{Line, Lines};
use super::n2k::fast::FastCounts;
use clock::{BrokenClock, LineClock};

/// A fix and the log time it belongs to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Event {
    /// Log time from the first timed line (s).
    pub t_s: f64,
    /// What the line said.
    pub fix: Fix,
}

/// A decoded log, whole (for tests and tools that want it at once).
#[derive(Debug, Clone, Default)]
pub struct Log {
    /// The lines that carried data, in order.
    pub events: Vec<Event>,
    /// Every line, by outcome.
    pub counts: LineCounts,
    /// Log time of the last line (s).
    pub duration_s: f64,
    /// The first lines skipped as broken (not the well-formed unknown sentences):
    /// (line number from 1, reason), at most 10.
    pub first_rejects: Vec<(u64, Reject)>,
    /// Times of day that jumped by more than `max_clock_step_s` from the line
    /// before (a wrong time in one sentence, a clock reset): each was taken as one
    /// second on instead, so the log's time stays the time it took.
    pub clock_jumps: u64,
    /// NMEA 2000 fast packets put together and lost.
    pub fast_packets: FastCounts,
    /// Whether the log's clock showed itself broken ([`BrokenClock`]).
    pub broken_clock: Option<BrokenClock>,
}

/// Reads a log as its bytes come, in chunks of any size: each line decoded,
/// counted and, once its time is known, its fix ready as an [`Event`]. Bytes need
/// not be UTF-8 (a line that is not is counted as not NMEA); a line longer than
/// [`super::lines::MAX_LINE_BYTES`] is cut and counted as too long.
#[derive(Debug)]
pub struct LogReader {
    lines: Lines,
    /// What becomes of each line; apart from `lines`, which hands the lines to it.
    timed: TimedLines,
}

/// The lines' decoding, counts and times.
#[derive(Debug)]
struct TimedLines {
    decoder: Decoder,
    clock: LineClock<Option<Fix>>,
    counts: LineCounts,
    first_rejects: Vec<(u64, Reject)>,
    line_number: u64,
    ready: VecDeque<Event>,
}

impl LogReader {
    /// A reader with the bridge's format, rudder sign, untimed pacing, clock step
    /// limit, line rate limit and line pacing.
    pub fn new(cfg: &BridgeConfig) -> Self {
        let clock = LineClock::new(cfg.max_clock_step_s, cfg.untimed_baud)
            .with_line_limit(cfg.max_lines_per_log_s);
        LogReader {
            lines: Lines::default(),
            timed: TimedLines {
                decoder: Decoder::new(cfg.format, cfg.rudder_sign),
                clock: if cfg.pace_lines_hz > 0.0 {
                    clock.paced_per_line(cfg.pace_lines_hz)
                } else {
                    clock
                },
                counts: LineCounts::default(),
                first_rejects: Vec::new(),
                line_number: 0,
                ready: VecDeque::new(),
            },
        }
    }

    /// The next bytes of the log.
    pub fn push(&mut self, chunk: &[u8]) {
        self.lines.push(chunk, &mut |l| self.timed.line(l));
    }

    /// The log ended: every line read gets its time.
    pub fn finish(&mut self) {
        self.lines.finish(&mut |l| self.timed.line(l));
        let ready = &mut self.timed.ready;
        self.timed
            .clock
            .finish(&mut |t_s, fix| push_event(ready, t_s, fix));
    }

    /// The next fix whose time is known, in log order.
    pub fn pop(&mut self) -> Option<Event> {
        self.timed.ready.pop_front()
    }

    /// Every line so far, by outcome.
    pub fn counts(&self) -> LineCounts {
        self.timed.counts
    }

    /// The first broken lines (line number from 1, reason), at most 10.
    pub fn first_rejects(&self) -> &[(u64, Reject)] {
        &self.timed.first_rejects
    }

    /// Jumps of the log's clock stepped over so far.
    pub fn clock_jumps(&self) -> u64 {
        self.timed.clock.jumps()
    }

    /// NMEA 2000 fast packets put together and lost so far.
    pub fn fast_packets(&self) -> FastCounts {
        self.timed.decoder.fast_packets()
    }

    /// Whether the log's clock has shown itself broken: more lines within a second
    /// of its time than `max_lines_per_log_s`. Its times then mean nothing; a
    /// caller stops and says so.
    pub fn broken_clock(&self) -> Option<BrokenClock> {
        self.timed.clock.broken()
    }

    /// Log time of the last line timed so far (s): the duration once finished.
    pub fn duration_s(&self) -> f64 {
        self.timed.clock.latest_s()
    }
}

impl TimedLines {
    fn line(&mut self, line: Line<'_>) {
        self.line_number += 1;
        let outcome = match line {
            Line::Kept(raw) => std::str::from_utf8(raw)
                .map_err(|_| Reject::NotNmea)
                .and_then(|l| self.decoder.line(l)),
            Line::TooLong(_) => Err(Reject::TooLong),
        };
        self.counts.add(&outcome);
        if let Err(r) = outcome {
            if r != Reject::Unknown && self.first_rejects.len() < 10 {
                self.first_rejects.push((self.line_number, r));
            }
        }
        let (time_of_day, fix) = match outcome {
            Ok(Decoded::Used(f)) => (f.time_of_day_s, Some(f)),
            Ok(Decoded::Void(f)) => (f.time_of_day_s, None),
            _ => (None, None),
        };
        let ready = &mut self.ready;
        self.clock
            .line(time_of_day, line.wire_len(), fix, &mut |t_s, fix| {
                push_event(ready, t_s, fix)
            });
    }
}

fn push_event(ready: &mut VecDeque<Event>, t_s: f64, fix: Option<Fix>) {
    if let Some(fix) = fix {
        ready.push_back(Event { t_s, fix });
    }
}

/// Reads a whole log at once.
pub fn read_log(bytes: &[u8], cfg: &BridgeConfig) -> Log {
    let mut r = LogReader::new(cfg);
    r.push(bytes);
    r.finish();
    Log {
        events: std::iter::from_fn(|| r.pop()).collect(),
        counts: r.counts(),
        duration_s: r.duration_s(),
        first_rejects: r.first_rejects().to_vec(),
        clock_jumps: r.clock_jumps(),
        fast_packets: r.fast_packets(),
        broken_clock: r.broken_clock(),
    }
}

/// The states a bridge publishing every `period_s` would have published over a
/// log, fed its events in order: state k at log time k * `period_s`, from every
/// event up to that time.
#[derive(Debug)]
pub struct States {
    fusion: Fusion,
    period_s: f64,
    next: u64,
}

impl States {
    /// Nothing fused yet.
    pub fn new(cfg: &BridgeConfig, period_s: f64) -> Self {
        States {
            fusion: Fusion::new(cfg),
            period_s,
            next: 0,
        }
    }

    /// The next event: `out` gets every state before it.
    pub fn event(&mut self, e: &Event, out: &mut impl FnMut(FusedState)) {
        while (self.next as f64 * self.period_s) < e.t_s {
            out(self.fusion.state(self.next as f64 * self.period_s));
            self.next += 1;
        }
        self.fusion.apply(e.t_s, &e.fix);
    }

    /// The log of `duration_s` ended: `out` gets the states up to its end.
    pub fn finish(&mut self, duration_s: f64, out: &mut impl FnMut(FusedState)) {
        let periods = (duration_s / self.period_s).floor() as u64;
        while self.next <= periods {
            out(self.fusion.state(self.next as f64 * self.period_s));
            self.next += 1;
        }
    }
}

/// [`States`] over a whole log, as fast as they can be computed.
pub fn states(log: &Log, cfg: &BridgeConfig, period_s: f64) -> Vec<FusedState> {
    let mut s = States::new(cfg, period_s);
    let mut out = Vec::new();
    for e in &log.events {
        s.event(e, &mut |f| out.push(f));
    }
    s.finish(log.duration_s, &mut |f| out.push(f));
    out
}
