//! A navigation filter: an extended Kalman filter over the ship's position,
//! heading, yaw rate and velocity over ground, fed each sensor at its own rate.
//! Between measurements it predicts with the ship's kinematics and the design
//! model's yaw dynamics (first-order Nomoto, the rudder as input), so its
//! uncertainty grows while a sensor is silent; a measurement too far from the
//! prediction for that uncertainty (a GNSS jump, a heading spike) is refused and
//! counted. The equations, with their signs, are in
//! `docs/design/navigation-filter.md`.
//!
//! State x = [n, e, psi, r, u, v]: north and east (m), heading (rad, unwrapped),
//! yaw rate (rad/s, starboard positive), surge and sway over ground (m/s, body
//! axes). Stack-only (nalgebra's fixed-size matrices): it runs on the loop's
//! thread without allocating.

use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

type V6 = SVector<f64, 6>;
type M6 = SMatrix<f64, 6, 6>;

const N: usize = 0;
const E: usize = 1;
const PSI: usize = 2;
const R: usize = 3;
const U: usize = 4;
const V: usize = 5;

/// The longest Euler step of the prediction (s): a tenth of a second is far
/// inside the yaw dynamics' time constant of any ship.
const MAX_STEP_S: f64 = 0.1;

/// The filter's tuning: each sensor's noise as its datasheet gives it, and what
/// the ship can do between two measurements (`[bridge.filter]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FilterConfig {
    /// Filter the state the loop sees (otherwise the latest measurements as they are).
    pub enabled: bool,
    /// GNSS position noise, one standard deviation per axis (m).
    pub position_noise_m: f64,
    /// Heading sensor noise (deg).
    pub heading_noise_deg: f64,
    /// Rate-of-turn sensor noise (deg/s).
    pub rot_noise_dps: f64,
    /// Speed over ground noise (m/s).
    pub sog_noise_mps: f64,
    /// Course over ground noise at speed (deg).
    pub cog_noise_deg: f64,
    /// How fast the yaw rate can change beyond what the rudder explains: the
    /// spectral density of the yaw acceleration (deg/s^2 per sqrt(Hz)).
    pub yaw_acceleration_noise_dps2: f64,
    /// The same for the velocity over ground (m/s^2 per sqrt(Hz)): a current, a
    /// wave, the engine.
    pub acceleration_noise_mps2: f64,
    /// Nomoto gain of the yaw dynamics (1/s); 0: the yaw rate is a random walk.
    pub nomoto_k_per_s: f64,
    /// Nomoto time constant (s).
    pub nomoto_t_s: f64,
    /// A measurement whose normalised innovation squared is above this is refused
    /// (13.8 is the chi-square 99.9 % point for two degrees of freedom, 99.98 %
    /// for one).
    pub outlier_nis: f64,
    /// After this many refusals in a row the filter starts again from the next
    /// position and heading: it, not every sensor, has gone wrong.
    pub restart_after_refusals: u32,
    /// The yaw rate's uncertainty when the filter starts (deg/s).
    pub initial_yaw_rate_sigma_dps: f64,
    /// The velocity's uncertainty when the filter starts (m/s).
    pub initial_speed_sigma_mps: f64,
    /// Longer than this without any measurement, the filter gives no estimate
    /// (s): the model alone is not a ship's state, and every field is stale by then.
    pub max_prediction_s: f64,
    /// How long before it reaches the bridge each sensor measured (s), from its
    /// datasheet: a measurement is compared with the state that long ago.
    pub latency: SensorLatency,
}

/// Each sensor's latency, measurement to bridge (s).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SensorLatency {
    /// GNSS position.
    pub position_s: f64,
    /// Heading.
    pub heading_s: f64,
    /// Rate of turn.
    pub rate_of_turn_s: f64,
    /// Speed and course over ground.
    pub velocity_s: f64,
}

