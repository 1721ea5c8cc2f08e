//! The latest sensor data as a ship state: every field keeps its value, the time it
//! was measured and its source; a state is assembled at any time from what is
//! fresh, and says which fields are not. Nothing is made up: a field past its age
//! limit keeps its last value with its fresh flag cleared.

use ipc_types::state_flags;

use super::config::BridgeConfig;
use super::fix::{Fix, Source};
use super::gate::{AngleRule, Gate, PositionRule, Quantity, ScalarRule, Verdict};
use super::local_frame::LocalFrame;
use super::navfilter::{Estimate, Measurement, NavFilter};

/// The gates of the quantities the controller steers on.
#[derive(Debug, Clone, Copy, Default)]
struct Gates {
    position: Gate<(f64, f64)>,
    heading: Gate<f64>,
    speed: Gate<f64>,
    course: Gate<f64>,
    rate: Gate<f64>,
}

/// A value with when it was measured and where it came from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stamped {
    /// The value.
    pub value: f64,
    /// Bridge time of the measurement (s).
    pub at_s: f64,
    /// Its sentence or PGN.
    pub source: Source,
}

/// Headings kept for the fitted yaw rate; at 10 Hz and a 1 s window, 3x enough.
const HISTORY: usize = 32;

/// The fused sensor data.
#[derive(Debug, Clone)]
pub struct Fusion {
    /// The `[bridge]` table: age limits, smoothing, origin and plausibility.
    cfg: BridgeConfig,
    frame: Option<LocalFrame>,
    lat: Option<Stamped>,
    lon: Option<Stamped>,
    cog: Option<Stamped>,
    sog: Option<Stamped>,
    /// True heading, unwrapped (deg), and whether it came from a true sensor.
    heading: Option<(Stamped, bool)>,
    rot: Option<Stamped>,
    rudder: Option<Stamped>,
    stw: Option<Stamped>,
    rudder_order: Option<Stamped>,
    /// The variation last sent with a position fix (deg).
    gnss_variation_deg: Option<f64>,
    /// (time s, unwrapped heading deg), oldest first, at most [`HISTORY`].
    history: [(f64, f64); HISTORY],
    history_len: usize,
    gates: Gates,
    /// Samples refused as implausible so far.
    refused: u64,
    /// The quantity of the last one ([`Quantity::code`]; 0 if none was).
    last_refused: u64,
    /// The navigation filter, fed only when `[bridge.filter]` is enabled.
    nav: NavFilter,
}

impl Fusion {
    /// No data yet.
    pub fn new(cfg: &BridgeConfig) -> Fusion {
        Fusion {
            cfg: cfg.clone(),
            frame: cfg
                .origin_lat_deg
                .zip(cfg.origin_lon_deg)
                .map(|(a, o)| LocalFrame::new(a, o)),
            lat: None,
            lon: None,
            cog: None,
            sog: None,
            heading: None,
            rot: None,
            rudder: None,
            stw: None,
            rudder_order: None,
            gnss_variation_deg: None,
            history: [(0.0, 0.0); HISTORY],
            history_len: 0,
            gates: Gates::default(),
            refused: 0,
            last_refused: 0,
            nav: NavFilter::new(&cfg.filter),
        }
    }

    /// A measurement for the navigation filter, if it is on.
    fn filter(&mut self, t_s: f64, m: Measurement) {
        if self.cfg.filter.enabled {
            self.nav.update(t_s, m);
        }
    }

    /// The rudder command applied from bridge time `t_s` (rad): the filter's
    /// input while no fresh rudder angle is measured.
    pub fn rudder_command(&mut self, t_s: f64, rudder_rad: f64) {
        let measured = self
            .rudder
            .is_some_and(|r| t_s - r.at_s <= self.cfg.rudder_stale_s);
        if !measured {
            self.nav.set_rudder(rudder_rad);
        }
    }

    /// The navigation filter's measurements refused as outliers and its restarts
    /// so far.
    pub fn filter_counts(&self) -> (u64, u64) {
        (self.nav.refused(), self.nav.restarts())
    }

    /// Samples refused as implausible so far, and the last one's quantity code.
    pub fn refusals(&self) -> (u64, u64) {
        (self.refused, self.last_refused)
    }

    /// Whether the gate takes `verdict`'s sample; a refusal is counted.
    fn taken(&mut self, verdict: Verdict, q: Quantity) -> bool {
        if verdict == Verdict::Reject {
            self.refused += 1;
            self.last_refused = q.code();
        }
        verdict == Verdict::Accept
    }

