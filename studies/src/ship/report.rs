//! What a manoeuvre or an identification reports: tables for a terminal and the
//! manoeuvre's time series as CSV.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

use helm_report::Table;

use crate::ship::manoeuvre::{Assumptions, Sample, TurningResult, ZigzagResult};
use crate::ship::nomoto::NomotoIdentification;

fn assumptions_lines(out: &mut String, a: &Assumptions) {
    let _ = writeln!(
        out,
        "  ship                 {} (rudder: {})",
        a.ship, a.rudder_variant
    );
    let _ = writeln!(
        out,
        "  approach             {:.3} m/s at {:.2} rpm (straight-running equilibrium, held)",
        a.approach_speed_mps, a.propeller_rpm
    );
    let _ = writeln!(
        out,
        "  steering gear        {:.2} deg/s, limit {:.1} deg; {}",
        a.rudder_rate_dps, a.rudder_limit_deg, a.rudder_execution
    );
    let _ = writeln!(
        out,
        "  integrator           {} at {} s",
        a.integrator, a.step_s
    );
    let _ = writeln!(
        out,
        "  x'_P, k_zz/L, rho    {}, {}, {} kg/m^3",
        a.x_p_over_lpp, a.yaw_gyration_radius_over_lpp, a.water_density_kgpm3
    );
    let _ = writeln!(out, "  wake model           {}", a.wake_model);
    let _ = write!(out, "  environment          {}", a.environment);
}

/// Table for a turning circle.
pub fn turning_table(r: &TurningResult) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Turning circle, {} deg rudder to {:?}",
        r.rudder_deg, r.side
    );
    let _ = writeln!(s, "  advance              {:.3} L", r.advance_l);
    let _ = writeln!(s, "  transfer             {:.3} L", r.transfer_l);
    let _ = writeln!(s, "  tactical diameter    {:.3} L", r.tactical_diameter_l);
    let _ = writeln!(
        s,
        "  steady diameter      {:.3} L",
        r.steady_turning_diameter_l
    );
    let _ = writeln!(s, "  steady speed / U0    {:.3}", r.speed_loss_ratio);
    let _ = writeln!(
        s,
        "  steady yaw rate      {:.3} deg/s",
        r.steady_yaw_rate_dps
    );
    let _ = writeln!(
        s,
        "  time to 90 / 180 deg {:.0} s / {:.0} s",
        r.time_to_90_deg_s, r.time_to_180_deg_s
    );
    let _ = writeln!(s, "assumptions:");
    assumptions_lines(&mut s, &r.assumptions);
    s
}

/// Table for a zig-zag.
pub fn zigzag_table(r: &ZigzagResult) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Zig-zag {}/{} deg, {:?} first",
        r.rudder_deg, r.check_deg, r.side
    );
    let _ = writeln!(s, "  1st overshoot        {:.2} deg", r.first_overshoot_deg);
    let _ = writeln!(
        s,
        "  2nd overshoot        {:.2} deg",
        r.second_overshoot_deg
    );
    let _ = writeln!(s, "  3rd overshoot        {:.2} deg", r.third_overshoot_deg);
    let _ = writeln!(
        s,
        "  distance to check    {:.3} L",
        r.initial_turning_distance_l
    );
    let _ = writeln!(s, "  period               {:.0} s", r.period_s);
    let _ = writeln!(s, "assumptions:");
    assumptions_lines(&mut s, &r.assumptions);
    s
}

/// Table for a Nomoto identification.
pub fn nomoto_table(n: &NomotoIdentification) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "First-order Nomoto fit  T r_dot + r = K (delta + delta_0), {} at {:.3} m/s",
        n.ship, n.speed_mps
    );
    let mut t = Table::new([
        "record",
        "K (1/s)",
        "T (s)",
        "K'",
        "T'",
        "d0 (deg)",
        "rms (deg/s)",
    ]);
    for f in n.fits.iter().chain(std::iter::once(&n.combined)) {
        t.row([
            f.record.to_string(),
            format!("{:.5}", f.k_per_s),
            format!("{:.1}", f.t_s),
            format!("{:.3}", f.k_nd),
            format!("{:.3}", f.t_nd),
            format!("{:.3}", f.rudder_offset_deg),
            format!("{:.5}", f.residual_rms_dps),
        ]);
    }
    let _ = writeln!(s, "{}", t.text());
    let _ = write!(
        s,
        "design model (combined fit): K = {:.5} 1/s, T = {:.1} s",
        n.combined.k_per_s, n.combined.t_s
    );
    s
}

/// Writes a manoeuvre's time series.
pub fn write_csv(path: &Path, log: &[Sample]) -> std::io::Result<()> {
    let mut f = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(
        f,
        "t_s,x_m,y_m,heading_deg,rudder_deg,command_deg,speed_mps,yaw_rate_dps"
    )?;
    for s in log {
        writeln!(
            f,
            "{},{},{},{},{},{},{},{}",
            scenario::trajectory::time_cell(s.t_s),
            s.x_m,
            s.y_m,
            s.heading_deg,
            s.rudder_deg,
            s.command_deg,
            s.speed_mps,
            s.yaw_rate_dps
        )?;
    }
    f.flush()
}
