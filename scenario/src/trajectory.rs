//! One row per control step: what `trajectory.csv` holds, built from the samples
//! the processes exchange, by `simulate` and `run` alike (that is why lockstep
//! equals offline byte for byte), and its CSV writer.

use std::io::Write as _;
use std::path::Path;

use helm_math::{GuidedSurface, NomotoModel};
use ipc_types::{command_flags, RudderCommand, ShipState};
use serde::Serialize;

/// One control step, as written to `trajectory.csv`.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct Row {
    /// Time (s).
    pub t_s: f64,
    /// North (m).
    pub x_m: f64,
    /// East (m).
    pub y_m: f64,
    /// Heading wrapped to (-180, 180] (deg).
    pub psi_deg: f64,
    /// Surge over ground (m/s).
    pub u_ground_mps: f64,
    /// Sway over ground (m/s).
    pub v_ground_mps: f64,
    /// Surge through the water (m/s): what the scenario's `initial.u_mps` sets.
    pub u_water_mps: f64,
    /// Sway through the water (m/s).
    pub v_water_mps: f64,
    /// Yaw rate (deg/s).
    pub r_dps: f64,
    /// Rudder command after saturation (deg).
    pub rudder_cmd_deg: f64,
    /// Rudder angle applied (deg).
    pub rudder_deg: f64,
    /// Cross-track error (m).
    pub e_y_m: f64,
    /// Heading error (deg).
    pub e_psi_deg: f64,
    /// Sliding variable (rad).
    pub s_rad: f64,
    /// h (fixed for SMC) (rad/s).
    pub h_hat_radps: f64,
    /// rho (fixed for SMC) (rad/s).
    pub rho_hat_radps: f64,
    /// Observer estimate available at this step (rad/s); subtracted only by afsmc-ftdo.
    pub delta_hat_radps: f64,
    /// The plant's true matched uncertainty s_dot - A - B delta_applied (rad/s).
    pub delta_true_radps: f64,
    /// Active segment (0 = WP1 -> WP2).
    pub segment: usize,
    /// Unsaturated rudder demand (deg).
    pub rudder_demand_deg: f64,
    /// The demand was beyond the rudder limit.
    pub saturated: bool,
    /// The gear's rate limit acted during the period.
    pub rate_limited: bool,
    /// Along-track distance on the active segment (m).
    pub along_m: f64,
}

/// Builds row k from state k, command k, and whether the gear was rate-limited
/// during period k (reported by state k+1). Shared by `simulate` and `run`.
pub fn assemble_row(
    s: &ShipState,
    c: &RudderCommand,
    rate_limited: bool,
    surface: &GuidedSurface,
    design: &NomotoModel,
) -> Row {
    // The truth, from the plant's own derivatives at state k.
    let e_y_dot = s.u_mps * c.e_psi_rad.sin() + s.v_mps * c.e_psi_rad.cos();
    let s_dot = surface.s_dot(
        (c.e_y_m, e_y_dot),
        (s.r_radps, s.r_dot_radps2),
        (s.u_mps, s.v_mps),
        c.integral_m,
    );
    let delta_true = s_dot - c.a - surface.b_term(design) * s.rudder_rad;
    Row {
        t_s: s.t_s,
        x_m: s.x_m,
        y_m: s.y_m,
        psi_deg: helm_math::wrap_pi(s.heading_rad).to_degrees(),
        u_ground_mps: s.u_mps,
        v_ground_mps: s.v_mps,
        u_water_mps: s.u_water_mps,
        v_water_mps: s.v_water_mps,
        r_dps: s.r_radps.to_degrees(),
        rudder_cmd_deg: c.command_rad.to_degrees(),
        rudder_deg: s.rudder_rad.to_degrees(),
        e_y_m: c.e_y_m,
        e_psi_deg: c.e_psi_rad.to_degrees(),
        s_rad: c.s,
        h_hat_radps: c.h_hat,
        rho_hat_radps: c.rho_hat,
        delta_hat_radps: c.delta_hat_input,
        delta_true_radps: delta_true,
        segment: c.segment as usize,
        rudder_demand_deg: c.demand_rad.to_degrees(),
        saturated: c.flags & command_flags::SATURATED != 0,
        rate_limited,
        along_m: c.along_m,
    }
}

/// Column order of `trajectory.csv`; every name carries its unit
/// (docs/real-time-loop.md, "The trajectory file").
pub const CSV_HEADER: &str = "t_s,x_m,y_m,psi_deg,u_ground_mps,v_ground_mps,u_water_mps,v_water_mps,r_dps,rudder_cmd_deg,rudder_deg,e_y_m,e_psi_deg,s_rad,h_hat_radps,rho_hat_radps,delta_hat_radps,delta_true_radps,segment,rudder_demand_deg,saturated,rate_limited";

