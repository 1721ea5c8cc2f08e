//! The sliding surface with a choice of guidance law (issue 11): the paper's
//! cross-track surface, or the same surface on a line-of-sight heading error, so
//! the paper's controllers can be compared with helm's guidance and without it.
//!
//! - `cross-track` (the paper): s = l1 e_y + l2 e_psi + l3 r (see [`SlidingSurface`]).
//! - `los`: the heading to steer is the line of sight to a point `Delta` ahead on
//!   the leg, psi_d = phi - atan(e_y / Delta), and s = l2 wrap(psi - psi_d) + l3 r
//!   = l2 wrap(e_psi + atan(e_y / Delta)) + l3 r. Near the path atan(e_y / Delta)
//!   ~ e_y / Delta: the cross-track surface with l1 = l2 / Delta, and the same
//!   poles; far from it the term saturates at l2 pi/2 instead of growing without
//!   bound. l1 is not used.
//! - `ilos` (Borhaug, Pavlov & Pettersen 2008): e_y + sigma y_int in place of e_y,
//!   with y_int' = U Delta e_y / ((e_y + sigma y_int)^2 + Delta^2): the integral
//!   takes up a steady drift (current, wind) that leaves the others off the path.
//!
//! A and B keep their meaning, s_dot = A + B delta + Delta under the Nomoto design
//! model T r' + r = K delta: for the LOS laws, with chi = atan(e / Delta),
//! A = l2 (r + chi') - l3 r / T and chi' = Delta e' / (Delta^2 + e^2), where
//! e' = u sin e_psi + v cos e_psi (+ sigma y_int'), and B = l3 K / T as before.

use serde::{Deserialize, Serialize};

use crate::{wrap_pi, NomotoModel, SlidingSurface};

/// How the surface's heading error is formed.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "law", rename_all = "kebab-case", deny_unknown_fields)]
pub enum GuidanceLaw {
    /// The paper's: the cross-track error weighted by lambda1.
    #[default]
    CrossTrack,
    /// Line of sight `lookahead_m` ahead on the leg.
    Los {
        /// Lookahead Delta (m).
        lookahead_m: f64,
    },
    /// Integral line of sight.
    Ilos {
        /// Lookahead Delta (m).
        lookahead_m: f64,
        /// Integral gain sigma (dimensionless).
        integral_gain: f64,
        /// Bound of |sigma y_int| (m), and the |e_y| within which it integrates.
        integral_limit_m: f64,
    },
}

/// The surface with its guidance law.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct GuidedSurface {
    /// The gains lambda1..3.
    pub surface: SlidingSurface,
    /// The guidance law.
    #[serde(default)]
    pub law: GuidanceLaw,
}

/// The lookahead and integral gain of a LOS law, `None` for the cross-track one.
fn los_of(law: GuidanceLaw) -> Option<(f64, f64)> {
    match law {
        GuidanceLaw::CrossTrack => None,
        GuidanceLaw::Los { lookahead_m } => Some((lookahead_m, 0.0)),
        GuidanceLaw::Ilos {
            lookahead_m,
            integral_gain,
            ..
        } => Some((lookahead_m, integral_gain)),
    }
}

impl GuidedSurface {
    /// The paper's surface, unchanged.
    pub fn cross_track(surface: SlidingSurface) -> Self {
        GuidedSurface {
            surface,
            law: GuidanceLaw::CrossTrack,
        }
    }

    /// The heading error the surface uses (rad): e_psi, or the LOS one.
    pub fn heading_error(&self, e_y_m: f64, e_psi_rad: f64, y_int_m: f64) -> f64 {
        match los_of(self.law) {
            None => e_psi_rad,
            Some((delta, sigma)) => wrap_pi(e_psi_rad + ((e_y_m + sigma * y_int_m) / delta).atan()),
        }
    }

