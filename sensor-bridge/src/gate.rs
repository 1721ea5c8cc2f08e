//! Plausibility gates: a sensor sample is taken only when it is what the ship can
//! physically have done since the last one taken. A fix with a valid checksum can
//! still be false (a receiver's glitch, a replayed or spoofed sentence, a `0,0`
//! fix); one such sample must never steer the ship.
//!
//! Each quantity has its own gate. While it holds a recent accepted value, a new
//! sample is accepted when it lies within what the ship can move in the time since
//! (the limit times the time, plus a noise allowance) and refused otherwise. With
//! no accepted value, or one older than the quantity's stale limit, the gate
//! acquires: `acquire_samples` samples in a row, each consistent with the one
//! before, are needed before the first is taken. So a single false sample is
//! refused while the true stream goes on, and cannot start the stream either; a
//! real jump (the GNSS came back after an outage far from where it was lost) is
//! taken up once the old value is stale and the new one has shown itself
//! consistent. Every refusal is counted and its quantity kept, for the state.

use serde::{Deserialize, Serialize};

/// The limits: the `[bridge.plausibility]` table.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct GateConfig {
    /// Fastest speed over ground the ship can have (m/s).
    pub max_speed_mps: f64,
    /// Largest change of speed over ground per second (m/s^2).
    pub max_acceleration_mps2: f64,
    /// Fastest rate of turn (deg/s): bounds heading and course changes and the ROT.
    pub max_yaw_rate_dps: f64,
    /// Largest change of the rate of turn per second (deg/s^2).
    pub max_yaw_acceleration_dps2: f64,
    /// Position noise allowed on top of the distance the ship can sail (m).
    pub position_allowance_m: f64,
    /// Heading noise allowed on top of the turn the ship can make (deg).
    pub heading_allowance_deg: f64,
    /// Course-over-ground noise allowed on top of the turn (deg).
    pub course_allowance_deg: f64,
    /// Speed noise allowed on top of the acceleration (m/s).
    pub speed_allowance_mps: f64,
    /// Rate-of-turn noise allowed on top of the yaw acceleration (deg/s).
    pub yaw_rate_allowance_dps: f64,
    /// Consistent samples in a row before a quantity is taken after start or after
    /// it went stale (1 takes the first sample).
    pub acquire_samples: u32,
}

impl GateConfig {
    /// Checks every limit against its range.
    pub fn validate(&self, v: &helm_config::Validator) -> Result<(), helm_config::ConfigError> {
        for (key, value, hi) in [
            (
                "bridge.plausibility.max_speed_mps",
                self.max_speed_mps,
                100.0,
            ),
            (
                "bridge.plausibility.max_acceleration_mps2",
                self.max_acceleration_mps2,
                50.0,
            ),
            (
                "bridge.plausibility.max_yaw_rate_dps",
                self.max_yaw_rate_dps,
                360.0,
            ),
            (
                "bridge.plausibility.max_yaw_acceleration_dps2",
                self.max_yaw_acceleration_dps2,
                3600.0,
            ),
            (
                "bridge.plausibility.position_allowance_m",
                self.position_allowance_m,
                10_000.0,
            ),
            (
                "bridge.plausibility.heading_allowance_deg",
                self.heading_allowance_deg,
                180.0,
            ),
            (
                "bridge.plausibility.course_allowance_deg",
                self.course_allowance_deg,
                180.0,
            ),
            (
                "bridge.plausibility.speed_allowance_mps",
                self.speed_allowance_mps,
                100.0,
            ),
            (
                "bridge.plausibility.yaw_rate_allowance_dps",
                self.yaw_rate_allowance_dps,
                360.0,
            ),
        ] {
            v.positive(key, value, hi)?;
        }
        v.positive(
            "bridge.plausibility.acquire_samples",
            f64::from(self.acquire_samples),
            100.0,
        )
    }
}

/// What a gate checks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    /// Latitude and longitude.
    Position,
    /// True heading.
    Heading,
    /// Speed over ground.
    Speed,
    /// Course over ground.
    Course,
    /// Rate of turn.
    RateOfTurn,
}

