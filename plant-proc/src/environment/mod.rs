//! Environmental loads (docs/design/ship-model.md): wind, waves and current, each switchable
//! and seeded. A realised environment is a pure function of time and the ship's
//! pose and velocity, so runs are reproducible bit for bit and restartable.

pub mod current;
pub mod isherwood;
pub mod sea_state;
pub mod waves;
pub mod wind;

use std::path::Path;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::mmg::Forces;
use crate::ship::Ship;
pub use current::Current;
use helm_config::{Bound, ConfigError, Validator};
pub use waves::Waves;
pub use wind::{Wind, WindLoads};

/// The `[environment]` table of a scenario.
#[derive(Debug, Clone, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct EnvironmentConfig {
    /// Seed for every random draw (wave and gust phases, frequency jitter).
    #[serde(default)]
    pub seed: u64,
    /// Sea state as a Beaufort number (0..=12); fills wind speed, H_s and T_p that
    /// are not given explicitly.
    #[serde(default)]
    pub beaufort: Option<u8>,
    /// Gravitational acceleration (m/s^2).
    #[serde(default = "default_gravity")]
    pub gravity_mps2: f64,
    /// Wind; absent = no wind.
    #[serde(default)]
    pub wind: Option<WindConfig>,
    /// Waves; absent = calm water.
    #[serde(default)]
    pub waves: Option<WavesConfig>,
    /// Current; absent = none.
    #[serde(default)]
    pub current: Option<CurrentConfig>,
}

fn default_gravity() -> f64 {
    9.81
}

/// Calm water, as a scenario without an `[environment]` table: the derived
/// default had a gravity of 0, which the plant then refused.
impl Default for EnvironmentConfig {
    fn default() -> Self {
        EnvironmentConfig {
            seed: 0,
            beaufort: None,
            gravity_mps2: default_gravity(),
            wind: None,
            waves: None,
            current: None,
        }
    }
}
fn yes() -> bool {
    true
}

/// Which wind-coefficient model to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum WindModelKind {
    /// Blendermann (1994), tanker coefficients.
    Blendermann,
    /// Isherwood (1972) regression.
    Isherwood,
}

/// Wind description.
#[derive(Debug, Clone, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct WindConfig {
    /// Switch without deleting the table.
    #[serde(default = "yes")]
    pub enabled: bool,
    /// Coefficient model.
    pub model: WindModelKind,
    /// Mean true wind speed at 10 m (m/s); from the Beaufort number if absent.
    #[serde(default)]
    pub speed_mps: Option<f64>,
    /// Direction the wind comes from (deg, clockwise from North).
    pub direction_from_deg: f64,
    /// Add gusts from the Harris spectrum.
    #[serde(default)]
    pub gusts: bool,
    /// Number of gust sinusoids.
    #[serde(default = "default_gust_components")]
    pub gust_components: usize,
    /// Lowest gust frequency (Hz).
    #[serde(default = "default_gust_fmin")]
    pub gust_freq_min_hz: f64,
    /// Highest gust frequency (Hz).
    #[serde(default = "default_gust_fmax")]
    pub gust_freq_max_hz: f64,
    /// Harris spectrum surface drag coefficient kappa.
    #[serde(default = "default_gust_kappa")]
    pub gust_surface_drag_coefficient: f64,
    /// Harris spectrum length scale (m).
    #[serde(default = "default_gust_length")]
    pub gust_length_scale_m: f64,
}

fn default_gust_components() -> usize {
    30
}
fn default_gust_fmin() -> f64 {
    0.0005
}
fn default_gust_fmax() -> f64 {
    0.1
}
fn default_gust_kappa() -> f64 {
    0.0026
}
fn default_gust_length() -> f64 {
    1800.0
}

/// Wave spectrum family.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum SpectrumKind {
    /// JONSWAP with peak enhancement gamma.
    Jonswap,
    /// ITTC / modified Pierson-Moskowitz, modal period = peak period.
    Ittc,
}

