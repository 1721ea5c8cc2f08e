use super::*;

fn cfg(fallback: Fallback) -> PilotConfig {
    PilotConfig {
        engage_max_cross_track_m: 200.0,
        engage_max_course_difference_deg: 30.0,
        off_track_m: 150.0,
        course_difference_deg: 30.0,
        low_speed_mps: 2.0,
        early_course_change_s: 60.0,
        end_of_route_warning_s: 120.0,
        backup_navigator_after_s: 30.0,
        fallback,
    }
}

/// On the track, every sensor valid, no turn ahead, far from the end.
fn on_track(t_s: f64) -> Seen {
    Seen {
        t_s,
        position_valid: true,
        heading_valid: true,
        speed_valid: true,
        heading_rad: 0.5,
        speed_mps: 7.0,
        cross_track_m: 10.0,
        course_difference_rad: 0.02,
        to_wheel_over_s: None,
        to_end_s: 3000.0,
        end_reached: false,
    }
}

fn events(p: &mut Pilot, f: impl FnOnce(&mut Pilot, &mut dyn FnMut(Event))) -> Vec<Event> {
    let mut out = Vec::new();
    f(p, &mut |e| out.push(e));
    out
}

fn engaged() -> Pilot {
    let mut p = Pilot::new(cfg(Fallback::LastHeading));
    events(&mut p, |p, e| p.command(Command::Track, &on_track(0.0), e));
    assert_eq!(p.mode(), Mode::Track);
    p
}

fn raised(ev: &[Event], id: AlarmId) -> bool {
    ev.iter().any(
        |e| matches!(e, Event::Alarm { alarm, change: AlarmChange::Raised, .. } if *alarm == id),
    )
}

/// The reason `command` was refused with, if it was refused (and nothing else
/// happened).
fn refusal(p: &mut Pilot, command: Command, seen: &Seen) -> Option<Refusal> {
    match events(p, |p, e| p.command(command, seen, e))[..] {
        [Event::Refused { reason, .. }] => Some(reason),
        _ => None,
    }
}

#[test]
fn track_control_engages_only_within_the_standards_conditions() {
    let mut p = Pilot::new(cfg(Fallback::LastHeading));
    let mut refused = |seen: Seen| refusal(&mut p, Command::Track, &seen);
    let far = refused(Seen {
        cross_track_m: 250.0,
        ..on_track(0.0)
    });
    assert!(matches!(far, Some(Refusal::OffTrack { .. })), "{far:?}");
    let unknown = refused(Seen {
        cross_track_m: f64::NAN,
        ..on_track(0.0)
    });
    assert!(
        matches!(unknown, Some(Refusal::OffTrack { .. })),
        "{unknown:?}"
    );
    let askew = refused(Seen {
        course_difference_rad: 0.7,
        ..on_track(0.0)
    });
    assert!(
        matches!(askew, Some(Refusal::CourseDifference { .. })),
        "{askew:?}"
    );
    let blind = refused(Seen {
        speed_valid: false,
        ..on_track(0.0)
    });
    let speed = Refusal::SensorInvalid {
        sensor: AlarmId::SpeedFailure,
    };
    assert_eq!(blind, Some(speed));
    assert_eq!(p.mode(), Mode::Standby);
    let ev = events(&mut p, |p, e| p.command(Command::Track, &on_track(1.0), e));
    assert_eq!(p.mode(), Mode::Track);
    assert!(
        matches!(
            ev[1],
            Event::ModeChanged {
                by_operator: true,
                to: Mode::Track,
                ..
            }
        ),
        "{ev:?}"
    );
}

