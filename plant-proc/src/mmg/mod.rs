//! The MMG standard method at midship (docs/design/ship-model.md): hull, propeller and rudder
//! forces and the coupled equations of motion.

pub mod hull;
pub mod propeller;
pub mod rudder;

use nalgebra::{Matrix2, Vector2};
use serde::{Deserialize, Serialize};

use crate::ship::Ship;
use propeller::PropellerOutput;
use rudder::{RudderInflow, RudderModel, RudderOutput};

/// Surge force, sway force and yaw moment in body axes at midship.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Forces {
    /// Surge force, positive forward (N).
    pub x_n: f64,
    /// Sway force, positive to starboard (N).
    pub y_n: f64,
    /// Yaw moment, positive bow to starboard (N m).
    pub n_nm: f64,
}

impl std::ops::Add for Forces {
    type Output = Forces;
    fn add(self, o: Forces) -> Forces {
        Forces {
            x_n: self.x_n + o.x_n,
            y_n: self.y_n + o.y_n,
            n_nm: self.n_nm + o.n_nm,
        }
    }
}

/// Velocities through the water at midship, body axes.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct BodyVelocity {
    /// Surge (m/s).
    pub u_mps: f64,
    /// Sway at midship, positive to starboard (m/s).
    pub v_mps: f64,
    /// Yaw rate, positive bow to starboard (rad/s).
    pub r_radps: f64,
}

/// Breakdown of the calm-water MMG forces at one instant.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct MmgForces {
    /// Hull forces.
    pub hull: Forces,
    /// Propeller output.
    pub propeller: PropellerOutput,
    /// Rudder output.
    pub rudder: RudderOutput,
}

impl MmgForces {
    /// Sum of hull, propeller and rudder forces.
    pub fn total(&self) -> Forces {
        self.hull
            + Forces {
                x_n: self.propeller.x_n,
                y_n: 0.0,
                n_nm: 0.0,
            }
            + self.rudder.forces
    }
}

/// The ship's force model and mass properties, precomputed from a validated [`Ship`].
#[derive(Debug, Clone)]
pub struct MmgModel {
    ship: Ship,
    rudder: RudderModel,
    half_rho_l_d: f64,
    surge_mass_kg: f64,
    sway_mass_kg: f64,
    xg_m_kg: f64,
    inverse_mass: Matrix2<f64>,
    speed_floor_mps: f64,
}

impl MmgModel {
    /// Builds the model; `speed_floor_mps` is the U -> 0 guard used in the
    /// non-dimensional velocities (docs/design/ship-model.md).
    pub fn new(ship: Ship, speed_floor_mps: f64) -> Self {
        let p = &ship.file.principal;
        let rho = p.water_density_kgpm3;
        let l = p.length_pp_m;
        let m = ship.mass_kg;
        let xg_m_kg = p.x_g_m * m;
        let sway_mass_kg = m + ship.added_mass_y_kg;
        let yaw_inertia = ship.inertia_zg_kgm2 + p.x_g_m * p.x_g_m * m + ship.added_inertia_z_kgm2;
        let mass = Matrix2::new(sway_mass_kg, xg_m_kg, xg_m_kg, yaw_inertia);
        // Positive definite for any validated ship (|x_G| < 0.2 L, k_zz >= 0.1 L), so the
        // inverse exists; fall back to the diagonal only to stay total.
        let inverse_mass = mass
            .try_inverse()
            .unwrap_or_else(|| Matrix2::new(1.0 / sway_mass_kg, 0.0, 0.0, 1.0 / yaw_inertia));
        MmgModel {
            rudder: RudderModel::new(
                &ship.rudder,
                rho,
                l,
                ship.rudder_lift_slope,
                ship.file.propeller.diameter_m,
            ),
            half_rho_l_d: 0.5 * rho * l * p.draft_m,
            surge_mass_kg: m + ship.added_mass_x_kg,
            sway_mass_kg,
            xg_m_kg,
            inverse_mass,
            speed_floor_mps,
            ship,
        }
    }