/// Wave description.
#[derive(Debug, Clone, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct WavesConfig {
    /// Switch without deleting the table.
    #[serde(default = "yes")]
    pub enabled: bool,
    /// Spectrum family.
    pub spectrum: SpectrumKind,
    /// Significant wave height (m); from the Beaufort number if absent.
    #[serde(default)]
    pub significant_height_m: Option<f64>,
    /// Peak period (s); from the Beaufort number (PM relation) if absent.
    #[serde(default)]
    pub peak_period_s: Option<f64>,
    /// JONSWAP peak enhancement factor.
    #[serde(default = "default_gamma")]
    pub jonswap_gamma: f64,
    /// Direction the waves come from (deg, clockwise from North).
    pub direction_from_deg: f64,
    /// Number of spectral components.
    #[serde(default = "default_components")]
    pub components: usize,
    /// Lowest component frequency (rad/s).
    #[serde(default = "default_wmin")]
    pub omega_min_radps: f64,
    /// Highest component frequency (rad/s).
    #[serde(default = "default_wmax")]
    pub omega_max_radps: f64,
    /// Lower clamp of lambda/L in the drift polynomials (the fits explode outside).
    #[serde(default = "default_lmin")]
    pub lambda_over_l_min: f64,
    /// Upper clamp of lambda/L in the drift polynomials.
    #[serde(default = "default_lmax")]
    pub lambda_over_l_max: f64,
    /// Add the oscillating part per component (SHU-S2R style emulation).
    #[serde(default)]
    pub oscillating: bool,
}

fn default_gamma() -> f64 {
    3.3
}
fn default_components() -> usize {
    50
}
fn default_wmin() -> f64 {
    0.2
}
fn default_wmax() -> f64 {
    2.5
}
fn default_lmin() -> f64 {
    0.2
}
fn default_lmax() -> f64 {
    1.2
}

/// Current description.
#[derive(Debug, Clone, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CurrentConfig {
    /// Switch without deleting the table.
    #[serde(default = "yes")]
    pub enabled: bool,
    /// Speed (m/s).
    pub speed_mps: f64,
    /// Direction the water flows to (deg, clockwise from North).
    pub direction_to_deg: f64,
}

/// A realised environment for one ship.
#[derive(Debug, Clone, Default)]
pub struct Environment {
    /// Wind, if any.
    pub wind: Option<Wind>,
    /// Waves, if any.
    pub waves: Option<Waves>,
    /// Current (zero speed if none).
    pub current: Current,
}

/// Environmental loads at one instant.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EnvironmentLoads {
    /// Wind loads and apparent wind.
    pub wind: WindLoads,
    /// Wave drift loads.
    pub waves: Forces,
}

impl EnvironmentLoads {
    /// Wind plus waves.
    pub fn total(&self) -> Forces {
        self.wind.forces + self.waves
    }
}

impl Environment {
    /// Calm water, no wind, no current.
    pub fn calm() -> Self {
        Environment::default()
    }

    /// Validates `cfg` (errors name `path`) and realises it for `ship`.
    pub fn new(cfg: &EnvironmentConfig, ship: &Ship, path: &Path) -> Result<Self, ConfigError> {
        let v = Validator { path };
        v.range("environment.gravity_mps2", cfg.gravity_mps2, 9.7, 9.9)?;
        let sea = match cfg.beaufort {
            Some(b) => Some(sea_state::beaufort(b, cfg.gravity_mps2).ok_or_else(|| {
                ConfigError::Invalid {
                    path: path.to_path_buf(),
                    key: "environment.beaufort".into(),
                    value: b.to_string(),
                    expected: "a Beaufort number 0..=12".into(),
                }
            })?),
            None => None,
        };
        let missing = |key: &str| ConfigError::Invalid {
            path: path.to_path_buf(),
            key: key.to_string(),
            value: "absent".into(),
            expected: "a value, or environment.beaufort to derive it".into(),
        };
        let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
        let p = &ship.file.principal;
        let wind = match &cfg.wind {
            Some(w) if w.enabled => {
                let speed = w
                    .speed_mps
                    .or(sea.map(|s| s.wind_speed_mps))
                    .ok_or_else(|| missing("environment.wind.speed_mps"))?;
                check_wind(&v, w, speed)?;
                Some(Wind::new(w, speed, &ship.file.windage, p.beam_m, &mut rng))
            }
            _ => None,
        };
        // Beaufort 0 is a sea without waves (H_s 0, no peak period): none to make.
        let glassy = |w: &WavesConfig| {
            w.significant_height_m.is_none() && sea.is_some_and(|s| s.significant_height_m == 0.0)
        };
        let waves = match &cfg.waves {
            Some(w) if w.enabled && !glassy(w) => {
                let hs = w
                    .significant_height_m
                    .or(sea.map(|s| s.significant_height_m))
                    .ok_or_else(|| missing("environment.waves.significant_height_m"))?;
                let tp = w
                    .peak_period_s
                    .or(sea.map(|s| s.peak_period_s))
                    .ok_or_else(|| missing("environment.waves.peak_period_s"))?;
                check_waves(&v, w, hs, tp)?;
                Some(Waves::new(
                    w,
                    hs,
                    tp,
                    p.length_pp_m,
                    p.water_density_kgpm3,
                    cfg.gravity_mps2,
                    &mut rng,
                ))
            }
            _ => None,
        };
        let current = match &cfg.current {
            Some(c) if c.enabled => {
                v.range("environment.current.speed_mps", c.speed_mps, 0.0, 5.0)?;
                v.finite("environment.current.direction_to_deg", c.direction_to_deg)?;
                Current {
                    speed_mps: c.speed_mps,
                    direction_to_rad: c.direction_to_deg.to_radians(),
                }
            }
            _ => Current::default(),
        };
        Ok(Environment {
            wind,
            waves,
            current,
        })
    }

