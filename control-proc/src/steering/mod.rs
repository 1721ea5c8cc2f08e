//! The controller with its track-control system: what answers each state in
//! the loop and offline alike. Without a `[pilot]` it is the controller as it
//! always was (every state steered along the route). With one, the pilot
//! decides who steers: in track control the controller steps; in heading
//! control every controller holds the set heading with one heading loop
//! ([`helm::hold`]; the paper's laws are path-following laws and have no
//! heading mode); in standby no rudder order leaves (the sample says so, and
//! its rudder is midships). Scripted operator actions are taken at the first
//! state at or after their time, so a run and its offline twin take them at the
//! same step.

use helm_math::PathError;
use ipc_types::{command_flags, pilot_event, state_flags, PilotCommand, PilotEvent, RudderCommand};
use ipc_types::{pilot_mode, ShipState};
use pilot::{Action, Command, Event, Mode, Pilot, Seen};

use crate::helm;
use crate::pilot_wire::{self, Origin};
use crate::process::{
    command_sample, input_from, refusal_sample, steerable, ControllerProcessConfig,
};
use crate::Controller;

mod routes;

/// The controller and, with a `[pilot]`, its track-control system.
#[derive(Debug, Clone)]
pub struct Steering {
    controller: Controller,
    pilot: Option<Pilot>,
    actions: Vec<Action>,
    next_action: usize,
    cfg: ControllerProcessConfig,
    /// The rudder last ordered, whatever the mode (rad).
    last_command_rad: Option<f64>,
    /// The mode of the last answer was track control (or there is no pilot).
    tracking: bool,
    /// Events published so far.
    events: u64,
    /// A route offered, waiting for the operator.
    waiting: Option<routes::Waiting>,
    /// The route in force (0: the scenario's).
    route: u64,
    /// The scenario's scripted routes in time order, and the next to offer.
    scripted: Vec<pilot::ScriptedRoute>,
    next_scripted: usize,
}

impl Steering {
    /// The controller of `cfg`, with its pilot if `cfg` has one (in standby, the
    /// scripted actions waiting).
    pub fn new(cfg: &ControllerProcessConfig) -> Result<Steering, PathError> {
        let mut actions = cfg.pilot.as_ref().map_or(Vec::new(), |p| p.actions.clone());
        actions.sort_by(|a, b| a.at_s.total_cmp(&b.at_s));
        // A restarted controller resumes in the mode it had, and the actions
        // of the steps already answered are not taken again.
        let start_s = cfg.start_sequence as f64 * cfg.period_s;
        let next_action = actions.iter().take_while(|a| a.at_s < start_s).count();
        let routes = cfg.pilot.as_ref().map_or(&[][..], |p| &p.routes[..]);
        let (scripted, next_scripted) = routes::scripted(routes, start_s);
        let mut pilot = cfg.pilot.as_ref().map(|p| Pilot::new(p.limits));
        if let (Some(p), Some(m)) = (pilot.as_mut(), cfg.resume_pilot_mode) {
            p.resume(m);
        }
        // Engaging track control takes the track up where the ship is; a
        // controller resumed in track control carries on from its saved state.
        let tracking = pilot
            .as_ref()
            .is_none_or(|p| p.mode() == Mode::Track && cfg.resume.is_some());
        // A route accepted before a restart is the track again, and the saved
        // state (its leg, integral, previous sample) is the state on it.
        let mut controller = cfg.build()?;
        let mut route = 0;
        let offer = cfg.resume_route.as_ref().map(|r| r.offer()).or_else(|| {
            let k = (cfg.resume_route_id as usize).checked_sub(1)?;
            Some(routes::scripted_offer(
                scripted.get(k)?,
                cfg.resume_route_id,
            ))
        });
        let resumed = offer
            .and_then(|o| routes::path_of(&o, cfg.live_route_turn_radius_m).map(|p| (o.id, p)));
        if let Some((id, path)) = resumed {
            controller = controller.with_path(path);
            if let Some(st) = cfg.resume {
                controller.set_state(st);
            }
            route = id;
        }
        Ok(Steering {
            controller,
            pilot,
            actions,
            next_action,
            cfg: cfg.clone(),
            last_command_rad: None,
            tracking,
            events: cfg.resume_pilot_events,
            waiting: None,
            route,
            scripted,
            next_scripted,
        })
    }