impl Quantity {
    /// The code carried in [`ipc_types::ShipState::last_sensor_refusal`].
    pub fn code(self) -> u64 {
        match self {
            Quantity::Position => ipc_types::sensor_refusal::POSITION,
            Quantity::Heading => ipc_types::sensor_refusal::HEADING,
            Quantity::Speed => ipc_types::sensor_refusal::SPEED,
            Quantity::Course => ipc_types::sensor_refusal::COURSE,
            Quantity::RateOfTurn => ipc_types::sensor_refusal::RATE_OF_TURN,
        }
    }
}

/// A gate's answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Consistent: take it.
    Accept,
    /// Consistent with the samples before it, but not yet enough of them.
    Acquiring,
    /// Not what the ship can have done: drop it.
    Reject,
}

/// One quantity's gate over values of type `V`.
#[derive(Debug, Clone, Copy)]
pub struct Gate<V: Copy> {
    /// The last accepted value and its time (s).
    accepted: Option<(f64, V)>,
    /// The newest sample of a chain not yet accepted, and the chain's length.
    candidate: Option<(f64, V, u32)>,
}

impl<V: Copy> Default for Gate<V> {
    fn default() -> Self {
        Gate {
            accepted: None,
            candidate: None,
        }
    }
}

/// How far apart two values are, and how far apart they may be after `dt_s`.
pub trait Rule<V> {
    /// Distance between `a` and `b`, in the rule's unit; NaN when either is invalid.
    fn distance(&self, a: V, b: V) -> f64;
    /// The largest distance the ship can cover in `dt_s`.
    fn bound(&self, dt_s: f64) -> f64;
    /// Whether `v` is possible at all, before any comparison.
    fn possible(&self, v: V) -> bool;
}

impl<V: Copy> Gate<V> {
    /// Judges sample `v` at time `t_s`; `stale_s` is the quantity's age limit.
    pub fn judge(
        &mut self,
        t_s: f64,
        v: V,
        stale_s: f64,
        rule: &impl Rule<V>,
        acquire: u32,
    ) -> Verdict {
        if !t_s.is_finite() || !rule.possible(v) {
            return Verdict::Reject;
        }
        let fits = |at: f64, w: V| {
            let dt = (t_s - at).max(0.0);
            rule.distance(w, v) <= rule.bound(dt)
        };
        if let Some((at, w)) = self.accepted.filter(|(at, _)| t_s - at <= stale_s) {
            if fits(at, w) {
                self.accepted = Some((t_s, v));
                self.candidate = None;
                return Verdict::Accept;
            }
            self.chain(t_s, v, &fits);
            return Verdict::Reject;
        }
        let (n, broke) = self.chain(t_s, v, &fits);
        if n >= acquire.max(1) {
            self.accepted = Some((t_s, v));
            self.candidate = None;
            Verdict::Accept
        } else if broke {
            // It does not follow the chain before it: one of the two was false.
            Verdict::Reject
        } else {
            Verdict::Acquiring
        }
    }

    /// Extends the candidate chain with `v`, or starts a new one: its length, and
    /// whether a chain was broken.
    fn chain(&mut self, t_s: f64, v: V, fits: &impl Fn(f64, V) -> bool) -> (u32, bool) {
        let (n, broke) = match self.candidate {
            Some((at, w, n)) if fits(at, w) => (n + 1, false),
            Some(_) => (1, true),
            None => (1, false),
        };
        self.candidate = Some((t_s, v, n));
        (n, broke)
    }
}

/// Positions (lat, lon in degrees): the great-circle distance against the
/// distance sailed at the top speed.
pub struct PositionRule<'a>(pub &'a GateConfig);

impl Rule<(f64, f64)> for PositionRule<'_> {
    fn distance(&self, a: (f64, f64), b: (f64, f64)) -> f64 {
        haversine_m(a, b)
    }
    fn bound(&self, dt_s: f64) -> f64 {
        self.0.max_speed_mps * dt_s + self.0.position_allowance_m
    }
    fn possible(&self, (lat, lon): (f64, f64)) -> bool {
        lat.is_finite() && lon.is_finite() && lat.abs() <= 90.0 && lon.abs() <= 180.0
    }
}

