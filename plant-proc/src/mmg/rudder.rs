//! Rudder forces (docs/design/ship-model.md).

use crate::mmg::Forces;
use crate::ship::RudderConfig;

/// Inputs of the rudder model that come from the rest of the ship.
#[derive(Debug, Clone, Copy)]
pub struct RudderInflow {
    /// Total speed U (m/s).
    pub speed_mps: f64,
    /// Hull drift angle beta = atan2(-v, u) (rad).
    pub drift_rad: f64,
    /// Non-dimensional yaw rate r' = r L / U.
    pub yaw_rate_nd: f64,
    /// Propeller inflow u_P = u (1 - w_P) (m/s).
    pub propeller_inflow_mps: f64,
    /// Thrust T (N).
    pub thrust_n: f64,
}

/// Geometry constants of the rudder in use, precomputed once.
#[derive(Debug, Clone)]
pub struct RudderModel {
    cfg: RudderConfig,
    half_rho_area: f64,
    lift_slope: f64,
    eta: f64,
    yaw_lever_m: f64,
    rho_pi_d2: f64,
}

/// Rudder forces and the flow it saw.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RudderOutput {
    /// Forces at midship.
    pub forces: Forces,
    /// Rudder normal force F_N (N).
    pub normal_force_n: f64,
    /// Effective inflow speed U_R (m/s).
    pub inflow_speed_mps: f64,
    /// Effective angle of attack alpha_R (rad).
    pub attack_angle_rad: f64,
}

impl RudderModel {
    /// Precomputes the constants for `cfg` on a ship of length `length_m`.
    pub fn new(
        cfg: &RudderConfig,
        rho: f64,
        length_m: f64,
        lift_slope: f64,
        prop_diameter_m: f64,
    ) -> Self {
        RudderModel {
            cfg: cfg.clone(),
            half_rho_area: 0.5 * rho * cfg.area_m2,
            lift_slope,
            eta: prop_diameter_m / cfg.span_m,
            // x_R and x_H are dimensional here (docs/design/ship-model.md).
            yaw_lever_m: (cfg.x_r_over_lpp + cfg.force_increase_a_h * cfg.x_h_over_lpp) * length_m,
            rho_pi_d2: rho * std::f64::consts::PI * prop_diameter_m * prop_diameter_m,
        }
    }

    /// Forces for the actual rudder angle `rudder_rad` (positive = starboard turn).
    pub fn forces(&self, rudder_rad: f64, f: &RudderInflow) -> RudderOutput {
        let c = &self.cfg;
        let u_p = f.propeller_inflow_mps;
        // 8 K_T n^2 D^2 / pi written with the thrust: no division by J_P.
        let slip_sq = u_p * u_p + 8.0 * f.thrust_n / self.rho_pi_d2;
        let slip = u_p + c.slipstream_kappa * (slip_sq.sqrt() - u_p);
        let u_r =
            c.wake_ratio_epsilon * (self.eta * slip * slip + (1.0 - self.eta) * u_p * u_p).sqrt();
        let beta_r = f.drift_rad - c.l_r_over_lpp * f.yaw_rate_nd;
        let gamma = if beta_r < 0.0 {
            c.gamma_r_beta_neg
        } else {
            c.gamma_r_beta_pos
        };
        let v_r = f.speed_mps * gamma * beta_r;
        let attack = rudder_rad - v_r.atan2(u_r);
        let inflow_sq = u_r * u_r + v_r * v_r;
        let normal = self.half_rho_area * inflow_sq * self.lift_slope * attack.sin();
        let (sin_d, cos_d) = rudder_rad.sin_cos();
        RudderOutput {
            forces: Forces {
                x_n: -(1.0 - c.steering_resistance_deduction) * normal * sin_d,
                y_n: -(1.0 + c.force_increase_a_h) * normal * cos_d,
                n_nm: -self.yaw_lever_m * normal * cos_d,
            },
            normal_force_n: normal,
            inflow_speed_mps: inflow_sq.sqrt(),
            attack_angle_rad: attack,
        }
    }
}
