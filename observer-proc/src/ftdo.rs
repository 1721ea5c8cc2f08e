//! The FTDO and its discretisation.
//!
//! With z = s - mu and mu_dot = A + B delta_applied + Delta_hat, z_dot = Delta - Delta_hat.
//! ISM manifold q = n z_dot + a z; observation law (signs restored in docs/design/controller.md):
//!   Delta_hat_dot = k1 |q|^alpha0 sat(q/phi) + k2 |q|^beta0 sat(q/phi) + w
//!   w_dot         = k3 |q|^alpha0 sat(q/phi) + k4 |q|^beta0 sat(q/phi) - p w
//! with sat(x) = x / (1 + |x|), phi = vartheta |q|^gamma, and sat(q/phi) = 0 at q = 0.
//!
//! Discretisation (docs/design/controller.md): the control period brings one increment of s.
//! `SubstepsTrapezoidal` spreads it evenly over `substeps` Euler sub-steps and uses
//! the trapezoidal mean of A + B delta_applied over the period; `Euler` takes one
//! step per period with the value at the start of the period (the naive form,
//! kept to show why it is not used).

use serde::{Deserialize, Serialize};

/// How the observer is integrated over one control period.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum Discretisation {
    /// `substeps` Euler sub-steps, trapezoidal A + B delta over the period.
    SubstepsTrapezoidal,
    /// One forward-Euler step per period, A + B delta from the period's start.
    Euler,
}

/// Observer gains (all positive; 0 < gamma < 1, 0 < alpha0 < 1 < beta0).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FtdoConfig {
    /// ISM weight on z_dot.
    pub n: f64,
    /// ISM weight on z (1/s).
    pub a: f64,
    /// Exponent of the boundary width phi = vartheta |q|^gamma.
    pub gamma: f64,
    /// Leak of w (1/s).
    pub p: f64,
    /// Boundary width scale.
    pub vartheta: f64,
    /// Low-power exponent.
    pub alpha0: f64,
    /// High-power exponent.
    pub beta0: f64,
    /// Gains.
    pub k1: f64,
    /// Gains.
    pub k2: f64,
    /// Gains.
    pub k3: f64,
    /// Gains.
    pub k4: f64,
    /// Integration scheme.
    pub discretisation: Discretisation,
    /// Sub-steps per control period (SubstepsTrapezoidal).
    pub substeps: u32,
    /// Delta_hat(0) (rad/s).
    pub initial_estimate: f64,
}

/// The observer's whole state.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, schemars::JsonSchema)]
pub struct FtdoState {
    /// z = s - mu (rad).
    pub z: f64,
    /// Delta_hat (rad/s).
    pub delta_hat: f64,
    /// Super-twisting integral state w.
    pub w: f64,
    /// Rudder applied at the previous update (rad).
    pub rudder_previous_rad: f64,
    /// Whether `rudder_previous_rad` is valid.
    pub has_previous: bool,
    /// Last q.
    pub q: f64,
}

/// What the observer receives each control period.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ObserverInput {
    /// s now minus s one period ago, on one segment (rad).
    pub s_increment: f64,
    /// Whether `s_increment` is valid.
    pub has_increment: bool,
    /// A now (rad/s).
    pub a: f64,
    /// A one period ago, expressed on the current segment (rad/s).
    pub a_previous: f64,
    /// B (1/s).
    pub b: f64,
    /// Rudder angle the plant actually has now (rad).
    pub rudder_applied_rad: f64,
}

/// The estimate after an update.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ObserverOutput {
    /// Delta_hat, for the controller's next step (rad/s).
    pub delta_hat: f64,
    /// q at the end of the update.
    pub q: f64,
    /// z at the end of the update.
    pub z: f64,
    /// w at the end of the update.
    pub w: f64,
}

/// The observer.
#[derive(Debug, Clone, Copy)]
pub struct Ftdo {
    config: FtdoConfig,
    state: FtdoState,
}

impl Ftdo {
    /// A fresh observer at Delta_hat(0).
    pub fn new(config: FtdoConfig) -> Self {
        Ftdo {
            config,
            state: FtdoState {
                delta_hat: config.initial_estimate,
                ..FtdoState::default()
            },
        }
    }

    /// The state (to save).
    pub fn state(&self) -> FtdoState {
        self.state
    }

    /// Restores a saved state.
    pub fn set_state(&mut self, state: FtdoState) {
        self.state = state;
    }
}

/// The two terms |q|^alpha0 sat(q/phi) and |q|^beta0 sat(q/phi); 0 at q = 0.
fn terms(c: &FtdoConfig, q: f64) -> (f64, f64) {
    if q == 0.0 || !q.is_finite() {
        return (0.0, 0.0);
    }
    // |q|^e = exp(e ln|q|): one logarithm for the three powers.
    let ln_q = q.abs().ln();
    // q / phi = sign(q) |q|^(1 - gamma) / vartheta.
    let x = ((1.0 - c.gamma) * ln_q).exp() / c.vartheta;
    let sat = q.signum() * x / (1.0 + x);
    ((c.alpha0 * ln_q).exp() * sat, (c.beta0 * ln_q).exp() * sat)
}

impl Ftdo {
    /// One control period of length `dt_s`.
    pub fn step(&mut self, input: &ObserverInput, dt_s: f64) -> ObserverOutput {
        let known_now = input.a + input.b * input.rudder_applied_rad;
        if input.has_increment && self.state.has_previous && dt_s > 0.0 {
            let c = self.config;
            let known_previous = input.a_previous + input.b * self.state.rudder_previous_rad;
            let (known, substeps) = match c.discretisation {
                Discretisation::SubstepsTrapezoidal => {
                    (0.5 * (known_previous + known_now), c.substeps.max(1))
                }
                Discretisation::Euler => (known_previous, 1),
            };
            // Measured s_dot minus the known part, constant over the period.
            let measured = input.s_increment / dt_s - known;
            let tau = dt_s / f64::from(substeps);
            let st = &mut self.state;
            for _ in 0..substeps {
                let z_dot = measured - st.delta_hat;
                st.z += z_dot * tau;
                let q = c.n * z_dot + c.a * st.z;
                let (lo, hi) = terms(&c, q);
                let dh = c.k1 * lo + c.k2 * hi + st.w;
                let dw = c.k3 * lo + c.k4 * hi - c.p * st.w;
                st.delta_hat += dh * tau;
                st.w += dw * tau;
                st.q = q;
            }
        }
        self.state.rudder_previous_rad = input.rudder_applied_rad;
        self.state.has_previous = true;
        ObserverOutput {
            delta_hat: self.state.delta_hat,
            q: self.state.q,
            z: self.state.z,
            w: self.state.w,
        }
    }
}
