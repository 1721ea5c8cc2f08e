#![allow(clippy::unwrap_used)] // tests may panic on broken fixtures
//! The track-control system in the offline loop: the operator's scripted
//! actions taken at their step, the modes obeyed by the rudder, the alarms of
//! a route's turns, and a loop without a `[pilot]` exactly as before.

use std::path::{Path, PathBuf};

use control_proc::{pilot_wire, ControllerKind};
use ipc_types::{command_flags, pilot_mode};
use pilot::alarm::AlarmId;
use pilot::{AlarmChange, Event, Mode};
use plant_proc::Environment;
use scenario::{ClosedLoop, Scenario};

fn shipped(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../scenarios")
        .join(name)
}

fn load(set: &[&str]) -> Scenario {
    let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
    Scenario::load_with(&shipped("north-sea-pilot.toml"), &set).unwrap_or_else(|e| panic!("{e}"))
}

fn sail(s: &Scenario, kind: ControllerKind, duration_s: f64) -> (ClosedLoop, Vec<scenario::Row>) {
    let env = Environment::new(&s.file.environment, &s.ship, &s.path).unwrap();
    let mut lp = ClosedLoop::new(s, kind, env).unwrap();
    let rows = (0..s.periods(duration_s)).map(|_| lp.step()).collect();
    (lp, rows)
}

fn events(lp: &ClosedLoop) -> Vec<Event> {
    lp.pilot_events
        .iter()
        .map(|e| pilot_wire::decode(e).unwrap())
        .collect()
}

fn mode_at(rows_cmds: &ClosedLoop) -> Option<Mode> {
    rows_cmds.controller.pilot().map(pilot::Pilot::mode)
}

#[test]
fn the_officers_script_is_obeyed_at_its_steps_and_every_indication_is_acknowledged() {
    let s = load(&[]);
    let (lp, rows) = sail(&s, ControllerKind::Helm, s.file.duration_s);
    let ev = events(&lp);
    let modes: Vec<(Mode, bool)> = ev
        .iter()
        .filter_map(|e| match *e {
            Event::ModeChanged {
                to, by_operator, ..
            } => Some((to, by_operator)),
            _ => None,
        })
        .collect();
    // Engaged, a heading, another, track again, and heading control at the end
    // of the route: only the last is not the operator's.
    assert_eq!(modes.len(), 5, "{modes:?}");
    assert_eq!(modes[0], (Mode::Track, true));
    assert!(
        matches!(modes[1], (Mode::Heading { set_rad }, true) if (set_rad.to_degrees() - 92.0).abs() < 1e-9)
    );
    assert_eq!(modes[3], (Mode::Track, true));
    assert!(matches!(modes[4], (Mode::Heading { .. }, false)));
    assert_eq!(
        mode_at(&lp).map(|m| matches!(m, Mode::Heading { .. })),
        Some(true)
    );
    // The early re-engage was refused, off the track by more than the limit.
    let refused: Vec<_> = ev
        .iter()
        .filter_map(|e| match e {
            Event::Refused { t_s, reason, .. } => Some((*t_s, *reason)),
            _ => None,
        })
        .collect();
    assert_eq!(refused.len(), 1, "{refused:?}");
    assert!(
        matches!(refused[0].1, pilot::Refusal::OffTrack { cross_track_m } if cross_track_m > 200.0),
        "{refused:?}"
    );
    // Three turns, each announced before its wheel-over point and then begun,
    // and nobody had to call the back-up navigator.
    let raised = |id: AlarmId| {
        ev.iter()
            .filter(|e| matches!(e, Event::Alarm { alarm, change: AlarmChange::Raised, .. } if *alarm == id))
            .count()
    };
    assert_eq!(raised(AlarmId::EarlyCourseChange), 3);
    assert_eq!(raised(AlarmId::CourseChange), 3);
    assert_eq!(raised(AlarmId::EndOfRouteReached), 1);
    assert!(!ev.iter().any(|e| matches!(
        e,
        Event::Alarm {
            change: AlarmChange::BackupNavigator,
            ..
        }
    )));
    // In heading control the rudder is the heading loop's, flagged: the observer
    // does not adapt on it; the ship holds the set heading.
    let k = s.periods(2790.0) as usize;
    assert!((rows[k].psi_deg - 92.0).abs() < 1.0, "{}", rows[k].psi_deg);
}

