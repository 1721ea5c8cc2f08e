//! The timer floor: how late an absolute-deadline periodic thread wakes, by
//! `clock_nanosleep(TIMER_ABSTIME)` (as cyclictest measures) or by a periodic
//! `timerfd` (the loop's two `--tick` strategies), alone or beside a running
//! loop, and cyclictest's own figure where it is installed.

use std::process::Command;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use hdrhistogram::Histogram;

use rt_shell::{TickStrategy, Ticker};

use crate::rt::RtArgs;

/// Wakes every `period` for `duration` on CPU 0 (when pinning), waiting by
/// `tick`, and records how late each wake-up was (ns). Runs in its own thread
/// so its privileges stay there.
pub fn measure(
    period: Duration,
    duration: Duration,
    rt: RtArgs,
    tick: TickStrategy,
) -> Histogram<u64> {
    let stop = Arc::new(AtomicBool::new(false));
    let floor = Floor::start(period, rt, tick, Some(duration), stop);
    histogram_of(floor.join().iter())
}

/// A timer floor measured in a thread of its own while something else runs
/// (the loop, in `loop-sweep`): until `stop` is set or for `duration`. Each
/// wake-up is kept with its deadline, so the histogram can be taken over a
/// window of the run (its periods, not its start-up or its plotting).
pub struct Floor {
    thread: std::thread::JoinHandle<Vec<(u64, u64)>>,
    stop: Arc<AtomicBool>,
}

/// Wake-ups a floor without a duration keeps room for: ten minutes at 0.5 ms.
const OPEN_FLOOR_SAMPLES: usize = 1_200_000;

impl Floor {
    /// Starts waking every `period` from one period from now.
    pub fn start(
        period: Duration,
        rt: RtArgs,
        tick: TickStrategy,
        duration: Option<Duration>,
        stop: Arc<AtomicBool>,
    ) -> Floor {
        let flag = stop.clone();
        let thread = std::thread::spawn(move || {
            let _rt = rt.apply(0);
            let period_ns = (period.as_nanos() as u64).max(1);
            let n = duration.map_or(u64::MAX, |d| (d.as_nanos() as u64 / period_ns).max(1));
            let mut wakes = Vec::with_capacity(n.min(OPEN_FLOOR_SAMPLES as u64) as usize);
            let (mut ticker, _) =
                Ticker::new(rt_shell::monotonic_ns() + period_ns, period_ns, tick);
            let mut k = 0;
            while k < n && !flag.load(Ordering::Relaxed) {
                let late = ticker.wait(k);
                wakes.push((ticker.deadline_ns(k), late));
                k += 1;
            }
            wakes
        });
        Floor { thread, stop }
    }

    /// Stops the thread; the lateness of every wake-up whose deadline is in
    /// `from_ns..to_ns` (monotonic).
    pub fn finish_within(self, from_ns: u64, to_ns: u64) -> Histogram<u64> {
        self.stop.store(true, Ordering::Relaxed);
        let wakes = self.join();
        histogram_of(wakes.iter().filter(|(d, _)| (from_ns..to_ns).contains(d)))
    }

    fn join(self) -> Vec<(u64, u64)> {
        self.thread.join().unwrap_or_default()
    }
}

fn histogram_of<'a>(wakes: impl Iterator<Item = &'a (u64, u64)>) -> Histogram<u64> {
    let mut h = helm_report::hgrm::histogram();
    for (_, late) in wakes {
        h.saturating_record((*late).max(1));
    }
    h
}

