//! The `[pilot]` table's checks: every limit in a range a track-control system
//! can mean, the early course-change indication at least the minute the
//! performance standard asks for, and each scripted action at a time within
//! the run with a command that can be carried out.

use helm_config::{ConfigError, Validator};
use ipc_types::MAX_ROUTE_WAYPOINTS;
use pilot::{Command, PilotSetup};

/// Checks `[pilot]` of a run of `duration_s`; `bridge`: the plant is a sensor
/// bridge, whose routes come from its plotter.
pub(crate) fn validate(
    v: &Validator,
    p: &PilotSetup,
    duration_s: f64,
    bridge: bool,
) -> Result<(), ConfigError> {
    let l = &p.limits;
    v.positive(
        "pilot.engage_max_cross_track_m",
        l.engage_max_cross_track_m,
        1e4,
    )?;
    v.range(
        "pilot.engage_max_course_difference_deg",
        l.engage_max_course_difference_deg,
        1.0,
        180.0,
    )?;
    v.positive("pilot.off_track_m", l.off_track_m, 1e4)?;
    v.range(
        "pilot.course_difference_deg",
        l.course_difference_deg,
        1.0,
        180.0,
    )?;
    v.range("pilot.low_speed_mps", l.low_speed_mps, 0.0, 20.0)?;
    // The standard: the early course-change indication a stated time, at
    // least one minute, before the wheel-over point.
    v.range(
        "pilot.early_course_change_s",
        l.early_course_change_s,
        60.0,
        3600.0,
    )?;
    v.range(
        "pilot.end_of_route_warning_s",
        l.end_of_route_warning_s,
        0.0,
        36_000.0,
    )?;
    v.range(
        "pilot.backup_navigator_after_s",
        l.backup_navigator_after_s,
        1.0,
        600.0,
    )?;
    for (k, a) in p.actions.iter().enumerate() {
        let key = format!("pilot.actions[{k}]");
        v.range(&format!("{key}.at_s"), a.at_s, 0.0, duration_s)?;
        if let Command::Heading { set_deg } = a.command {
            v.range(&format!("{key}.set_deg"), set_deg, 0.0, 359.999_999)?;
        }
    }
    validate_routes(v, p, duration_s, bridge)
}

/// Each scripted route: offered within the run, a route the controller can
/// take (2 to 32 waypoints, every value a number, no two consecutive at one
/// place); none in a bridge run, where the bridge numbers the plotter's routes
/// and a scripted one could take a number it gives.
fn validate_routes(
    v: &Validator,
    p: &PilotSetup,
    duration_s: f64,
    bridge: bool,
) -> Result<(), ConfigError> {
    if bridge && !p.routes.is_empty() {
        return Err(v.expected(
            "pilot.routes",
            "no scripted routes with plant.source = \"bridge\" (its routes come from the plotter)",
            format!("{} routes", p.routes.len()),
        ));
    }
    for (k, r) in p.routes.iter().enumerate() {
        let key = format!("pilot.routes[{k}]");
        v.range(&format!("{key}.at_s"), r.at_s, 0.0, duration_s)?;
        let n = r.waypoints_m.len();
        if !(2..=MAX_ROUTE_WAYPOINTS).contains(&n) {
            let expected = format!("2 to {MAX_ROUTE_WAYPOINTS} waypoints");
            return Err(v.expected(&format!("{key}.waypoints_m"), &expected, n));
        }
        if let Err(e) = helm_math::Path::new(&r.waypoints_m) {
            let expected = "waypoints that are numbers, no two consecutive at one place";
            return Err(v.expected(&format!("{key}.waypoints_m"), expected, e));
        }
    }
    Ok(())
}
