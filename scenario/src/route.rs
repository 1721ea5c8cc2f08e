//! A scenario's `[guidance] route_file`: a route from a chart plotter or ECDIS
//! read (`sensor_bridge::route`) and put in the loop's local frame, so everything
//! after loading sees `waypoints_m` as if it had been written in the file.
//!
//! The frame must be the one the ship's positions are in: with a bridge it is the
//! bridge's origin (a route given in another frame would steer the ship to the
//! wrong place, so a different `route_origin_*` is refused); with the simulated
//! plant it is `route_origin_*`, else the route's first waypoint.

use std::path::{Path, PathBuf};

use helm_config::ConfigError;
pub use sensor_bridge::route::{parse_route, Route, RouteFormat, METRES_PER_NAUTICAL_MILE};
pub use sensor_bridge::LocalFrame;

use sensor_bridge::BridgeConfig;

use crate::file::ScenarioFile;

/// A route read for a scenario.
#[derive(Debug, Clone)]
pub struct LoadedRoute {
    /// The file it came from, resolved.
    pub path: PathBuf,
    /// The route as read.
    pub route: Route,
    /// The local frame its waypoints were put in.
    pub frame: LocalFrame,
}

fn invalid(path: &Path, key: &str, value: impl ToString, expected: &str) -> ConfigError {
    ConfigError::Invalid {
        path: path.to_path_buf(),
        key: key.into(),
        value: value.to_string(),
        expected: expected.into(),
    }
}

/// The origin the loop's positions are measured from, if the scenario fixes one:
/// the NMEA ship's, or the bridge's.
fn loop_origin(file: &ScenarioFile, bridge: Option<&BridgeConfig>) -> Option<(f64, f64)> {
    if let Some(n) = &file.nmea_ship {
        return Some((n.sensors.origin_lat_deg, n.sensors.origin_lon_deg));
    }
    let b = bridge?;
    b.origin_lat_deg.zip(b.origin_lon_deg)
}

impl crate::Scenario {
    /// Where the loop's local frame lies on the chart, if the scenario says:
    /// its route's frame, else the NMEA ship's or the bridge's fixed origin.
    /// `None` for a simulated ship without a route file, and for a bridge that
    /// takes its first fix as origin (known to the bridge alone).
    pub fn chart_origin(&self) -> Option<(f64, f64)> {
        if let Some(r) = &self.route {
            return Some((r.frame.lat0_deg, r.frame.lon0_deg));
        }
        loop_origin(&self.file, self.bridge.as_ref())
    }
}

/// Reads `file.guidance.route_file`, if named, and fills `waypoints_m` from it.
/// `scenario` is the scenario's path (the route is relative to its folder);
/// `bridge` the bridge's settings when the plant is the bridge.
pub fn resolve(
    scenario: &Path,
    file: &mut ScenarioFile,
    bridge: Option<&BridgeConfig>,
) -> Result<Option<LoadedRoute>, ConfigError> {
    let g = &file.guidance;
    let Some(name) = g.route_file.clone() else {
        return Ok(None);
    };
    if !g.waypoints_m.is_empty() {
        return Err(invalid(
            scenario,
            "guidance.route_file",
            name.display(),
            "either guidance.waypoints_m or guidance.route_file, not both",
        ));
    }
    let path = crate::scenario::beside_or_shipped(scenario, &name, "guidance.route_file")?;
    let text = std::fs::read_to_string(&path).map_err(|source| ConfigError::Io {
        path: path.clone(),
        source,
    })?;
    let route = parse_route(&text).map_err(|e| ConfigError::Parse {
        path: path.clone(),
        message: e.to_string(),
    })?;
    let given = match (g.route_origin_lat_deg, g.route_origin_lon_deg) {
        (Some(a), Some(o)) if a.abs() <= 90.0 && o.abs() <= 180.0 => Some((a, o)),
        (None, None) => None,
        (a, o) => {
            return Err(invalid(
                scenario,
                "guidance.route_origin_lat_deg",
                format!("{a:?}, {o:?}"),
                "both route_origin_lat_deg (-90 to 90) and route_origin_lon_deg (-180 to 180), or neither",
            ))
        }
    };
    let (lat0, lon0) = match (loop_origin(file, bridge), given) {
        (Some(o), Some(g)) if o != g => {
            return Err(invalid(
                scenario,
                "guidance.route_origin_lat_deg",
                format!("{}, {}", g.0, g.1),
                &format!("the bridge's origin {}, {} (the ship's positions are in its frame), or leave it out", o.0, o.1),
            ))
        }
        (Some(o), _) => o,
        (None, _) if bridge.is_some() => {
            return Err(invalid(
                scenario,
                "guidance.route_file",
                name.display(),
                "a bridge with bridge.origin_lat_deg and origin_lon_deg set: without them the bridge takes its first fix as origin, unknown before the run, so a route in latitude and longitude cannot be placed",
            ))
        }
        (None, Some(g)) => g,
        (None, None) => (route.points[0].lat_deg, route.points[0].lon_deg),
    };
    let frame = LocalFrame::new(lat0, lon0);
    file.guidance.waypoints_m = route.north_east_m(&frame);
    Ok(Some(LoadedRoute { path, route, frame }))
}
