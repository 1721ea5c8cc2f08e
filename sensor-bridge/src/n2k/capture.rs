//! The capture formats NMEA 2000 logs come in, each line read into a
//! [`Message`] and whether it is one CAN frame (to be put together with others
//! when its PGN is a fast packet) or a whole message:
//!
//! | format | a line | frames or messages |
//! |---|---|---|
//! | canboat PLAIN/FAST | `2021-08-06-11:45:30.505,2,127237,5,255,8,80,15,...` | a fast PGN's line of at most 8 bytes is a frame, a longer one a message |
//! | `candump -L` (SocketCAN) | `(1502984866.421964) can0 09F112CC#FF725AFF7FFF7FFD` | frames |
//! | Yacht Devices YDWG-02 raw | `00:29:58.617 R 0DFF180D A2 8C 50 C0 FF FF FF FF` | frames |
//! | Actisense N2K ASCII | `A000159.990 CCFF7 0FF63 3B9F0000000002FF` | messages |
//!
//! The CAN identifier of a frame holds the priority, the PGN and the sender
//! (ISO 11783-3; `docs/design/nmea2000.md`).

use super::{parse_line, time_of_day, Message, MAX_PAYLOAD};
use crate::fix::Reject;

/// A line's content before fast packets are put together.
#[derive(Debug, Clone, PartialEq)]
pub struct Captured {
    /// The message, or the one frame of it this line holds.
    pub message: Message,
    /// One CAN frame of a message that may span several.
    pub frame: bool,
}

/// The capture format of a log.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Capture {
    /// canboat PLAIN (frames) and FAST (whole messages), one or both in a file.
    Canboat,
    /// `candump -L`.
    Candump,
    /// Yacht Devices YDWG-02 raw.
    Ydwg,
    /// Actisense N2K ASCII.
    ActisenseAscii,
}

/// Reads one line of `capture`; `None` for a comment or an empty line.
pub fn parse(line: &str, capture: Capture) -> Result<Option<Captured>, Reject> {
    let line = line.trim();
    if line.is_empty() || line.starts_with('#') {
        return Ok(None);
    }
    let captured = match capture {
        Capture::Canboat => parse_line(line)?.map(|m| Captured {
            frame: m.data.len() <= 8,
            message: m,
        }),
        Capture::Candump => Some(candump(line)?),
        Capture::Ydwg => Some(ydwg(line)?),
        Capture::ActisenseAscii => Some(actisense_ascii(line)?),
    };
    Ok(captured)
}

/// The PGN and sender in a 29-bit CAN identifier: bits 26-28 the priority, 24-25
/// the data page bits, 16-23 the PDU format (PF), 8-15 the PDU specific (PS), 0-7
/// the sender. Below PF 240 the PS is a destination address, not part of the PGN.
pub fn pgn_and_source(id: u32) -> (u32, u8) {
    let page = (id >> 24) & 0x03;
    let pf = (id >> 16) & 0xFF;
    let ps = (id >> 8) & 0xFF;
    let pgn = if pf < 240 {
        (page << 16) | (pf << 8)
    } else {
        (page << 16) | (pf << 8) | ps
    };
    (pgn, (id & 0xFF) as u8)
}

/// A frame from its identifier (hex) and its bytes.
fn frame(time_of_day_s: Option<f64>, id: &str, data: Vec<u8>) -> Result<Captured, Reject> {
    // An 11-bit identifier is plain CAN, not NMEA 2000.
    if id.len() != 8 {
        return Err(Reject::NotNmea);
    }
    let id = u32::from_str_radix(id, 16).map_err(|_| Reject::NotNmea)?;
    if id > 0x1FFF_FFFF || data.len() > 8 {
        return Err(Reject::Malformed);
    }
    let (pgn, src) = pgn_and_source(id);
    Ok(Captured {
        message: Message {
            time_of_day_s,
            pgn,
            src,
            data,
        },
        frame: true,
    })
}