#[test]
fn standby_gives_no_order_and_the_early_warning_comes_a_minute_ahead() {
    let s = load(&["pilot.actions = [{ at_s = 0.0, command = \"track\" }, { at_s = 100.0, command = \"standby\" }]"]);
    let env = Environment::new(&s.file.environment, &s.ship, &s.path).unwrap();
    let mut lp = ClosedLoop::new(&s, ControllerKind::Smc, env).unwrap();
    let state = |lp: &ClosedLoop| lp.truth();
    let mut standby_flags = 0;
    for k in 0..s.periods(200.0) {
        let st = state(&lp);
        let mut probe = lp.controller.clone();
        let c = probe.answer(&st, 0.0, &mut |_| {});
        if k > s.periods(101.0) {
            standby_flags |= c.flags;
            assert_eq!(c.pilot_mode, pilot_mode::STANDBY);
            assert_eq!(c.command_rad, 0.0);
        }
        lp.step();
    }
    assert_ne!(standby_flags & command_flags::STANDBY, 0);
    assert_ne!(standby_flags & command_flags::NOT_TRACKING, 0);
    // Engaged for the whole route: the early indication at least 60 s of
    // sailing before the course change itself.
    let s = load(&["pilot.actions = [{ at_s = 0.0, command = \"track\" }]"]);
    let (lp, _) = sail(&s, ControllerKind::Smc, 700.0);
    let ev = events(&lp);
    let at = |id: AlarmId| {
        ev.iter().find_map(|e| match *e {
            Event::Alarm {
                t_s,
                alarm,
                change: AlarmChange::Raised,
            } if alarm == id => Some(t_s),
            _ => None,
        })
    };
    let (early, change) = (
        at(AlarmId::EarlyCourseChange).unwrap(),
        at(AlarmId::CourseChange).unwrap(),
    );
    assert!(
        change - early >= 59.0 && change - early <= 70.0,
        "{early} {change}"
    );
}

#[test]
fn without_a_pilot_the_loop_is_as_it_was_and_engaged_at_once_it_is_the_same() {
    let s = load(&[
        "pilot.actions = [{ at_s = 0.0, command = \"track\" }]",
        "duration_s = 400.0",
    ]);
    let mut plain = s.clone();
    plain.file.pilot = None;
    for kind in [ControllerKind::Helm, ControllerKind::AfsmcFtdo] {
        let (_, a) = sail(&plain, kind, 400.0);
        let (lp, b) = sail(&s, kind, 400.0);
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(&b) {
            assert_eq!(format!("{x:?}"), format!("{y:?}"), "{kind:?}");
        }
        assert!(!lp.pilot_events.is_empty());
    }
}

#[test]
fn a_bad_pilot_table_is_refused_naming_the_key() {
    let set: Vec<String> = vec!["pilot.early_course_change_s = 30.0".into()];
    let e = Scenario::load_with(&shipped("north-sea-pilot.toml"), &set)
        .unwrap_err()
        .to_string();
    assert!(e.contains("pilot.early_course_change_s"), "{e}");
    let set: Vec<String> = vec!["pilot.actions = [{ at_s = 99999.0, command = \"track\" }]".into()];
    let e = Scenario::load_with(&shipped("north-sea-pilot.toml"), &set)
        .unwrap_err()
        .to_string();
    assert!(e.contains("pilot.actions[0].at_s"), "{e}");
    let set: Vec<String> =
        vec!["pilot.actions = [{ at_s = 1.0, command = \"steer-left\" }]".into()];
    assert!(Scenario::load_with(&shipped("north-sea-pilot.toml"), &set).is_err());
}

