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
/// wake-up was (ns), 0 if the deadline had already passed.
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