/// One measurement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Measurement {
    /// North and east in the local frame (m).
    Position(f64, f64),
    /// True heading (rad, any turn).
    Heading(f64),
    /// Rate of turn (rad/s).
    YawRate(f64),
    /// Speed (m/s) and course (rad) over ground.
    Velocity(f64, f64),
}

impl Measurement {
    /// Its sensor's latency in `l` (s).
    fn latency_s(&self, l: &SensorLatency) -> f64 {
        [l.position_s, l.heading_s, l.rate_of_turn_s, l.velocity_s][self.kind()]
    }

    /// Which sensor: 0 position, 1 heading, 2 rate of turn, 3 velocity.
    fn kind(&self) -> usize {
        match self {
            Measurement::Position(..) => 0,
            Measurement::Heading(_) => 1,
            Measurement::YawRate(_) => 2,
            Measurement::Velocity(..) => 3,
        }
    }
}

/// The filtered state and its uncertainty.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// North, east (m).
    pub north_east_m: (f64, f64),
    /// Heading (rad, unwrapped).
    pub heading_rad: f64,
    /// Yaw rate (rad/s).
    pub r_radps: f64,
    /// Surge and sway over ground (m/s).
    pub u_mps: f64,
    /// Sway over ground (m/s).
    pub v_mps: f64,
    /// One standard deviation of position (m, the larger axis), heading (rad)
    /// and yaw rate (rad/s).
    pub sigma: (f64, f64, f64),
}

/// The filter.
#[derive(Debug, Clone)]
pub struct NavFilter {
    cfg: FilterConfig,
    /// None until a position and a heading have come.
    x: Option<V6>,
    p: M6,
    t_s: f64,
    rudder_rad: f64,
    /// Pieces for the first state: position, heading.
    first_position: Option<(f64, f64)>,
    first_heading: Option<f64>,
    refused: u64,
    /// Refusals in a row of each kind of measurement ([`Measurement::kind`]):
    /// a good GNSS must not hide a heading refused for ever.
    refused_in_a_row: [u32; 4],
    /// Times the filter started again after too many refusals in a row.
    restarts: u64,
}

impl NavFilter {
    /// No state yet.
    pub fn new(cfg: &FilterConfig) -> NavFilter {
        NavFilter {
            cfg: *cfg,
            x: None,
            p: M6::zeros(),
            t_s: 0.0,
            rudder_rad: 0.0,
            first_position: None,
            first_heading: None,
            refused: 0,
            refused_in_a_row: [0; 4],
            restarts: 0,
        }
    }

    /// Times the filter started again, taking itself to be wrong after
    /// `restart_after_refusals` refusals in a row.
    pub fn restarts(&self) -> u64 {
        self.restarts
    }

    /// Measurements refused as outliers so far.
    pub fn refused(&self) -> u64 {
        self.refused
    }

    /// The rudder angle from now on (rad): the input of the yaw dynamics.
    pub fn set_rudder(&mut self, rudder_rad: f64) {
        if rudder_rad.is_finite() {
            self.rudder_rad = rudder_rad;
        }
    }

    /// The time derivative of the state.
    fn rate(&self, x: &V6) -> V6 {
        let (s, c) = x[PSI].sin_cos();
        let k = self.cfg.nomoto_k_per_s;
        let r_dot = if k > 0.0 {
            (k * self.rudder_rad - x[R]) / self.cfg.nomoto_t_s
        } else {
            0.0
        };
        V6::new(
            x[U] * c - x[V] * s,
            x[U] * s + x[V] * c,
            x[R],
            r_dot,
            0.0,
            0.0,
        )
    }

    /// The Jacobian of [`NavFilter::rate`].
    fn jacobian(&self, x: &V6) -> M6 {
        let (s, c) = x[PSI].sin_cos();
        let mut a = M6::zeros();
        a[(N, PSI)] = -x[U] * s - x[V] * c;
        a[(N, U)] = c;
        a[(N, V)] = -s;
        a[(E, PSI)] = x[U] * c - x[V] * s;
        a[(E, U)] = s;
        a[(E, V)] = c;
        a[(PSI, R)] = 1.0;
        if self.cfg.nomoto_k_per_s > 0.0 {
            a[(R, R)] = -1.0 / self.cfg.nomoto_t_s;
        }
        a
    }

