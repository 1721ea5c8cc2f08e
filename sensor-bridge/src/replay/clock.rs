//! The log clock, line by line: each line's log time from the times of day some
//! lines carry, holding only the lines since the last new second.
//!
//! A line's time is interpolated by its place between the first lines of two
//! consecutive seconds, so the lines of a second wait for the next second's first
//! line; lines after the last timed one keep the rate of the interval before.
//! Lines before the first timed one belong to its second. A log with no time at
//! all is paced as a serial talker sends it, at the configured baud rate. At most
//! [`MAX_LINES_AWAITING_TIME`] lines wait: past that, the oldest are given the
//! time they would have at the end of the log, so memory stays bounded whatever
//! the log holds.

use std::collections::VecDeque;

/// Seconds in a day, for logs that run past midnight.
const DAY_S: f64 = 86_400.0;

/// The most lines that wait for the next second's first line. A second of the
/// busiest logs we read is a few hundred lines; a stretch longer than this without
/// a new second is paced as if the log ended there.
pub const MAX_LINES_AWAITING_TIME: usize = 4096;

/// A log whose times do not advance as lines come: more lines within one second
/// of its time than any sender sends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BrokenClock {
    /// The line (from 1) at which it showed.
    pub line: u64,
    /// Lines within that second.
    pub lines: u64,
    /// The log time those lines spanned (s).
    pub span_s: f64,
    /// The most lines a second of log time may hold (`max_lines_per_log_s`).
    pub limit: f64,
}

impl std::fmt::Display for BrokenClock {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "the log's clock is broken: {} lines within {:.3} s of its time by line {} \
             (more than max_lines_per_log_s = {} in one second), so its times cannot pace \
             a replay; replay it in line order with --pace-lines-hz HZ \
             (bridge.pace_lines_hz) at the rate its sender sent",
            self.lines, self.span_s, self.line, self.limit
        )
    }
}

/// A timed line, the first of a new second: its line number and clock time (s).
#[derive(Debug, Clone, Copy)]
struct Step {
    line: u64,
    t_s: f64,
}

/// Gives lines their log times as they come; `T` is what a line carries along.
#[derive(Debug)]
pub struct LineClock<T> {
    max_step_s: f64,
    per_byte_s: f64,
    /// Clock corrections: days added past midnight, and the jumps stepped over.
    days_s: f64,
    offset_s: f64,
    jumps: u64,
    /// The first new second's clock time: log time 0 (after `base_s`).
    t0_s: f64,
    last: Option<Step>,
    /// The rate of the last interval between new seconds (s per line).
    rate_s: f64,
    /// Log time at the first new second: the untimed lines paced before it.
    base_s: f64,
    /// The baud clock: where the next line would start were the log untimed.
    untimed_s: f64,
    /// Untimed lines were given their baud times: no time came in time.
    untimed_given: bool,
    /// Lines waiting for their time: line number, baud time, what it carries.
    waiting: VecDeque<(u64, f64, T)>,
    lines: u64,
    /// The time given to the last line so far.
    latest_s: f64,
    /// Every line this far after the one before, times ignored (s).
    per_line_s: Option<f64>,
    /// The most lines within a second of log time before the clock is broken.
    max_lines_per_s: f64,
    /// The second of log time being counted: its start and its lines so far.
    window: Option<(f64, u64)>,
    broken: Option<BrokenClock>,
}

impl<T> LineClock<T> {
    /// A clock stepping over jumps of more than `max_step_s` and pacing untimed
    /// lines at `untimed_baud` (10 bits a character).
    pub fn new(max_step_s: f64, untimed_baud: u32) -> Self {
        LineClock {
            max_step_s,
            per_byte_s: 10.0 / f64::from(untimed_baud.max(1)),
            days_s: 0.0,
            offset_s: 0.0,
            jumps: 0,
            t0_s: 0.0,
            last: None,
            rate_s: 0.0,
            base_s: 0.0,
            untimed_s: 0.0,
            untimed_given: false,
            waiting: VecDeque::new(),
            lines: 0,
            latest_s: 0.0,
            per_line_s: None,
            max_lines_per_s: f64::INFINITY,
            window: None,
            broken: None,
        }
    }