/// Time as written: to the nanosecond, which drops the binary noise of a sum of
/// steps (0.30000000000000004 -> 0.3) and nothing a clock could tell apart.
pub fn time_cell(t_s: f64) -> String {
    let s = format!("{t_s:.9}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// Writes rows as CSV at full precision (time to the ns), so two runs compare bit
/// for bit.
pub fn write_csv(path: &Path, rows: &[Row]) -> std::io::Result<()> {
    let mut f = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(f, "{CSV_HEADER}")?;
    for r in rows {
        write_row(&mut f, r)?;
    }
    f.flush()
}

/// Writes one row of [`CSV_HEADER`], full precision.
pub fn write_row(f: &mut impl std::io::Write, r: &Row) -> std::io::Result<()> {
    writeln!(
        f,
        "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
        time_cell(r.t_s),
        r.x_m,
        r.y_m,
        r.psi_deg,
        r.u_ground_mps,
        r.v_ground_mps,
        r.u_water_mps,
        r.v_water_mps,
        r.r_dps,
        r.rudder_cmd_deg,
        r.rudder_deg,
        r.e_y_m,
        r.e_psi_deg,
        r.s_rad,
        r.h_hat_radps,
        r.rho_hat_radps,
        r.delta_hat_radps,
        r.delta_true_radps,
        r.segment,
        r.rudder_demand_deg,
        u8::from(r.saturated),
        u8::from(r.rate_limited)
    )
}

/// Reads a `trajectory.csv` written by [`write_csv`] (by `simulate` or `run`).
/// Columns are found by name; `along_m`, not in the file, is 0.
pub fn read_csv(path: &Path) -> Result<Vec<Row>, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let col = |name: &str| {
        header.iter().position(|h| *h == name).ok_or_else(|| {
            format!(
                "{}: no column {name} (expected the header of a trajectory.csv: {CSV_HEADER})",
                path.display()
            )
        })
    };
    let names: Vec<&str> = CSV_HEADER.split(',').collect();
    let idx = names
        .iter()
        .map(|n| col(n))
        .collect::<Result<Vec<usize>, String>>()?;
    let mut rows = Vec::new();
    for (n, line) in lines.enumerate() {
        let cells: Vec<&str> = line.split(',').collect();
        let v = |k: usize| -> Result<f64, String> {
            let cell = cells.get(idx[k]).copied().unwrap_or("");
            cell.trim().parse().map_err(|_| {
                format!(
                    "{}: line {}: {} = {cell:?}: expected a number",
                    path.display(),
                    n + 2,
                    names[k]
                )
            })
        };
        rows.push(Row {
            t_s: v(0)?,
            x_m: v(1)?,
            y_m: v(2)?,
            psi_deg: v(3)?,
            u_ground_mps: v(4)?,
            v_ground_mps: v(5)?,
            u_water_mps: v(6)?,
            v_water_mps: v(7)?,
            r_dps: v(8)?,
            rudder_cmd_deg: v(9)?,
            rudder_deg: v(10)?,
            e_y_m: v(11)?,
            e_psi_deg: v(12)?,
            s_rad: v(13)?,
            h_hat_radps: v(14)?,
            rho_hat_radps: v(15)?,
            delta_hat_radps: v(16)?,
            delta_true_radps: v(17)?,
            segment: v(18)? as usize,
            rudder_demand_deg: v(19)?,
            saturated: v(20)? != 0.0,
            rate_limited: v(21)? != 0.0,
            along_m: 0.0,
        });
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_is_written_without_the_noise_of_a_sum_of_steps() {
        let t = (0..3).fold(0.0, |t, _| t + 0.1);
        assert_ne!(t, 0.3);
        assert_eq!(time_cell(t), "0.3");
        assert_eq!(time_cell(0.0), "0");
        assert_eq!(time_cell(1200.0), "1200");
        assert_eq!(time_cell(12.000000001), "12.000000001");
        assert_eq!(time_cell(-1.5), "-1.5");
    }

    #[test]
    fn a_row_reads_back_as_written_with_both_speeds() {
        let row = Row {
            t_s: 0.1 + 0.2,
            x_m: 1.0,
            y_m: -2.0,
            psi_deg: 30.0,
            u_ground_mps: 6.15,
            v_ground_mps: -0.2,
            u_water_mps: 6.0,
            v_water_mps: 0.1,
            r_dps: 0.01,
            rudder_cmd_deg: 5.0,
            rudder_deg: 4.0,
            e_y_m: 3.0,
            e_psi_deg: -1.0,
            s_rad: 0.5,
            h_hat_radps: 0.2,
            rho_hat_radps: 0.3,
            delta_hat_radps: 1e-5,
            delta_true_radps: 2e-5,
            segment: 2,
            rudder_demand_deg: 40.0,
            saturated: true,
            rate_limited: false,
            along_m: 0.0,
        };
        let path = std::env::temp_dir().join(format!("traj-{}.csv", std::process::id()));
        write_csv(&path, &[row]).expect("write");
        let back = read_csv(&path).expect("read");
        let _ = std::fs::remove_file(&path);
        assert_eq!(back.len(), 1);
        let b = back[0];
        assert_eq!(b.t_s, 0.3);
        assert_eq!((b.u_ground_mps, b.u_water_mps), (6.15, 6.0));
        assert_eq!((b.v_ground_mps, b.v_water_mps), (-0.2, 0.1));
        assert_eq!((b.segment, b.saturated, b.rate_limited), (2, true, false));
        assert_eq!(b.rudder_demand_deg, 40.0);
    }
}
