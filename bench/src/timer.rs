//! The timer floor: how late an absolute-deadline periodic thread wakes
//! (`clock_nanosleep(TIMER_ABSTIME)`, as the loop's plant does and as cyclictest
//! measures), and cyclictest's own figure where it is installed.

use std::process::Command;
use std::time::Duration;

use hdrhistogram::Histogram;

use crate::rt::RtArgs;

/// Wakes every `period` for `duration` on CPU 0 (when pinning) and records how
/// late each wake-up was (ns). Runs in its own thread so its privileges stay there.
pub fn measure(period: Duration, duration: Duration, rt: RtArgs) -> Histogram<u64> {
    let handle = std::thread::spawn(move || {
        let _rt = rt.apply(0);
        let mut h = helm_report::hgrm::histogram();
        let period_ns = period.as_nanos() as u64;
        let n = (duration.as_nanos() as u64 / period_ns.max(1)).max(1);
        let start = rt_shell::monotonic_ns() + period_ns;
        for k in 0..n {
            let late = rt_shell::sleep_until_ns(start + k * period_ns);
            h.saturating_record(late.max(1));
        }
        h
    });
    handle
        .join()
        .unwrap_or_else(|_| helm_report::hgrm::histogram())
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
        );
        assert_eq!(h.len(), 50);
    }
}
