//! The ship told to other boat software as NMEA 0183: what a chart plotter or a
//! Signal K server reads from an autopilot and its instruments. Position, course
//! and speed over ground (`RMC`, `GGA`, `VTG`), heading (`HDT`), rate of turn
//! (`ROT`), rudder angle (`RSA`), and while the ship is steered along a track its
//! cross-track error and the bearings of the leg (`XTE`, `APB`). Pure: the
//! caller passes the samples and the UTC instant, and sends the lines.
//!
//! Validity is never invented: a position the loop holds without a fresh fix is
//! marked estimated (RMC mode `E`, GGA quality 6), a simulated ship's simulated
//! (mode `S`, quality 8); a heading without a fresh compass is not sent at all
//! (`HDT` has no validity field); `ROT` and `RSA` carry their status.

use ipc_types::{command_flags, state_flags, RudderCommand, ShipState};
use nmea_0183_rs::nmea::sentences::{Apb, Gga, Hdt, Rmc, Rot, Rsa, Vtg, Xte};
use nmea_0183_rs::NmeaEncodable;

use crate::local_frame::LocalFrame;
use crate::nmea0183::MPS_PER_KNOT;
use crate::sensors::ddmm;

/// Metres in a nautical mile, the unit of `XTE` and `APB`.
const METRES_PER_NM: f64 = 1852.0;

/// The leg being steered: from its start to its end waypoint (north, east m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Leg {
    /// Where it starts.
    pub from_m: [f64; 2],
    /// Where it ends: the destination waypoint.
    pub to_m: [f64; 2],
    /// The destination's number on the route (1-based), its `APB` name `WPn`.
    pub to_number: usize,
}

/// How the sentences are made.
#[derive(Debug, Clone)]
pub struct Broadcast {
    frame: LocalFrame,
    talker: String,
    simulated: bool,
    arrival_radius_m: f64,
}

/// One moment of the loop: its newest state and the command answering it.
#[derive(Debug, Clone, Copy)]
pub struct Moment<'a> {
    /// The state.
    pub state: &'a ShipState,
    /// The command, if one has come.
    pub command: Option<&'a RudderCommand>,
    /// The leg the command steers, where it is known.
    pub leg: Option<Leg>,
}

impl Broadcast {
    /// Sentences from `talker` (two letters) in the local frame whose origin
    /// is (`lat0_deg`, `lon0_deg`); `simulated` for a simulated ship; `APB`'s
    /// arrival circle of `arrival_radius_m`.
    pub fn new(
        (lat0_deg, lon0_deg): (f64, f64),
        talker: &str,
        simulated: bool,
        arrival_radius_m: f64,
    ) -> Broadcast {
        Broadcast {
            frame: LocalFrame::new(lat0_deg, lon0_deg),
            talker: talker.to_string(),
            simulated,
            arrival_radius_m,
        }
    }

    /// The sentences of `m` at UTC `utc_unix_s` (seconds since 1970), each
    /// ending in CR LF.
    pub fn sentences(&self, utc_unix_s: f64, m: &Moment) -> Vec<String> {
        let s = m.state;
        let fresh = |f: u32| s.flags & f == f;
        let mut out = self.position(utc_unix_s, s);
        if fresh(state_flags::HEADING_FRESH) {
            let hdt = Hdt {
                heading_true: Some(tenth(s.heading_rad.to_degrees().rem_euclid(360.0))),
            };
            out.push(self.encode(&hdt));
        }
        let rot = Rot {
            rate_of_turn: Some(tenth(s.r_radps.to_degrees() * 60.0)),
            valid: Some(status(fresh(state_flags::YAW_RATE_FRESH))),
        };
        out.push(self.encode(&rot));
        let rsa = Rsa {
            starboard_angle: Some(tenth(s.rudder_rad.to_degrees())),
            starboard_status: Some(status(fresh(state_flags::RUDDER_FRESH))),
            port_angle: None,
            port_status: Some('V'),
        };
        out.push(self.encode(&rsa));
        if let (Some(c), Some(leg)) = (m.command, m.leg) {
            if c.flags & command_flags::NOT_TRACKING == 0 {
                out.extend(self.track(s, c, &leg));
            }
        }
        // A value that is not a number fails its sentence, which is then not
        // sent rather than sent wrong.
        out.retain(|l| !l.is_empty());
        out
    }

