//! When an alarm goes out as an IEC 61162-1 `ALR` sentence: on every change of
//! its state, and again every repeat interval while it is active or not yet
//! acknowledged, so a display that missed a datagram, or joined late, still
//! shows every alarm that stands. One rule for every sender (the bridge's own
//! output and the NMEA server); the caller passes the time.

use crate::alarm::{AlarmId, ALL};

/// Each alarm's last `ALR`: (active, acknowledged, when it went, ns).
#[derive(Debug, Clone)]
pub struct AlrSchedule {
    last: [(bool, bool, Option<u64>); ALL.len()],
    repeat_ns: u64,
}

impl AlrSchedule {
    /// Nothing sent yet; a standing alarm goes again after `repeat_ns`.
    pub fn new(repeat_ns: u64) -> AlrSchedule {
        AlrSchedule {
            last: [(false, true, None); ALL.len()],
            repeat_ns: repeat_ns.max(1),
        }
    }

    /// Calls `send(alarm, active, acknowledged)` for each `ALR` due at `now_ns`
    /// (any monotonic clock) with the alarms as the masks of a command sample
    /// show them: each whose state changed, and each active or unacknowledged
    /// whose last was `repeat_ns` ago or never sent.
    pub fn due(
        &mut self,
        (active_mask, unacknowledged_mask): (u32, u32),
        now_ns: u64,
        mut send: impl FnMut(AlarmId, bool, bool),
    ) {
        for (a, last) in ALL.iter().zip(self.last.iter_mut()) {
            let (active, acknowledged) = a.state_in(active_mask, unacknowledged_mask);
            let changed = (active, acknowledged) != (last.0, last.1);
            let standing = active || !acknowledged;
            let stale = last
                .2
                .is_none_or(|t| now_ns.saturating_sub(t) >= self.repeat_ns);
            if changed || (standing && stale) {
                send(*a, active, acknowledged);
                *last = (active, acknowledged, Some(now_ns));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const S: u64 = 1_000_000_000;

    fn sent(s: &mut AlrSchedule, masks: (u32, u32), t: u64) -> Vec<(u16, bool, bool)> {
        let mut v = Vec::new();
        s.due(masks, t, |a, active, ack| v.push((a.alr().0, active, ack)));
        v
    }

    #[test]
    fn a_standing_alarm_goes_on_each_change_and_every_interval_and_a_cleared_one_never() {
        let mut s = AlrSchedule::new(30 * S);
        let off = AlarmId::OffTrack.bit();
        assert!(sent(&mut s, (0, 0), 0).is_empty(), "nothing stands");
        assert_eq!(sent(&mut s, (off, off), S), [(103, true, false)]);
        assert!(sent(&mut s, (off, off), 30 * S).is_empty(), "29 s on");
        assert_eq!(sent(&mut s, (off, off), 31 * S), [(103, true, false)]);
        // Acknowledged: a change, sent at once; still active, so repeated.
        assert_eq!(sent(&mut s, (off, 0), 32 * S), [(103, true, true)]);
        assert_eq!(sent(&mut s, (off, 0), 62 * S), [(103, true, true)]);
        // Rectified and acknowledged: one last ALR, then silence.
        assert_eq!(sent(&mut s, (0, 0), 63 * S), [(103, false, true)]);
        assert!(sent(&mut s, (0, 0), 200 * S).is_empty());
    }

    #[test]
    fn a_rectified_alarm_not_yet_acknowledged_keeps_going() {
        let mut s = AlrSchedule::new(10 * S);
        let low = AlarmId::LowSpeed.bit();
        assert_eq!(sent(&mut s, (low, low), 0), [(105, true, false)]);
        assert_eq!(sent(&mut s, (0, low), S), [(105, false, false)]);
        assert_eq!(sent(&mut s, (0, low), 11 * S), [(105, false, false)]);
    }
}