    /// The state and covariance moved on by `dt` s (Euler steps of at most
    /// [`MAX_STEP_S`]).
    fn propagate(&self, mut x: V6, mut p: M6, dt: f64) -> (V6, M6) {
        let steps = (dt / MAX_STEP_S).ceil().max(1.0);
        let h = dt / steps;
        let qa = self.cfg.yaw_acceleration_noise_dps2.to_radians().powi(2);
        let qv = self.cfg.acceleration_noise_mps2.powi(2);
        let mut q = M6::zeros();
        q[(R, R)] = qa * h;
        q[(U, U)] = qv * h;
        q[(V, V)] = qv * h;
        for _ in 0..steps as u32 {
            let f = M6::identity() + self.jacobian(&x) * h;
            x += self.rate(&x) * h;
            p = f * p * f.transpose() + q;
        }
        (x, p)
    }

    /// Moves the filter to `t_s` (a time before its own is taken as its own).
    fn advance(&mut self, t_s: f64) {
        let Some(x) = self.x.filter(|_| t_s > self.t_s) else {
            return;
        };
        let (x, p) = self.propagate(x, self.p, t_s - self.t_s);
        (self.x, self.p, self.t_s) = (Some(x), p, t_s);
    }

    /// The estimate at `t_s`, predicted from the last measurement; None before
    /// the first position and heading.
    pub fn estimate(&self, t_s: f64) -> Option<Estimate> {
        let dt = (t_s - self.t_s).max(0.0);
        if dt > self.cfg.max_prediction_s {
            return None;
        }
        let (x, p) = self.propagate(self.x?, self.p, dt);
        Some(Estimate {
            north_east_m: (x[N], x[E]),
            heading_rad: x[PSI],
            r_radps: x[R],
            u_mps: x[U],
            v_mps: x[V],
            sigma: (
                p[(N, N)].max(p[(E, E)]).max(0.0).sqrt(),
                p[(PSI, PSI)].max(0.0).sqrt(),
                p[(R, R)].max(0.0).sqrt(),
            ),
        })
    }

    /// Takes one measurement made at `t_s`; false when it was refused as an
    /// outlier.
    pub fn update(&mut self, t_s: f64, m: Measurement) -> bool {
        if self.x.is_none() {
            self.start(t_s, m);
            return true;
        }
        self.advance(t_s);
        let Some(x) = self.x else { return true };
        // The state when the sensor measured, `lag` s ago, to first order:
        // x - lag f(x), whose Jacobian is I - lag A; a measurement of it is
        // h(x_then) with the rows of h times that Jacobian.
        let lag = m.latency_s(&self.cfg.latency);
        let then = x - self.rate(&x) * lag;
        let g = M6::identity() - self.jacobian(&x) * lag;
        let taken = match m {
            Measurement::Position(n, e) => {
                let sd = self.cfg.position_noise_m;
                let h = g.fixed_rows::<2>(N).into_owned();
                let r = SMatrix::<f64, 2, 2>::identity() * sd * sd;
                let y = SVector::<f64, 2>::new(n - then[N], e - then[E]);
                self.correct(y, h, r)
            }
            Measurement::Heading(psi) => {
                // The measured heading taken to the turn the state is on.
                let y = helm_math::wrap_pi(psi - then[PSI]);
                let sd = self.cfg.heading_noise_deg.to_radians();
                self.correct_scalar(y, g.fixed_rows::<1>(PSI).into_owned(), sd * sd)
            }
            Measurement::YawRate(r) => {
                let sd = self.cfg.rot_noise_dps.to_radians();
                self.correct_scalar(r - then[R], g.fixed_rows::<1>(R).into_owned(), sd * sd)
            }
            Measurement::Velocity(sog, cog) => self.velocity((&then, &g), sog, cog),
        };
        let in_a_row = &mut self.refused_in_a_row[m.kind()];
        if taken {
            *in_a_row = 0;
        } else {
            self.refused += 1;
            *in_a_row += 1;
            if *in_a_row >= self.cfg.restart_after_refusals {
                *self = NavFilter {
                    refused: self.refused,
                    restarts: self.restarts + 1,
                    rudder_rad: self.rudder_rad,
                    ..NavFilter::new(&self.cfg)
                };
            }
        }
        taken
    }

