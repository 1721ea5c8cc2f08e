//! Irregular long-crested waves (docs/design/ship-model.md): a JONSWAP or ITTC spectrum cut into N
//! components with seeded phases, mean drift loads from the Daidola-type drift
//! polynomials with lambda/L clamped, and an optional oscillating part.
//!
//! Each component's phase is taken at the ship's position, omega t - k (x cos b + y sin b),
//! so its rate of change is the encounter frequency without integrating anything.

use std::f64::consts::PI;

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::{SpectrumKind, WavesConfig};
use crate::mmg::Forces;

/// JONSWAP spectral density (m^2 s) at `omega` for H_s, peak frequency and gamma
/// (DNV form with the (1 - 0.287 ln gamma) normalisation).
pub fn jonswap(omega: f64, hs_m: f64, omega_p: f64, gamma: f64, g: f64) -> f64 {
    let alpha = 5.0 / 16.0 * hs_m * hs_m * omega_p.powi(4) / (g * g) * (1.0 - 0.287 * gamma.ln());
    let sigma = if omega < omega_p { 0.07 } else { 0.09 };
    let shape = (-(omega - omega_p).powi(2) / (2.0 * sigma * sigma * omega_p * omega_p)).exp();
    alpha * g * g * omega.powi(-5) * (-1.25 * (omega_p / omega).powi(4)).exp() * gamma.powf(shape)
}

/// ITTC (modified Pierson-Moskowitz) spectral density with modal period T_0:
/// A = 487 H_s^2 / T_0^4, B = 1949 / T_0^4.
pub fn ittc(omega: f64, hs_m: f64, modal_period_s: f64) -> f64 {
    let t4 = modal_period_s.powi(4);
    487.0 * hs_m * hs_m / t4 * omega.powi(-5) * (-1949.0 / t4 * omega.powi(-4)).exp()
}

fn c_x(l: f64) -> f64 {
    0.05 - 0.20 * l + 0.75 * l * l - 0.51 * l * l * l
}
fn c_y(l: f64) -> f64 {
    0.46 + 6.83 * l - 15.65 * l * l + 8.44 * l * l * l
}
fn c_n(l: f64) -> f64 {
    -0.11 + 0.68 * l - 0.79 * l * l + 0.21 * l * l * l
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Component {
    amplitude_m: f64,
    omega_radps: f64,
    wavenumber_pm: f64,
    phase_rad: f64,
    /// Oscillating-part amplitudes rho g L a^2 C(lambda/L) (N, N, N m).
    osc: [f64; 3],
}

/// A realised wave field and its drift-load model for one ship.
#[derive(Debug, Clone)]
pub struct Waves {
    components: Vec<Component>,
    propagation_rad: f64,
    /// sin and cos of `propagation_rad`, computed once.
    propagation_sin_cos: (f64, f64),
    /// Sum over components of 0.5 rho g L a^2 C(lambda/L): (X, Y, N).
    mean: [f64; 3],
    oscillating: bool,
}

impl Waves {
    /// Realises the spectrum for a ship of length `length_m` in water of density `rho`.
    pub fn new(
        cfg: &WavesConfig,
        hs_m: f64,
        tp_s: f64,
        length_m: f64,
        rho: f64,
        g: f64,
        rng: &mut ChaCha8Rng,
    ) -> Self {
        let n = cfg.components;
        let dw = (cfg.omega_max_radps - cfg.omega_min_radps) / n as f64;
        let omega_p = 2.0 * PI / tp_s;
        let mut components = Vec::with_capacity(n);
        let mut mean = [0.0; 3];
        for i in 0..n {
            let omega = cfg.omega_min_radps + (i as f64 + rng.gen::<f64>()) * dw;
            let s = match cfg.spectrum {
                SpectrumKind::Jonswap => jonswap(omega, hs_m, omega_p, cfg.jonswap_gamma, g),
                SpectrumKind::Ittc => ittc(omega, hs_m, tp_s),
            };
            let a = (2.0 * s * dw).sqrt();
            let k = omega * omega / g;
            let lambda_over_l =
                (2.0 * PI / k / length_m).clamp(cfg.lambda_over_l_min, cfg.lambda_over_l_max);
            let coef = [
                c_x(lambda_over_l),
                c_y(lambda_over_l),
                c_n(lambda_over_l) * length_m,
            ];
            let base = rho * g * length_m * a * a;
            for (m, c) in mean.iter_mut().zip(coef) {
                *m += 0.5 * base * c;
            }
            components.push(Component {
                amplitude_m: a,
                omega_radps: omega,
                wavenumber_pm: k,
                phase_rad: rng.gen::<f64>() * 2.0 * PI,
                osc: [base * coef[0], base * coef[1], base * coef[2]],
            });
        }
        // Waves given as "coming from"; they propagate the opposite way.
        let propagation_rad = cfg.direction_from_deg.to_radians() + PI;
        Waves {
            components,
            propagation_rad,
            propagation_sin_cos: propagation_rad.sin_cos(),
            mean,
            oscillating: cfg.oscillating,
        }
    }

    /// Sum of a_i^2 / 2, the realised zeroth spectral moment (m^2): H_s^2/16 ideally.
    pub fn realised_m0(&self) -> f64 {
        self.components
            .iter()
            .map(|c| 0.5 * c.amplitude_m * c.amplitude_m)
            .sum()
    }

    fn along_m(&self, x_m: f64, y_m: f64) -> f64 {
        let (sb, cb) = self.propagation_sin_cos;
        x_m * cb + y_m * sb
    }

    fn phase_cos(c: &Component, t_s: f64, along_m: f64) -> f64 {
        (c.omega_radps * t_s - c.wavenumber_pm * along_m + c.phase_rad).cos()
    }

    /// Wave elevation at midship (m), for plots and logs.
    pub fn elevation_m(&self, t_s: f64, x_m: f64, y_m: f64) -> f64 {
        let along = self.along_m(x_m, y_m);
        self.components
            .iter()
            .map(|c| c.amplitude_m * Self::phase_cos(c, t_s, along))
            .sum()
    }

    /// Loads at time `t_s` on a ship at (x, y) with heading `psi_rad`.
    pub fn loads(&self, t_s: f64, x_m: f64, y_m: f64, psi_rad: f64) -> Forces {
        // chi: from the ship's heading to the propagation direction (0 = following sea).
        let (sin_chi, cos_chi) = (self.propagation_rad - psi_rad).sin_cos();
        let mut f = [self.mean[0], self.mean[1], self.mean[2]];
        if self.oscillating {
            let along = self.along_m(x_m, y_m);
            for c in &self.components {
                let cos_phase = Self::phase_cos(c, t_s, along);
                for (fj, osc) in f.iter_mut().zip(c.osc) {
                    *fj += osc * cos_phase;
                }
            }
        }
        Forces {
            x_n: f[0] * cos_chi,
            y_n: f[1] * sin_chi,
            n_nm: f[2] * sin_chi,
        }
    }
}