    /// The ship this model was built from.
    pub fn ship(&self) -> &Ship {
        &self.ship
    }

    /// Calm-water hull, propeller and rudder forces for velocities through the water.
    pub fn forces(&self, vel: &BodyVelocity, rudder_rad: f64, n_rps: f64) -> MmgForces {
        let p = &self.ship.file.principal;
        let l = p.length_pp_m;
        let BodyVelocity {
            u_mps: u,
            v_mps: v,
            r_radps: r,
        } = *vel;
        let speed = (u * u + v * v).sqrt();
        let speed_nd = speed.max(self.speed_floor_mps);
        let drift = (-v).atan2(u);
        let r_nd = r * l / speed_nd;
        let prop_cfg = &self.ship.file.propeller;
        let beta_p = drift - prop_cfg.x_p_over_lpp * r_nd;
        let propeller = propeller::propeller(prop_cfg, p.water_density_kgpm3, u, n_rps, beta_p);
        let hull = hull::hull_forces(
            &self.ship.file.hull,
            self.half_rho_l_d,
            l,
            v,
            r,
            speed,
            self.speed_floor_mps,
        );
        let rudder = self.rudder.forces(
            rudder_rad,
            &RudderInflow {
                speed_mps: speed,
                drift_rad: drift,
                yaw_rate_nd: r_nd,
                propeller_inflow_mps: propeller.inflow_mps,
                thrust_n: propeller.thrust_n,
            },
        );
        MmgForces {
            hull,
            propeller,
            rudder,
        }
    }

    /// Accelerations (u_dot, v_dot, r_dot) from the equations of motion at midship
    /// (docs/design/ship-model.md) for total external forces `f`, solving the coupled sway/yaw pair.
    pub fn accelerations(&self, vel: &BodyVelocity, f: &Forces) -> BodyVelocity {
        let BodyVelocity {
            u_mps: u,
            v_mps: v,
            r_radps: r,
        } = *vel;
        let m = self.ship.mass_kg;
        let u_dot = (f.x_n + self.sway_mass_kg * v * r + self.xg_m_kg * r * r) / self.surge_mass_kg;
        let rhs = Vector2::new(
            f.y_n - (m + self.ship.added_mass_x_kg) * u * r,
            f.n_nm - self.xg_m_kg * u * r,
        );
        let acc = self.inverse_mass * rhs;
        BodyVelocity {
            u_mps: u_dot,
            v_mps: acc[0],
            r_radps: acc[1],
        }
    }

    /// Propeller revolutions (rev/s) that hold `speed_mps` straight ahead in calm water
    /// with zero rudder: the positive root of X_H + X_P = 0 (docs/design/ship-model.md).
    pub fn equilibrium_rps(&self, speed_mps: f64) -> f64 {
        let p = &self.ship.file.principal;
        let pr = &self.ship.file.propeller;
        let rho = p.water_density_kgpm3;
        let d = pr.diameter_m;
        let [k0, k1, k2] = pr.kt_coefficients;
        let u_p = speed_mps * (1.0 - pr.wake_fraction_straight);
        let keep = (1.0 - pr.thrust_deduction) * rho;
        let a = keep * k0 * d.powi(4);
        let b = keep * k1 * u_p * d.powi(3);
        let c = keep * k2 * u_p * u_p * d * d
            - self.ship.file.hull.resistance_r0 * self.half_rho_l_d * speed_mps * speed_mps;
        (-b + (b * b - 4.0 * a * c).max(0.0).sqrt()) / (2.0 * a)
    }

    /// Straight-running calm-water speed (m/s) at propeller revolutions `n_rps`: the
    /// inverse of [`MmgModel::equilibrium_rps`], by bisection (that map is monotonic).
    pub fn equilibrium_speed_mps(&self, n_rps: f64) -> f64 {
        let (mut lo, mut hi) = (0.0_f64, 30.0_f64);
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if self.equilibrium_rps(mid) < n_rps {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }
}