/// A route offered while the loop runs (as the bridge offers a plotter's):
/// nothing changes until the operator accepts it; in track control a route
/// the ship is far from is refused and the old one stays; one it is near
/// becomes the track at once.
#[test]
fn an_offered_route_is_the_track_only_once_accepted_and_only_where_it_could_be_engaged() {
    use ipc_types::{PilotEvent, RouteOffer, LAYOUT_VERSION};
    let s = load(&["pilot.actions = [{ at_s = 0.0, command = \"track\" }]"]);
    let env = Environment::new(&s.file.environment, &s.ship, &s.path).unwrap();
    let mut lp = ClosedLoop::new(&s, ControllerKind::Helm, env).unwrap();
    for _ in 0..100 {
        lp.step();
    }
    let offer = |id: u64, east_m: f64, count: u32| {
        let mut o = RouteOffer {
            layout_version: LAYOUT_VERSION,
            count,
            id,
            ..RouteOffer::default()
        };
        o.waypoints_m[0] = [0.0, east_m];
        o.waypoints_m[1] = [8000.0, east_m];
        o.waypoints_m[2] = [9000.0, east_m + 3000.0];
        o
    };
    let mut got: Vec<PilotEvent> = Vec::new();
    let accept =
        |route: u64| pilot_wire::command_sample(pilot::Command::AcceptRoute { route }, 9, 2);
    let truth = lp.truth();
    let c = &mut lp.controller;
    // Not a route: nothing happens.
    c.offer(&offer(1, 1000.0, 1), &truth, &mut |e| got.push(e));
    assert!(got.is_empty());
    // 900 m from the ship: offered, waiting, refused in track control.
    c.offer(&offer(2, 1000.0, 3), &truth, &mut |e| got.push(e));
    c.operator(&accept(7), &truth, &mut |e| got.push(e));
    c.operator(&accept(2), &truth, &mut |e| got.push(e));
    let ev: Vec<Event> = got.iter().map(|e| pilot_wire::decode(e).unwrap()).collect();
    assert!(
        matches!(
            ev[0],
            Event::RouteOffered {
                route: 2,
                waypoints: 3,
                ..
            }
        ),
        "{ev:?}"
    );
    assert!(
        matches!(
            ev[1],
            Event::Refused {
                reason: pilot::Refusal::NoSuchRoute,
                ..
            }
        ),
        "{ev:?}"
    );
    assert!(
        matches!(
            ev[2],
            Event::Refused {
                reason: pilot::Refusal::OffTrack { .. },
                ..
            }
        ),
        "{ev:?}"
    );
    let before = lp.step();
    assert!(
        (before.e_y_m.abs()) < 150.0,
        "still the scenario's track: {}",
        before.e_y_m
    );
    // 100 m to port of the ship: accepted, the track from the next step.
    let truth = lp.truth();
    got.clear();
    lp.controller
        .offer(&offer(3, truth.y_m - 100.0, 3), &truth, &mut |e| {
            got.push(e)
        });
    lp.controller
        .operator(&accept(3), &truth, &mut |e| got.push(e));
    let ev: Vec<Event> = got.iter().map(|e| pilot_wire::decode(e).unwrap()).collect();
    assert!(
        matches!(
            ev[1],
            Event::Accepted {
                command: pilot::Command::AcceptRoute { route: 3 },
                ..
            }
        ),
        "{ev:?}"
    );
    let row = lp.step();
    assert!(
        (row.e_y_m - 100.0).abs() < 5.0,
        "the new track, 100 m to port: {}",
        row.e_y_m
    );
    let c = lp.controller.answer(&lp.truth(), 0.0, &mut |_| {});
    assert_eq!((c.route, c.route_offered), (3, 0));
}

/// A controller restarted after the operator accepted a live route resumes on
/// it (the supervisor hands it the route with the saved state), not on the
/// scenario's.
#[test]
fn a_restarted_controller_resumes_on_the_route_accepted() {
    use control_proc::process::ResumedRoute;
    let s = load(&["pilot.actions = []"]);
    let mut cfg = s.controller_config(ControllerKind::Helm, 100);
    cfg.resume_pilot_mode = Some(Mode::Track);
    cfg.resume_route = Some(ResumedRoute {
        id: 4,
        waypoints_m: vec![[0.0, 500.0], [9000.0, 500.0]],
    });
    cfg.resume = Some(control_proc::ControllerState::default());
    let mut st = control_proc::Steering::new(&cfg).unwrap();
    let env = Environment::new(&s.file.environment, &s.ship, &s.path).unwrap();
    let lp = ClosedLoop::new(&s, ControllerKind::Helm, env).unwrap();
    let c = st.answer(&lp.truth(), 0.0, &mut |_| {});
    assert_eq!((c.route, c.pilot_mode), (4, pilot_mode::TRACK));
    // The ship starts 100 m east of the scenario's first leg: 400 m west of this one.
    assert!((c.e_y_m + 400.0).abs() < 1.0, "{}", c.e_y_m);
}
