//! The simulated ship's sensors, as a real ship's would talk: GNSS (GGA, RMC, VTG),
//! a gyro (HDT), a rate-of-turn sensor (ROT) and a rudder angle sensor (RSA) as
//! NMEA 0183 sentences at their own rates, with noise, a latency and dropouts.
//! Pure: the `plant-proc nmea-ship` shell sends what this produces, and the
//! bridge's decoders are tested against it.

use ipc_types::ShipState;
use nmea_0183_rs::nmea::sentences::{Gga, Hdt, Rmc, Rot, Rsa, Vtg};
use nmea_0183_rs::NmeaEncodable;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::local_frame::LocalFrame;
use crate::nmea0183::MPS_PER_KNOT;

/// The `[nmea_ship.sensors]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SensorConfig {
    /// Latitude of the local frame's origin (deg).
    pub origin_lat_deg: f64,
    /// Longitude of the local frame's origin (deg).
    pub origin_lon_deg: f64,
    /// UTC date of ship time 0, `YYYY-MM-DD`.
    pub utc_date: String,
    /// UTC time of day of ship time 0 (s since midnight).
    pub utc_start_s: f64,
    /// GGA, RMC and VTG per second (GNSS receivers: 1 to 10 Hz).
    pub position_hz: f64,
    /// HDT per second (gyros: 10 Hz or more).
    pub heading_hz: f64,
    /// ROT per second.
    pub rate_of_turn_hz: f64,
    /// RSA per second.
    pub rudder_hz: f64,
    /// Position noise, one sigma per axis (m).
    pub position_noise_m: f64,
    /// Heading noise, one sigma (deg).
    pub heading_noise_deg: f64,
    /// Rate-of-turn noise, one sigma (deg/s).
    pub rate_of_turn_noise_dps: f64,
    /// Speed-over-ground noise, one sigma (m/s).
    pub speed_noise_mps: f64,
    /// Rudder angle noise, one sigma (deg).
    pub rudder_noise_deg: f64,
    /// Every sentence leaves this long after its measurement (ms).
    pub latency_ms: f64,
    /// Each sentence is lost with this probability.
    pub dropout_probability: f64,
    /// Talker of GGA, RMC and VTG.
    pub gnss_talker: String,
    /// Talker of HDT and ROT.
    pub heading_talker: String,
    /// Talker of RSA.
    pub rudder_talker: String,
    /// Seed of the noise and the dropouts.
    pub seed: u64,
}

impl SensorConfig {
    /// Checks every value against its range; `path` names the file in errors.
    pub fn validate(&self, path: &std::path::Path) -> Result<(), helm_config::ConfigError> {
        let v = helm_config::Validator { path };
        let k = |name: &str| format!("nmea_ship.sensors.{name}");
        v.range(&k("origin_lat_deg"), self.origin_lat_deg, -89.0, 89.0)?;
        v.range(&k("origin_lon_deg"), self.origin_lon_deg, -180.0, 180.0)?;
        v.range(&k("utc_start_s"), self.utc_start_s, 0.0, 86_400.0)?;
        for (name, hz) in [
            ("position_hz", self.position_hz),
            ("heading_hz", self.heading_hz),
            ("rate_of_turn_hz", self.rate_of_turn_hz),
            ("rudder_hz", self.rudder_hz),
        ] {
            v.range(&k(name), hz, 0.0, 100.0)?;
        }
        for (name, sigma) in [
            ("position_noise_m", self.position_noise_m),
            ("heading_noise_deg", self.heading_noise_deg),
            ("rate_of_turn_noise_dps", self.rate_of_turn_noise_dps),
            ("speed_noise_mps", self.speed_noise_mps),
            ("rudder_noise_deg", self.rudder_noise_deg),
        ] {
            v.range(&k(name), sigma, 0.0, 1000.0)?;
        }
        v.range(&k("latency_ms"), self.latency_ms, 0.0, 60_000.0)?;
        v.range(
            &k("dropout_probability"),
            self.dropout_probability,
            0.0,
            0.999,
        )?;
        for (name, t) in [
            ("gnss_talker", &self.gnss_talker),
            ("heading_talker", &self.heading_talker),
            ("rudder_talker", &self.rudder_talker),
        ] {
            if t.len() != 2 || !t.bytes().all(|b| b.is_ascii_uppercase()) {
                return Err(v.expected(&k(name), "two upper-case letters such as GP", t));
            }
        }
        Sensors::new(self.clone())
            .map(|_| ())
            .map_err(|e| v.expected(&k("utc_date"), "YYYY-MM-DD", e))
    }
}

/// One stream of sentences at its own rate.
#[derive(Debug, Clone, Copy)]
struct Stream {
    period_s: f64,
    next_s: f64,
}

impl Stream {
    fn new(hz: f64) -> Stream {
        Stream {
            period_s: if hz > 0.0 { 1.0 / hz } else { f64::INFINITY },
            next_s: 0.0,
        }
    }