    /// Speed and course over ground as north and east velocity: the model's own
    /// (n', e') of the state `then` the sensor measured, and their rows of its
    /// Jacobian through `g`, that state's Jacobian.
    fn velocity(&mut self, (then, g): (&V6, &M6), sog: f64, cog: f64) -> bool {
        let (sc, cc) = cog.sin_cos();
        let z = SVector::<f64, 2>::new(sog * cc, sog * sc);
        let pred = self.rate(then).fixed_rows::<2>(N).into_owned();
        let h = self.jacobian(then).fixed_rows::<2>(N).into_owned() * g;
        // Noise along the course from the speed, across it from the course.
        let along = self.cfg.sog_noise_mps.powi(2);
        let across =
            (sog.max(self.cfg.sog_noise_mps) * self.cfg.cog_noise_deg.to_radians()).powi(2);
        let rot = SMatrix::<f64, 2, 2>::new(cc, -sc, sc, cc);
        let r = rot * SMatrix::<f64, 2, 2>::new(along, 0.0, 0.0, across) * rot.transpose();
        self.correct(z - pred, h, r)
    }

    fn correct_scalar(&mut self, y: f64, h: SMatrix<f64, 1, 6>, r: f64) -> bool {
        self.correct(SVector::<f64, 1>::new(y), h, SMatrix::<f64, 1, 1>::new(r))
    }

    /// The Kalman correction with innovation `y`, unless it is an outlier.
    fn correct<const D: usize>(
        &mut self,
        y: SVector<f64, D>,
        h: SMatrix<f64, D, 6>,
        r: SMatrix<f64, D, D>,
    ) -> bool {
        let Some(x) = self.x else { return false };
        let s = h * self.p * h.transpose() + r;
        let Some(s_inv) = s.try_inverse() else {
            return false;
        };
        let nis = (y.transpose() * s_inv * y)[(0, 0)];
        if !nis.is_finite() || nis > self.cfg.outlier_nis {
            return false;
        }
        let k = self.p * h.transpose() * s_inv;
        // Joseph form: keeps the covariance symmetric and positive.
        let i_kh = M6::identity() - k * h;
        self.p = i_kh * self.p * i_kh.transpose() + k * r * k.transpose();
        self.x = Some(x + k * y);
        true
    }

    /// Collects the first position and heading; the state starts once both are in.
    fn start(&mut self, t_s: f64, m: Measurement) {
        match m {
            Measurement::Position(n, e) => self.first_position = Some((n, e)),
            Measurement::Heading(psi) => self.first_heading = Some(psi),
            _ => return,
        }
        let (Some((n, e)), Some(psi)) = (self.first_position, self.first_heading) else {
            return;
        };
        self.x = Some(V6::new(n, e, psi, 0.0, 0.0, 0.0));
        let c = &self.cfg;
        self.p = M6::from_diagonal(&V6::new(
            c.position_noise_m.powi(2),
            c.position_noise_m.powi(2),
            c.heading_noise_deg.to_radians().powi(2),
            c.initial_yaw_rate_sigma_dps.to_radians().powi(2),
            c.initial_speed_sigma_mps.powi(2),
            c.initial_speed_sigma_mps.powi(2),
        ));
        self.t_s = t_s;
    }
}