/// Angles in degrees (heading, course): the shorter way round against the turn
/// at the top rate of turn.
pub struct AngleRule {
    /// Degrees per second the angle can change.
    pub rate_dps: f64,
    /// Noise allowance (deg).
    pub allowance_deg: f64,
}

impl Rule<f64> for AngleRule {
    fn distance(&self, a: f64, b: f64) -> f64 {
        ((b - a + 180.0).rem_euclid(360.0) - 180.0).abs()
    }
    fn bound(&self, dt_s: f64) -> f64 {
        (self.rate_dps * dt_s + self.allowance_deg).min(180.0)
    }
    fn possible(&self, v: f64) -> bool {
        v.is_finite()
    }
}

/// Scalars with a limit on their size and on their rate of change (speed, ROT).
pub struct ScalarRule {
    /// Smallest possible value.
    pub min: f64,
    /// Largest possible value.
    pub max: f64,
    /// Change per second it can have.
    pub rate: f64,
    /// Noise allowance.
    pub allowance: f64,
}

impl Rule<f64> for ScalarRule {
    fn distance(&self, a: f64, b: f64) -> f64 {
        (b - a).abs()
    }
    fn bound(&self, dt_s: f64) -> f64 {
        self.rate * dt_s + self.allowance
    }
    fn possible(&self, v: f64) -> bool {
        v.is_finite() && v >= self.min && v <= self.max
    }
}