    /// The controller.
    pub fn controller(&self) -> &Controller {
        &self.controller
    }

    /// The controller, to restore a saved state.
    pub fn controller_mut(&mut self) -> &mut Controller {
        &mut self.controller
    }

    /// The pilot, if the scenario has one.
    pub fn pilot(&self) -> Option<&Pilot> {
        self.pilot.as_ref()
    }

    /// What the pilot sees in state `s`: the sensors' validity from its flags,
    /// the track from the leg being steered (in track control) or the one it
    /// would be taken up on.
    pub fn seen(&self, s: &ShipState) -> Seen {
        seen_on(&self.controller, self.tracking, s)
    }

    /// An operator's command sample, at state `s`; its reply (and any change
    /// it makes) goes to `emit`. A loop without a pilot refuses it, saying so.
    pub fn operator(&mut self, c: &PilotCommand, s: &ShipState, emit: &mut dyn FnMut(PilotEvent)) {
        let reason = match (&self.pilot, pilot_wire::command_of(c)) {
            (None, _) => pilot_event::reason::NO_PILOT,
            (Some(_), None) => pilot_event::reason::UNKNOWN_COMMAND,
            (Some(_), Some(command)) => {
                let from = Origin {
                    id: c.id,
                    origin: c.origin,
                };
                self.command(command, s, from, emit);
                return;
            }
        };
        self.events += 1;
        emit(pilot_wire::unreadable(
            c,
            reason,
            s.t_s,
            (self.events, s.sequence),
        ));
    }

    fn command(
        &mut self,
        command: Command,
        s: &ShipState,
        from: Origin,
        emit: &mut dyn FnMut(PilotEvent),
    ) {
        let seen = self.seen(s);
        let refusal = self.route_refusal(command, s);
        let Some(p) = self.pilot.as_mut() else {
            return;
        };
        let mut accepted_route = None;
        {
            let mut numbered = pilot_wire::numbered(&mut self.events, s.sequence, from, emit);
            let mut send = |e: Event| {
                if let Event::Accepted {
                    command: Command::AcceptRoute { route },
                    ..
                } = e
                {
                    accepted_route = Some(route);
                }
                numbered(e);
            };
            match refusal {
                Some(reason) => send(Event::Refused {
                    t_s: s.t_s,
                    command,
                    reason,
                }),
                None => p.command(command, &seen, &mut send),
            }
        }
        if let Some(route) = accepted_route {
            self.take_route(route);
        }
    }

    /// Command k answering state `s` with the observer's `delta_hat`: the
    /// scripted actions due, the pilot's step, then the rudder of its mode.
    pub fn answer(
        &mut self,
        s: &ShipState,
        delta_hat: f64,
        emit: &mut dyn FnMut(PilotEvent),
    ) -> RudderCommand {
        self.offer_scripted(s, emit);
        while let Some(a) = self
            .actions
            .get(self.next_action)
            .copied()
            .filter(|a| a.at_s <= s.t_s)
        {
            self.next_action += 1;
            let from = Origin {
                id: 0,
                origin: pilot_event::origin::SCRIPT,
            };
            self.command(a.command, s, from, emit);
        }
        // Without a pilot nothing looks at the track beyond the controller's
        // own step, so nothing else is computed.
        let seen = self.pilot.is_some().then(|| self.seen(s));
        if let (Some(p), Some(seen)) = (self.pilot.as_mut(), &seen) {
            let mut send = pilot_wire::numbered(&mut self.events, s.sequence, Origin::NONE, emit);
            p.step(seen, &mut send);
        }
        let mode = self.pilot.as_ref().map(Pilot::mode);
        let mut c = match (mode, &seen) {
            (Some(Mode::Heading { set_rad }), Some(seen)) => self.hold(s, set_rad, seen, delta_hat),
            (Some(Mode::Standby), Some(seen)) => self.standby(s, seen, delta_hat),
            _ => self.track(s, delta_hat),
        };
        self.tracking = matches!(mode, None | Some(Mode::Track));
        self.last_command_rad = Some(c.command_rad);
        self.status(&mut c, mode);
        c
    }

