//! Wind loads (docs/design/ship-model.md): apparent wind, Blendermann (1994) or Isherwood (1972)
//! coefficients, and gusts as a seeded sum of sinusoids drawn from the Harris
//! spectrum (Fossen 2021, ch. 10), so the wind is a pure function of time.

use std::f64::consts::PI;
use std::sync::{Arc, OnceLock};

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::isherwood::IsherwoodShip;
use super::{WindConfig, WindModelKind};
use crate::mmg::Forces;
use crate::ship::WindageConfig;

/// One gust component: amplitude (m/s), angular frequency (rad/s), phase (rad).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Gust {
    amplitude_mps: f64,
    omega_radps: f64,
    phase_rad: f64,
}

/// Wind field and the ship's wind-load model.
#[derive(Debug, Clone)]
pub struct Wind {
    mean_speed_mps: f64,
    direction_from_rad: f64,
    gusts: Vec<Gust>,
    model: WindModelKind,
    windage: WindageConfig,
    isherwood: IsherwoodShip,
    /// The wind speed at the times a plant will ask for it, kept once computed
    /// and shared by every run that sails through this wind.
    table: Option<Arc<GustTable>>,
}

/// Wind speeds at known times, each computed on first use: runs through the
/// same wind (a campaign's controllers on one draw) ask for the same times, and
/// a value kept is the same to the bit as one computed again.
#[derive(Debug)]
struct GustTable {
    /// Ascending.
    times_s: Vec<f64>,
    speeds_mps: Vec<OnceLock<f64>>,
}

/// Apparent wind and the loads it causes.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct WindLoads {
    /// Forces at midship.
    pub forces: Forces,
    /// True wind speed at this instant, gusts included (m/s).
    pub true_speed_mps: f64,
    /// Apparent wind speed (m/s).
    pub apparent_speed_mps: f64,
    /// Apparent wind angle, 0 = head wind, positive from starboard (rad).
    pub apparent_angle_rad: f64,
}

/// Harris spectrum S(f) = 4 kappa L V10 / (2 + (L f / V10)^2)^(5/6) in (m/s)^2/Hz.
pub fn harris_spectrum(f_hz: f64, mean_speed_mps: f64, kappa: f64, length_scale_m: f64) -> f64 {
    let x = length_scale_m * f_hz / mean_speed_mps;
    4.0 * kappa * length_scale_m * mean_speed_mps / (2.0 + x * x).powf(5.0 / 6.0)
}

impl Wind {
    /// Builds the wind for `speed_mps` from `cfg`, drawing gust phases from `rng`.
    pub fn new(
        cfg: &WindConfig,
        speed_mps: f64,
        windage: &WindageConfig,
        beam_m: f64,
        rng: &mut ChaCha8Rng,
    ) -> Self {
        let mut gusts = Vec::new();
        if cfg.gusts && speed_mps > 0.0 && cfg.gust_components > 0 {
            let n = cfg.gust_components;
            let df = (cfg.gust_freq_max_hz - cfg.gust_freq_min_hz) / n as f64;
            for i in 0..n {
                // Jitter inside each bin keeps the sum from repeating with a short period.
                let f = cfg.gust_freq_min_hz + (i as f64 + rng.gen::<f64>()) * df;
                let s = harris_spectrum(
                    f,
                    speed_mps,
                    cfg.gust_surface_drag_coefficient,
                    cfg.gust_length_scale_m,
                );
                gusts.push(Gust {
                    amplitude_mps: (2.0 * s * df).sqrt(),
                    omega_radps: 2.0 * PI * f,
                    phase_rad: rng.gen::<f64>() * 2.0 * PI,
                });
            }
        }
        Wind {
            mean_speed_mps: speed_mps,
            direction_from_rad: cfg.direction_from_deg.to_radians(),
            gusts,
            model: cfg.model,
            windage: windage.clone(),
            isherwood: IsherwoodShip::new(windage, beam_m),
            table: None,
        }
    }

