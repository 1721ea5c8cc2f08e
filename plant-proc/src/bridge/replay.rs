//! Recorded logs: every line decoded and counted, given a time, and replayed into
//! the fusion at the loop's fixed rate.
//!
//! Only some sentences carry a time (GGA, RMC, GLL, ZDA at 1 Hz); a compass sends
//! ten untimed HDG between two of them. A log line's time is therefore interpolated
//! by its place between the first lines of two consecutive seconds, the way the
//! talker sent them; lines after the last timed one keep the rate of the interval
//! before. A log with no time at all is paced as a serial talker sends it, at the
//! configured baud rate. A canboat line carries its own time.

use super::config::LogFormat;
use super::fix::{Decoded, Fix, LineCounts, Reject};
use super::fusion::{FusedState, Fusion, FusionConfig};
use super::{n2k, nmea0183};

/// Seconds in a day, for logs that run past midnight.
const DAY_S: f64 = 86_400.0;

/// A fix and the log time it belongs to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Event {
    /// Log time from the first timed line (s).
    pub t_s: f64,
    /// What the line said.
    pub fix: Fix,
}

/// A decoded log.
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
    pub first_rejects: Vec<(usize, Reject)>,
    /// Times of day that jumped by more than [`MAX_CLOCK_STEP_S`] from the line
    /// before (a wrong time in one sentence, a clock reset): each was taken as one
    /// second on instead, so the log's time stays the time it took.
    pub clock_jumps: u64,
}

/// The largest step between two timed lines taken as the log's own time (s): a
/// receiver sends its time every second or more often, so a step of a minute
/// forward or back is a broken clock, not time passing. Without the bound one
/// wrong time of day made a 143 s log six hours long (a 546 MB dump), and times
/// alternating across midnight added a day at every line.
pub const MAX_CLOCK_STEP_S: f64 = 60.0;

/// Decodes one line of `format`.
pub fn decode(
    line: &str,
    format: LogFormat,
    decoding: &nmea0183::Decoding,
) -> Result<Decoded, Reject> {
    match format {
        LogFormat::Nmea0183 => nmea0183::decode_line(line, decoding),
        LogFormat::N2kPlain => n2k::decode_line(line, decoding.rudder_sign),
    }
}

/// Reads a whole log. `bytes` need not be UTF-8: a line that is not is counted as
/// not NMEA.
pub fn read_log(
    bytes: &[u8],
    format: LogFormat,
    decoding: &nmea0183::Decoding,
    untimed_baud: u32,
) -> Log {
    let mut log = Log::default();
    let mut decoded = Vec::new();
    let mut lengths = Vec::new();
    let body = bytes.strip_suffix(b"\n").unwrap_or(bytes);
    for (i, raw) in body.split(|b| *b == b'\n').enumerate() {
        let outcome = std::str::from_utf8(raw)
            .map_err(|_| Reject::NotNmea)
            .and_then(|l| decode(l, format, decoding));
        log.counts.add(&outcome);
        if let Err(r) = outcome {
            if r != Reject::Unknown && log.first_rejects.len() < 10 {
                log.first_rejects.push((i + 1, r));
            }
        }
        lengths.push(raw.len() + 1);
        decoded.push(outcome);
    }
    let anchors: Vec<Option<f64>> = decoded
        .iter()
        .map(|d| match d {
            Ok(Decoded::Used(f)) | Ok(Decoded::Void(f)) => f.time_of_day_s,
            _ => None,
        })
        .collect();
    let times = line_times(&anchors, &lengths, untimed_baud);
    log.clock_jumps = clock_steps(&anchors).1;
    for (d, t) in decoded.iter().zip(&times) {
        if let Ok(Decoded::Used(fix)) = d {
            log.events.push(Event { t_s: *t, fix: *fix });
        }
    }
    log.duration_s = times.last().copied().unwrap_or(0.0);
    log
}

