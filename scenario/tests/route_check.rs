#![allow(clippy::unwrap_used)] // tests may panic on broken fixtures
//! The route check: a planned turn whose radius had to be cut between short
//! legs asks more rudder than the ship can give while it is eased onto the arc;
//! the scenario names it, and a route offered while the loop runs with such a
//! turn cannot be accepted, in any mode.

use std::path::{Path, PathBuf};

use control_proc::{pilot_wire, ControllerKind};
use ipc_types::{PilotEvent, RouteOffer, LAYOUT_VERSION};
use pilot::{Command, Event, Refusal};
use plant_proc::Environment;
use scenario::{ClosedLoop, Scenario};

fn shipped(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../scenarios")
        .join(name)
}

fn load(name: &str, set: &[&str]) -> Scenario {
    let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
    Scenario::load_with(&shipped(name), &set).unwrap_or_else(|e| panic!("{e}"))
}

/// A right-angle turn to starboard between legs of `leg_m`, from (north, east).
fn right_angle(leg_m: f64, [x, y]: [f64; 2]) -> [[f64; 2]; 3] {
    [[x, y], [x + leg_m, y], [x + leg_m, y + leg_m]]
}

#[test]
fn a_turn_the_ship_cannot_be_held_on_is_named_and_a_roomy_one_is_not() {
    let radius = ["guidance.turns.plan = \"radius\""];
    let roomy = load("sharp-turns.toml", &radius);
    let t = roomy.tightest_turn().unwrap();
    assert!(t.rudder_share <= 0.9, "{t:?}");
    assert!(!roomy.notices.iter().any(|n| n.contains("route check")));
    let wps = right_angle(1600.0, [0.0, 0.0]);
    let set = format!("guidance.waypoints_m = {wps:?}");
    let tight = load("sharp-turns.toml", &[radius[0], &set]);
    let t = tight.tightest_turn().unwrap();
    assert_eq!(t.waypoint, 1);
    assert!(t.rudder_share > 1.0, "{t:?}");
    let said: Vec<_> = tight
        .notices
        .iter()
        .filter(|n| n.contains("route check: the turn at WP2"))
        .collect();
    assert_eq!(said.len(), 1, "{:#?}", tight.notices);
    assert!(said[0].contains("route_check_rudder_share"), "{}", said[0]);
    // The corners of the paper's path are not checked: there is no arc.
    assert_eq!(load("sharp-turns.toml", &[]).tightest_turn(), None);
}

fn offer(id: u64, wps: &[[f64; 2]]) -> RouteOffer {
    let mut o = RouteOffer {
        layout_version: LAYOUT_VERSION,
        count: wps.len() as u32,
        id,
        ..RouteOffer::default()
    };
    o.waypoints_m[..wps.len()].copy_from_slice(wps);
    o
}

#[test]
fn a_live_route_with_a_turn_too_tight_is_refused_in_standby_and_the_old_track_stays() {
    // No action: the pilot stays in standby, where accepting is otherwise free.
    let s = load("north-sea-pilot.toml", &["pilot.actions = []"]);
    let env = Environment::new(&s.file.environment, &s.ship, &s.path).unwrap();
    let mut lp = ClosedLoop::new(&s, ControllerKind::Helm, env).unwrap();
    for _ in 0..10 {
        lp.step();
    }
    let truth = lp.truth();
    let here = [truth.x_m, truth.y_m];
    let mut got: Vec<PilotEvent> = Vec::new();
    let accept = |route: u64| pilot_wire::command_sample(Command::AcceptRoute { route }, 9, 2);
    let c = &mut lp.controller;
    c.offer(&offer(1, &right_angle(1600.0, here)), &truth, &mut |e| {
        got.push(e)
    });
    c.operator(&accept(1), &truth, &mut |e| got.push(e));
    let ev: Vec<Event> = got.iter().map(|e| pilot_wire::decode(e).unwrap()).collect();
    let Event::Refused {
        reason: Refusal::TurnTooTight {
            waypoint,
            rudder_share,
        },
        ..
    } = ev[1]
    else {
        panic!("{ev:?}");
    };
    assert_eq!(waypoint, 2);
    assert!(rudder_share > 0.9, "{rudder_share}");
    let words = Refusal::TurnTooTight {
        waypoint,
        rudder_share,
    }
    .to_string();
    assert!(
        words.contains("WP2") && words.contains("% of the rudder"),
        "{words}"
    );
    let cmd = c.answer(&truth, 0.0, &mut |_| {});
    assert_eq!(
        (cmd.route, cmd.route_offered),
        (0, 1),
        "the old track stays"
    );
    // The same turn between legs with room for its radius is accepted.
    got.clear();
    c.offer(&offer(2, &right_angle(9000.0, here)), &truth, &mut |e| {
        got.push(e)
    });
    c.operator(&accept(2), &truth, &mut |e| got.push(e));
    let ev: Vec<Event> = got.iter().map(|e| pilot_wire::decode(e).unwrap()).collect();
    assert!(matches!(ev[1], Event::Accepted { .. }), "{ev:?}");
    let cmd = c.answer(&truth, 0.0, &mut |_| {});
    assert_eq!(cmd.route, 2);
}
