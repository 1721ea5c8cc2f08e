//! # sensor-bridge
//!
//! A real ship's sensors in place of the simulated plant, as a pure library: NMEA
//! 0183 sentences and NMEA 2000 captures decoded ([`nmea0183`], [`n2k`],
//! [`decoder`]),
//! judged against what the ship can physically do ([`gate`]), fused into the
//! loop's [`ShipState`] ([`fusion`]), recorded logs timed and replayed
//! ([`replay`]), rudder orders written as HTC/ROR sentences ([`order`]), and
//! routes from chart plotters and ECDIS read (WPL+RTE, GPX, RTZ: [`route`]). It
//! also holds the other direction, a simulated ship's sensors talking NMEA
//! ([`sensors`]), so the two can be tested against each other, and the loop's
//! ship told to chart plotters and Signal K servers ([`broadcast`]).
//!
//! No I/O, no clock and no threads here: the `plant-proc bridge` shell reads the
//! sockets, serial ports and files and keeps the time, so a replayed log gives the
//! same states offline and in the loop. The page for users is
//! `docs/sensor-bridge.md`.

pub mod alert;
pub mod broadcast;
pub mod config;
pub mod decoder;
pub mod endpoints;
pub mod fix;
pub mod fusion;
pub mod gate;
pub mod lines;
pub mod local_frame;
pub mod n2k;
pub mod navfilter;
pub mod nmea0183;
pub mod order;
pub mod replay;
pub mod route;
pub mod sensors;

use std::io::Write;

use ipc_types::{ShipState, LAYOUT_VERSION, NO_LATE_COMMAND};

pub use config::{BridgeConfig, LogFormat, OrderSentence};
pub use decoder::Decoder;
pub use endpoints::{Input, Output, Speed};
pub use fix::{Decoded, Fix, LineCounts, Reject, Source};
pub use fusion::{FusedState, Fusion};
pub use gate::GateConfig;
pub use local_frame::LocalFrame;

/// The state sample for `fused`: the navigation filter's estimate where it has
/// one, the measurements otherwise. A field never received is 0 with its fresh
/// flag clear; one gone stale keeps its last value, flag clear (the flags say
/// what the sensors did, filtered or not). Without a rudder measurement the
/// rudder is the last order sent (`order_rad`), flag clear. The yaw acceleration
/// is not measured: NaN.
pub fn ship_state(fused: &FusedState, sequence: u64, order_rad: f64) -> ShipState {
    // (x, y, heading, u, v, r): the filter's, or the measurements'.
    let (x, y, heading, u, v, r) = match fused.filtered {
        Some(f) => (
            f.north_east_m.0,
            f.north_east_m.1,
            f.heading_rad,
            f.u_mps,
            f.v_mps,
            f.r_radps,
        ),
        None => {
            let (x, y) = fused.north_east_m.unwrap_or((0.0, 0.0));
            (
                x,
                y,
                fused.heading_deg.unwrap_or(0.0).to_radians(),
                fused.u_mps.unwrap_or(0.0),
                fused.v_mps.unwrap_or(0.0),
                fused.rot_dps.unwrap_or(0.0).to_radians(),
            )
        }
    };
    let rudder_fresh = fused.flags & ipc_types::state_flags::RUDDER_FRESH != 0;
    ShipState {
        layout_version: LAYOUT_VERSION,
        flags: fused.flags,
        sequence,
        late_command_sequence: NO_LATE_COMMAND,
        t_s: fused.t_s,
        x_m: x,
        y_m: y,
        heading_rad: heading,
        u_ground_mps: u,
        v_ground_mps: v,
        r_radps: r,
        r_dot_radps2: f64::NAN,
        rudder_rad: match fused.rudder_deg {
            Some(d) if rudder_fresh => d.to_radians(),
            _ => order_rad,
        },
        // No sway log: the water speed is the log's surge, or the ground speed's.
        u_water_mps: fused.stw_mps.unwrap_or(u),
        v_water_mps: 0.0,
        refused_sensor_samples: fused.refused_samples,
        last_sensor_refusal: fused.last_refused,
        ..ShipState::default()
    }
}

/// Columns of `--dump-csv`.
pub const DUMP_HEADER: &str = "t_s,lat_deg,lon_deg,x_north_m,y_east_m,heading_deg,sog_mps,cog_deg,\
rot_dps,rudder_deg,u_mps,v_mps,stw_mps,rudder_order_deg,position_age_s,heading_age_s,\
velocity_age_s,yaw_rate_age_s,rudder_age_s,heading_source,yaw_rate_source,flags,\
filtered_x_north_m,filtered_y_east_m,filtered_heading_deg,filtered_rot_dps,filtered_u_mps,\
filtered_v_mps,position_sigma_m,heading_sigma_deg,filter_refused,filter_restarts";

/// Writes the header and one row per state.
pub fn write_dump_csv(w: &mut impl Write, states: &[FusedState]) -> std::io::Result<()> {
    writeln!(w, "{DUMP_HEADER}")?;
    for s in states {
        write_dump_row(w, s)?;
    }
    Ok(())
}

/// Writes one state's row of [`DUMP_HEADER`]; a field never received is an empty
/// cell.
pub fn write_dump_row(w: &mut impl Write, s: &FusedState) -> std::io::Result<()> {
    let cell = |v: Option<f64>, digits: usize| v.map_or(String::new(), |v| format!("{v:.digits$}"));
    {
        let (x, y) = s.north_east_m.unzip();
        let a = &s.ages_s;
        let cells = [
            format!("{:.3}", s.t_s),
            cell(s.lat_deg, 8),
            cell(s.lon_deg, 8),
            cell(x, 3),
            cell(y, 3),
            cell(s.heading_deg.map(|h| h.rem_euclid(360.0)), 2),
            cell(s.sog_mps, 3),
            cell(s.cog_deg, 2),
            cell(s.rot_dps, 4),
            cell(s.rudder_deg, 2),
            cell(s.u_mps, 3),
            cell(s.v_mps, 3),
            cell(s.stw_mps, 3),
            cell(s.rudder_order_deg, 2),
            cell(a.position, 3),
            cell(a.heading, 3),
            cell(a.velocity, 3),
            cell(a.yaw_rate, 3),
            cell(a.rudder, 3),
            s.heading_source.label(),
            s.yaw_rate_source.label(),
            format!("{}", s.flags),
        ];
        let f = s.filtered;
        // The filter's counts only where it gives an estimate.
        let count = |n: u64| f.map_or(String::new(), |_| n.to_string());
        let filtered = [
            cell(f.map(|f| f.north_east_m.0), 3),
            cell(f.map(|f| f.north_east_m.1), 3),
            cell(f.map(|f| f.heading_rad.to_degrees().rem_euclid(360.0)), 2),
            cell(f.map(|f| f.r_radps.to_degrees()), 4),
            cell(f.map(|f| f.u_mps), 3),
            cell(f.map(|f| f.v_mps), 3),
            cell(f.map(|f| f.sigma.0), 3),
            cell(f.map(|f| f.sigma.1.to_degrees()), 3),
            count(s.filter_refused),
            count(s.filter_restarts),
        ];
        writeln!(w, "{},{}", cells.join(","), filtered.join(","))?;
    }
    Ok(())
}
