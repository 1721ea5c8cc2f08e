//! Any bytes as NMEA 0183: one line, and a whole log (line splitting, the log
//! clock and the fusion). Nothing may panic; every state must stay finite.
#![no_main]

use libfuzzer_sys::fuzz_target;
use sensor_bridge::nmea0183::{decode_line, Decoding};
use sensor_bridge::replay::{read_log, states};
use sensor_bridge::BridgeConfig;

fuzz_target!(|data: &[u8]| {
    let decoding = Decoding { rudder_sign: 1.0 };
    if let Ok(s) = std::str::from_utf8(data) {
        let _ = decode_line(s, &decoding);
    }
    let cfg = BridgeConfig::defaults();
    let log = read_log(data, &cfg);
    if log.duration_s < 600.0 {
        for s in states(&log, &cfg, 0.1) {
            assert!(s.heading_deg.is_none_or(f64::is_finite));
            assert!(s.rot_dps.is_none_or(f64::is_finite));
        }
    }
});