    /// s (rad).
    pub fn s(&self, e_y_m: f64, e_psi_rad: f64, r_radps: f64, y_int_m: f64) -> f64 {
        let g = &self.surface;
        match self.law {
            GuidanceLaw::CrossTrack => g.s(e_y_m, e_psi_rad, r_radps),
            _ => g.lambda2 * self.heading_error(e_y_m, e_psi_rad, y_int_m) + g.lambda3_s * r_radps,
        }
    }

    /// y_int' (m/s) of the ILOS law at over-ground speeds u, v; 0 for the others.
    pub fn integral_rate(&self, u_mps: f64, v_mps: f64, e_y_m: f64, y_int_m: f64) -> f64 {
        match self.law {
            GuidanceLaw::Ilos {
                lookahead_m,
                integral_gain,
                ..
            } => {
                let e = e_y_m + integral_gain * y_int_m;
                u_mps.hypot(v_mps) * lookahead_m * e_y_m / (e * e + lookahead_m * lookahead_m)
            }
            _ => 0.0,
        }
    }

    /// chi' (rad/s) for a cross-track rate `e_y_dot` (LOS laws only).
    fn chi_rate(&self, e_y_m: f64, e_y_dot: f64, y_int_m: f64, y_int_dot: f64) -> f64 {
        match los_of(self.law) {
            None => 0.0,
            Some((delta, sigma)) => {
                let e = e_y_m + sigma * y_int_m;
                delta * (e_y_dot + sigma * y_int_dot) / (delta * delta + e * e)
            }
        }
    }

    /// A (rad/s) from the measured over-ground velocities.
    pub fn a_term(
        &self,
        model: &NomotoModel,
        (u_mps, v_mps): (f64, f64),
        (e_y_m, e_psi_rad): (f64, f64),
        r_radps: f64,
        y_int_m: f64,
    ) -> f64 {
        let g = &self.surface;
        match self.law {
            GuidanceLaw::CrossTrack => g.a_term(model, u_mps, v_mps, e_psi_rad, r_radps),
            _ => {
                let e_y_dot = u_mps * e_psi_rad.sin() + v_mps * e_psi_rad.cos();
                let y_dot = self.integral_rate(u_mps, v_mps, e_y_m, y_int_m);
                let chi_dot = self.chi_rate(e_y_m, e_y_dot, y_int_m, y_dot);
                g.lambda2 * (r_radps + chi_dot) - g.lambda3_s * r_radps / model.t_s
            }
        }
    }

    /// B (1/s per rad of rudder): the law does not change it.
    pub fn b_term(&self, model: &NomotoModel) -> f64 {
        self.surface.b_term(model)
    }

    /// s_1 - s_0 between two instants on the same segment, (e_y, e_psi, r, y_int)
    /// each, the heading difference wrapped.
    pub fn increment(&self, before: [f64; 4], after: [f64; 4]) -> f64 {
        let g = &self.surface;
        let [y0, p0, r0, i0] = before;
        let [y1, p1, r1, i1] = after;
        match self.law {
            GuidanceLaw::CrossTrack => g.increment(y0, p0, r0, y1, p1, r1),
            _ => {
                g.lambda2 * wrap_pi(self.heading_error(y1, p1, i1) - self.heading_error(y0, p0, i0))
                    + g.lambda3_s * (r1 - r0)
            }
        }
    }