    /// This environment with its wind speed kept at `times_s` (ascending) once
    /// computed, shared by its clones ([`Wind::tabulated`]).
    pub fn with_wind_tabulated(mut self, times_s: Vec<f64>) -> Environment {
        self.wind = self.wind.map(|w| w.tabulated(times_s));
        self
    }

    /// True wind speed at `t_s` (m/s), 0 without wind. Depends on time only, so a
    /// caller can evaluate it once for several loads at the same instant.
    pub fn wind_speed_mps(&self, t_s: f64) -> f64 {
        self.wind.as_ref().map_or(0.0, |w| w.speed_at(t_s))
    }

    /// Wind and wave loads at time `t_s` for pose (x, y, psi) and velocity over
    /// ground in body axes; `wind_speed_mps` must be [`Environment::wind_speed_mps`]
    /// at `t_s`.
    #[allow(clippy::too_many_arguments)]
    pub fn loads(
        &self,
        t_s: f64,
        wind_speed_mps: f64,
        x_m: f64,
        y_m: f64,
        psi_rad: f64,
        u_ground_mps: f64,
        v_ground_mps: f64,
    ) -> EnvironmentLoads {
        EnvironmentLoads {
            wind: self
                .wind
                .as_ref()
                .map(|w| w.loads(wind_speed_mps, psi_rad, u_ground_mps, v_ground_mps))
                .unwrap_or_default(),
            waves: self
                .waves
                .as_ref()
                .map(|w| w.loads(t_s, x_m, y_m, psi_rad))
                .unwrap_or_default(),
        }
    }
}

/// Range checks of an enabled wind table, with its resolved mean speed.
fn check_wind(v: &Validator, w: &WindConfig, speed: f64) -> Result<(), ConfigError> {
    v.range("environment.wind.speed_mps", speed, 0.0, 80.0)?;
    v.finite("environment.wind.direction_from_deg", w.direction_from_deg)?;
    v.range(
        "environment.wind.gust_components",
        w.gust_components as f64,
        0.0,
        1000.0,
    )?;
    v.positive(
        "environment.wind.gust_freq_min_hz",
        w.gust_freq_min_hz,
        10.0,
    )?;
    v.within(
        "environment.wind.gust_freq_max_hz",
        w.gust_freq_max_hz,
        Bound::key("environment.wind.gust_freq_min_hz", w.gust_freq_min_hz),
        Bound::key("10", 10.0),
    )?;
    v.positive(
        "environment.wind.gust_surface_drag_coefficient",
        w.gust_surface_drag_coefficient,
        0.1,
    )?;
    v.positive(
        "environment.wind.gust_length_scale_m",
        w.gust_length_scale_m,
        1e5,
    )?;
    Ok(())
}

/// Range checks of an enabled waves table, with its resolved height and period.
fn check_waves(v: &Validator, w: &WavesConfig, hs: f64, tp: f64) -> Result<(), ConfigError> {
    v.range("environment.waves.significant_height_m", hs, 0.0, 20.0)?;
    v.positive("environment.waves.peak_period_s", tp, 30.0)?;
    v.range("environment.waves.jonswap_gamma", w.jonswap_gamma, 1.0, 7.0)?;
    v.finite("environment.waves.direction_from_deg", w.direction_from_deg)?;
    v.range(
        "environment.waves.components",
        w.components as f64,
        1.0,
        1000.0,
    )?;
    v.positive("environment.waves.omega_min_radps", w.omega_min_radps, 10.0)?;
    v.within(
        "environment.waves.omega_max_radps",
        w.omega_max_radps,
        Bound::key("environment.waves.omega_min_radps", w.omega_min_radps),
        Bound::key("10", 10.0),
    )?;
    v.positive(
        "environment.waves.lambda_over_l_min",
        w.lambda_over_l_min,
        10.0,
    )?;
    v.within(
        "environment.waves.lambda_over_l_max",
        w.lambda_over_l_max,
        Bound::key("environment.waves.lambda_over_l_min", w.lambda_over_l_min),
        Bound::key("10", 10.0),
    )?;
    Ok(())
}
