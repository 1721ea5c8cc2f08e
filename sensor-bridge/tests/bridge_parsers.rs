#![allow(clippy::expect_used, clippy::unwrap_used)] // tests may panic on broken fixtures
//! The sentence and PGN parsers: what each reads, what each refuses and why, and
//! that no input at all can make them panic.

use proptest::prelude::*;
use sensor_bridge::n2k;
use sensor_bridge::nmea0183::{decode_line, Decoding};
use sensor_bridge::{Decoded, Fix, Reject};

const IEC: Decoding = Decoding { rudder_sign: 1.0 };

/// A sentence with its checksum, from its body.
fn framed(body: &str) -> String {
    format!("${body}*{:02X}", body.bytes().fold(0u8, |a, b| a ^ b))
}

fn used(line: &str, cfg: &Decoding) -> Fix {
    match decode_line(line, cfg) {
        Ok(Decoded::Used(f)) => f,
        other => panic!("{line}: {other:?}"),
    }
}

#[test]
fn each_sentence_gives_its_fields_in_si_and_degrees() {
    let f = used(
        &framed("GPGGA,094736,5251.0094,N,00518.8172,W,1,12,0.60,-4,M,46.8,M,,"),
        &IEC,
    );
    assert!((f.lat_deg.unwrap() - (52.0 + 51.0094 / 60.0)).abs() < 1e-12);
    assert!((f.lon_deg.unwrap() + (5.0 + 18.8172 / 60.0)).abs() < 1e-12);
    assert_eq!(f.time_of_day_s, Some(9.0 * 3600.0 + 47.0 * 60.0 + 36.0));
    let f = used(
        &framed("GPRMC,094737,A,5251.0093,S,00518.8170,E,5.6,230.5,200818,1.4,W,A"),
        &IEC,
    );
    assert!(f.lat_deg.unwrap() < 0.0 && (f.sog_mps.unwrap() - 5.6 * 1852.0 / 3600.0).abs() < 1e-6);
    assert_eq!(f.variation_deg.map(|v| (v * 10.0).round()), Some(-14.0));
    // HDG: magnetic sensor heading + deviation; the variation travels along.
    let f = used(&framed("SDHDG,229.8,2.0,W,1.3,E"), &IEC);
    assert!((f.heading_magnetic_deg.unwrap() - 227.8).abs() < 1e-4);
    assert!((f.variation_deg.unwrap() - 1.3).abs() < 1e-6);
    // ROT in deg/min, to deg/s; RSA and XDR signs by configuration.
    assert!((used(&framed("TIROT,-30.0,A"), &IEC).rot_dps.unwrap() + 0.5).abs() < 1e-6);
    assert_eq!(
        used(&framed("AGRSA,-4.5,A,,V"), &IEC).rudder_deg,
        Some(-4.5)
    );
    let flipped = Decoding { rudder_sign: -1.0 };
    assert_eq!(
        used(&framed("AGRSA,-4.5,A,,V"), &flipped).rudder_deg,
        Some(4.5)
    );
    let x = used(&framed("IIXDR,A,2.9,D,TRIM,A,-3.9,D,RUDDER"), &IEC);
    assert!((x.rudder_deg.unwrap() + 3.9).abs() < 1e-6);
    assert!(
        (used(&framed("HEHDT,12.5,T"), &IEC)
            .heading_true_deg
            .unwrap()
            - 12.5)
            .abs()
            < 1e-6
    );
    assert!(
        (used(&framed("GPVTG,231.0,T,229.6,M,5.4,N,10.0,K,A"), &IEC)
            .cog_deg
            .unwrap()
            - 231.0)
            .abs()
            < 1e-4
    );
}

