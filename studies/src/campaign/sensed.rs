//! A campaign through the sensors: each draw's sensor quality applied to the
//! base scenario's NMEA ship and bridge, and the rows measured on the ship's true
//! track (what the bridge saw differs from it by the sensors' noise).

use control_proc::ControllerKind;
use scenario::{Row, Scenario};

use crate::campaign::draw::SensorDraw;

/// The name a controller has in the results when it sailed through the
/// sensors (a file name too: `worst_helm-sensed.png`).
pub fn sensed_name(kind: ControllerKind) -> String {
    format!("{}{SENSED}", kind.name())
}

/// The end of a sensed controller's name.
pub const SENSED: &str = "-sensed";

/// `s` with draw `d`'s sensors: every noise figure of its NMEA ship's sensors
/// scaled by the drawn factor, and with them the navigation filter's noise
/// figures and the plausibility gates' allowances (each set from the sensors'
/// datasheet, so from the drawn quality); the latency (the filter told it too),
/// the losses and the seed drawn. An error names what the base scenario lacks.
pub fn apply(s: &mut Scenario, d: &SensorDraw) -> Result<(), String> {
    let (Some(ship), Some(bridge)) = (s.file.nmea_ship.as_mut(), s.bridge.as_mut()) else {
        return Err(format!(
            "{}: a campaign with [sensors] needs a base scenario with an [nmea_ship] table and plant.source = \"bridge\" (scenarios/paper-hil.toml)",
            s.path.display()
        ));
    };
    let (n, f, g) = (
        &mut ship.sensors,
        &mut bridge.filter,
        &mut bridge.plausibility,
    );
    n.latency_ms = d.latency_ms;
    n.dropout_probability = d.dropout_probability;
    n.seed = d.seed;
    // The filter is told the sensors' latency, as their datasheet would.
    let lag_s = d.latency_ms * 1e-3;
    f.latency = sensor_bridge::navfilter::SensorLatency {
        position_s: lag_s,
        heading_s: lag_s,
        rate_of_turn_s: lag_s,
        velocity_s: lag_s,
    };
    for v in [
        &mut n.position_noise_m,
        &mut n.heading_noise_deg,
        &mut n.rate_of_turn_noise_dps,
        &mut n.speed_noise_mps,
        &mut n.rudder_noise_deg,
        &mut f.position_noise_m,
        &mut f.heading_noise_deg,
        &mut f.rot_noise_dps,
        &mut f.sog_noise_mps,
        &mut f.cog_noise_deg,
        &mut g.position_allowance_m,
        &mut g.heading_allowance_deg,
        &mut g.course_allowance_deg,
        &mut g.speed_allowance_mps,
        &mut g.yaw_rate_allowance_dps,
    ] {
        *v *= d.noise_factor;
    }
    Ok(())
}

/// Row `seen` (what the bridge published) with the true state `truth` in its
/// place: the position, heading and rudder the track measures read.
pub fn true_row(seen: &Row, truth: &ipc_types::ShipState) -> Row {
    Row {
        x_m: truth.x_m,
        y_m: truth.y_m,
        psi_deg: helm_math::wrap_pi(truth.heading_rad).to_degrees(),
        rudder_deg: truth.rudder_rad.to_degrees(),
        ..*seen
    }
}