    /// RMC, GGA and VTG.
    fn position(&self, utc_unix_s: f64, s: &ShipState) -> Vec<String> {
        let fix = s.flags & state_flags::POSITION_FRESH != 0;
        let (mode, quality) = match (self.simulated, fix) {
            (true, _) => ('S', 8),
            (false, true) => ('A', 1),
            (false, false) => ('E', 6),
        };
        let (lat, lon) = self.frame.to_lat_lon(s.x_m, s.y_m);
        let (lat_ddmm, ns) = ddmm(lat, 'N', 'S');
        let (lon_ddmm, ew) = ddmm(lon, 'E', 'W');
        let sog = s.u_ground_mps.hypot(s.v_ground_mps);
        let cog = (s.heading_rad + s.v_ground_mps.atan2(s.u_ground_mps))
            .to_degrees()
            .rem_euclid(360.0);
        let knots = ((sog / MPS_PER_KNOT * 100.0).round() / 100.0) as f32;
        let (time, date) = utc_fields(utc_unix_s);
        let rmc = Rmc {
            time: Some(time.clone()),
            status: Some(if fix || self.simulated { 'A' } else { 'V' }),
            lat: Some(lat_ddmm),
            ns: Some(ns),
            lon: Some(lon_ddmm),
            ew: Some(ew),
            sog: Some(knots),
            cog: Some(tenth(cog)),
            date: Some(date),
            mag_var: None,
            mag_var_ew: None,
            pos_mode: Some(mode),
            nav_status: None,
        };
        let gga = Gga {
            time: Some(time),
            lat: Some(lat_ddmm),
            ns: Some(ns),
            lon: Some(lon_ddmm),
            ew: Some(ew),
            quality: Some(quality),
            ..Gga::default()
        };
        let vtg = Vtg {
            course_true: Some(tenth(cog)),
            course_mag: None,
            speed_kts: Some(knots),
            speed_kmh: Some(((sog * 3.6 * 100.0).round() / 100.0) as f32),
            mode: Some(mode),
        };
        vec![self.encode(&rmc), self.encode(&gga), self.encode(&vtg)]
    }

    /// XTE and APB of the leg being steered.
    fn track(&self, s: &ShipState, c: &RudderCommand, leg: &Leg) -> [String; 2] {
        let xte_nm = ((c.e_y_m.abs() / METRES_PER_NM * 1000.0).round() / 1000.0) as f32;
        // The error is positive to starboard of the track: steer to port.
        let steer = if c.e_y_m > 0.0 { 'L' } else { 'R' };
        let bearing = |[n0, e0]: [f64; 2], [n1, e1]: [f64; 2]| {
            tenth((e1 - e0).atan2(n1 - n0).to_degrees().rem_euclid(360.0))
        };
        let [n, e] = leg.to_m;
        let along = {
            let [n0, e0] = leg.from_m;
            let (dn, de) = (n - n0, e - e0);
            let len = dn.hypot(de);
            ((s.x_m - n0) * dn + (s.y_m - e0) * de) / len.max(f64::MIN_POSITIVE) - len
        };
        let arrived = (s.x_m - n).hypot(s.y_m - e) <= self.arrival_radius_m;
        let xte = Xte {
            gwarn: Some('A'),
            lccwarn: Some('A'),
            ctrkerr: Some(xte_nm),
            dirs: Some(steer),
            disunit: Some('N'),
            mode: Some('A'),
        };
        let apb = Apb {
            lcgwarn: Some('A'),
            lccwarn: Some('A'),
            ctrkerr: Some(xte_nm),
            dirs: Some(steer),
            ctrkunit: Some('N'),
            aalmcirc: Some(status(arrived)),
            aalmperp: Some(status(along >= 0.0)),
            bear_o2d: Some(bearing(leg.from_m, leg.to_m)),
            bear_o2d_type: Some('T'),
            wpt: Some(format!("WP{}", leg.to_number)),
            bear_dest: Some(bearing([s.x_m, s.y_m], leg.to_m)),
            bear_dest_type: Some('T'),
            // Only helm and heading control set a heading to steer.
            bear_steer: c
                .heading_desired_rad
                .is_finite()
                .then(|| tenth(c.heading_desired_rad.to_degrees().rem_euclid(360.0))),
            bear_steer_type: Some('T'),
            mode: Some('A'),
        };
        [self.encode(&xte), self.encode(&apb)]
    }

    fn encode(&self, s: &impl NmeaEncodable) -> String {
        // The talker is two letters and every field a finite number or a
        // letter: encoding cannot fail.
        s.to_sentence(&self.talker).unwrap_or_default()
    }
}

fn status(valid: bool) -> char {
    if valid {
        'A'
    } else {
        'V'
    }
}

fn tenth(v: f64) -> f32 {
    ((v * 10.0).round() / 10.0) as f32
}

/// `hhmmss.ss` and `ddmmyy` of a UTC instant.
fn utc_fields(utc_unix_s: f64) -> (String, String) {
    let whole = utc_unix_s.floor();
    let at = time::OffsetDateTime::from_unix_timestamp(whole as i64)
        .unwrap_or(time::OffsetDateTime::UNIX_EPOCH);
    let seconds = f64::from(at.second()) + (utc_unix_s - whole);
    (
        format!("{:02}{:02}{seconds:05.2}", at.hour(), at.minute()),
        format!(
            "{:02}{:02}{:02}",
            at.day(),
            u8::from(at.month()),
            at.year().rem_euclid(100)
        ),
    )
}

#[cfg(test)]
#[path = "broadcast_tests.rs"]
mod tests;