/// Hex digits in pairs, `A0B1C2` or `A0 B1 C2`.
fn hex_bytes<'a>(pairs: impl Iterator<Item = &'a str>) -> Result<Vec<u8>, Reject> {
    let mut out = Vec::new();
    for s in pairs {
        if s.len() % 2 != 0 || !s.is_ascii() {
            return Err(Reject::Malformed);
        }
        for i in (0..s.len()).step_by(2) {
            out.push(u8::from_str_radix(&s[i..i + 2], 16).map_err(|_| Reject::Malformed)?);
            if out.len() > MAX_PAYLOAD {
                return Err(Reject::Malformed);
            }
        }
    }
    Ok(out)
}

/// `(1502984866.421964) can0 09F112CC#FF725AFF7FFF7FFD`: seconds since the epoch
/// (UTC), the interface, identifier#data. A remote frame (`#R`) or a CAN FD frame
/// (`##`) carries no NMEA 2000 data.
fn candump(line: &str) -> Result<Captured, Reject> {
    let mut f = line.split_whitespace();
    let (Some(stamp), Some(_interface), Some(frame_text), None) =
        (f.next(), f.next(), f.next(), f.next())
    else {
        return Err(Reject::NotNmea);
    };
    let epoch_s: f64 = stamp
        .strip_prefix('(')
        .and_then(|s| s.strip_suffix(')'))
        .and_then(|s| s.parse().ok())
        .filter(|s: &f64| s.is_finite() && *s >= 0.0)
        .ok_or(Reject::NotNmea)?;
    let (id, data) = frame_text.split_once('#').ok_or(Reject::NotNmea)?;
    if data.starts_with('#') || data.starts_with('R') {
        return Err(Reject::Unknown);
    }
    frame(
        Some(epoch_s.rem_euclid(86_400.0)),
        id,
        hex_bytes(std::iter::once(data))?,
    )
}

/// `00:29:58.617 R 0DFF180D A2 8C 50 C0 FF FF FF FF`: the gateway's time of day,
/// R (received) or T (sent by the gateway), identifier, bytes.
fn ydwg(line: &str) -> Result<Captured, Reject> {
    let mut f = line.split_whitespace();
    let (Some(clock), Some(direction), Some(id)) = (f.next(), f.next(), f.next()) else {
        return Err(Reject::NotNmea);
    };
    if !matches!(direction, "R" | "T") {
        return Err(Reject::NotNmea);
    }
    let t = time_of_day(clock).ok_or(Reject::NotNmea)?;
    frame(Some(t), id, hex_bytes(f)?)
}

/// `A000159.990 CCFF7 0FF63 3B9F0000000002FF`: `A` and the time of day as
/// hhmmss.ddd, then sender, destination and priority (`SSDDP`), the PGN, and the
/// whole message's bytes (the gateway puts fast packets together itself).
fn actisense_ascii(line: &str) -> Result<Captured, Reject> {
    let mut f = line.split_whitespace();
    let (Some(clock), Some(addresses), Some(pgn)) = (f.next(), f.next(), f.next()) else {
        return Err(Reject::NotNmea);
    };
    let clock = clock.strip_prefix('A').ok_or(Reject::NotNmea)?;
    let t = hhmmss(clock).ok_or(Reject::NotNmea)?;
    if addresses.len() != 5 {
        return Err(Reject::NotNmea);
    }
    let addresses = u32::from_str_radix(addresses, 16).map_err(|_| Reject::NotNmea)?;
    let pgn = u32::from_str_radix(pgn, 16).map_err(|_| Reject::NotNmea)?;
    if pgn > super::MAX_LOGGED_PGN {
        return Err(Reject::NotNmea);
    }
    Ok(Captured {
        message: Message {
            time_of_day_s: Some(t),
            pgn,
            src: (addresses >> 12) as u8,
            data: hex_bytes(f)?,
        },
        frame: false,
    })
}

