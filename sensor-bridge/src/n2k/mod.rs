//! NMEA 2000: the messages the bridge reads, out of the capture formats real
//! users have ([`capture`]), with multi-frame messages put together from their
//! CAN frames ([`fast`]). canboat's PLAIN and FAST log format,
//! `timestamp,prio,pgn,src,dst,len,b0,b1,...` (bytes in hex), is read here.
//!
//! No maintained Rust crate decodes these PGNs from these formats without pulling
//! in a CAN stack, and the seven PGNs the bridge reads are fixed little-endian
//! layouts, so they are decoded here with the field offsets and resolutions of
//! canboat's PGN database (`docs/design/nmea2000.md` lists them). A value in the
//! top three codes of its field (unknown, out of range, reserved) is "not
//! available", never a number.

pub mod capture;
pub mod fast;

use super::fix::{Decoded, Fix, Reject, Source};

/// The largest PGN a log line may carry: the 18 bits of a CAN identifier's, and
/// the gateways' own messages logged above them.
const MAX_LOGGED_PGN: u32 = 0xF_FFFF;

/// The longest fast-packet payload (bytes).
const MAX_PAYLOAD: usize = 223;

/// Radians per unit of the 0.0001 rad angle fields.
const RAD_PER_ANGLE_UNIT: f64 = 1.0e-4;
/// Rad/s per unit of PGN 127251's rate field.
const RADPS_PER_RATE_UNIT: f64 = 3.125e-8;
/// Degrees per unit of PGN 129025's latitude and longitude.
const DEG_PER_LATLON_UNIT: f64 = 1.0e-7;
/// Degrees per unit of PGN 129029's latitude and longitude.
const DEG_PER_GNSS_LATLON_UNIT: f64 = 1.0e-16;
/// M/s per unit of PGN 129026's SOG.
const MPS_PER_SOG_UNIT: f64 = 0.01;

/// One message of a log line.
#[derive(Debug, Clone, PartialEq)]
pub struct Message {
    /// UTC time of day from the line's timestamp (s since midnight).
    pub time_of_day_s: Option<f64>,
    /// Parameter group number.
    pub pgn: u32,
    /// Source address.
    pub src: u8,
    /// Payload.
    pub data: Vec<u8>,
}

/// Splits a PLAIN or FAST line into its message.
pub fn parse_line(line: &str) -> Result<Option<Message>, Reject> {
    let line = line.trim();
    if line.is_empty() || line.starts_with('#') {
        return Ok(None);
    }
    let mut f = line.split(',');
    let (Some(ts), Some(_prio), Some(pgn), Some(src), Some(_dst), Some(len)) =
        (f.next(), f.next(), f.next(), f.next(), f.next(), f.next())
    else {
        return Err(Reject::NotNmea);
    };
    let num = |s: &str| s.trim().parse::<u32>().map_err(|_| Reject::NotNmea);
    let (pgn, src, len) = (num(pgn)?, num(src)?, num(len)? as usize);
    // Gateways log their own messages above the 18-bit CAN range (canboat gives
    // Actisense's 0x40000 and up): well-formed lines, not needed.
    if pgn > MAX_LOGGED_PGN || src > 255 || len > MAX_PAYLOAD {
        return Err(Reject::NotNmea);
    }
    let data = f
        .map(|b| u8::from_str_radix(b.trim(), 16).map_err(|_| Reject::Malformed))
        .collect::<Result<Vec<u8>, Reject>>()?;
    if data.len() != len {
        return Err(Reject::Malformed);
    }
    Ok(Some(Message {
        time_of_day_s: time_of_day(ts),
        pgn,
        src: src as u8,
        data,
    }))
}

/// The time of day of `2016-02-28T19:57:41.000Z`, `2011-11-24-22:42:04.388` or
/// `19:57:41.000`.
fn time_of_day(ts: &str) -> Option<f64> {
    let t = ts.trim().trim_end_matches('Z');
    let clock = t.rsplit(['T', '-', ' ']).next()?;
    let mut p = clock.split(':');
    let (h, m, s) = (p.next()?, p.next()?, p.next()?);
    let (h, m, s): (f64, f64, f64) = (h.parse().ok()?, m.parse().ok()?, s.parse().ok()?);
    (h < 24.0 && m < 60.0 && (0.0..61.0).contains(&s)).then_some(h * 3600.0 + m * 60.0 + s)
}