    /// This wind with its speed kept at `times_s` (ascending) once computed;
    /// any other time is computed as before. Without gusts the speed is a
    /// constant and nothing is kept.
    pub fn tabulated(mut self, times_s: Vec<f64>) -> Wind {
        if !self.gusts.is_empty() {
            let speeds_mps = times_s.iter().map(|_| OnceLock::new()).collect();
            self.table = Some(Arc::new(GustTable {
                times_s,
                speeds_mps,
            }));
        }
        self
    }

    /// True wind speed at time `t_s` (m/s), never negative.
    pub fn speed_at(&self, t_s: f64) -> f64 {
        let Some(table) = &self.table else {
            return self.computed_speed_at(t_s);
        };
        // total_cmp is equal for the same bits only: a time one rounding away
        // is not taken for another.
        match table.times_s.binary_search_by(|t| t.total_cmp(&t_s)) {
            Ok(i) => *table.speeds_mps[i].get_or_init(|| self.computed_speed_at(t_s)),
            Err(_) => self.computed_speed_at(t_s),
        }
    }

    fn computed_speed_at(&self, t_s: f64) -> f64 {
        let gust: f64 = self
            .gusts
            .iter()
            .map(|g| g.amplitude_mps * (g.omega_radps * t_s + g.phase_rad).cos())
            .sum();
        (self.mean_speed_mps + gust).max(0.0)
    }

    /// Loads for true wind speed `vw` (from [`Wind::speed_at`]), heading `psi_rad`
    /// and velocity over ground (u, v) in body axes.
    pub fn loads(&self, vw: f64, psi_rad: f64, u_ground_mps: f64, v_ground_mps: f64) -> WindLoads {
        let rel = self.direction_from_rad - psi_rad;
        let u_a = u_ground_mps + vw * rel.cos();
        let v_a = v_ground_mps + vw * rel.sin();
        let va2 = u_a * u_a + v_a * v_a;
        let gamma_a = v_a.atan2(u_a);
        let gamma_rw = -gamma_a;
        let w = &self.windage;
        let (cx, cy, cn) = match self.model {
            WindModelKind::Blendermann => self.blendermann(gamma_rw),
            WindModelKind::Isherwood => self.isherwood.coefficients(gamma_rw),
        };
        let q = 0.5 * w.air_density_kgpm3 * va2;
        WindLoads {
            forces: Forces {
                x_n: q * w.frontal_area_m2 * cx,
                y_n: q * w.lateral_area_m2 * cy,
                n_nm: q * w.lateral_area_m2 * w.length_oa_m * cn,
            },
            true_speed_mps: vw,
            apparent_speed_mps: va2.sqrt(),
            apparent_angle_rad: gamma_a,
        }
    }

    /// Blendermann coefficients for `gamma` (0 = head, positive from port).
    fn blendermann(&self, gamma: f64) -> (f64, f64, f64) {
        let w = &self.windage;
        let c_dl_af = if gamma.abs() <= PI / 2.0 {
            w.blendermann_c_dl_bow
        } else {
            w.blendermann_c_dl_stern
        };
        let c_dl = c_dl_af * w.frontal_area_m2 / w.lateral_area_m2;
        let s2 = (2.0 * gamma).sin();
        let den = 1.0 - 0.5 * w.blendermann_delta * (1.0 - c_dl / w.blendermann_c_dt) * s2 * s2;
        let cx = -c_dl_af * gamma.cos() / den;
        let cy = w.blendermann_c_dt * gamma.sin() / den;
        // |gamma| keeps C_N odd in gamma (docs/design/ship-model.md).
        let cn = (w.lateral_centroid_ahead_of_midship_m / w.length_oa_m
            - 0.18 * (gamma.abs() - PI / 2.0))
            * cy;
        (cx, cy, cn)
    }
}
