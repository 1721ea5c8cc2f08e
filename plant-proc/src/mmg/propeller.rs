//! Propeller thrust and the manoeuvring wake (docs/design/ship-model.md).

use crate::ship::PropellerConfig;

/// Result of the propeller model for one instant.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PropellerOutput {
    /// Surge force X_P = (1 - t_P) T (N).
    pub x_n: f64,
    /// Thrust T (N), never negative.
    pub thrust_n: f64,
    /// Propeller inflow speed u_P = u (1 - w_P) (m/s).
    pub inflow_mps: f64,
    /// Wake fraction w_P in use.
    pub wake_fraction: f64,
    /// True when K_T(J_P) came out negative and thrust was clamped to zero.
    pub kt_clamped: bool,
}

/// Wake fraction w_P for the geometric inflow angle beta_P (rad), exactly as in the
/// standard method: (1 - w_P)/(1 - w_P0) = 1 + [1 - exp(-C_1 |beta_P|)] (C_2 - 1).
pub fn wake_fraction(p: &PropellerConfig, beta_p_rad: f64) -> f64 {
    let c2 = if beta_p_rad > 0.0 {
        p.wake_c2_beta_pos
    } else {
        p.wake_c2_beta_neg
    };
    let ratio = 1.0 + (1.0 - (-p.wake_c1 * beta_p_rad.abs()).exp()) * (c2 - 1.0);
    1.0 - (1.0 - p.wake_fraction_straight) * ratio
}

/// Thrust for surge speed `u_mps`, revolutions `n_rps` and inflow angle `beta_p_rad`.
///
/// Written as T = rho (k0 n^2 D^4 + k1 u_P n D^3 + k2 u_P^2 D^2), which equals
/// rho n^2 D^4 K_T(J_P) without dividing by n (defined at n -> 0).
pub fn propeller(
    p: &PropellerConfig,
    rho: f64,
    u_mps: f64,
    n_rps: f64,
    beta_p_rad: f64,
) -> PropellerOutput {
    let w = wake_fraction(p, beta_p_rad);
    let u_p = u_mps * (1.0 - w);
    let d = p.diameter_m;
    let [k0, k1, k2] = p.kt_coefficients;
    let nd = n_rps * d;
    let raw = rho * d * d * (k0 * nd * nd + k1 * u_p * nd + k2 * u_p * u_p);
    let kt_clamped = raw < 0.0;
    let thrust_n = raw.max(0.0);
    PropellerOutput {
        x_n: (1.0 - p.thrust_deduction) * thrust_n,
        thrust_n,
        inflow_mps: u_p,
        wake_fraction: w,
        kt_clamped,
    }
}
