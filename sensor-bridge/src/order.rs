//! Rudder orders out, as IEC 61162-1 sentences: HTC (heading/track control command)
//! in steering mode R, direct rudder, and ROR (rudder order).
//!
//! `nmea-0183-rs` has no HTC, HTD or ROR, so the fields are written here; the frame
//! and its checksum are the crate's (`encode_frame`).

use nmea_0183_rs::encode_frame;

use super::config::OrderSentence;

/// One order as the sentences in `which`, each ending in CR LF.
/// `rudder_deg` is positive to starboard.
pub fn sentences(rudder_deg: f64, talker: &str, which: &[OrderSentence]) -> String {
    let mut out = String::new();
    for s in which {
        let line = match s {
            OrderSentence::Htc => htc(rudder_deg, talker),
            OrderSentence::Ror => ror(rudder_deg, talker),
        };
        out.push_str(&line);
    }
    out
}

/// HTC: override not in use (V), the rudder angle as a magnitude with its direction
/// (L port, R starboard), steering mode R (direct rudder), turn not controlled (N);
/// the heading and track fields are left empty, as direct rudder control ignores
/// them.
pub fn htc(rudder_deg: f64, talker: &str) -> String {
    let angle = format!("{:.1}", rudder_deg.abs());
    let direction = if rudder_deg < 0.0 { "L" } else { "R" };
    let fields = [
        "V", &angle, direction, "R", "N", "", "", "", "", "", "", "", "T",
    ];
    encode(talker, "HTC", &fields)
}

/// ROR: the starboard (or single) rudder order, signed ("-" is a turn to port),
/// status A; no port rudder; the order comes from the bridge (B).
pub fn ror(rudder_deg: f64, talker: &str) -> String {
    let angle = format!("{rudder_deg:.1}");
    encode(talker, "ROR", &[&angle, "A", "", "V", "B"])
}

fn encode(talker: &str, kind: &str, fields: &[&str]) -> String {
    // The fields are numbers and letters from above, and the talker is checked by
    // the configuration: encoding cannot fail.
    encode_frame('$', talker, kind, fields).unwrap_or_default()
}

/// The rudder angle of an HTC, HTD or ROR sentence (deg, starboard positive): what
/// a steering system would read, for tests and for the simulated NMEA ship. The
/// bridge's own decoder reads it, signs as IEC 61162-1 has them.
pub fn parse_order(line: &str) -> Option<f64> {
    let iec = super::nmea0183::Decoding { rudder_sign: 1.0 };
    match super::nmea0183::decode_line(line, &iec) {
        Ok(super::fix::Decoded::Used(f)) => f.rudder_order_deg,
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orders_have_valid_checksums_and_round_trip() {
        for deg in [-35.0, -2.5, 0.0, 0.04, 10.0, 35.0] {
            let text = sentences(deg, "AG", &[OrderSentence::Htc, OrderSentence::Ror]);
            let lines: Vec<&str> = text.lines().collect();
            assert_eq!(lines.len(), 2, "{text}");
            assert!(lines[0].starts_with("$AGHTC,V,") && lines[1].starts_with("$AGROR,"));
            for l in lines {
                assert!(l.len() <= 80, "{l}");
                let back = parse_order(l).unwrap();
                assert!((back - deg).abs() <= 0.05 + 1e-9, "{l}: {back}");
            }
        }
        // Checksums computed independently (Python, XOR of the body).
        assert_eq!(htc(-12.34, "AG"), "$AGHTC,V,12.3,L,R,N,,,,,,,,T*39\r\n");
        assert_eq!(ror(-12.34, "AG"), "$AGROR,-12.3,A,,V,B*03\r\n");
    }
}
