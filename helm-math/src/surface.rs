//! The sliding surface and its A, B terms (docs/design/controller.md).
//!
//! s = lambda1 e_y + lambda2 e_psi + lambda3 r, and with the first-order Nomoto
//! design model s_dot = A + B delta + Delta, where
//! A = lambda1 (u e_psi + v) + lambda2 r - lambda3 r / T and B = lambda3 K / T.
//! Units: lambda1 in rad/m, lambda2 dimensionless, lambda3 in s, so s is in rad.

use serde::{Deserialize, Serialize};

use crate::wrap_pi;

/// First-order Nomoto design model T r_dot + r = K delta.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct NomotoModel {
    /// Gain K (1/s).
    pub k_per_s: f64,
    /// Time constant T (s).
    pub t_s: f64,
}

/// The surface coefficients.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SlidingSurface {
    /// Weight of the cross-track error (rad/m).
    pub lambda1_per_m: f64,
    /// Weight of the heading error.
    pub lambda2: f64,
    /// Weight of the yaw rate (s).
    pub lambda3_s: f64,
}

impl SlidingSurface {
    /// s for cross-track error (m), heading error (rad) and yaw rate (rad/s).
    pub fn s(&self, e_y_m: f64, e_psi_rad: f64, r_radps: f64) -> f64 {
        self.lambda1_per_m * e_y_m + self.lambda2 * e_psi_rad + self.lambda3_s * r_radps
    }

    /// s_1 - s_0 between two instants measured on the *same* segment, with the
    /// heading difference wrapped so a +-180 deg crossing adds no spike.
    pub fn increment(
        &self,
        e_y0_m: f64,
        e_psi0_rad: f64,
        r0: f64,
        e_y1_m: f64,
        e_psi1_rad: f64,
        r1: f64,
    ) -> f64 {
        self.lambda1_per_m * (e_y1_m - e_y0_m)
            + self.lambda2 * wrap_pi(e_psi1_rad - e_psi0_rad)
            + self.lambda3_s * (r1 - r0)
    }

    /// A = lambda1 (u e_psi + v) + lambda2 r - lambda3 r / T (rad/s).
    pub fn a_term(
        &self,
        model: &NomotoModel,
        u_mps: f64,
        v_mps: f64,
        e_psi_rad: f64,
        r_radps: f64,
    ) -> f64 {
        self.lambda1_per_m * (u_mps * e_psi_rad + v_mps) + self.lambda2 * r_radps
            - self.lambda3_s * r_radps / model.t_s
    }

    /// B = lambda3 K / T (1/s per rad of rudder).
    pub fn b_term(&self, model: &NomotoModel) -> f64 {
        self.lambda3_s * model.k_per_s / model.t_s
    }

    /// Poles of the cross-track error on s = 0 at speed U (linearised:
    /// lambda3 p^2 + lambda2 p + lambda1 U = 0), as (re, im) pairs.
    pub fn poles(&self, speed_mps: f64) -> [(f64, f64); 2] {
        let (a, b, c) = (self.lambda3_s, self.lambda2, self.lambda1_per_m * speed_mps);
        let disc = b * b - 4.0 * a * c;
        if disc >= 0.0 {
            let r = disc.sqrt();
            [((-b + r) / (2.0 * a), 0.0), ((-b - r) / (2.0 * a), 0.0)]
        } else {
            let im = (-disc).sqrt() / (2.0 * a);
            [(-b / (2.0 * a), im), (-b / (2.0 * a), -im)]
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_gains_poles_match_the_spec_finding() {
        let s = SlidingSurface {
            lambda1_per_m: 0.1,
            lambda2: 1.0,
            lambda3_s: 3.0,
        };
        let [(re, im), _] = s.poles(6.0);
        // docs/design/controller.md: -0.17 +- 0.41j at 6 m/s.
        assert!(
            (re + 0.1667).abs() < 1e-3 && (im.abs() - 0.415).abs() < 1e-3,
            "{re} {im}"
        );
        let flipped = SlidingSurface {
            lambda1_per_m: -0.1,
            ..s
        };
        assert!(
            flipped.poles(6.0).iter().any(|p| p.0 > 0.0),
            "flipping lambda1 must destabilise"
        );
    }

    #[test]
    fn increment_ignores_the_wrap() {
        let s = SlidingSurface {
            lambda1_per_m: 0.0,
            lambda2: 1.0,
            lambda3_s: 0.0,
        };
        let pi = std::f64::consts::PI;
        let d = s.increment(0.0, pi - 0.01, 0.0, 0.0, -pi + 0.01, 0.0);
        assert!((d - 0.02).abs() < 1e-12);
    }
}