/// The lateness of both tick strategies in alternating slices of about a
/// second in one thread, so that a slow spell of the machine falls on both:
/// (sleep, timerfd), each over half of `duration`.
pub fn measure_both(
    period: Duration,
    duration: Duration,
    rt: RtArgs,
) -> (Histogram<u64>, Histogram<u64>) {
    let handle = std::thread::spawn(move || {
        let _rt = rt.apply(0);
        let mut h = [
            helm_report::hgrm::histogram(),
            helm_report::hgrm::histogram(),
        ];
        let period_ns = (period.as_nanos() as u64).max(1);
        let slices = duration.as_secs().max(2);
        let per_slice = (duration.as_nanos() as u64 / slices / period_ns).max(1);
        for slice in 0..slices {
            let which = (slice % 2) as usize;
            let tick = [TickStrategy::Sleep, TickStrategy::Timerfd][which];
            let (mut ticker, _) =
                Ticker::new(rt_shell::monotonic_ns() + period_ns, period_ns, tick);
            for k in 0..per_slice {
                h[which].saturating_record(ticker.wait(k).max(1));
            }
        }
        let [sleep, fd] = h;
        (sleep, fd)
    });
    handle.join().unwrap_or_else(|_| {
        (
            helm_report::hgrm::histogram(),
            helm_report::hgrm::histogram(),
        )
    })
}

/// cyclictest's histogram of the same measurement, or why there is none.
pub fn cyclictest(
    period: Duration,
    duration: Duration,
    rt: RtArgs,
) -> Result<Histogram<u64>, String> {
    let max_us = 20_000u64;
    let mut cmd = Command::new("cyclictest");
    cmd.args(["-q", "-t1", "-m"])
        .arg(format!("-i{}", period.as_micros()))
        .arg(format!("-D{}", duration.as_secs().max(1)))
        .arg(format!("-h{max_us}"));
    if let Some(p) = rt.fifo_priority {
        cmd.arg(format!("-p{p}"));
    }
    if rt.pin {
        cmd.arg("-a0");
    }
    let out = cmd
        .output()
        .map_err(|e| format!("cyclictest not runnable ({e}); Debian package rt-tests"))?;
    if !out.status.success() {
        return Err(format!(
            "cyclictest failed: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    parse_cyclictest_histogram(&String::from_utf8_lossy(&out.stdout), max_us)
}

/// Reads cyclictest's `-h` output: one `bucket_us count` line per microsecond;
/// overflows are counted at the histogram's top, a lower bound.
pub fn parse_cyclictest_histogram(text: &str, max_us: u64) -> Result<Histogram<u64>, String> {
    let mut h = helm_report::hgrm::histogram();
    for line in text.lines() {
        if let Some(rest) = line.strip_prefix("# Histogram Overflows:") {
            let n: u64 = rest.trim().parse().unwrap_or(0);
            if n > 0 {
                h.saturating_record_n((max_us + 1) * 1000, n);
            }
            continue;
        }
        if line.starts_with('#') {
            continue;
        }
        let mut f = line.split_whitespace();
        if let (Some(b), Some(c), None) = (f.next(), f.next(), f.next()) {
            if let (Ok(us), Ok(n)) = (b.parse::<u64>(), c.parse::<u64>()) {
                if n > 0 {
                    h.saturating_record_n((us * 1000).max(1), n);
                }
            }
        }
    }
    if h.is_empty() {
        return Err("cyclictest printed no histogram".into());
    }
    Ok(h)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cyclictest_buckets_and_overflows_are_read() {
        let text = "# /dev/cpu_dma_latency set to 0us\n000000 000000\n000003 000010\n000004 000005\n# Total: 000000016\n# Min Latencies: 00003\n# Histogram Overflows: 00001\n";
        let h = parse_cyclictest_histogram(text, 10).unwrap();
        assert_eq!(h.len(), 16);
        assert!(h.min() >= 2_990 && h.min() <= 3_010);
        assert!(h.max() >= 11_000, "the overflow counts at the top");
    }

    #[test]
    fn a_short_floor_has_one_value_per_period() {
        let h = measure(
            Duration::from_millis(1),
            Duration::from_millis(50),
            RtArgs::default(),
            TickStrategy::Timerfd,
        );
        assert_eq!(h.len(), 50);
    }
}
