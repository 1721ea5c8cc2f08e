//! `supervisor route FILE`: a route from a chart plotter or ECDIS (GPX, RTZ, or
//! NMEA 0183 WPL+RTE sentences) as helmsman reads it: each waypoint in latitude,
//! longitude and the local frame, each leg's bearing and length and each turn,
//! and the `waypoints_m` a scenario would steer, so a user checks the route
//! before naming it in `[guidance] route_file`.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::Context;
use scenario::route::{parse_route, LocalFrame, Route, METRES_PER_NAUTICAL_MILE};

/// Its arguments.
#[derive(clap::Args)]
pub(crate) struct Args {
    /// The route file (GPX, RTZ, or NMEA 0183 sentences); a shipped one by its
    /// name under `scenarios/` (`routes/north-sea.gpx`).
    file: PathBuf,
    /// Origin of the local frame, `LAT,LON` in degrees (default: the first
    /// waypoint; use the bridge's origin for a live run).
    #[arg(long, value_parser = supervisor::parse_origin)]
    origin: Option<(f64, f64)>,
}

impl Args {
    /// Reads and prints.
    pub(crate) fn run(&self) -> anyhow::Result<()> {
        let file = super::found(&self.file)?;
        let text = std::fs::read_to_string(&file)
            .with_context(|| format!("reading {}", file.display()))?;
        let route = parse_route(&text).with_context(|| format!("{}", file.display()))?;
        let (lat0, lon0) = self
            .origin
            .unwrap_or((route.points[0].lat_deg, route.points[0].lon_deg));
        print!("{}", table(&route, &LocalFrame::new(lat0, lon0)));
        Ok(())
    }
}

/// The route as a table, then the scenario line.
pub(crate) fn table(route: &Route, frame: &LocalFrame) -> String {
    let ne = route.north_east_m(frame);
    let bearing = |i: usize| {
        let (d_n, d_e) = (ne[i + 1][0] - ne[i][0], ne[i + 1][1] - ne[i][1]);
        // Rounded to the tenth first, so that a leg due north reads 0.0, not 360.0.
        let deg = (d_e.atan2(d_n).to_degrees() * 10.0).round() / 10.0;
        (deg.rem_euclid(360.0), d_n.hypot(d_e))
    };
    let mut out = String::new();
    let _ = writeln!(
        out,
        "route {:?} ({}), {} waypoints; local frame origin {:.6}, {:.6}\n",
        route.name,
        route.format.label(),
        route.points.len(),
        frame.lat0_deg,
        frame.lon0_deg
    );
    let _ = writeln!(
        out,
        "{:>3}  {:<12} {:>11} {:>11} {:>10} {:>10} {:>8} {:>9} {:>8} {:>9}",
        "#",
        "name",
        "lat_deg",
        "lon_deg",
        "north_m",
        "east_m",
        "turn_deg",
        "radius_m",
        "leg_deg",
        "leg_nm"
    );
    for (i, p) in route.points.iter().enumerate() {
        let leg = (i + 1 < ne.len()).then(|| bearing(i));
        let turn = (i > 0 && leg.is_some()).then(|| {
            let t = leg.map_or(0.0, |l| l.0) - bearing(i - 1).0;
            (t + 180.0).rem_euclid(360.0) - 180.0
        });
        let cell = |v: Option<f64>, d: usize| v.map_or("-".to_string(), |v| format!("{v:.d$}"));
        let _ = writeln!(
            out,
            "{:>3}  {:<12} {:>11.6} {:>11.6} {:>10.1} {:>10.1} {:>8} {:>9} {:>8} {:>9}",
            i + 1,
            p.name,
            p.lat_deg,
            p.lon_deg,
            ne[i][0],
            ne[i][1],
            cell(turn, 1),
            cell(p.turn_radius_m.filter(|_| turn.is_some()), 0),
            cell(leg.map(|l| l.0), 1),
            cell(leg.map(|l| l.1 / METRES_PER_NAUTICAL_MILE), 3)
        );
    }
    let points: Vec<String> = ne
        .iter()
        .map(|[n, e]| format!("[{n:.1}, {e:.1}]"))
        .collect();
    let _ = writeln!(
        out,
        "\nturn_deg: + to starboard. In a scenario, as this route in this frame:\n[guidance]\nwaypoints_m = [{}]",
        points.join(", ")
    );
    out
}
