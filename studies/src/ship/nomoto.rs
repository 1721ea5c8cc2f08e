//! First-order Nomoto identification (docs/design/ship-model.md): linear least squares
//! of r = -T r_dot + K delta + c over 10/10 and 20/20 zig-zags of the plant.

use nalgebra::{Matrix3, Vector3};
use plant_proc::Ship;
use serde::Serialize;

use crate::ship::manoeuvre::{self, ManoeuvreError, ManoeuvreSetup, Sample, Side};

/// One fit.
#[derive(Debug, Clone, Serialize)]
pub struct NomotoFit {
    /// Which record(s): `10/10`, `20/20` or `combined`.
    pub record: String,
    /// Gain K (1/s).
    pub k_per_s: f64,
    /// Time constant T (s).
    pub t_s: f64,
    /// K' = K L / U.
    pub k_nd: f64,
    /// T' = T U / L.
    pub t_nd: f64,
    /// Rudder offset delta_0 = c / K (deg).
    pub rudder_offset_deg: f64,
    /// RMS of the yaw-rate residual (deg/s).
    pub residual_rms_dps: f64,
    /// RMS of the yaw rate itself over the record (deg/s), to judge the residual.
    pub yaw_rate_rms_dps: f64,
    /// Samples used.
    pub samples: usize,
}

/// The identification: per record and combined.
#[derive(Debug, Clone, Serialize)]
pub struct NomotoIdentification {
    /// Ship name.
    pub ship: String,
    /// Speed (m/s).
    pub speed_mps: f64,
    /// L_pp (m).
    pub length_pp_m: f64,
    /// Per-record fits (10/10 and 20/20, starboard first).
    pub fits: Vec<NomotoFit>,
    /// Fit over both records together: the controller's default design model.
    pub combined: NomotoFit,
    /// Method.
    pub method: &'static str,
}

fn fit(record: &str, logs: &[&[Sample]], length_m: f64, speed_mps: f64) -> NomotoFit {
    // Normal equations for [T, K, c] with regressors [-r_dot, delta, 1].
    let mut ata = Matrix3::zeros();
    let mut atb = Vector3::zeros();
    let mut n = 0usize;
    for log in logs {
        for s in log.iter().take(log.len().saturating_sub(1)) {
            let row = Vector3::new(-s.yaw_accel_radps2, s.rudder_deg.to_radians(), 1.0);
            let r = s.yaw_rate_dps.to_radians();
            ata += row * row.transpose();
            atb += row * r;
            n += 1;
        }
    }
    let x = ata.lu().solve(&atb).unwrap_or_else(Vector3::zeros);
    let (t, k, c) = (x[0], x[1], x[2]);
    let (mut sq, mut rr) = (0.0, 0.0);
    for log in logs {
        for s in log.iter().take(log.len().saturating_sub(1)) {
            let r = s.yaw_rate_dps.to_radians();
            let pred = -t * s.yaw_accel_radps2 + k * s.rudder_deg.to_radians() + c;
            sq += (r - pred).powi(2);
            rr += r * r;
        }
    }
    let nf = n.max(1) as f64;
    NomotoFit {
        record: record.to_string(),
        k_per_s: k,
        t_s: t,
        k_nd: k * length_m / speed_mps,
        t_nd: t * speed_mps / length_m,
        rudder_offset_deg: (c / k).to_degrees(),
        residual_rms_dps: (sq / nf).sqrt().to_degrees(),
        yaw_rate_rms_dps: (rr / nf).sqrt().to_degrees(),
        samples: n,
    }
}

/// Runs both zig-zags (starboard first) and fits K, T. The yaw acceleration comes
/// from the equations of motion, not from differencing.
pub fn identify(
    ship: &Ship,
    setup: &ManoeuvreSetup,
) -> Result<NomotoIdentification, ManoeuvreError> {
    let z10 = manoeuvre::zigzag(ship, setup, 10.0, 10.0, Side::Starboard)?;
    let z20 = manoeuvre::zigzag(ship, setup, 20.0, 20.0, Side::Starboard)?;
    let l = ship.length_m();
    let u = setup.approach_speed_mps;
    Ok(NomotoIdentification {
        ship: ship.name.clone(),
        speed_mps: u,
        length_pp_m: l,
        fits: vec![fit("10/10", &[&z10.log], l, u), fit("20/20", &[&z20.log], l, u)],
        combined: fit("combined", &[&z10.log, &z20.log], l, u),
        method: "linear least squares of r = -T r_dot + K delta + c over the zig-zag records (actual rudder, exact r_dot)",
    })
}