    /// Whether a sentence is due at `t_s`; schedules the next.
    fn due(&mut self, t_s: f64) -> bool {
        if t_s + 1e-9 < self.next_s {
            return false;
        }
        // Keep the rate exact: the next is a whole period after this one was due.
        while self.next_s <= t_s + 1e-9 {
            self.next_s += self.period_s;
        }
        true
    }
}

/// The sensors.
#[derive(Debug, Clone)]
pub struct Sensors {
    cfg: SensorConfig,
    frame: LocalFrame,
    rng: ChaCha8Rng,
    streams: [Stream; 4],
    date_ddmmyy: String,
}

/// A sentence and when it leaves (ship s).
pub type Outgoing = (f64, String);

impl Sensors {
    /// Sensors with `cfg`; the date must be `YYYY-MM-DD`.
    pub fn new(cfg: SensorConfig) -> Result<Sensors, String> {
        let d: Vec<&str> = cfg.utc_date.split('-').collect();
        let [y, m, day] = d.as_slice() else {
            return Err(format!("utc_date {:?}: expected YYYY-MM-DD", cfg.utc_date));
        };
        if y.len() != 4 || m.len() != 2 || day.len() != 2 {
            return Err(format!("utc_date {:?}: expected YYYY-MM-DD", cfg.utc_date));
        }
        Ok(Sensors {
            frame: LocalFrame::new(cfg.origin_lat_deg, cfg.origin_lon_deg),
            rng: ChaCha8Rng::seed_from_u64(cfg.seed),
            streams: [
                Stream::new(cfg.position_hz),
                Stream::new(cfg.heading_hz),
                Stream::new(cfg.rate_of_turn_hz),
                Stream::new(cfg.rudder_hz),
            ],
            date_ddmmyy: format!("{day}{m}{}", &y[2..]),
            cfg,
        })
    }