#[test]
fn data_never_changes_the_mode_but_a_failed_sensor_and_the_end_of_route_do() {
    let mut p = engaged();
    // Off the track and slow: alarms, but track control stays on.
    let bad = Seen {
        cross_track_m: 400.0,
        speed_mps: 1.0,
        ..on_track(5.0)
    };
    let ev = events(&mut p, |p, e| p.step(&bad, e));
    assert!(
        raised(&ev, AlarmId::OffTrack) && raised(&ev, AlarmId::LowSpeed),
        "{ev:?}"
    );
    assert_eq!(p.mode(), Mode::Track);
    // The position lost: heading control on the last heading, said as not the operator's.
    let lost = Seen {
        position_valid: false,
        ..on_track(6.0)
    };
    let ev = events(&mut p, |p, e| p.step(&lost, e));
    assert!(raised(&ev, AlarmId::PositionFailure), "{ev:?}");
    assert_eq!(p.mode(), Mode::Heading { set_rad: 0.5 });
    assert!(ev.iter().any(|e| matches!(
        e,
        Event::ModeChanged {
            by_operator: false,
            ..
        }
    )));
    // Configured for midships: standby.
    let mut p = Pilot::new(cfg(Fallback::Midships));
    events(&mut p, |p, e| p.command(Command::Track, &on_track(0.0), e));
    events(&mut p, |p, e| p.step(&lost, e));
    assert_eq!(p.mode(), Mode::Standby);
    // The end of the route: heading control on the heading there.
    let mut p = engaged();
    let end = Seen {
        end_reached: true,
        heading_rad: 1.2,
        ..on_track(9.0)
    };
    let ev = events(&mut p, |p, e| p.step(&end, e));
    assert!(raised(&ev, AlarmId::EndOfRouteReached), "{ev:?}");
    assert_eq!(p.mode(), Mode::Heading { set_rad: 1.2 });
}

#[test]
fn a_course_change_is_announced_then_calls_the_backup_navigator_if_unacknowledged() {
    let mut p = engaged();
    let ahead = |t_s: f64, wop: f64| Seen {
        to_wheel_over_s: Some(wop),
        ..on_track(t_s)
    };
    assert!(events(&mut p, |p, e| p.step(&ahead(0.0, 90.0), e)).is_empty());
    let ev = events(&mut p, |p, e| p.step(&ahead(30.0, 60.0), e));
    assert!(raised(&ev, AlarmId::EarlyCourseChange), "{ev:?}");
    // Not acknowledged for 30 s: the back-up navigator, once.
    let ev = events(&mut p, |p, e| p.step(&ahead(60.0, 30.0), e));
    let backup = |ev: &[Event]| {
        ev.iter()
            .filter(|e| {
                matches!(
                    e,
                    Event::Alarm {
                        change: AlarmChange::BackupNavigator,
                        ..
                    }
                )
            })
            .count()
    };
    assert_eq!(backup(&ev), 1, "{ev:?}");
    assert_eq!(
        backup(&events(&mut p, |p, e| p.step(&ahead(70.0, 20.0), e))),
        0
    );
    // At the wheel-over point: the course change itself; the early one rectified
    // but still shown, since nobody acknowledged it.
    let ev = events(&mut p, |p, e| p.step(&ahead(90.0, 0.0), e));
    assert!(raised(&ev, AlarmId::CourseChange), "{ev:?}");
    assert!(p.alarm(AlarmId::EarlyCourseChange).shown());
    let ev = events(&mut p, |p, e| {
        p.command(
            Command::Ack {
                alarm: AlarmId::EarlyCourseChange,
            },
            &ahead(91.0, -1.0),
            e,
        )
    });
    assert!(
        matches!(
            ev[0],
            Event::Alarm {
                change: AlarmChange::Acknowledged,
                ..
            }
        ),
        "{ev:?}"
    );
    assert!(!p.alarm(AlarmId::EarlyCourseChange).shown());
    // Acknowledged in time: no back-up call.
    let ev = events(&mut p, |p, e| {
        p.command(
            Command::Ack {
                alarm: AlarmId::CourseChange,
            },
            &ahead(95.0, -5.0),
            e,
        )
    });
    assert!(
        matches!(ev[..], [Event::Alarm { .. }, Event::Accepted { .. }]),
        "{ev:?}"
    );
    assert_eq!(
        backup(&events(&mut p, |p, e| p.step(&ahead(130.0, -40.0), e))),
        0
    );
    let ev = events(&mut p, |p, e| {
        p.command(
            Command::Ack {
                alarm: AlarmId::OffTrack,
            },
            &on_track(131.0),
            e,
        )
    });
    assert!(
        matches!(
            ev[..],
            [Event::Refused {
                reason: Refusal::NothingToAcknowledge,
                ..
            }]
        ),
        "{ev:?}"
    );
}