    /// The same clock, taking more than `max_lines_per_s` lines within one second
    /// of log time as a broken clock ([`LineClock::broken`]).
    pub fn with_line_limit(mut self, max_lines_per_s: f64) -> Self {
        self.max_lines_per_s = max_lines_per_s;
        self
    }

    /// A clock that ignores the log's times: line n (from 0) at n / `hz` s.
    pub fn paced_per_line(mut self, hz: f64) -> Self {
        self.per_line_s = Some(1.0 / hz);
        self
    }

    /// Whether, and where, the log's clock showed itself broken.
    pub fn broken(&self) -> Option<BrokenClock> {
        self.broken
    }

    /// Jumps of the clock stepped over so far.
    pub fn jumps(&self) -> u64 {
        self.jumps
    }

    /// The time of the last line given one (s): the log's duration once finished.
    pub fn latest_s(&self) -> f64 {
        self.latest_s
    }

    /// The next line: its time of day if it carries one, and its length on the
    /// wire. `emit` gets every line whose time is now known, in order.
    pub fn line(
        &mut self,
        time_of_day_s: Option<f64>,
        wire_len: usize,
        item: T,
        emit: &mut impl FnMut(f64, T),
    ) {
        let n = self.lines;
        self.lines += 1;
        if let Some(per_line_s) = self.per_line_s {
            self.give(n as f64 * per_line_s, item, emit);
            return;
        }
        let baud_s = self.untimed_s;
        self.untimed_s += wire_len as f64 * self.per_byte_s;
        let second = time_of_day_s.and_then(|t| self.new_second(t));
        match (second, self.last) {
            (None, None) if self.untimed_given => self.give(baud_s, item, emit),
            (None, _) => self.waiting.push_back((n, baud_s, item)),
            (Some(t), None) => {
                // The first new second: what came before it belongs to it.
                if self.untimed_given {
                    self.base_s = baud_s;
                }
                self.t0_s = t;
                self.last = Some(Step { line: n, t_s: t });
                self.flush(emit);
                self.waiting.push_back((n, baud_s, item));
            }
            (Some(t), Some(last)) => {
                self.rate_s = (t - last.t_s) / (n - last.line) as f64;
                self.flush(emit);
                self.last = Some(Step { line: n, t_s: t });
                self.waiting.push_back((n, baud_s, item));
            }
        }
        self.count_in_second(n, second);
        if self.waiting.len() > MAX_LINES_AWAITING_TIME {
            if self.last.is_none() {
                // No time yet: these lines are untimed, as far as anyone can wait.
                self.untimed_given = true;
                self.flush(emit);
            } else if let Some((n, baud_s, item)) = self.waiting.pop_front() {
                let t = self.time_of(n, baud_s);
                self.give(t, item, emit);
            }
        }
    }

    /// Counts line `n` in its second of log time (from the first timed line on);
    /// `second` is the clock time it advanced to, if it did.
    fn count_in_second(&mut self, n: u64, second: Option<f64>) {
        match (self.window, second) {
            (None, Some(t)) => self.window = Some((t, 0)),
            (Some((start, _)), Some(t)) if t - start >= 1.0 => self.window = Some((t, 0)),
            _ => {}
        }
        let Some((start, lines)) = &mut self.window else {
            return;
        };
        *lines += 1;
        if *lines as f64 > self.max_lines_per_s && self.broken.is_none() {
            self.broken = Some(BrokenClock {
                line: n + 1,
                lines: *lines,
                span_s: self.last.map_or(*start, |l| l.t_s) - *start,
                limit: self.max_lines_per_s,
            });
        }
    }

    /// The log ended: every waiting line gets its time.
    pub fn finish(&mut self, emit: &mut impl FnMut(f64, T)) {
        self.flush(emit);
    }