/// Decodes one canboat line as a whole message (a fast packet's single frame
/// is too short for its PGN: [`crate::decoder::Decoder`] puts frames together);
/// `rudder_sign` as in [`super::nmea0183::Decoding`].
pub fn decode_line(line: &str, rudder_sign: f64) -> Result<Decoded, Reject> {
    match parse_line(line)? {
        Some(m) => decode_message(&m, rudder_sign),
        None => Ok(Decoded::Comment),
    }
}

/// Decodes one whole message.
pub fn decode_message(m: &Message, rudder_sign: f64) -> Result<Decoded, Reject> {
    let fix = Fix {
        time_of_day_s: m.time_of_day_s,
        ..Fix::from(Source::Nmea2000(m.pgn))
    };
    let d = &m.data;
    let fix = match m.pgn {
        127237 => heading_track_control(d, fix, rudder_sign)?,
        127245 => rudder(d, fix, rudder_sign)?,
        127250 => vessel_heading(d, fix)?,
        127251 => Fix {
            rot_dps: i32_at(need(d, 5)?, 1)
                .map(|r| (f64::from(r) * RADPS_PER_RATE_UNIT).to_degrees()),
            ..fix
        },
        129025 => position(need(d, 8)?, fix)?,
        129026 => cog_sog(need(d, 6)?, fix),
        129029 => gnss_position(need(d, 43)?, fix)?,
        _ => return Ok(Decoded::Unused),
    };
    Ok(if fix.has_data() {
        Decoded::Used(fix)
    } else {
        Decoded::Void(fix)
    })
}

/// The payload, if it has at least `n` bytes.
fn need(d: &[u8], n: usize) -> Result<&[u8], Reject> {
    if d.len() >= n {
        Ok(d)
    } else {
        Err(Reject::Malformed)
    }
}

fn u16_at(d: &[u8], i: usize) -> Option<u16> {
    let v = u16::from_le_bytes([d[i], d[i + 1]]);
    (v < 0xFFFD).then_some(v)
}

fn i16_at(d: &[u8], i: usize) -> Option<i16> {
    let v = i16::from_le_bytes([d[i], d[i + 1]]);
    (v < 0x7FFD).then_some(v)
}

fn i32_at(d: &[u8], i: usize) -> Option<i32> {
    let v = i32::from_le_bytes([d[i], d[i + 1], d[i + 2], d[i + 3]]);
    (v < 0x7FFF_FFFD).then_some(v)
}

fn i64_at(d: &[u8], i: usize) -> Option<i64> {
    let mut b = [0u8; 8];
    b.copy_from_slice(&d[i..i + 8]);
    let v = i64::from_le_bytes(b);
    (v < i64::MAX - 2).then_some(v)
}

fn angle_deg(units: impl Into<f64>) -> f64 {
    (units.into() * RAD_PER_ANGLE_UNIT).to_degrees()
}

/// PGN 127237 Heading/Track Control (fast packet, 21 bytes): the commanded rudder.
fn heading_track_control(d: &[u8], fix: Fix, sign: f64) -> Result<Fix, Reject> {
    let d = need(d, 21)?;
    Ok(Fix {
        rudder_order_deg: i16_at(d, 3).map(|a| angle_deg(a) * sign),
        ..fix
    })
}

/// PGN 127245 Rudder: angle order (bytes 2-3) and position (bytes 4-5).
fn rudder(d: &[u8], fix: Fix, sign: f64) -> Result<Fix, Reject> {
    let d = need(d, 6)?;
    Ok(Fix {
        rudder_order_deg: i16_at(d, 2).map(|a| angle_deg(a) * sign),
        rudder_deg: i16_at(d, 4).map(|a| angle_deg(a) * sign),
        ..fix
    })
}

