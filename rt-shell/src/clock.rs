//! Monotonic time and absolute-deadline sleeps: `clock_nanosleep(CLOCK_MONOTONIC,
//! TIMER_ABSTIME)`, so a late wake-up does not shift every later deadline (a
//! relative sleep would, and the WaitSet interval rounds to whole milliseconds).

use nix::sys::time::TimeSpec;
use nix::time::{clock_gettime, clock_nanosleep, ClockId, ClockNanosleepFlags};

/// CLOCK_MONOTONIC in nanoseconds.
pub fn monotonic_ns() -> u64 {
    match clock_gettime(ClockId::CLOCK_MONOTONIC) {
        Ok(ts) => ts.tv_sec() as u64 * 1_000_000_000 + ts.tv_nsec() as u64,
        // CLOCK_MONOTONIC cannot fail on Linux; 0 keeps the caller total.
        Err(_) => 0,
    }
}

/// Sleeps until the absolute monotonic time `deadline_ns`; returns how late the
/// wake-up was (ns). A deadline already past returns at once, and its lateness is
/// how long ago it was: a missed tick shows in the lateness, not as 0.
pub fn sleep_until_ns(deadline_ns: u64) -> u64 {
    let ts = TimeSpec::new(
        (deadline_ns / 1_000_000_000) as i64,
        (deadline_ns % 1_000_000_000) as i64,
    );
    // Absolute deadline: restarting after a signal (EINTR) sleeps to the same instant.
    while let Err(nix::errno::Errno::EINTR) = clock_nanosleep(
        ClockId::CLOCK_MONOTONIC,
        ClockNanosleepFlags::TIMER_ABSTIME,
        &ts,
    ) {}
    monotonic_ns().saturating_sub(deadline_ns)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_clock_never_goes_back() {
        let a = monotonic_ns();
        let b = monotonic_ns();
        assert!(a > 0 && b >= a);
    }

    #[test]
    fn a_past_deadline_returns_at_once_with_its_whole_lateness() {
        let now = monotonic_ns();
        let late = sleep_until_ns(now - 5_000_000);
        assert!(late >= 5_000_000, "{late}");
    }

    #[test]
    fn a_future_deadline_is_not_woken_early() {
        let deadline = monotonic_ns() + 2_000_000;
        sleep_until_ns(deadline);
        assert!(monotonic_ns() >= deadline);
    }
}
