//! Fast packets: an NMEA 2000 message of 9 to 223 bytes sent as up to 32 CAN
//! frames of 8 bytes. Byte 0 of every frame holds a 3-bit sequence counter (the
//! same in all frames of one message, the next message's is one higher) and a
//! 5-bit frame counter (0, 1, 2...). Frame 0 carries the message's length in
//! byte 1 and its first 6 bytes; each later frame the next 7. Frames of
//! different senders, and of different PGNs from one sender, interleave on the
//! bus, so a message is put together per (sender, PGN).
//!
//! A message whose frames do not come in order (a frame lost, a new message
//! begun before the last one ended) is dropped and counted, never patched: its
//! bytes would be someone's position with a hole in it. See
//! `docs/design/nmea2000.md`.

use std::collections::HashMap;

use super::Message;

/// The most bytes a fast packet carries: 6 in frame 0, 7 in each of 31 more.
pub const MAX_FAST_BYTES: usize = 223;

/// Messages being put together at once. A bus has at most 252 senders, each
/// sending a few fast PGNs; a hostile stream of frame 0s from made-up senders
/// costs this many partial messages, not memory without end.
pub const MAX_PARTIAL_MESSAGES: usize = 512;

/// The PGNs sent as fast packets, as ranges, with the proprietary range
/// 130816-131071 whole (every PGN in it is one); `docs/design/nmea2000.md` says
/// where the list comes from.
const FAST_PGNS: &[(u32, u32)] = &[
    (126208, 126208),
    (126464, 126464),
    (126720, 126720),
    (126983, 126988),
    (126996, 126996),
    (126998, 126998),
    (127233, 127233),
    (127237, 127237),
    (127489, 127491),
    (127494, 127498),
    (127503, 127504),
    (127506, 127507),
    (127509, 127514),
    (128275, 128275),
    (128520, 128520),
    (128538, 128538),
    (129029, 129029),
    (129038, 129041),
    (129044, 129045),
    (129284, 129285),
    (129301, 129302),
    (129538, 129538),
    (129540, 129542),
    (129545, 129545),
    (129547, 129547),
    (129549, 129549),
    (129551, 129551),
    (129556, 129556),
    (129792, 129816),
    (130052, 130054),
    (130060, 130061),
    (130064, 130074),
    (130320, 130324),
    (130329, 130330),
    (130561, 130575),
    (130577, 130578),
    (130580, 130581),
    (130583, 130584),
    (130586, 130586),
    (130816, 131071),
];

/// Whether `pgn` is sent as fast packets.
pub fn is_fast_packet(pgn: u32) -> bool {
    FAST_PGNS.iter().any(|(lo, hi)| (*lo..=*hi).contains(&pgn))
}

/// What became of one frame.
#[derive(Debug, Clone, PartialEq)]
pub enum Frame {
    /// It completed a message.
    Whole(Message),
    /// Kept until the rest of its message comes.
    Held,
    /// Its message cannot be put together: a frame before it was lost, or its
    /// message's first frame was never seen.
    Lost,
}

/// Fast packets put together and lost so far.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct FastCounts {
    /// Messages put together whole.
    pub whole: u64,
    /// Messages begun but never completed: a frame missing or out of order, or a
    /// new message from the same sender begun first.
    pub dropped: u64,
    /// Frames whose message's first frame was never seen (a log that starts in the
    /// middle of a message, or frames after a loss).
    pub orphan_frames: u64,
}

impl std::fmt::Display for FastCounts {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "fast packets: {} whole, {} dropped (a frame lost or out of order), {} frames without their first",
            self.whole, self.dropped, self.orphan_frames
        )
    }
}

/// A message so far.
#[derive(Debug)]
struct Partial {
    sequence: u8,
    next_frame: u8,
    len: usize,
    data: Vec<u8>,
}

/// Puts fast packets together, frame by frame, per sender and PGN.
#[derive(Debug, Default)]
pub struct Reassembly {
    partial: HashMap<(u8, u32), Partial>,
    counts: FastCounts,
}

impl Reassembly {
    /// Counts so far.
    pub fn counts(&self) -> FastCounts {
        self.counts
    }

