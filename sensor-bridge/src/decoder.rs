//! One input's lines decoded in order, whatever its format: NMEA 0183 sentences
//! stand alone, but NMEA 2000 frames of a fast packet are only a message once the
//! last of them has come, so a decoder keeps what it has put together so far.

use crate::config::LogFormat;
use crate::fix::{Decoded, Reject};
use crate::n2k::capture::{self, Capture};
use crate::n2k::fast::{self, FastCounts, Frame, Reassembly};
use crate::{n2k, nmea0183};

/// Decodes the lines of one input.
#[derive(Debug)]
pub struct Decoder {
    format: LogFormat,
    decoding: nmea0183::Decoding,
    fast: Reassembly,
}

impl Decoder {
    /// A decoder for `format`, with `rudder_sign` as in [`nmea0183::Decoding`].
    pub fn new(format: LogFormat, rudder_sign: f64) -> Self {
        Decoder {
            format,
            decoding: nmea0183::Decoding { rudder_sign },
            fast: Reassembly::default(),
        }
    }

    /// The next line. A frame that does not complete its message is
    /// [`Decoded::Frame`].
    pub fn line(&mut self, line: &str) -> Result<Decoded, Reject> {
        let capture = match self.format {
            LogFormat::Nmea0183 => return nmea0183::decode_line(line, &self.decoding),
            LogFormat::N2kPlain => Capture::Canboat,
            LogFormat::Candump => Capture::Candump,
            LogFormat::Ydwg => Capture::Ydwg,
            LogFormat::ActisenseAscii => Capture::ActisenseAscii,
        };
        let Some(c) = capture::parse(line, capture)? else {
            return Ok(Decoded::Comment);
        };
        let message = if c.frame && fast::is_fast_packet(c.message.pgn) {
            match self.fast.frame(c.message)? {
                Frame::Whole(m) => m,
                Frame::Held | Frame::Lost => return Ok(Decoded::Frame),
            }
        } else {
            c.message
        };
        n2k::decode_message(&message, self.decoding.rudder_sign)
    }

    /// Fast packets put together and lost so far.
    pub fn fast_packets(&self) -> FastCounts {
        self.fast.counts()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fix::Fix;

    /// A 129029 message: the position in 1e-16 deg, method 1 (GNSS fix).
    fn gnss(lat: f64, lon: f64, method: u8) -> Vec<u8> {
        let mut d = vec![0xFFu8; 43];
        d[0] = 1;
        d[7..15].copy_from_slice(&((lat * 1e16) as i64).to_le_bytes());
        d[15..23].copy_from_slice(&((lon * 1e16) as i64).to_le_bytes());
        d[31] = method << 4;
        d
    }

    fn used(r: Result<Decoded, Reject>) -> Fix {
        match r {
            Ok(Decoded::Used(f)) => f,
            other => panic!("{other:?}"),
        }
    }

    /// PGN 129029 sent as frames, one canboat PLAIN line each, and as one FAST
    /// line: the same position either way.
    #[test]
    fn a_gnss_position_comes_whole_from_its_frames() {
        let data = gnss(52.850_021_3, 5.309_987_1, 1);
        let mut d = Decoder::new(LogFormat::N2kPlain, 1.0);
        let frames = fast::frames_of(&data, 2);
        let (last, head) = frames.split_last().unwrap();
        for f in head {
            let line = n2k::format_line(10.0, 129029, 3, f);
            assert_eq!(d.line(&line), Ok(Decoded::Frame));
        }
        let fix = used(d.line(&n2k::format_line(10.01, 129029, 3, last)));
        assert!(
            (fix.lat_deg.unwrap() - 52.850_021_3).abs() < 1e-12,
            "{fix:?}"
        );
        assert!((fix.lon_deg.unwrap() - 5.309_987_1).abs() < 1e-12);
        assert_eq!(fix.time_of_day_s, Some(10.01));
        let whole = used(d.line(&n2k::format_line(11.0, 129029, 3, &data)));
        assert_eq!(whole.lat_deg, fix.lat_deg);
        assert_eq!(d.fast_packets().whole, 1);
    }

    /// Dead reckoning, simulation and "no GNSS" are no position; an
    /// out-of-range latitude is a malformed message.
    #[test]
    fn a_gnss_position_without_a_satellite_fix_is_no_position() {
        let mut d = Decoder::new(LogFormat::ActisenseAscii, 1.0);
        let line = |data: &[u8]| {
            let hex: String = data.iter().map(|b| format!("{b:02X}")).collect();
            format!("A101010.000 03FF3 1F805 {hex}")
        };
        for method in [0, 6, 7, 8] {
            let r = d.line(&line(&gnss(52.0, 5.0, method)));
            assert!(matches!(r, Ok(Decoded::Void(_))), "{method}: {r:?}");
        }
        assert_eq!(d.line(&line(&gnss(95.0, 5.0, 1))), Err(Reject::Malformed));
        let f = used(d.line(&line(&gnss(-33.5, 151.25, 4))));
        assert_eq!(f.source.label(), "129029");
    }

    /// A candump of the autopilot's 127237 in frames: the commanded rudder.
    #[test]
    fn a_heading_track_control_from_candump_frames() {
        let mut data = vec![0xFFu8; 21];
        data[3..5].copy_from_slice(&(-1745i16).to_le_bytes());
        let mut d = Decoder::new(LogFormat::Candump, 1.0);
        let mut got = Vec::new();
        for f in fast::frames_of(&data, 0) {
            let hex: String = f.iter().map(|b| format!("{b:02X}")).collect();
            got.push(d.line(&format!("(1502984866.500000) can0 09F10505#{hex}")));
        }
        let fix = used(got.pop().unwrap());
        assert!(
            (fix.rudder_order_deg.unwrap() + 10.0).abs() < 0.01,
            "{fix:?}"
        );
        assert!(got.iter().all(|g| *g == Ok(Decoded::Frame)));
    }
}