#[test]
fn invalid_status_is_no_data_and_broken_fields_are_malformed() {
    let void = |l: &str| matches!(decode_line(l, &IEC), Ok(Decoded::Void(_)));
    assert!(void(&framed(
        "GPRMC,094737,V,5251.0093,N,00518.8170,E,5.6,230.5,200818,1.4,E,N"
    )));
    assert!(void(&framed(
        "GPGGA,094736,5251.0094,N,00518.8172,E,0,00,,,M,,M,,"
    )));
    assert!(void(&framed("HETHS,123.4,V")));
    assert!(void(&framed("TIROT,3.0,V")));
    let bad = |l: &str| decode_line(l, &IEC);
    assert_eq!(bad(&framed("SDHDG,abc,,,1.3,E")), Err(Reject::Malformed));
    assert_eq!(bad(&framed("SDHDG,400.0,,,1.3,E")), Err(Reject::Malformed));
    assert_eq!(
        bad(&framed(
            "GPGGA,094736,5271.0094,N,00518.8172,E,1,12,0.60,-4,M,46.8,M,,"
        )),
        Err(Reject::Malformed)
    );
    assert_eq!(
        bad(&framed(
            "GPGGA,094736,5251.0094,X,00518.8172,E,1,12,0.60,-4,M,46.8,M,,"
        )),
        Err(Reject::Malformed)
    );
    assert_eq!(
        bad(&framed(
            "GPGGA,250000,5251.0094,N,00518.8172,E,1,12,0.60,-4,M,46.8,M,,"
        )),
        Err(Reject::Malformed)
    );
    // XDR groups out of step (gofree-merrimac.log's rudder).
    assert_eq!(
        bad(&framed("IIXDR,C,C,10.7,C,AIRTEMP,A,-4.-3,D,RUDDER")),
        Err(Reject::Malformed)
    );
    assert_eq!(bad("$SDHDG,229.8,,,1.3,E*00"), Err(Reject::BadChecksum));
    assert_eq!(bad("$SDHDG,229.8,,,1.3,E*G0"), Err(Reject::BadChecksum));
    assert_eq!(
        bad(&framed(&format!("GPTXT,{}", "x".repeat(80)))),
        Err(Reject::TooLong)
    );
    assert_eq!(bad("hello"), Err(Reject::NotNmea));
    assert_eq!(bad(&framed("GPGLC,9960,,,,,,,,,,,,")), Err(Reject::Unknown));
    assert_eq!(
        decode_line(&framed("WIMWV,57.5,R,13.0,N,A"), &IEC),
        Ok(Decoded::Unused)
    );
    // A sentence without checksum is read (the checksum is checked when present).
    assert!(matches!(
        decode_line("$HEHDT,12.5,T", &IEC),
        Ok(Decoded::Used(_))
    ));
}

#[test]
fn n2k_not_available_and_short_payloads() {
    let line = n2k::format_line(
        3600.0,
        127250,
        1,
        &[0, 0xFF, 0xFF, 0xFF, 0x7F, 0xFF, 0x7F, 0xFC],
    );
    assert!(matches!(n2k::decode_line(&line, 1.0), Ok(Decoded::Void(_))));
    let short = n2k::format_line(3600.0, 129025, 1, &[1, 2, 3]);
    assert_eq!(n2k::decode_line(&short, 1.0), Err(Reject::Malformed));
    assert_eq!(
        n2k::decode_line("2025-01-01T00:00:00Z,2,abc,1,255,1,00", 1.0),
        Err(Reject::NotNmea)
    );
    // 0.0001 rad per unit: 0x4DE7 = 19943 -> 114.26 deg true.
    let h = n2k::format_line(
        0.0,
        127250,
        1,
        &[0, 0xE7, 0x4D, 0xFF, 0x7F, 0xFF, 0x7F, 0xFC],
    );
    let Ok(Decoded::Used(f)) = n2k::decode_line(&h, 1.0) else {
        panic!()
    };
    assert!((f.heading_true_deg.unwrap() - 1.9943f64.to_degrees()).abs() < 1e-9);
}