#[test]
fn heading_control_needs_a_heading_and_a_real_set_heading() {
    let mut p = Pilot::new(cfg(Fallback::LastHeading));
    let blind = Seen {
        heading_valid: false,
        ..on_track(0.0)
    };
    let ev = events(&mut p, |p, e| {
        p.command(Command::Heading { set_deg: 90.0 }, &blind, e)
    });
    assert!(
        matches!(
            ev[..],
            [Event::Refused {
                reason: Refusal::NoHeading,
                ..
            }]
        ),
        "{ev:?}"
    );
    for bad in [f64::NAN, -1.0, 360.0, 1e9] {
        let ev = events(&mut p, |p, e| {
            p.command(Command::Heading { set_deg: bad }, &on_track(0.0), e)
        });
        assert!(
            matches!(
                ev[..],
                [Event::Refused {
                    reason: Refusal::BadHeading,
                    ..
                }]
            ),
            "{bad}: {ev:?}"
        );
    }
    events(&mut p, |p, e| {
        p.command(Command::Heading { set_deg: 90.0 }, &on_track(0.0), e)
    });
    assert_eq!(
        p.mode(),
        Mode::Heading {
            set_rad: 90f64.to_radians()
        }
    );
    // Track alarms do not apply outside track control; a lost heading does.
    let ev = events(&mut p, |p, e| {
        p.step(
            &Seen {
                cross_track_m: 900.0,
                ..on_track(1.0)
            },
            e,
        )
    });
    assert!(ev.is_empty(), "{ev:?}");
    let ev = events(&mut p, |p, e| {
        p.step(
            &Seen {
                heading_valid: false,
                ..on_track(2.0)
            },
            e,
        )
    });
    assert!(raised(&ev, AlarmId::HeadingFailure));
    assert_eq!(p.mode(), Mode::Standby);
}

#[test]
fn a_pilot_table_reads_its_limits_and_actions_and_refuses_a_stray_key() {
    let text = r#"
engage_max_cross_track_m = 200.0
engage_max_course_difference_deg = 30.0
off_track_m = 150.0
course_difference_deg = 30.0
low_speed_mps = 2.0
early_course_change_s = 60.0
end_of_route_warning_s = 120.0
backup_navigator_after_s = 30.0
fallback = "midships"
actions = [
  { at_s = 0.0, command = "track" },
  { at_s = 60.0, command = "heading", set_deg = 45.0 },
  { at_s = 90.0, command = "ack", alarm = "off-track" },
  { at_s = 95.0, command = "ack-all" },
]
"#;
    let s: PilotSetup = toml_like(text).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.limits.fallback, Fallback::Midships);
    assert_eq!(s.actions.len(), 4);
    assert_eq!(s.actions[1].command, Command::Heading { set_deg: 45.0 });
    let stray = text.replace("off_track_m", "off_trak_m");
    assert!(toml_like::<PilotSetup>(&stray).is_err());
}

fn toml_like<T: serde::de::DeserializeOwned>(text: &str) -> Result<T, String> {
    toml::from_str(text).map_err(|e| e.to_string())
}

#[test]
fn only_the_route_waiting_can_be_accepted_and_only_once() {
    let mut p = engaged();
    let accept = |route| Command::AcceptRoute { route };
    assert_eq!(
        refusal(&mut p, accept(1), &on_track(1.0)),
        Some(Refusal::NoSuchRoute)
    );
    let ev = events(&mut p, |p, e| p.offer(4, 6, 2.0, e));
    assert!(matches!(
        ev[..],
        [Event::RouteOffered {
            route: 4,
            waypoints: 6,
            ..
        }]
    ));
    // A newer offer replaces it.
    events(&mut p, |p, e| p.offer(5, 3, 3.0, e));
    assert_eq!(p.offered(), Some(5));
    assert_eq!(
        refusal(&mut p, accept(4), &on_track(4.0)),
        Some(Refusal::NoSuchRoute)
    );
    let ev = events(&mut p, |p, e| p.command(accept(5), &on_track(5.0), e));
    assert!(matches!(ev[..], [Event::Accepted { .. }]), "{ev:?}");
    assert_eq!((p.offered(), p.mode()), (None, Mode::Track));
    assert_eq!(
        refusal(&mut p, accept(5), &on_track(6.0)),
        Some(Refusal::NoSuchRoute)
    );
}