    /// One CAN frame (at most 8 bytes) of a fast-packet PGN; the message it
    /// completes carries this frame's time. A frame 0 shorter than 2 bytes or
    /// announcing more than [`MAX_FAST_BYTES`] is a frame that cannot be.
    pub fn frame(&mut self, f: Message) -> Result<Frame, super::Reject> {
        let (&counter, rest) = f.data.split_first().ok_or(super::Reject::Malformed)?;
        if f.data.len() > 8 {
            return Err(super::Reject::Malformed);
        }
        let (sequence, index) = (counter >> 5, counter & 0x1F);
        let key = (f.src, f.pgn);
        if index == 0 {
            let (&len, first) = rest.split_first().ok_or(super::Reject::Malformed)?;
            let len = usize::from(len);
            if len == 0 || len > MAX_FAST_BYTES {
                return Err(super::Reject::Malformed);
            }
            if self.partial.remove(&key).is_some() {
                self.counts.dropped += 1;
            }
            let p = Partial {
                sequence,
                next_frame: 1,
                len,
                data: first[..first.len().min(len)].to_vec(),
            };
            return Ok(self.keep_or_finish(key, p, f));
        }
        match self.partial.remove(&key) {
            Some(mut p) if p.sequence == sequence && p.next_frame == index => {
                let room = p.len - p.data.len();
                p.data.extend_from_slice(&rest[..rest.len().min(room)]);
                p.next_frame += 1;
                Ok(self.keep_or_finish(key, p, f))
            }
            Some(_) => {
                self.counts.dropped += 1;
                self.counts.orphan_frames += 1;
                Ok(Frame::Lost)
            }
            None => {
                self.counts.orphan_frames += 1;
                Ok(Frame::Lost)
            }
        }
    }

    fn keep_or_finish(&mut self, key: (u8, u32), p: Partial, f: Message) -> Frame {
        if p.data.len() >= p.len {
            self.counts.whole += 1;
            return Frame::Whole(Message { data: p.data, ..f });
        }
        if self.partial.len() >= MAX_PARTIAL_MESSAGES {
            self.counts.dropped += 1;
            return Frame::Lost;
        }
        self.partial.insert(key, p);
        Frame::Held
    }
}

