//! Hull forces of the MMG standard method (docs/design/ship-model.md).

use crate::mmg::Forces;
use crate::ship::HullCoefficients;

/// Hull forces at midship for velocities through the water.
///
/// `speed_mps` is the true U = sqrt(u^2 + v^2); `speed_floor_mps` is the guard used in
/// the non-dimensional velocities so that U -> 0 stays finite. Forces scale with the
/// true U^2, so they vanish at rest.
#[allow(clippy::too_many_arguments)]
pub fn hull_forces(
    c: &HullCoefficients,
    half_rho_l_d: f64,
    length_m: f64,
    v_mps: f64,
    r_radps: f64,
    speed_mps: f64,
    speed_floor_mps: f64,
) -> Forces {
    let u_nd = speed_mps.max(speed_floor_mps);
    let v = v_mps / u_nd;
    let r = r_radps * length_m / u_nd;
    let (v2, r2) = (v * v, r * r);
    let x = -c.resistance_r0 + c.x_vv * v2 + c.x_vr * v * r + c.x_rr * r2 + c.x_vvvv * v2 * v2;
    let y = c.y_v * v
        + c.y_r * r
        + c.y_vvv * v2 * v
        + c.y_vvr * v2 * r
        + c.y_vrr * v * r2
        + c.y_rrr * r2 * r;
    let n = c.n_v * v
        + c.n_r * r
        + c.n_vvv * v2 * v
        + c.n_vvr * v2 * r
        + c.n_vrr * v * r2
        + c.n_rrr * r2 * r;
    let q = half_rho_l_d * speed_mps * speed_mps;
    Forces {
        x_n: q * x,
        y_n: q * y,
        n_nm: q * length_m * n,
    }
}