    fn gauss(&mut self, sigma: f64) -> f64 {
        // Box-Muller: two uniforms, one normal; rand's distributions live in
        // rand_distr, a dependency for one line.
        let (u1, u2): (f64, f64) = (self.rng.gen_range(f64::EPSILON..1.0), self.rng.gen());
        sigma * (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }

    /// The sentences measured at ship time `t_s` from the true state `s`, each with
    /// the time it leaves; lost ones are left out.
    pub fn measure(&mut self, t_s: f64, s: &ShipState) -> Vec<Outgoing> {
        let mut out = Vec::new();
        let leave = t_s + self.cfg.latency_ms * 1e-3;
        let due: Vec<bool> = (0..4).map(|i| self.streams[i].due(t_s)).collect();
        if due[0] {
            for line in self.gnss(t_s, s) {
                out.push((leave, line));
            }
        }
        if due[1] {
            let h = (s.heading_rad.to_degrees() + self.gauss(self.cfg.heading_noise_deg))
                .rem_euclid(360.0);
            let hdt = Hdt {
                heading_true: Some(tenth(h) as f32),
            };
            out.push((leave, encode(&hdt, &self.cfg.heading_talker)));
        }
        if due[2] {
            let r = s.r_radps.to_degrees() + self.gauss(self.cfg.rate_of_turn_noise_dps);
            let rot = Rot {
                rate_of_turn: Some(tenth(r * 60.0) as f32),
                valid: Some('A'),
            };
            out.push((leave, encode(&rot, &self.cfg.heading_talker)));
        }
        if due[3] {
            let d = s.rudder_rad.to_degrees() + self.gauss(self.cfg.rudder_noise_deg);
            let rsa = Rsa {
                starboard_angle: Some(tenth(d) as f32),
                starboard_status: Some('A'),
                port_angle: None,
                port_status: Some('V'),
            };
            out.push((leave, encode(&rsa, &self.cfg.rudder_talker)));
        }
        let p = self.cfg.dropout_probability;
        out.retain(|_| p <= 0.0 || self.rng.gen::<f64>() >= p);
        out
    }

    /// GGA, RMC and VTG of one fix.
    fn gnss(&mut self, t_s: f64, s: &ShipState) -> Vec<String> {
        let (n, e) = (
            s.x_m + self.gauss(self.cfg.position_noise_m),
            s.y_m + self.gauss(self.cfg.position_noise_m),
        );
        let (lat, lon) = self.frame.to_lat_lon(n, e);
        let sog =
            (s.u_ground_mps.hypot(s.v_ground_mps) + self.gauss(self.cfg.speed_noise_mps)).max(0.0);
        let cog = (s.heading_rad + s.v_ground_mps.atan2(s.u_ground_mps))
            .to_degrees()
            .rem_euclid(360.0);
        let time = clock(self.cfg.utc_start_s + t_s);
        let (lat_ddmm, ns) = ddmm(lat, 'N', 'S');
        let (lon_ddmm, ew) = ddmm(lon, 'E', 'W');
        let knots = (sog / MPS_PER_KNOT * 100.0).round() / 100.0;
        let gga = Gga {
            time: Some(time.clone()),
            lat: Some(lat_ddmm),
            ns: Some(ns),
            lon: Some(lon_ddmm),
            ew: Some(ew),
            quality: Some(1),
            num_sats: Some(12),
            hdop: Some(0.8),
            altitude: Some(0.0),
            alt_unit: Some('M'),
            geoid_sep: Some(0.0),
            geoid_unit: Some('M'),
            dgps_age: None,
            dgps_station: None,
        };
        let rmc = Rmc {
            time: Some(time),
            status: Some('A'),
            lat: Some(lat_ddmm),
            ns: Some(ns),
            lon: Some(lon_ddmm),
            ew: Some(ew),
            sog: Some(knots as f32),
            cog: Some(tenth(cog) as f32),
            date: Some(self.date_ddmmyy.clone()),
            mag_var: None,
            mag_var_ew: None,
            pos_mode: Some('A'),
            nav_status: None,
        };
        let vtg = Vtg {
            course_true: Some(tenth(cog) as f32),
            course_mag: None,
            speed_kts: Some(knots as f32),
            speed_kmh: Some((sog * 3.6 * 100.0).round() as f32 / 100.0),
            mode: Some('A'),
        };
        let t = &self.cfg.gnss_talker;
        vec![encode(&gga, t), encode(&rmc, t), encode(&vtg, t)]
    }
}

fn tenth(v: f64) -> f64 {
    (v * 10.0).round() / 10.0
}

/// Signed degrees as NMEA `ddmm.mmmmm` and the hemisphere letter.
pub(crate) fn ddmm(deg: f64, positive: char, negative: char) -> (f64, char) {
    let a = deg.abs();
    let d = a.trunc();
    // 1e-5 minute is 2 cm: finer than any GNSS, short enough for 82 characters.
    let v = ((d * 100.0 + (a - d) * 60.0) * 1e5).round() / 1e5;
    (v, if deg < 0.0 { negative } else { positive })
}

/// `hhmmss.ss` of a time of day.
fn clock(t: f64) -> String {
    let t = t.rem_euclid(86_400.0);
    let h = (t / 3600.0).floor();
    let m = ((t - h * 3600.0) / 60.0).floor();
    let s = t - h * 3600.0 - m * 60.0;
    format!("{h:02}{m:02}{s:05.2}")
}

fn encode(s: &impl NmeaEncodable, talker: &str) -> String {
    // Talkers are checked by the configuration and every field is a finite
    // number or a letter: encoding cannot fail.
    s.to_sentence(talker).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nmea0183::{decode_line, Decoding};
    use crate::Decoded;

    fn cfg() -> SensorConfig {
        toml::from_str(
            r#"origin_lat_deg = 51.9
origin_lon_deg = 3.9
utc_date = "2025-06-01"
utc_start_s = 43200.0
position_hz = 1.0
heading_hz = 10.0
rate_of_turn_hz = 10.0
rudder_hz = 5.0
position_noise_m = 0.0
heading_noise_deg = 0.0
rate_of_turn_noise_dps = 0.0
speed_noise_mps = 0.0
rudder_noise_deg = 0.0
latency_ms = 50.0
dropout_probability = 0.0
gnss_talker = "GP"
heading_talker = "HE"
rudder_talker = "AG"
seed = 1"#,
        )
        .unwrap()
    }

    #[test]
    fn the_bridge_reads_back_what_the_sensors_sent() {
        let mut sensors = Sensors::new(cfg()).unwrap();
        let s = ShipState {
            x_m: 600.0,
            y_m: 500.0,
            heading_rad: 30f64.to_radians(),
            u_ground_mps: 6.0,
            v_ground_mps: 0.3,
            r_radps: 0.1f64.to_radians(),
            rudder_rad: (-5f64).to_radians(),
            ..ShipState::default()
        };
        let out = sensors.measure(0.0, &s);
        assert_eq!(out.len(), 6, "{out:?}");
        let frame = LocalFrame::new(51.9, 3.9);
        for (at, line) in &out {
            assert!((at - 0.05).abs() < 1e-12 && line.len() <= 82, "{line}");
            let Ok(Decoded::Used(f)) = decode_line(line, &Decoding { rudder_sign: 1.0 }) else {
                panic!("{line}")
            };
            if let (Some(a), Some(o)) = (f.lat_deg, f.lon_deg) {
                let (n, e) = frame.to_north_east(a, o);
                assert!(
                    (n - 600.0).abs() < 0.05 && (e - 500.0).abs() < 0.05,
                    "{line}: {n} {e}"
                );
            }
            if let Some(h) = f.heading_true_deg {
                assert!((h - 30.0).abs() < 0.051);
            }
            if let Some(r) = f.rudder_deg {
                assert!((r + 5.0).abs() < 0.051);
            }
        }
        // Ten headings a second, one fix.
        let later: usize = (1..10)
            .map(|k| sensors.measure(k as f64 * 0.1, &s).len())
            .sum();
        assert_eq!(later, 9 * 2 + 4, "HDT and ROT every 0.1 s, RSA every 0.2 s");
    }
}