    fn flush(&mut self, emit: &mut impl FnMut(f64, T)) {
        while let Some((n, baud_s, item)) = self.waiting.pop_front() {
            let t = self.time_of(n, baud_s);
            self.give(t, item, emit);
        }
    }

    /// Line `n`'s time with what is known now.
    fn time_of(&self, n: u64, baud_s: f64) -> f64 {
        match self.last {
            None => baud_s,
            Some(last) if n < last.line => self.base_s,
            Some(last) => {
                self.base_s + (last.t_s - self.t0_s + (n - last.line) as f64 * self.rate_s)
            }
        }
    }

    /// Times never run back, even where lines were given theirs before the next
    /// second came.
    fn give(&mut self, t_s: f64, item: T, emit: &mut impl FnMut(f64, T)) {
        self.latest_s = t_s.max(self.latest_s);
        emit(self.latest_s, item);
    }

    /// The clock time of a line's time of day, if it starts a new second: on a
    /// clock that keeps counting past midnight and steps over jumps of more than
    /// `max_step_s` (each taken as one second on). A sentence a second behind (an
    /// RMC sent after the next GGA) starts nothing.
    fn new_second(&mut self, time_of_day_s: f64) -> Option<f64> {
        let mut t = time_of_day_s + self.days_s - self.offset_s;
        let Some(last) = self.last.map(|s| s.t_s) else {
            return Some(t);
        };
        if t < last - DAY_S / 2.0 && t + DAY_S - last <= self.max_step_s {
            self.days_s += DAY_S;
            t += DAY_S;
        }
        if (t - last).abs() > self.max_step_s {
            self.offset_s += t - last - 1.0;
            t = last + 1.0;
            self.jumps += 1;
        }
        (t > last).then_some(t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every line's time, with lines of `lengths` bytes.
    fn line_times(anchors: &[Option<f64>], lengths: &[usize], baud: u32) -> Vec<f64> {
        let mut clock = LineClock::new(60.0, baud);
        let mut times = Vec::new();
        for (a, len) in anchors.iter().zip(lengths) {
            clock.line(*a, *len, (), &mut |t, ()| times.push(t));
        }
        clock.finish(&mut |t, ()| times.push(t));
        times
    }

    fn jumps(anchors: &[Option<f64>]) -> u64 {
        let mut clock = LineClock::new(60.0, 4800);
        for a in anchors {
            clock.line(*a, 10, (), &mut |_, ()| {});
        }
        clock.jumps()
    }

    #[test]
    fn untimed_lines_are_spread_over_their_second() {
        let a = [
            Some(10.0),
            None,
            None,
            None,
            Some(11.0),
            Some(11.0),
            None,
            Some(12.0),
            None,
        ];
        let t = line_times(&a, &[10; 9], 4800);
        let expect = [
            0.0,
            0.25,
            0.5,
            0.75,
            1.0,
            1.0 + 1.0 / 3.0,
            1.0 + 2.0 / 3.0,
            2.0,
            2.0 + 1.0 / 3.0,
        ];
        for (g, e) in t.iter().zip(expect) {
            assert!((g - e).abs() < 1e-12, "{t:?}");
        }
    }

    #[test]
    fn midnight_and_late_sentences_do_not_turn_time_back() {
        let a = [Some(86_399.0), Some(86_398.0), None, Some(0.0), Some(1.0)];
        let t = line_times(&a, &[10; 5], 4800);
        assert_eq!(t[3], 1.0);
        assert_eq!(t[4], 2.0);
        assert!(t.windows(2).all(|w| w[1] >= w[0]), "{t:?}");
    }

    /// One wrong time of day (six hours ahead) and times alternating across
    /// midnight: each jump is taken as one second on, counted, and the log stays
    /// as long as it took. Before, the first made the log six hours long and the
    /// second added a day at every line.
    #[test]
    fn clock_jumps_are_stepped_over_and_counted() {
        let mut a: Vec<Option<f64>> = (0..10).map(|k| Some(43_200.0 + f64::from(k))).collect();
        a[5] = Some(43_200.0 + 6.0 * 3600.0);
        let t = line_times(&a, &[10; 10], 4800);
        assert!(*t.last().unwrap() < 12.0, "{t:?}");
        assert!(t.windows(2).all(|w| w[1] >= w[0]), "{t:?}");
        assert_eq!(jumps(&a), 2);
        let alternating: Vec<Option<f64>> = (0..1000)
            .map(|k| Some(if k % 2 == 0 { 86_399.0 } else { 1.0 }))
            .collect();
        // A few seconds a line at the most, not a day.
        let t = line_times(&alternating, &[10; 1000], 4800);
        assert!(*t.last().unwrap() <= 2.0 * 1000.0, "{}", t.last().unwrap());
        assert!(jumps(&alternating) > 400);
    }

    /// 23,795 lines stamped within 56 ms (a real capture's clock) is a broken
    /// clock, found by the 2,001st line; a busy but sound log of 1,500 lines a
    /// second for a minute is not. Paced by line order, the lines get their
    /// times from their places.
    #[test]
    fn a_clock_that_does_not_advance_is_broken() {
        let mut clock = LineClock::new(60.0, 4800).with_line_limit(2000.0);
        for k in 0..23_795 {
            let t = 19_000.0 + 0.056 * f64::from(k) / 23_795.0;
            clock.line(Some(t), 40, (), &mut |_, ()| {});
        }
        let b = clock.broken().expect("broken");
        assert_eq!((b.line, b.lines), (2001, 2001));
        assert!(b.span_s < 0.01, "{b:?}");
        assert!(b.to_string().contains("--pace-lines-hz"), "{b}");
        let mut busy = LineClock::new(60.0, 4800).with_line_limit(2000.0);
        for k in 0..90_000 {
            busy.line(Some(f64::from(k) / 1500.0), 40, (), &mut |_, ()| {});
        }
        assert_eq!(busy.broken(), None);
        let mut paced = LineClock::new(60.0, 4800).paced_per_line(100.0);
        let mut times = Vec::new();
        for k in 0..5 {
            paced.line(
                Some(19_000.0 + f64::from(k) * 1e-6),
                40,
                (),
                &mut |t, ()| times.push(t),
            );
        }
        for (k, t) in times.iter().enumerate() {
            assert!((t - k as f64 * 0.01).abs() < 1e-12, "{times:?}");
        }
        assert_eq!(times.len(), 5);
    }

    #[test]
    fn a_log_without_times_is_paced_at_the_baud_rate() {
        let t = line_times(&[None, None, None], &[48, 48, 48], 4800);
        assert_eq!(t, vec![0.0, 0.1, 0.2]);
    }

    /// More untimed lines than may wait, then timed ones: the untimed stretch is
    /// paced at the baud rate and the timed lines go on from where it ended, in
    /// order, each line given its time once.
    #[test]
    fn a_long_untimed_stretch_does_not_wait_in_memory() {
        let n = MAX_LINES_AWAITING_TIME + 100;
        let mut a: Vec<Option<f64>> = vec![None; n];
        a.extend((0..5).map(|k| Some(100.0 + f64::from(k))));
        let lengths = vec![48; a.len()];
        let t = line_times(&a, &lengths, 4800);
        assert_eq!(t.len(), a.len());
        assert!(t.windows(2).all(|w| w[1] >= w[0]), "times run back");
        assert!((t[1] - 0.1).abs() < 1e-12);
        let at_first_time = n as f64 * 0.1;
        assert!((t[n] - at_first_time).abs() < 1e-9, "{}", t[n]);
        assert!((t[n + 4] - at_first_time - 4.0).abs() < 1e-9);
        // And a timed log with a long stretch between two seconds keeps its order.
        let mut b = vec![Some(0.0)];
        b.extend(vec![None; MAX_LINES_AWAITING_TIME + 10]);
        b.push(Some(1.0));
        let t = line_times(&b, &vec![10; b.len()], 4800);
        assert_eq!(t.len(), b.len());
        assert!(t.windows(2).all(|w| w[1] >= w[0]));
        assert_eq!(*t.last().unwrap(), 1.0);
    }
}