proptest! {
    #[test]
    fn no_line_makes_the_nmea_parser_panic(s in "\\PC{0,120}") {
        let _ = decode_line(&s, &IEC);
        let _ = decode_line(&format!("${s}"), &IEC);
    }

    #[test]
    fn mutated_real_sentences_are_read_or_refused_never_panic(
        pos in 0usize..70, byte in any::<u8>(), which in 0usize..6,
    ) {
        let base = [
            "$GPGGA,094736,5251.0094,N,00518.8172,E,1,12,0.60,-4,M,46.8,M,,*4B",
            "$GPRMC,094737,A,5251.0093,N,00518.8170,E,5.6,230.5,200818,1.4,E,A*1F",
            "$SDHDG,229.8,,,1.3,E*36",
            "$IIXDR,C,,C,AIRTEMP,A,-1.0,D,HEEL,A,2.9,D,TRIM,P,,B,BARO,A,-3.9,D,RUDDER*29",
            "$GPVTG,230.5,T,229.1,M,5.6,N,10.4,K,A*19",
            "$APROT,0.013,A*35",
        ][which];
        // Every base line is valid as it stands (taken from the real logs).
        prop_assert!(matches!(decode_line(base, &IEC), Ok(Decoded::Used(_))), "{base}");
        let mut b = base.as_bytes().to_vec();
        let i = pos % b.len();
        b[i] = byte;
        if let Ok(s) = std::str::from_utf8(&b) {
            let r = decode_line(s, &IEC);
            // A changed byte before the checksum is caught by it, unless it was
            // the same byte or the checksum itself was hit.
            if b[i] != base.as_bytes()[i] && i > 0 && i < base.len() - 3 {
                prop_assert!(r.is_err() || matches!(r, Ok(Decoded::Unused)), "{s}: {r:?}");
            }
        }
    }

    #[test]
    fn no_payload_makes_the_pgn_decoder_panic(
        pgn in prop::sample::select(vec![127237u32, 127245, 127250, 127251, 129025, 129026]),
        data in prop::collection::vec(any::<u8>(), 0..30),
    ) {
        let line = n2k::format_line(100.0, pgn, 1, &data);
        if let Ok(Decoded::Used(f)) = n2k::decode_line(&line, 1.0) {
            for v in [f.lat_deg, f.lon_deg, f.heading_true_deg, f.heading_magnetic_deg, f.cog_deg, f.sog_mps] {
                prop_assert!(v.is_none_or(f64::is_finite));
            }
            prop_assert!(f.lat_deg.is_none_or(|a| a.abs() <= 90.0));
        }
    }
}

#[test]
fn another_autopilots_rudder_orders_are_read_as_orders() {
    let order = |l: &str| used(l, &IEC).rudder_order_deg;
    assert_eq!(order(&framed("AGHTC,V,12.3,L,R,N,,,,,,,,T")), Some(-12.3));
    // HTD: the HTC fields, then rudder, off-heading and off-track status and the heading.
    assert_eq!(
        order(&framed("AGHTD,V,5.0,R,R,N,,,,,,,,T,A,A,A,231.0")),
        Some(5.0)
    );
    assert_eq!(order(&framed("AGROR,-7.5,A,,V,B")), Some(-7.5));
    // Our own orders read back.
    let ours = sensor_bridge::order::htc(-3.2, "AG");
    assert_eq!(order(ours.trim()), Some(-3.2));
    assert!(matches!(
        decode_line(&framed("AGROR,-7.5,V,,V,B"), &IEC),
        Ok(Decoded::Void(_))
    ));
    assert_eq!(
        decode_line(&framed("AGHTC,V,12.3,X,R,N,,,,,,,,T"), &IEC),
        Err(Reject::Malformed)
    );
    assert_eq!(
        decode_line(&framed("AGROR,abc,A,,V,B"), &IEC),
        Err(Reject::Malformed)
    );
}