/// Great-circle distance on a sphere of the WGS-84 mean radius (m); accurate to
/// a few tenths of a percent, which a plausibility bound does not need better.
pub fn haversine_m((lat1, lon1): (f64, f64), (lat2, lon2): (f64, f64)) -> f64 {
    const MEAN_EARTH_RADIUS_M: f64 = 6_371_008.8;
    let (p1, p2) = (lat1.to_radians(), lat2.to_radians());
    let dp = p2 - p1;
    let dl = (lon2 - lon1).to_radians();
    let h = (dp / 2.0).sin().powi(2) + p1.cos() * p2.cos() * (dl / 2.0).sin().powi(2);
    2.0 * MEAN_EARTH_RADIUS_M * h.sqrt().min(1.0).asin()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg() -> GateConfig {
        GateConfig {
            max_speed_mps: 10.0,
            max_acceleration_mps2: 0.5,
            max_yaw_rate_dps: 3.0,
            max_yaw_acceleration_dps2: 1.0,
            position_allowance_m: 30.0,
            heading_allowance_deg: 5.0,
            course_allowance_deg: 20.0,
            speed_allowance_mps: 0.5,
            yaw_rate_allowance_dps: 0.5,
            acquire_samples: 3,
        }
    }

    /// A position `north_m` north of 52 N 5 E.
    fn north(north_m: f64) -> (f64, f64) {
        (52.0 + north_m / 111_200.0, 5.0)
    }

    #[test]
    fn a_false_fix_far_away_is_refused_and_the_track_goes_on() {
        let c = cfg();
        let mut g = Gate::default();
        let r = PositionRule(&c);
        let verdicts: Vec<_> = (0..3)
            .map(|k| g.judge(f64::from(k), north(5.0 * f64::from(k)), 3.0, &r, 3))
            .collect();
        assert_eq!(
            verdicts,
            [Verdict::Acquiring, Verdict::Acquiring, Verdict::Accept]
        );
        // 1,000 km away, then the `-0000.0000` fix at 0 N: both refused.
        assert_eq!(g.judge(3.0, north(1.0e6), 3.0, &r, 3), Verdict::Reject);
        assert_eq!(g.judge(3.5, (0.0, 5.0), 3.0, &r, 3), Verdict::Reject);
        assert_eq!(g.judge(4.0, north(20.0), 3.0, &r, 3), Verdict::Accept);
        assert_eq!(g.judge(4.1, (91.0, 5.0), 3.0, &r, 3), Verdict::Reject);
        assert_eq!(g.judge(4.2, (f64::NAN, 5.0), 3.0, &r, 3), Verdict::Reject);
    }

    #[test]
    fn one_false_first_fix_cannot_start_the_track() {
        let c = cfg();
        let mut g = Gate::default();
        let r = PositionRule(&c);
        assert_eq!(g.judge(0.0, (0.0, 0.0), 3.0, &r, 3), Verdict::Acquiring);
        // The true fixes break its chain and build their own.
        assert_eq!(g.judge(1.0, north(0.0), 3.0, &r, 3), Verdict::Reject);
        assert_eq!(g.judge(2.0, north(5.0), 3.0, &r, 3), Verdict::Acquiring);
        assert_eq!(g.judge(3.0, north(10.0), 3.0, &r, 3), Verdict::Accept);
    }

    #[test]
    fn a_real_jump_is_taken_once_the_old_fix_is_stale_and_the_new_one_consistent() {
        let c = cfg();
        let mut g = Gate::default();
        let r = PositionRule(&c);
        for k in 0..3 {
            g.judge(f64::from(k), north(0.0), 3.0, &r, 3);
        }
        // 2 km in 1 s while the last fix is fresh is refused, and so are the fixes
        // that follow it while the old fix is within its stale limit (3 s)...
        assert_eq!(g.judge(3.0, north(2000.0), 3.0, &r, 3), Verdict::Reject);
        assert_eq!(g.judge(4.0, north(2005.0), 3.0, &r, 3), Verdict::Reject);
        // ...then the last accepted fix (t = 2) is 3.5 s old and the new chain, three
        // consistent fixes long, is taken.
        assert_eq!(g.judge(5.5, north(2010.0), 3.0, &r, 3), Verdict::Accept);
        assert_eq!(g.judge(6.5, north(2015.0), 3.0, &r, 3), Verdict::Accept);
    }

    #[test]
    fn heading_jumps_are_bounded_by_the_rate_of_turn_and_wrap() {
        let c = cfg();
        let rule = AngleRule {
            rate_dps: c.max_yaw_rate_dps,
            allowance_deg: c.heading_allowance_deg,
        };
        let mut g = Gate::default();
        assert_eq!(g.judge(0.0, 359.0, 1.0, &rule, 1), Verdict::Accept);
        assert_eq!(g.judge(0.1, 1.0, 1.0, &rule, 1), Verdict::Accept);
        assert_eq!(g.judge(0.2, 90.0, 1.0, &rule, 1), Verdict::Reject);
        assert_eq!(g.judge(1.2, 4.0, 1.0, &rule, 1), Verdict::Accept);
        assert_eq!(g.judge(1.3, f64::INFINITY, 1.0, &rule, 1), Verdict::Reject);
    }

    #[test]
    fn speed_and_rate_of_turn_have_size_and_change_limits() {
        let c = cfg();
        let speed = ScalarRule {
            min: 0.0,
            max: c.max_speed_mps,
            rate: c.max_acceleration_mps2,
            allowance: c.speed_allowance_mps,
        };
        let mut g = Gate::default();
        assert_eq!(g.judge(0.0, 6.0, 3.0, &speed, 1), Verdict::Accept);
        assert_eq!(g.judge(1.0, 6.9, 3.0, &speed, 1), Verdict::Accept);
        assert_eq!(g.judge(2.0, 9.0, 3.0, &speed, 1), Verdict::Reject);
        assert_eq!(g.judge(2.5, 40.0, 3.0, &speed, 1), Verdict::Reject);
        assert_eq!(g.judge(2.6, -1.0, 3.0, &speed, 1), Verdict::Reject);
    }

    #[test]
    fn haversine_matches_a_known_distance() {
        // One minute of latitude is about one nautical mile (1,852 m).
        let d = haversine_m((52.0, 5.0), (52.0 + 1.0 / 60.0, 5.0));
        assert!((d - 1853.0).abs() < 5.0, "{d}");
    }
}