/// The log time of every line (s from the first timed line), from the times of day
/// some lines carry and the lengths of all (bytes, for untimed pacing).
pub fn line_times(anchors: &[Option<f64>], lengths: &[usize], untimed_baud: u32) -> Vec<f64> {
    let steps = clock_steps(anchors).0;
    let n = anchors.len();
    let Some(&(_, t0)) = steps.first() else {
        let per_byte = 10.0 / f64::from(untimed_baud.max(1));
        let mut t = 0.0;
        return lengths
            .iter()
            .map(|len| {
                let now = t;
                t += *len as f64 * per_byte;
                now
            })
            .collect();
    };
    let mut times = vec![0.0; n];
    let mut rate = 0.0;
    for (k, &(i, t)) in steps.iter().enumerate() {
        let end = steps.get(k + 1).map_or(n, |s| s.0);
        if let Some(&(j, tn)) = steps.get(k + 1) {
            rate = (tn - t) / (j - i) as f64;
        }
        for (m, slot) in times.iter_mut().enumerate().take(end).skip(i) {
            *slot = t - t0 + (m - i) as f64 * rate;
        }
    }
    // Lines before the first timed one belong to its second.
    times
}

/// The first line of every new second, on a clock that keeps counting past
/// midnight and steps over jumps of more than [`MAX_CLOCK_STEP_S`] (each taken as
/// one second on); and how many jumps there were.
fn clock_steps(anchors: &[Option<f64>]) -> (Vec<(usize, f64)>, u64) {
    let mut steps: Vec<(usize, f64)> = Vec::new();
    let (mut days, mut offset, mut jumps) = (0.0, 0.0, 0u64);
    for (i, t) in anchors.iter().enumerate() {
        let Some(t) = *t else { continue };
        let last = steps.last().map(|s| s.1);
        let mut t = t + days - offset;
        if let Some(l) = last {
            if t < l - DAY_S / 2.0 && t + DAY_S - l <= MAX_CLOCK_STEP_S {
                days += DAY_S;
                t += DAY_S;
            }
            if (t - l).abs() > MAX_CLOCK_STEP_S {
                offset += t - l - 1.0;
                t = l + 1.0;
                jumps += 1;
            }
        }
        // A sentence a second behind (an RMC sent after the next GGA) moves nothing.
        if last.is_none_or(|l| t > l) {
            steps.push((i, t));
        }
    }
    (steps, jumps)
}

/// The states a bridge publishing every `period_s` would have published over the
/// log, as fast as they can be computed: state k at log time k * `period_s`, from
/// every line up to that time.
pub fn states(log: &Log, cfg: FusionConfig, period_s: f64) -> Vec<FusedState> {
    let mut fusion = Fusion::new(cfg);
    let periods = (log.duration_s / period_s).floor() as u64;
    let mut next = 0;
    let mut out = Vec::with_capacity(periods as usize + 1);
    for k in 0..=periods {
        let t = k as f64 * period_s;
        while let Some(e) = log.events.get(next).filter(|e| e.t_s <= t) {
            fusion.apply(e.t_s, &e.fix);
            next += 1;
        }
        out.push(fusion.state(t));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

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
        assert_eq!(clock_steps(&a).1, 2);
        let alternating: Vec<Option<f64>> = (0..1000)
            .map(|k| Some(if k % 2 == 0 { 86_399.0 } else { 1.0 }))
            .collect();
        // A few seconds a line at the most, not a day.
        let t = line_times(&alternating, &[10; 1000], 4800);
        assert!(*t.last().unwrap() <= 2.0 * 1000.0, "{}", t.last().unwrap());
        assert!(clock_steps(&alternating).1 > 400);
    }

    #[test]
    fn a_log_without_times_is_paced_at_the_baud_rate() {
        let t = line_times(&[None, None, None], &[48, 48, 48], 4800);
        assert_eq!(t, vec![0.0, 0.1, 0.2]);
    }
}
