//! Any bytes as lines of every NMEA 2000 capture format, frames put together as
//! they come: nothing may panic, decoded positions must be on the globe, and the
//! fast-packet counts must add up.
#![no_main]

use libfuzzer_sys::fuzz_target;
use sensor_bridge::{Decoded, Decoder, LogFormat};

fuzz_target!(|data: &[u8]| {
    let Ok(s) = std::str::from_utf8(data) else { return };
    for format in [
        LogFormat::N2kPlain,
        LogFormat::Candump,
        LogFormat::Ydwg,
        LogFormat::ActisenseAscii,
    ] {
        let mut d = Decoder::new(format, 1.0);
        let mut frames = 0u64;
        for line in s.lines() {
            match d.line(line) {
                Ok(Decoded::Used(f)) => {
                    assert!(f.lat_deg.is_none_or(|a| a.abs() <= 90.0));
                    assert!(f.lon_deg.is_none_or(|o| o.abs() <= 180.0));
                }
                Ok(Decoded::Frame) => frames += 1,
                _ => {}
            }
        }
        let c = d.fast_packets();
        assert!(c.orphan_frames <= frames, "{c:?} {frames}");
    }
});