/// PGN 127250 Vessel Heading: heading, deviation, variation, reference (0 true,
/// 1 magnetic).
fn vessel_heading(d: &[u8], fix: Fix) -> Result<Fix, Reject> {
    let d = need(d, 8)?;
    let heading = u16_at(d, 1).map(angle_deg);
    let deviation = i16_at(d, 3).map(angle_deg).unwrap_or(0.0);
    let variation = i16_at(d, 5).map(angle_deg);
    if heading.is_some_and(|h| h > 360.0) {
        return Err(Reject::Malformed);
    }
    Ok(match d[7] & 0x03 {
        0 => Fix {
            heading_true_deg: heading,
            variation_deg: variation,
            ..fix
        },
        1 => Fix {
            heading_magnetic_deg: heading.map(|h| (h + deviation).rem_euclid(360.0)),
            variation_deg: variation,
            ..fix
        },
        _ => fix,
    })
}

/// PGN 129025 Position, Rapid Update.
fn position(d: &[u8], fix: Fix) -> Result<Fix, Reject> {
    let lat = i32_at(d, 0).map(|v| f64::from(v) * DEG_PER_LATLON_UNIT);
    let lon = i32_at(d, 4).map(|v| f64::from(v) * DEG_PER_LATLON_UNIT);
    on_the_globe(lat, lon, fix)
}

/// The fix with a position both of whose parts are available; one off the
/// globe makes the message malformed.
fn on_the_globe(lat: Option<f64>, lon: Option<f64>, fix: Fix) -> Result<Fix, Reject> {
    match (lat, lon) {
        (Some(a), Some(o)) if a.abs() > 90.0 || o.abs() > 180.0 => Err(Reject::Malformed),
        (Some(a), Some(o)) => Ok(Fix {
            lat_deg: Some(a),
            lon_deg: Some(o),
            ..fix
        }),
        _ => Ok(fix),
    }
}

/// PGN 129029 GNSS Position Data (fast packet, at least 43 bytes): latitude and
/// longitude in 1e-16 deg (bytes 7-14, 15-22), used only when the method (high
/// nibble of byte 31) is a satellite fix: 1 GNSS, 2 DGNSS, 3 precise, 4 RTK fixed,
/// 5 RTK float. "No GNSS" (0), dead reckoning (6), manual input (7) and simulation
/// (8) are no position, as RMC's modes N, E, M and S are not.
fn gnss_position(d: &[u8], fix: Fix) -> Result<Fix, Reject> {
    let method = d[31] >> 4;
    if !(1..=5).contains(&method) {
        return Ok(fix);
    }
    let lat = i64_at(d, 7).map(|v| v as f64 * DEG_PER_GNSS_LATLON_UNIT);
    let lon = i64_at(d, 15).map(|v| v as f64 * DEG_PER_GNSS_LATLON_UNIT);
    on_the_globe(lat, lon, fix)
}

/// PGN 129026 COG & SOG, Rapid Update; a magnetic COG is left out (true only).
fn cog_sog(d: &[u8], fix: Fix) -> Fix {
    let true_reference = d[1] & 0x03 == 0;
    Fix {
        cog_deg: u16_at(d, 2).filter(|_| true_reference).map(angle_deg),
        sog_mps: u16_at(d, 4).map(|v| f64::from(v) * MPS_PER_SOG_UNIT),
        ..fix
    }
}

/// One PLAIN/FAST line for `pgn` from `src` at `time_of_day_s`, for tests and
/// for writing sample logs.
pub fn format_line(time_of_day_s: f64, pgn: u32, src: u8, data: &[u8]) -> String {
    let h = (time_of_day_s / 3600.0).floor();
    let m = ((time_of_day_s - h * 3600.0) / 60.0).floor();
    let s = time_of_day_s - h * 3600.0 - m * 60.0;
    let mut out = format!(
        "2025-01-01T{h:02}:{m:02}:{s:06.3}Z,2,{pgn},{src},255,{}",
        data.len()
    );
    for b in data {
        out.push_str(&format!(",{b:02x}"));
    }
    out
}