    /// Track control: the controller's step (taking the track up again if the
    /// last answer was in another mode), or the safe rudder on stale inputs.
    fn track(&mut self, s: &ShipState, delta_hat: f64) -> RudderCommand {
        if !steerable(s) {
            let held = self.controller.state();
            return refusal_sample(s, &held, self.cfg.stale_input_rudder_rad, delta_hat);
        }
        if !self.tracking {
            self.controller.rejoin(s.x_m, s.y_m);
        }
        let out = self
            .controller
            .step(&input_from(s, delta_hat), self.cfg.period_s);
        command_sample(&out, s, delta_hat)
    }

    /// A sample that is not a control step: the controller's state carried,
    /// the track's errors for the record.
    fn not_tracking(
        &self,
        s: &ShipState,
        seen: &Seen,
        delta_hat: f64,
        rudder_rad: f64,
    ) -> RudderCommand {
        let held = self.controller.state();
        let mut c = refusal_sample(s, &held, rudder_rad, delta_hat);
        c.flags = command_flags::NOT_TRACKING;
        c.e_y_m = seen.cross_track_m;
        c.e_psi_rad = seen.course_difference_rad;
        c
    }

    /// Heading control on `set_rad`: one heading loop for every controller,
    /// within the rudder's limit and rate; the safe rudder without a heading.
    fn hold(&mut self, s: &ShipState, set_rad: f64, seen: &Seen, delta_hat: f64) -> RudderCommand {
        let cfg = &self.cfg;
        if !(seen.heading_valid && s.r_radps.is_finite()) {
            let mut c = self.not_tracking(s, seen, delta_hat, cfg.stale_input_rudder_rad);
            c.flags |= command_flags::STALE_INPUT;
            return c;
        }
        let speed = if seen.speed_valid {
            seen.speed_mps
        } else {
            0.0
        };
        let (demand, _) = helm::hold(
            s.heading_rad,
            set_rad,
            (speed, s.r_radps),
            &cfg.control.design_model,
            &cfg.control.helm,
            &cfg.ship,
        );
        let (command, _) = helm::limit(
            demand,
            self.last_command_rad,
            cfg.rudder_limit_rad,
            &cfg.ship,
            cfg.period_s,
        );
        let mut c = self.not_tracking(s, seen, delta_hat, command);
        c.demand_rad = demand;
        c.heading_desired_rad = set_rad;
        if demand.abs() > cfg.rudder_limit_rad {
            c.flags |= command_flags::SATURATED;
        }
        c
    }

    /// Standby: no order; midships in the sample.
    fn standby(&self, s: &ShipState, seen: &Seen, delta_hat: f64) -> RudderCommand {
        let mut c = self.not_tracking(s, seen, delta_hat, 0.0);
        c.flags |= command_flags::STANDBY;
        c
    }

    /// The pilot's mode and alarms into the sample.
    fn status(&self, c: &mut RudderCommand, mode: Option<Mode>) {
        let (code, set) = mode.map_or((pilot_mode::NONE, 0.0), pilot_wire::mode_code);
        let (active, unack) = self.pilot.as_ref().map_or((0, 0), Pilot::masks);
        c.pilot_mode = code;
        c.set_heading_rad = set;
        c.alarms_active = active;
        c.alarms_unacknowledged = unack;
        c.pilot_events = self.events;
        (c.route_offered, c.route) = self.routes();
    }
}

/// What the pilot sees in state `s` with controller `c`: on the leg being
/// steered when `tracking`, else on the leg it would take the track up on.
fn seen_on(c: &Controller, tracking: bool, s: &ShipState) -> Seen {
    let f = |bit: u32| s.flags & bit != 0;
    let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
    let speed = s.u_ground_mps.hypot(s.v_ground_mps);
    let segment = if tracking {
        c.state().segment
    } else {
        c.rejoin_segment(s.x_m, s.y_m)
    };
    let view = c.track_view(segment, (s.x_m, s.y_m, s.heading_rad), speed);
    Seen {
        t_s: s.t_s,
        position_valid: f(state_flags::POSITION_FRESH) && finite(&[s.x_m, s.y_m]),
        heading_valid: f(state_flags::HEADING_FRESH) && finite(&[s.heading_rad]),
        speed_valid: f(state_flags::VELOCITY_FRESH) && finite(&[s.u_ground_mps, s.v_ground_mps]),
        heading_rad: s.heading_rad,
        speed_mps: speed,
        cross_track_m: view.cross_m,
        course_difference_rad: view.course_difference_rad,
        to_wheel_over_s: view.to_wheel_over_s,
        to_end_s: view.to_end_s,
        end_reached: view.end_reached,
    }
}
