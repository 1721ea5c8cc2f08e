use super::*;
use crate::nmea0183::{decode_line, Decoding};
use crate::Decoded;

fn state(flags: u32) -> ShipState {
    ShipState {
        flags,
        x_m: 1200.0,
        y_m: -300.0,
        heading_rad: 350f64.to_radians(),
        u_ground_mps: 7.0,
        v_ground_mps: -0.2,
        r_radps: (-0.2f64).to_radians(),
        rudder_rad: (-7.5f64).to_radians(),
        ..ShipState::default()
    }
}

fn command(e_y_m: f64, flags: u32) -> RudderCommand {
    RudderCommand {
        flags,
        e_y_m,
        heading_desired_rad: 355f64.to_radians(),
        ..RudderCommand::default()
    }
}

const LEG: Leg = Leg {
    from_m: [0.0, 0.0],
    to_m: [4000.0, 0.0],
    to_number: 2,
};

fn fields(line: &str) -> Vec<String> {
    let body = line.trim_start_matches('$').split('*').next().unwrap();
    body.split(',').map(str::to_string).collect()
}

/// The sentences' types, in order.
fn kinds(lines: &[String]) -> Vec<String> {
    lines
        .iter()
        .map(|l| fields(l)[0][2..].to_string())
        .collect()
}

/// 2024-02-29 23:59:58.25 UTC: a leap day, just before midnight.
const UTC: f64 = 1_709_251_198.25;

#[test]
fn what_the_ship_says_the_bridge_reads_back_to_the_same_ship() {
    let b = Broadcast::new((51.98, 3.70), "AG", false, 200.0);
    let s = state(state_flags::ALL_FRESH);
    let c = command(40.0, 0);
    let lines = b.sentences(
        UTC,
        &Moment {
            state: &s,
            command: Some(&c),
            leg: Some(LEG),
        },
    );
    assert_eq!(
        kinds(&lines),
        ["RMC", "GGA", "VTG", "HDT", "ROT", "RSA", "XTE", "APB"]
    );
    let frame = LocalFrame::new(51.98, 3.70);
    for line in &lines {
        assert!(line.ends_with("\r\n") && line.len() <= 82, "{line:?}");
        if line.contains("XTE") || line.contains("APB") {
            continue;
        }
        let Ok(Decoded::Used(f)) = decode_line(line, &Decoding { rudder_sign: 1.0 }) else {
            panic!("{line}")
        };
        if let (Some(a), Some(o)) = (f.lat_deg, f.lon_deg) {
            let (n, e) = frame.to_north_east(a, o);
            assert!(
                (n - 1200.0).abs() < 0.05 && (e + 300.0).abs() < 0.05,
                "{line}"
            );
        }
        if let Some(h) = f.heading_true_deg {
            assert!((h - 350.0).abs() < 0.051, "{line}");
        }
        if let Some(r) = f.rot_dps {
            assert!((r + 0.2).abs() < 0.002, "{line}");
        }
        if let Some(r) = f.rudder_deg {
            assert!((r + 7.5).abs() < 0.051, "{line}");
        }
        if let Some(v) = f.sog_mps {
            assert!((v - 7.0f64.hypot(0.2)).abs() < 0.01, "{line}");
        }
    }
    let rmc = fields(&lines[0]);
    assert_eq!((rmc[1].as_str(), rmc[9].as_str()), ("235958.25", "290224"));
}

#[test]
fn the_track_is_told_with_the_side_to_steer_and_the_legs_bearings() {
    let b = Broadcast::new((51.98, 3.70), "AG", false, 200.0);
    let s = state(state_flags::ALL_FRESH);
    let at = |e_y_m: f64, s: &ShipState| {
        let c = command(e_y_m, 0);
        let m = Moment {
            state: s,
            command: Some(&c),
            leg: Some(LEG),
        };
        b.sentences(UTC, &m)
    };
    // 40 m to starboard of the track: steer left, 0.022 NM.
    let lines = at(40.0, &s);
    let xte = fields(&lines[6]);
    assert_eq!(&xte[3..6], ["0.022", "L", "N"]);
    let apb = fields(&lines[7]);
    assert_eq!(&apb[3..8], ["0.022", "L", "N", "V", "V"]);
    assert_eq!((apb[8].as_str(), apb[10].as_str()), ("0", "WP2"));
    assert_eq!(apb[13], "355");
    // The destination is 2.8 km ahead and 300 m to port of the ship: 6.1 deg.
    let to_dest: f64 = apb[11].parse().unwrap();
    assert!((to_dest - 6.1).abs() < 0.06, "{to_dest}");
    assert_eq!(fields(&at(-12.0, &s)[6])[4], "R");
    // Within the arrival circle and past the perpendicular at the waypoint.
    let there = ShipState {
        x_m: 4050.0,
        y_m: -100.0,
        ..s
    };
    let apb = fields(&at(5.0, &there)[7]);
    assert_eq!(&apb[6..8], ["A", "A"]);
}

#[test]
fn nothing_is_told_as_more_certain_than_it_is() {
    let b = Broadcast::new((51.98, 3.70), "AG", false, 200.0);
    // No fresh fix or compass: the position estimated, no heading, ROT and RSA void.
    let s = state(0);
    let c = command(40.0, command_flags::NOT_TRACKING);
    let m = Moment {
        state: &s,
        command: Some(&c),
        leg: Some(LEG),
    };
    let lines = b.sentences(UTC, &m);
    assert_eq!(
        kinds(&lines),
        ["RMC", "GGA", "VTG", "ROT", "RSA"],
        "not tracking: no XTE, APB"
    );
    assert_eq!(
        (
            fields(&lines[0])[2].as_str(),
            fields(&lines[0])[12].as_str()
        ),
        ("V", "E")
    );
    assert_eq!(fields(&lines[1])[6], "6");
    assert_eq!(fields(&lines[3])[2], "V");
    assert_eq!(fields(&lines[4])[2], "V");
    // A simulated ship says so.
    let sim = Broadcast::new((51.98, 3.70), "AG", true, 200.0);
    let s = state(state_flags::ALL_FRESH);
    let lines = sim.sentences(
        UTC,
        &Moment {
            state: &s,
            command: None,
            leg: None,
        },
    );
    assert_eq!(fields(&lines[0])[12], "S");
    assert_eq!(fields(&lines[1])[6], "8");
}

#[test]
fn a_controller_without_a_heading_to_steer_leaves_the_field_empty_and_a_number_that_is_none_is_not_sent(
) {
    let b = Broadcast::new((51.98, 3.70), "AG", false, 200.0);
    let s = state(state_flags::ALL_FRESH);
    let c = RudderCommand {
        heading_desired_rad: f64::NAN,
        ..command(40.0, 0)
    };
    let m = Moment {
        state: &s,
        command: Some(&c),
        leg: Some(LEG),
    };
    let lines = b.sentences(UTC, &m);
    let apb = fields(lines.iter().find(|l| l.contains("APB")).unwrap());
    assert_eq!((apb[13].as_str(), apb[14].as_str()), ("", "T"));
    let lost = ShipState {
        r_radps: f64::NAN,
        ..s
    };
    let lines = b.sentences(UTC, &Moment { state: &lost, ..m });
    assert!(
        lines.iter().all(|l| !l.contains("ROT") && !l.is_empty()),
        "{lines:?}"
    );
    assert_eq!(lines.len(), 7);
}
