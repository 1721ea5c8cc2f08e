#![allow(clippy::unwrap_used)] // tests may panic on broken fixtures
//! Routes a scenario offers at stated times (`pilot.routes`), as a chart
//! plotter offers one while the loop runs: offered at the first step at or
//! after their time, numbered in time order, steered only once an
//! `accept-route` action accepts them, found again by a restarted controller,
//! and refused when they are no route or the plant is a sensor bridge.

use std::path::{Path, PathBuf};

use control_proc::{pilot_wire, ControllerKind};
use ipc_types::pilot_mode;
use pilot::{Command, Event, Mode};
use plant_proc::Environment;
use scenario::{ClosedLoop, Scenario};

fn shipped(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../scenarios")
        .join(name)
}

fn load_with(name: &str, set: &[&str]) -> Result<Scenario, String> {
    let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
    Scenario::load_with(&shipped(name), &set).map_err(|e| e.to_string())
}

/// Two routes, given out of time order: the north-sea route's first leg alone
/// at 50 s, and at 100 s a track 150 m east of it turning to the east.
const ROUTES: &str = "pilot.routes = [{ at_s = 100.0, name = \"DETOUR\", waypoints_m = [[0.0, 150.0], [4000.0, 150.0], [6000.0, 2000.0]] }, { at_s = 50.0, waypoints_m = [[0.0, 0.0], [5000.0, 0.0]] }]";

fn sail(set: &[&str], duration_s: f64) -> (ClosedLoop, Vec<scenario::Row>) {
    let s = load_with("north-sea-pilot.toml", set).unwrap();
    let env = Environment::new(&s.file.environment, &s.ship, &s.path).unwrap();
    let mut lp = ClosedLoop::new(&s, ControllerKind::Helm, env).unwrap();
    let rows = (0..s.periods(duration_s)).map(|_| lp.step()).collect();
    (lp, rows)
}

#[test]
fn a_scripted_route_is_offered_at_its_time_and_steered_once_accepted() {
    let actions = "pilot.actions = [{ at_s = 0.0, command = \"track\" }, { at_s = 110.0, command = \"accept-route\", route = 2 }]";
    let (lp, rows) = sail(&[actions, ROUTES], 200.0);
    let plain = "pilot.actions = [{ at_s = 0.0, command = \"track\" }]";
    let (_, without) = sail(&[plain], 110.0);
    let ev: Vec<Event> = lp
        .pilot_events
        .iter()
        .map(|e| pilot_wire::decode(e).unwrap())
        .collect();
    // Numbered in time order: the one at 50 s is 1, the detour at 100 s is 2
    // (offered later, it replaces 1 as the route waiting).
    let offered: Vec<(u64, u32, f64)> = ev
        .iter()
        .filter_map(|e| match *e {
            Event::RouteOffered {
                route,
                waypoints,
                t_s,
            } => Some((route, waypoints, t_s)),
            _ => None,
        })
        .collect();
    assert_eq!(offered.len(), 2, "{ev:?}");
    assert_eq!((offered[0].0, offered[0].1), (1, 2));
    assert_eq!((offered[1].0, offered[1].1), (2, 3));
    assert!((50.0..50.2).contains(&offered[0].2) && (100.0..100.2).contains(&offered[1].2));
    assert!(ev.iter().any(|e| matches!(
        e,
        Event::Accepted {
            command: Command::AcceptRoute { route: 2 },
            ..
        }
    )));
    // Until the acceptance the run is the run without the offers, to the bit;
    // from it the cross-track error is to the track 150 m east.
    let n = without.len() - 1;
    let bits = |r: &[scenario::Row]| format!("{r:?}");
    assert_eq!(bits(&rows[..n]), bits(&without[..n]));
    let e_y = |t: f64| rows.iter().find(|r| r.t_s >= t).unwrap().e_y_m;
    assert!(
        (e_y(110.5) - e_y(109.5) + 150.0).abs() < 10.0,
        "{} {}",
        e_y(109.5),
        e_y(110.5)
    );
    assert_eq!(
        lp.controller.pilot().map(pilot::Pilot::mode),
        Some(Mode::Track)
    );
}

#[test]
fn a_restarted_controller_finds_the_scripted_route_it_was_on() {
    let moved = "pilot.routes = [{ at_s = 10.0, waypoints_m = [[0.0, 500.0], [9000.0, 500.0]] }]";
    let s = load_with("north-sea-pilot.toml", &["pilot.actions = []", moved]).unwrap();
    let mut cfg = s.controller_config(ControllerKind::Helm, 100);
    cfg.resume_pilot_mode = Some(Mode::Track);
    cfg.resume_route_id = 1;
    cfg.resume = Some(control_proc::ControllerState::default());
    let mut st = control_proc::Steering::new(&cfg).unwrap();
    let env = Environment::new(&s.file.environment, &s.ship, &s.path).unwrap();
    let lp = ClosedLoop::new(&s, ControllerKind::Helm, env).unwrap();
    let c = st.answer(&lp.truth(), 0.0, &mut |_| {});
    assert_eq!((c.route, c.pilot_mode), (1, pilot_mode::TRACK));
    // The ship starts 100 m east of the scenario's first leg: 400 m west of this one.
    assert!((c.e_y_m + 400.0).abs() < 1.0, "{}", c.e_y_m);
}

#[test]
fn a_scripted_route_that_is_no_route_or_in_a_bridge_run_is_refused_naming_the_key() {
    let bad = [
        (
            "[{ at_s = 10.0, waypoints_m = [[0.0, 0.0]] }]",
            "pilot.routes[0].waypoints_m",
        ),
        (
            "[{ at_s = 10.0, waypoints_m = [[0.0, 0.0], [0.0, 0.0]] }]",
            "pilot.routes[0].waypoints_m",
        ),
        (
            "[{ at_s = 1.0e7, waypoints_m = [[0.0, 0.0], [1.0, 0.0]] }]",
            "pilot.routes[0].at_s",
        ),
    ];
    for (routes, key) in bad {
        let set = format!("pilot.routes = {routes}");
        let e = load_with("north-sea-pilot.toml", &[&set]).unwrap_err();
        assert!(e.contains(key), "{routes}: {e}");
    }
    let pilot = "pilot = { engage_max_cross_track_m = 5000.0, engage_max_course_difference_deg = 180.0, off_track_m = 100.0, course_difference_deg = 180.0, low_speed_mps = 0.0, early_course_change_s = 60.0, end_of_route_warning_s = 0.0, backup_navigator_after_s = 30.0, fallback = \"last-heading\", routes = [{ at_s = 1.0, waypoints_m = [[0.0, 0.0], [1000.0, 0.0]] }] }";
    let e = load_with("bridge-replay.toml", &[pilot]).unwrap_err();
    assert!(e.contains("pilot.routes") && e.contains("bridge"), "{e}");
}
