//! Any bytes as canboat PLAIN/FAST NMEA 2000 lines. Nothing may panic; decoded
//! positions must be on the globe.
#![no_main]

use libfuzzer_sys::fuzz_target;
use sensor_bridge::n2k::decode_line;
use sensor_bridge::Decoded;

fuzz_target!(|data: &[u8]| {
    let Ok(s) = std::str::from_utf8(data) else { return };
    for line in s.lines() {
        if let Ok(Decoded::Used(f)) = decode_line(line, 1.0) {
            assert!(f.lat_deg.is_none_or(|a| a.abs() <= 90.0));
            assert!(f.lon_deg.is_none_or(|o| o.abs() <= 180.0));
        }
    }
});