/// `hhmmss.ddd` as seconds since midnight.
fn hhmmss(s: &str) -> Option<f64> {
    let (h, m, rest) = (s.get(0..2)?, s.get(2..4)?, s.get(4..)?);
    let (h, m, sec): (f64, f64, f64) = (h.parse().ok()?, m.parse().ok()?, rest.parse().ok()?);
    (h < 24.0 && m < 60.0 && (0.0..61.0).contains(&sec)).then_some(h * 3600.0 + m * 60.0 + sec)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one(line: &str, capture: Capture) -> Captured {
        parse(line, capture).unwrap().unwrap()
    }

    #[test]
    fn a_can_identifier_holds_the_pgn_and_the_sender() {
        // PDU2 (PF >= 240): the PS is part of the PGN.
        assert_eq!(pgn_and_source(0x09F1_12CC), (127250, 0xCC));
        assert_eq!(pgn_and_source(0x0DF8_0503), (129029, 0x03));
        // PDU1 (PF < 240): the PS is the destination (here 0xFF, everyone).
        assert_eq!(pgn_and_source(0x18EA_FF01), (59904, 0x01));
        assert_eq!(pgn_and_source(0x18EA_2301), (59904, 0x01));
    }

    #[test]
    fn candump_lines_are_frames_with_their_time_of_day() {
        let c = one(
            "(1502984866.421964) slcan0 09F112CC#FF725AFF7FFF7FFD",
            Capture::Candump,
        );
        assert!(c.frame);
        assert_eq!((c.message.pgn, c.message.src), (127250, 0xCC));
        assert_eq!(
            c.message.data,
            [0xFF, 0x72, 0x5A, 0xFF, 0x7F, 0xFF, 0x7F, 0xFD]
        );
        let t = c.message.time_of_day_s.unwrap();
        assert!((t - (1_502_984_866.421_964f64).rem_euclid(86_400.0)).abs() < 1e-6);
        for bad in [
            "(1502984866.4) can0 123#00",
            "(x) can0 09F112CC#FF",
            "can0 09F112CC#FF",
            "(1.0) can0 09F112CC#FFF",
        ] {
            assert!(parse(bad, Capture::Candump).is_err(), "{bad}");
        }
        assert_eq!(
            parse("(1.0) can0 09F112CC#R", Capture::Candump),
            Err(Reject::Unknown)
        );
    }

    #[test]
    fn ydwg_and_actisense_ascii_lines() {
        let y = one(
            "00:29:58.617 R 09F8020D FF FC 9B 7F 00 00 FF FF",
            Capture::Ydwg,
        );
        assert!(y.frame);
        assert_eq!((y.message.pgn, y.message.src), (129026, 0x0D));
        assert_eq!(y.message.data.len(), 8);
        assert!((y.message.time_of_day_s.unwrap() - (29.0 * 60.0 + 58.617)).abs() < 1e-9);
        let a = one(
            "A000200.005 96FF2 1F801 20945F1F44ED0303",
            Capture::ActisenseAscii,
        );
        assert!(!a.frame);
        assert_eq!((a.message.pgn, a.message.src), (129025, 0x96));
        assert_eq!(
            a.message.data,
            [0x20, 0x94, 0x5F, 0x1F, 0x44, 0xED, 0x03, 0x03]
        );
        assert!((a.message.time_of_day_s.unwrap() - 120.005).abs() < 1e-9);
        assert!(parse("B000200.005 96FF2 1F801 20", Capture::ActisenseAscii).is_err());
        assert!(parse("00:29:58.617 X 09F8020D FF", Capture::Ydwg).is_err());
    }

    #[test]
    fn canboat_lines_of_up_to_8_bytes_are_frames() {
        let plain = one(
            "2021-08-06-11:45:30.505,2,127237,5,255,8,80,15,00,40,1f,ff,7f,ff",
            Capture::Canboat,
        );
        assert!(plain.frame);
        let whole = super::super::format_line(1.0, 127237, 5, &[0; 21]);
        assert!(!one(&whole, Capture::Canboat).frame);
        assert_eq!(parse("# a comment", Capture::Candump), Ok(None));
    }
}
