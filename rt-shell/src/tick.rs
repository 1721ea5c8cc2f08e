//! A loop's period: the deadlines `first + k * period`, kept either by an
//! absolute sleep per deadline or by a periodic absolute `timerfd`.
//!
//! Both keep absolute deadlines, so a late wake-up shifts no later one. They
//! differ in how the kernel arms the wake-up: `clock_nanosleep` applies the
//! thread's timer slack (50 us for a normal thread unless `--timer-slack-ns`
//! says otherwise), a `timerfd` is armed without slack, and the kernel keeps its
//! period, so a wait is one `read`.

use nix::sys::time::TimeSpec;
use nix::sys::timerfd::{ClockId, Expiration, TimerFd, TimerFlags, TimerSetTimeFlags};

use crate::clock::{monotonic_ns, sleep_until_ns};

/// How a loop waits for its next deadline (`--tick`).
#[derive(
    Debug,
    Clone,
    Copy,
    Default,
    PartialEq,
    Eq,
    clap::ValueEnum,
    serde::Serialize,
    serde::Deserialize,
)]
#[serde(rename_all = "lowercase")]
pub enum TickStrategy {
    /// `clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME)` to each deadline.
    #[default]
    Sleep,
    /// A periodic absolute `timerfd` on CLOCK_MONOTONIC, read once a deadline.
    Timerfd,
}

/// The deadlines of one loop and the means of waiting for them.
pub struct Ticker {
    first_ns: u64,
    period_ns: u64,
    timer: Option<TimerFd>,
    /// Deadlines known to have passed (0, 1, ... `passed - 1`).
    passed: u64,
}

impl Ticker {
    /// Deadlines at `first_ns + k * period_ns` (monotonic ns). A `timerfd` that
    /// cannot be made falls back to sleeping, with the reason as the warning.
    pub fn new(first_ns: u64, period_ns: u64, strategy: TickStrategy) -> (Ticker, Option<String>) {
        let period_ns = period_ns.max(1);
        let (timer, warning) = match strategy {
            TickStrategy::Sleep => (None, None),
            TickStrategy::Timerfd => match periodic_timerfd(first_ns, period_ns) {
                Ok(t) => (Some(t), None),
                Err(e) => (
                    None,
                    Some(format!("timerfd unavailable ({e}): sleeping instead")),
                ),
            },
        };
        let ticker = Ticker {
            first_ns,
            period_ns,
            timer,
            passed: 0,
        };
        (ticker, warning)
    }

    /// Which strategy is in force (after any fallback).
    pub fn strategy(&self) -> TickStrategy {
        match self.timer {
            Some(_) => TickStrategy::Timerfd,
            None => TickStrategy::Sleep,
        }
    }

    /// Deadline `k` (monotonic ns).
    pub fn deadline_ns(&self, k: u64) -> u64 {
        self.first_ns + k * self.period_ns
    }

    /// Waits for deadline `k`; returns how late the wake-up was (ns). A deadline
    /// already past returns at once with its whole lateness, as a sleep would:
    /// a missed tick shows in the lateness, whichever strategy.
    pub fn wait(&mut self, k: u64) -> u64 {
        let deadline = self.deadline_ns(k);
        let Some(timer) = &self.timer else {
            return sleep_until_ns(deadline);
        };
        while self.passed <= k {
            if timer.wait().is_err() {
                return sleep_until_ns(deadline);
            }
            // The kernel folds expirations it could not deliver into one read;
            // the clock says how many deadlines are behind us.
            let behind = monotonic_ns().saturating_sub(self.first_ns) / self.period_ns + 1;
            self.passed = behind.max(self.passed + 1);
        }
        monotonic_ns().saturating_sub(deadline)
    }
}

fn periodic_timerfd(first_ns: u64, period_ns: u64) -> nix::Result<TimerFd> {
    let fd = TimerFd::new(ClockId::CLOCK_MONOTONIC, TimerFlags::TFD_CLOEXEC)?;
    let at = |ns: u64| TimeSpec::new((ns / 1_000_000_000) as i64, (ns % 1_000_000_000) as i64);
    // An absolute first expiry of 0 would disarm the timer.
    fd.set(
        Expiration::IntervalDelayed(at(first_ns.max(1)), at(period_ns)),
        TimerSetTimeFlags::TFD_TIMER_ABSTIME,
    )?;
    Ok(fd)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn both() -> [Ticker; 2] {
        let first = monotonic_ns() + 1_000_000;
        [TickStrategy::Sleep, TickStrategy::Timerfd].map(|s| {
            let (t, warning) = Ticker::new(first, 2_000_000, s);
            assert_eq!((t.strategy(), warning), (s, None));
            t
        })
    }

    #[test]
    fn no_deadline_is_woken_early_whichever_strategy() {
        for mut t in both() {
            for k in 0..4 {
                t.wait(k);
                assert!(monotonic_ns() >= t.deadline_ns(k), "{:?} {k}", t.strategy());
            }
        }
    }

    #[test]
    fn a_stall_shows_as_lateness_of_each_deadline_passed_and_then_the_period_holds() {
        for mut t in both() {
            t.wait(0);
            std::thread::sleep(std::time::Duration::from_millis(7));
            // Deadlines 1, 2 and 3 (at 2, 4 and 6 ms) passed during the stall:
            // each returns at once with at least its lateness at the stall's end.
            let late: Vec<u64> = (1..4).map(|k| t.wait(k)).collect();
            for (k, l) in (1..4).zip(&late) {
                assert!(
                    *l >= 7_000_000 - k * 2_000_000,
                    "{:?} {late:?}",
                    t.strategy()
                );
            }
            // The next deadline is still on the original grid.
            let k = (monotonic_ns() - t.deadline_ns(0)) / 2_000_000 + 1;
            t.wait(k);
            assert!(monotonic_ns() >= t.deadline_ns(k));
        }
    }
}