    /// The local frame, once an origin is known.
    pub fn frame(&self) -> Option<LocalFrame> {
        self.frame
    }

    /// Takes in what `fix` says, measured at bridge time `t_s`: each quantity
    /// only if its gate finds it plausible.
    pub fn apply(&mut self, t_s: f64, fix: &Fix) {
        let stamp = |v: f64| Stamped {
            value: v,
            at_s: t_s,
            source: fix.source,
        };
        let g = self.cfg.plausibility;
        let acquire = g.acquire_samples;
        if let (Some(a), Some(o)) = (fix.lat_deg, fix.lon_deg) {
            let v = self.gates.position.judge(
                t_s,
                (a, o),
                self.cfg.position_stale_s,
                &PositionRule(&g),
                acquire,
            );
            if self.taken(v, Quantity::Position) {
                self.frame.get_or_insert(LocalFrame::new(a, o));
                self.lat = Some(stamp(a));
                self.lon = Some(stamp(o));
                if let Some((n, e)) = self.north_east() {
                    self.filter(t_s, Measurement::Position(n, e));
                }
                if fix.variation_deg.is_some() {
                    self.gnss_variation_deg = fix.variation_deg;
                }
            }
        }
        if let Some(sog) = fix.sog_mps {
            let rule = ScalarRule {
                min: 0.0,
                max: g.max_speed_mps,
                rate: g.max_acceleration_mps2,
                allowance: g.speed_allowance_mps,
            };
            let v = self
                .gates
                .speed
                .judge(t_s, sog, self.cfg.velocity_stale_s, &rule, acquire);
            if self.taken(v, Quantity::Speed) {
                self.sog = Some(stamp(sog));
            }
        }
        if let Some(cog) = fix.cog_deg {
            self.course_update(stamp(cog));
        }
        if let Some(rot) = fix.rot_dps {
            let rule = ScalarRule {
                min: -g.max_yaw_rate_dps,
                max: g.max_yaw_rate_dps,
                rate: g.max_yaw_acceleration_dps2,
                allowance: g.yaw_rate_allowance_dps,
            };
            let v = self
                .gates
                .rate
                .judge(t_s, rot, self.cfg.yaw_rate_stale_s, &rule, acquire);
            if self.taken(v, Quantity::RateOfTurn) {
                self.rot = Some(stamp(rot));
                self.filter(t_s, Measurement::YawRate(rot.to_radians()));
            }
        }
        let set = |slot: &mut Option<Stamped>, v: Option<f64>| {
            if let Some(v) = v.filter(|v| v.is_finite()) {
                *slot = Some(stamp(v));
            }
        };
        set(&mut self.rudder, fix.rudder_deg);
        if let Some(d) = fix.rudder_deg.filter(|d| d.is_finite()) {
            self.nav.set_rudder(d.to_radians());
        }
        set(&mut self.stw, fix.stw_mps);
        set(&mut self.rudder_order, fix.rudder_order_deg);
        if let Some(h) = fix.heading_true_deg {
            self.heading_update(stamp(h), true);
        } else if let Some(m) = fix.heading_magnetic_deg {
            let variation = fix
                .variation_deg
                .or(self.cfg.magnetic_variation_deg)
                .or(self.gnss_variation_deg);
            // A magnetic heading without any variation is not a true heading.
            if let Some(var) = variation {
                self.heading_update(stamp(m + var), false);
            }
        }
    }

    /// A course over ground: gated by the rate of turn while the ship makes way;
    /// below `min_sog_for_cog_mps` the course is noise, taken as it comes (the
    /// drift is zero then) and judged afresh once the ship makes way again.
    fn course_update(&mut self, cog: Stamped) {
        let slow = self
            .sog
            .is_none_or(|s| s.value < self.cfg.min_sog_for_cog_mps);
        if slow {
            self.gates.course = Gate::default();
            if cog.value.is_finite() {
                self.cog = Some(cog);
            }
            return;
        }
        let g = self.cfg.plausibility;
        let rule = AngleRule {
            rate_dps: g.max_yaw_rate_dps,
            allowance_deg: g.course_allowance_deg,
        };
        let v = self.gates.course.judge(
            cog.at_s,
            cog.value,
            self.cfg.velocity_stale_s,
            &rule,
            g.acquire_samples,
        );
        if self.taken(v, Quantity::Course) {
            self.cog = Some(cog);
            if let Some(sog) = self.sog {
                let m = Measurement::Velocity(sog.value, cog.value.to_radians());
                self.filter(cog.at_s, m);
            }
        }
    }