    /// The true s_dot from the plant's own derivatives: e_y' = `e_y_dot`, the yaw
    /// acceleration `r_dot`; over-ground speeds for the integral's rate.
    pub fn s_dot(
        &self,
        (e_y_m, e_y_dot): (f64, f64),
        (r_radps, r_dot): (f64, f64),
        (u_mps, v_mps): (f64, f64),
        y_int_m: f64,
    ) -> f64 {
        let g = &self.surface;
        match self.law {
            GuidanceLaw::CrossTrack => {
                g.lambda1_per_m * e_y_dot + g.lambda2 * r_radps + g.lambda3_s * r_dot
            }
            _ => {
                let y_dot = self.integral_rate(u_mps, v_mps, e_y_m, y_int_m);
                g.lambda2 * (r_radps + self.chi_rate(e_y_m, e_y_dot, y_int_m, y_dot))
                    + g.lambda3_s * r_dot
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SURFACE: SlidingSurface = SlidingSurface {
        lambda1_per_m: 1.031e-3,
        lambda2: 1.0,
        lambda3_s: 47.7,
    };
    const MODEL: NomotoModel = NomotoModel {
        k_per_s: 0.0192,
        t_s: 81.1,
    };

    fn los(lookahead_m: f64) -> GuidedSurface {
        GuidedSurface {
            surface: SURFACE,
            law: GuidanceLaw::Los { lookahead_m },
        }
    }

    #[test]
    fn near_the_path_los_is_the_cross_track_surface_with_l1_l2_over_delta() {
        let g = los(SURFACE.lambda2 / SURFACE.lambda1_per_m);
        let x = GuidedSurface::cross_track(SURFACE);
        let (e_y, e_psi, r) = (2.0, 0.001, 1e-4);
        let (a, b) = (g.s(e_y, e_psi, r, 0.0), x.s(e_y, e_psi, r, 0.0));
        assert!((a - b).abs() < 1e-8 * b.abs().max(1.0), "{a} {b}");
        let (a, b) = (
            g.a_term(&MODEL, (7.0, 0.1), (e_y, e_psi), r, 0.0),
            x.a_term(&MODEL, (7.0, 0.1), (e_y, e_psi), r, 0.0),
        );
        // First order only: the LOS A is exact in e_psi (sin, cos), the paper linear.
        assert!((a - b).abs() < 1e-4 * b.abs(), "{a} {b}");
        // Far off, the LOS term is bounded by l2 pi/2; the cross-track one is not.
        assert!(g.s(1e5, 0.0, 0.0, 0.0) < SURFACE.lambda2 * std::f64::consts::FRAC_PI_2);
        assert!(x.s(1e5, 0.0, 0.0, 0.0) > 100.0);
    }

    #[test]
    fn a_is_the_rate_of_s_along_a_nomoto_motion_without_rudder() {
        // Straight motion at a heading error, no rudder: s_dot = A exactly, so a
        // finite difference of s along the motion must give A.
        for law in [
            GuidanceLaw::Los { lookahead_m: 700.0 },
            GuidanceLaw::Ilos {
                lookahead_m: 700.0,
                integral_gain: 0.25,
                integral_limit_m: 100.0,
            },
        ] {
            let g = GuidedSurface {
                surface: SURFACE,
                law,
            };
            let (u, v, e_psi, r) = (7.0, 0.3, 0.05, 0.0);
            let (mut e_y, mut y_int) = (40.0, 10.0);
            let dt = 1e-3;
            let s0 = g.s(e_y, e_psi, r, y_int);
            let a = g.a_term(&MODEL, (u, v), (e_y, e_psi), r, y_int);
            y_int += dt * g.integral_rate(u, v, e_y, y_int);
            e_y += dt * (u * e_psi.sin() + v * e_psi.cos());
            let rate = (g.s(e_y, e_psi, r, y_int) - s0) / dt;
            assert!((rate - a).abs() < 1e-6, "{law:?}: {rate} against {a}");
        }
    }

    #[test]
    fn the_cross_track_law_is_the_papers_surface_bit_for_bit() {
        let x = GuidedSurface::cross_track(SURFACE);
        let (e_y, e_psi, r, u, v) = (123.4, -0.2, 0.003, 6.9, -0.4);
        assert_eq!(
            x.s(e_y, e_psi, r, 5.0).to_bits(),
            SURFACE.s(e_y, e_psi, r).to_bits()
        );
        assert_eq!(
            x.a_term(&MODEL, (u, v), (e_y, e_psi), r, 5.0).to_bits(),
            SURFACE.a_term(&MODEL, u, v, e_psi, r).to_bits()
        );
        assert_eq!(x.integral_rate(u, v, e_y, 5.0), 0.0);
    }
}
