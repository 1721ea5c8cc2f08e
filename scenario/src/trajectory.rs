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
    let e_y_dot = s.u_ground_mps * c.e_psi_rad.sin() + s.v_ground_mps * c.e_psi_rad.cos();
    let s_dot = surface.s_dot(
        (c.e_y_m, e_y_dot),
        (s.r_radps, s.r_dot_radps2),
        (s.u_ground_mps, s.v_ground_mps),
        c.integral_m,
    );
    let delta_true = s_dot - c.a - surface.b_term(design) * s.rudder_rad;
    Row {
        t_s: s.t_s,
        x_m: s.x_m,
        y_m: s.y_m,
        psi_deg: helm_math::wrap_pi(s.heading_rad).to_degrees(),
        u_ground_mps: s.u_ground_mps,
        v_ground_mps: s.v_ground_mps,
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

/// A column of `trajectory.csv`: its name, which carries its unit
/// (docs/real-time-loop.md, "The trajectory file"), and how a row gives and takes
/// its value. [`COLUMNS`] is the one list the header, the writer and the reader
/// follow.
pub struct Column {
    /// The header's name.
    pub name: &'static str,
    /// The row's value.
    pub get: fn(&Row) -> f64,
    /// Sets it in a row read back.
    pub set: fn(&mut Row, f64),
}

macro_rules! number {
    ($field:ident) => {
        Column {
            name: stringify!($field),
            get: |r| r.$field,
            set: |r, v| r.$field = v,
        }
    };
}

/// The columns of `trajectory.csv`, in order.
pub const COLUMNS: [Column; 22] = [
    number!(t_s),
    number!(x_m),
    number!(y_m),
    number!(psi_deg),
    number!(u_ground_mps),
    number!(v_ground_mps),
    number!(u_water_mps),
    number!(v_water_mps),
    number!(r_dps),
    number!(rudder_cmd_deg),
    number!(rudder_deg),
    number!(e_y_m),
    number!(e_psi_deg),
    number!(s_rad),
    number!(h_hat_radps),
    number!(rho_hat_radps),
    number!(delta_hat_radps),
    number!(delta_true_radps),
    Column {
        name: "segment",
        get: |r| r.segment as f64,
        set: |r, v| r.segment = v as usize,
    },
    number!(rudder_demand_deg),
    Column {
        name: "saturated",
        get: |r| f64::from(u8::from(r.saturated)),
        set: |r, v| r.saturated = v != 0.0,
    },
    Column {
        name: "rate_limited",
        get: |r| f64::from(u8::from(r.rate_limited)),
        set: |r, v| r.rate_limited = v != 0.0,
    },
];

/// The header line of `trajectory.csv`.
pub fn csv_header() -> String {
    COLUMNS.map(|c| c.name).join(",")
}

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
    writeln!(f, "{}", csv_header())?;
    for r in rows {
        write_row(&mut f, r)?;
    }
    f.flush()
}

/// Writes one row of [`COLUMNS`], full precision: the time to the ns, every other
/// value as Rust prints it (whole numbers without a point, flags as 0 or 1).
pub fn write_row(f: &mut impl std::io::Write, r: &Row) -> std::io::Result<()> {
    write!(f, "{}", time_cell(r.t_s))?;
    for c in &COLUMNS[1..] {
        write!(f, ",{}", (c.get)(r))?;
    }
    writeln!(f)
}

/// Reads a `trajectory.csv` written by [`write_csv`] (by `simulate` or `run`).
/// Columns are found by name; `along_m`, not in the file, is 0.
pub fn read_csv(path: &Path) -> Result<Vec<Row>, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let idx = COLUMNS
        .iter()
        .map(|c| {
            header.iter().position(|h| *h == c.name).ok_or_else(|| {
                format!(
                    "{}: no column {} (expected the header of a trajectory.csv: {})",
                    path.display(),
                    c.name,
                    csv_header()
                )
            })
        })
        .collect::<Result<Vec<usize>, String>>()?;
    let mut rows = Vec::new();
    for (n, line) in lines.enumerate() {
        let cells: Vec<&str> = line.split(',').collect();
        let mut row = Row::default();
        for (c, &i) in COLUMNS.iter().zip(&idx) {
            let cell = cells.get(i).copied().unwrap_or("");
            let v = cell.trim().parse().map_err(|_| {
                format!(
                    "{}: line {}: {} = {cell:?}: expected a number",
                    path.display(),
                    n + 2,
                    c.name
                )
            })?;
            (c.set)(&mut row, v);
        }
        rows.push(row);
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

    /// The page that explains the file lists the very columns, in order.
    #[test]
    fn the_docs_name_every_column_in_order() {
        let page = include_str!("../../docs/real-time-loop.md");
        let table = page
            .split("## The trajectory file")
            .nth(1)
            .and_then(|t| t.split("\n## ").next())
            .unwrap();
        let named: Vec<&str> = table
            .lines()
            .filter(|l| l.starts_with("| `"))
            .filter_map(|l| l.split('|').nth(1))
            .flat_map(|cell| cell.split('`').skip(1).step_by(2))
            .collect();
        assert_eq!(named, COLUMNS.map(|c| c.name));
    }

    /// A row written and read back is the row (but `along_m`, not in the file).
    #[test]
    fn a_row_reads_back_as_written() {
        let row = Row {
            t_s: 12.3,
            x_m: -1.5,
            segment: 2,
            saturated: true,
            rudder_demand_deg: f64::NAN,
            ..Row::default()
        };
        let dir = std::env::temp_dir().join(format!("helmsman-traj-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("t.csv");
        write_csv(&path, &[row]).unwrap();
        let back = read_csv(&path).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text.lines().next().unwrap(), csv_header());
        assert_eq!(back.len(), 1);
        for c in &COLUMNS {
            let (a, b) = ((c.get)(&row), (c.get)(&back[0]));
            assert!(a == b || (a.is_nan() && b.is_nan()), "{}: {a} {b}", c.name);
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}