    /// A new heading: a magnetic one is taken only while no true one is fresh.
    fn heading_update(&mut self, h: Stamped, is_true: bool) {
        if let Some((last, last_true)) = self.heading {
            let fresh = h.at_s - last.at_s <= self.cfg.heading_stale_s;
            if last_true && !is_true && fresh {
                return;
            }
        }
        let g = self.cfg.plausibility;
        let rule = AngleRule {
            rate_dps: g.max_yaw_rate_dps,
            allowance_deg: g.heading_allowance_deg,
        };
        let v = self.gates.heading.judge(
            h.at_s,
            h.value,
            self.cfg.heading_stale_s,
            &rule,
            g.acquire_samples,
        );
        if !self.taken(v, Quantity::Heading) {
            return;
        }
        if let Some((last, _)) = self.heading {
            let step = (h.value - last.value + 180.0).rem_euclid(360.0) - 180.0;
            self.heading = Some((
                Stamped {
                    value: last.value + step,
                    ..h
                },
                is_true,
            ));
        } else {
            self.heading = Some((
                Stamped {
                    value: h.value.rem_euclid(360.0),
                    ..h
                },
                is_true,
            ));
        }
        let unwrapped = self.heading.map_or(0.0, |(s, _)| s.value);
        self.filter(h.at_s, Measurement::Heading(unwrapped.to_radians()));
        if self.history_len == HISTORY {
            self.history.copy_within(1.., 0);
            self.history_len -= 1;
        }
        self.history[self.history_len] = (h.at_s, unwrapped);
        self.history_len += 1;
    }

    /// The yaw rate fitted to the headings of the last window (deg/s): the
    /// least-squares slope, once they span at least half the window.
    fn fitted_rate_dps(&self, t_s: f64) -> Option<f64> {
        let w = self.cfg.yaw_rate_window_s;
        let pts = &self.history[..self.history_len];
        let recent: &[(f64, f64)] = {
            let first = pts
                .iter()
                .position(|(at, _)| t_s - at <= w)
                .unwrap_or(pts.len());
            &pts[first..]
        };
        let (first, last) = (recent.first()?, recent.last()?);
        if recent.len() < 3 || last.0 - first.0 < 0.5 * w {
            return None;
        }
        let n = recent.len() as f64;
        let (mt, mh) = recent
            .iter()
            .fold((0.0, 0.0), |(a, b), (t, h)| (a + t / n, b + h / n));
        let (sth, stt) = recent.iter().fold((0.0, 0.0), |(a, b), (t, h)| {
            (a + (t - mt) * (h - mh), b + (t - mt) * (t - mt))
        });
        (stt > 0.0).then_some(sth / stt)
    }

    /// The state at bridge time `t_s`.
    pub fn state(&self, t_s: f64) -> FusedState {
        let c = &self.cfg;
        let fresh = |s: &Option<Stamped>, limit: f64| s.is_some_and(|s| t_s - s.at_s <= limit);
        let heading = self.heading.map(|(s, _)| s);
        let mut flags = state_flags::FROM_SENSORS;
        let mut set = |on: bool, bit: u32| {
            if on {
                flags |= bit;
            }
        };
        let position_fresh = fresh(&self.lat, self.cfg.position_stale_s);
        let heading_fresh = fresh(&heading, c.heading_stale_s);
        set(position_fresh, state_flags::POSITION_FRESH);
        set(heading_fresh, state_flags::HEADING_FRESH);
        let slow = self.sog.is_some_and(|s| s.value < c.min_sog_for_cog_mps);
        let velocity_fresh = fresh(&self.sog, self.cfg.velocity_stale_s)
            && (slow || fresh(&self.cog, self.cfg.velocity_stale_s))
            && heading_fresh;
        set(velocity_fresh, state_flags::VELOCITY_FRESH);
        let (rate, rate_source) = if fresh(&self.rot, self.cfg.yaw_rate_stale_s) {
            (
                self.rot.map(|r| r.value),
                self.rot.map_or(Source::None, |r| r.source),
            )
        } else if let Some(r) = self.fitted_rate_dps(t_s).filter(|_| heading_fresh) {
            set(true, state_flags::YAW_RATE_FROM_HEADING);
            (Some(r), heading.map_or(Source::None, |h| h.source))
        } else {
            (self.rot.map(|r| r.value), Source::None)
        };
        set(rate_source != Source::None, state_flags::YAW_RATE_FRESH);
        set(
            fresh(&self.rudder, c.rudder_stale_s),
            state_flags::RUDDER_FRESH,
        );
        let (u, v) = self.body_velocity(slow);
        let (filter_refused, filter_restarts) = self.filter_counts();
        FusedState {
            t_s,
            lat_deg: self.lat.map(|s| s.value),
            lon_deg: self.lon.map(|s| s.value),
            north_east_m: self.north_east(),
            heading_deg: heading.map(|h| h.value),
            sog_mps: self.sog.map(|s| s.value),
            cog_deg: self.cog.map(|s| s.value),
            rot_dps: rate,
            rudder_deg: self.rudder.map(|s| s.value),
            stw_mps: self.stw.map(|s| s.value),
            u_mps: u,
            v_mps: v,
            rudder_order_deg: self.rudder_order.map(|s| s.value),
            ages_s: Ages {
                position: self.lat.map(|s| t_s - s.at_s),
                heading: heading.map(|s| t_s - s.at_s),
                velocity: self.sog.map(|s| t_s - s.at_s),
                yaw_rate: self.rot.map(|s| t_s - s.at_s),
                rudder: self.rudder.map(|s| t_s - s.at_s),
            },
            heading_source: heading.map_or(Source::None, |h| h.source),
            yaw_rate_source: rate_source,
            flags,
            refused_samples: self.refused,
            last_refused: self.last_refused,
            filtered: if c.filter.enabled {
                self.nav.estimate(t_s)
            } else {
                None
            },
            filter_refused,
            filter_restarts,
        }
    }

