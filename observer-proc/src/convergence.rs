//! The convergence experiment of docs/design/controller.md: feed the observer the exact
//! increments of s for a known disturbance and measure how long the estimate takes
//! to settle, as a function of the initial error. Used by the tests and by
//! `supervisor ftdo-convergence`.

use crate::{Ftdo, FtdoConfig, ObserverInput};

/// A known-disturbance experiment.
#[derive(Debug, Clone, Copy)]
pub struct Experiment {
    /// Observer gains (its `initial_estimate` is replaced per run).
    pub config: FtdoConfig,
    /// Control period (s).
    pub dt_s: f64,
    /// Simulated time (s).
    pub horizon_s: f64,
    /// Settled when |Delta_hat - Delta| stays below this (rad/s).
    pub tolerance: f64,
}

/// Result of one run.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Settling {
    /// Initial error Delta(0) - Delta_hat(0) (rad/s).
    pub initial_error: f64,
    /// Time after which the error stays inside the tolerance (s); None if it never
    /// does before the last 10 % of the horizon, or the estimate is not finite.
    pub time_s: Option<f64>,
    /// Largest |error| in the last 10 % of the horizon (rad/s).
    pub final_error: f64,
}

/// The known part A + B delta of the experiment: a slow sine, as in a closed loop.
pub fn known_part(t_s: f64) -> f64 {
    0.01 * (0.05 * t_s).sin()
}

impl Experiment {
    /// Runs from `initial_error` on the disturbance `delta(t)`.
    pub fn settle(&self, delta: impl Fn(f64) -> f64, initial_error: f64) -> Settling {
        let mut config = self.config;
        config.initial_estimate = delta(0.0) - initial_error;
        let mut obs = Ftdo::new(config);
        let dt = self.dt_s;
        let steps = (self.horizon_s / dt).round() as usize;
        let tail_from = 0.9 * self.horizon_s;
        let (mut last_bad, mut final_error, mut finite) = (None, 0.0f64, true);
        for k in 0..=steps {
            let t = k as f64 * dt;
            // Exact increment of s over [t - dt, t] (Simpson: the integrand is smooth).
            let f = |tt: f64| known_part(tt) + delta(tt);
            let ds = if k == 0 {
                0.0
            } else {
                dt / 6.0 * (f(t - dt) + 4.0 * f(t - 0.5 * dt) + f(t))
            };
            let out = obs.step(
                &ObserverInput {
                    s_increment: ds,
                    has_increment: k > 0,
                    a: known_part(t),
                    a_previous: known_part(t - dt),
                    b: 0.0,
                    rudder_applied_rad: 0.0,
                },
                dt,
            );
            let err = (out.delta_hat - delta(t)).abs();
            finite &= err.is_finite();
            // A NaN error counts as not settled.
            if err.is_nan() || err >= self.tolerance {
                last_bad = Some(t);
            }
            if t >= tail_from {
                final_error = final_error.max(err);
            }
        }
        let time_s = match last_bad {
            _ if !finite => None,
            None => Some(0.0),
            Some(t) if t < tail_from => Some(t + dt),
            Some(_) => None,
        };
        Settling {
            initial_error,
            time_s,
            final_error: if finite { final_error } else { f64::INFINITY },
        }
    }
}