/// The CAN frames that carry `data` as a fast packet with sequence counter
/// `sequence`, for tests and for writing captures.
pub fn frames_of(data: &[u8], sequence: u8) -> Vec<Vec<u8>> {
    assert!(
        data.len() <= MAX_FAST_BYTES,
        "a fast packet is at most 223 bytes"
    );
    let counter = |i: usize| ((sequence & 0x07) << 5) | (i as u8);
    let mut out = Vec::new();
    let head = data.len().min(6);
    let mut first = vec![counter(0), data.len() as u8];
    first.extend_from_slice(&data[..head]);
    first.resize(8, 0xFF);
    out.push(first);
    for (i, chunk) in data[head..].chunks(7).enumerate() {
        let mut frame = vec![counter(i + 1)];
        frame.extend_from_slice(chunk);
        frame.resize(8, 0xFF);
        out.push(frame);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(src: u8, pgn: u32, data: &[u8]) -> Message {
        Message {
            time_of_day_s: Some(1.0),
            pgn,
            src,
            data: data.to_vec(),
        }
    }

    fn feed(r: &mut Reassembly, src: u8, pgn: u32, frames: &[Vec<u8>]) -> Vec<Frame> {
        frames
            .iter()
            .map(|f| r.frame(frame(src, pgn, f)).unwrap())
            .collect()
    }

    #[test]
    fn a_message_comes_back_whole_from_its_frames() {
        for len in [1usize, 6, 7, 13, 21, 43, 223] {
            let data: Vec<u8> = (0..len).map(|i| (i * 7 + 3) as u8).collect();
            let mut r = Reassembly::default();
            let got = feed(&mut r, 5, 129029, &frames_of(&data, 3));
            let (last, held) = got.split_last().unwrap();
            assert!(held.iter().all(|f| *f == Frame::Held), "{len}: {got:?}");
            assert_eq!(*last, Frame::Whole(frame(5, 129029, &data)), "{len}");
            assert_eq!(r.counts().whole, 1);
        }
    }

    /// Two senders' messages of one PGN, and one sender's two PGNs, frame by
    /// frame in turn, as they come on a busy bus: all four come out whole.
    #[test]
    fn interleaved_senders_and_pgns_are_kept_apart() {
        let a: Vec<u8> = (0..43).collect();
        let b: Vec<u8> = (100..143).collect();
        let c: Vec<u8> = (200..221).collect();
        let streams = [
            (1u8, 129029u32, frames_of(&a, 0)),
            (2, 129029, frames_of(&b, 5)),
            (1, 127237, frames_of(&c, 1)),
        ];
        let mut r = Reassembly::default();
        let mut whole = Vec::new();
        for i in 0..7 {
            for (src, pgn, frames) in &streams {
                if let Some(f) = frames.get(i) {
                    if let Frame::Whole(m) = r.frame(frame(*src, *pgn, f)).unwrap() {
                        whole.push(m);
                    }
                }
            }
        }
        assert_eq!(whole.len(), 3, "{whole:?}");
        assert!(whole.contains(&frame(1, 129029, &a)));
        assert!(whole.contains(&frame(2, 129029, &b)));
        assert!(whole.contains(&frame(1, 127237, &c)));
        assert_eq!(
            r.counts(),
            FastCounts {
                whole: 3,
                dropped: 0,
                orphan_frames: 0
            }
        );
    }

    /// A lost middle frame drops the message (and counts it); the frames after
    /// the loss are orphans; the next message comes through whole.
    #[test]
    fn a_lost_frame_drops_its_message_and_the_next_one_comes_through() {
        let data: Vec<u8> = (0..43).collect();
        let mut frames = frames_of(&data, 2);
        frames.remove(3);
        let mut r = Reassembly::default();
        let got = feed(&mut r, 9, 129029, &frames);
        assert!(got.iter().all(|f| !matches!(f, Frame::Whole(_))), "{got:?}");
        assert_eq!(got[3], Frame::Lost);
        let next = feed(&mut r, 9, 129029, &frames_of(&data, 3));
        assert_eq!(*next.last().unwrap(), Frame::Whole(frame(9, 129029, &data)));
        let c = r.counts();
        assert_eq!((c.whole, c.dropped), (1, 1), "{c:?}");
        assert_eq!(c.orphan_frames, 3, "frames 4, 5 and 6 after the loss");
    }

    /// A log that starts in the middle of a message, and a new message begun
    /// before the last one ended.
    #[test]
    fn frames_without_a_start_and_a_start_before_the_end_are_counted() {
        let data: Vec<u8> = (0..21).collect();
        let frames = frames_of(&data, 4);
        let mut r = Reassembly::default();
        assert_eq!(frames.len(), 4);
        assert_eq!(feed(&mut r, 1, 127237, &frames[1..]), vec![Frame::Lost; 3]);
        feed(&mut r, 1, 127237, &frames[..2]);
        let again = feed(&mut r, 1, 127237, &frames_of(&data, 5));
        assert_eq!(
            *again.last().unwrap(),
            Frame::Whole(frame(1, 127237, &data))
        );
        assert_eq!(
            r.counts(),
            FastCounts {
                whole: 1,
                dropped: 1,
                orphan_frames: 3
            }
        );
    }

    #[test]
    fn frames_that_cannot_be_are_refused() {
        let mut r = Reassembly::default();
        for bad in [
            &[][..],
            &[0x00],
            &[0x00, 0],
            &[0x00, 224, 1, 2, 3, 4, 5, 6],
            &[0; 9],
        ] {
            assert!(r.frame(frame(1, 129029, bad)).is_err(), "{bad:?}");
        }
    }

    /// Frame 0s from ever new senders and PGNs hold at most
    /// [`MAX_PARTIAL_MESSAGES`] partial messages.
    #[test]
    fn partial_messages_are_bounded() {
        let mut r = Reassembly::default();
        for k in 0..(4 * MAX_PARTIAL_MESSAGES as u32) {
            let _ = r.frame(frame(
                (k % 256) as u8,
                130816 + k / 256,
                &[0, 43, 1, 2, 3, 4, 5, 6],
            ));
        }
        assert!(r.partial.len() <= MAX_PARTIAL_MESSAGES);
        assert!(r.counts().dropped >= 3 * MAX_PARTIAL_MESSAGES as u64);
    }

    #[test]
    fn the_fast_pgns_include_the_ones_the_bridge_reads() {
        assert!(is_fast_packet(129029) && is_fast_packet(127237) && is_fast_packet(130900));
        for single in [127245, 127250, 127251, 129025, 129026] {
            assert!(!is_fast_packet(single), "{single}");
        }
    }
}