    fn north_east(&self) -> Option<(f64, f64)> {
        let (frame, lat, lon) = (self.frame?, self.lat?, self.lon?);
        Some(frame.to_north_east(lat.value, lon.value))
    }

    /// Surge and sway over ground (m/s) from SOG, COG and heading.
    fn body_velocity(&self, slow: bool) -> (Option<f64>, Option<f64>) {
        let (Some(sog), Some((h, _))) = (self.sog, self.heading) else {
            return (None, None);
        };
        if slow {
            return (Some(sog.value), Some(0.0));
        }
        let Some(cog) = self.cog else {
            return (None, None);
        };
        let drift = (cog.value - h.value).to_radians();
        (Some(sog.value * drift.cos()), Some(sog.value * drift.sin()))
    }
}

/// How old each field is (s); `None` when it was never received.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Ages {
    /// Position.
    pub position: Option<f64>,
    /// Heading.
    pub heading: Option<f64>,
    /// Speed over ground.
    pub velocity: Option<f64>,
    /// Rate of turn (a received one; a fitted rate is as old as the heading).
    pub yaw_rate: Option<f64>,
    /// Rudder angle.
    pub rudder: Option<f64>,
}

/// The ship as the sensors say, at one time. `None`: never received.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FusedState {
    /// Bridge time (s).
    pub t_s: f64,
    /// Latitude (deg).
    pub lat_deg: Option<f64>,
    /// Longitude (deg).
    pub lon_deg: Option<f64>,
    /// North and east of the origin (m).
    pub north_east_m: Option<(f64, f64)>,
    /// True heading, continuous (deg).
    pub heading_deg: Option<f64>,
    /// Speed over ground (m/s).
    pub sog_mps: Option<f64>,
    /// Course over ground (deg).
    pub cog_deg: Option<f64>,
    /// Rate of turn (deg/s), received or fitted to the heading.
    pub rot_dps: Option<f64>,
    /// Rudder angle (deg, starboard positive).
    pub rudder_deg: Option<f64>,
    /// Speed through the water (m/s).
    pub stw_mps: Option<f64>,
    /// Surge over ground (m/s).
    pub u_mps: Option<f64>,
    /// Sway over ground (m/s, to starboard).
    pub v_mps: Option<f64>,
    /// A rudder order seen on the bus (deg).
    pub rudder_order_deg: Option<f64>,
    /// Field ages.
    pub ages_s: Ages,
    /// Where the heading came from.
    pub heading_source: Source,
    /// Where the yaw rate came from ([`Source::None`] when stale).
    pub yaw_rate_source: Source,
    /// [`state_flags`]: `FROM_SENSORS` and the fresh bits.
    pub flags: u32,
    /// Samples refused as implausible so far.
    pub refused_samples: u64,
    /// The quantity of the last of them ([`ipc_types::sensor_refusal`]; 0: none).
    pub last_refused: u64,
    /// The navigation filter's estimate, when it is on and has started: what the
    /// loop steers on, the fields above staying as measured.
    pub filtered: Option<Estimate>,
    /// Measurements the filter refused as outliers so far.
    pub filter_refused: u64,
    /// Times the filter started again after too many refusals in a row.
    pub filter_restarts: u64,
}
