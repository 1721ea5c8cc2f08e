//! Routes offered while the loop runs (a chart plotter's, through the bridge):
//! checked, kept waiting, and made the track only when the operator accepts
//! one. In track control an accepted route must meet the engage conditions
//! where the ship is, as engaging does; otherwise the acceptance is refused
//! with the reason and the old route stays. In every mode a route with a turn
//! that fails the route check (`crate::route_check`) is refused: a plotter's
//! route with sharp turns between short legs would have its radii cut to fit,
//! and the ship could not be held on them.

use helm_math::{Path, MAX_WAYPOINTS};
use ipc_types::{PilotEvent, RouteOffer, ShipState, LAYOUT_VERSION, MAX_ROUTE_WAYPOINTS};
use pilot::{Command, Mode, Pilot, ScriptedRoute};

use super::Steering;
use crate::pilot_wire::{self, Origin};

/// A route waiting for the operator.
#[derive(Debug, Clone, Copy)]
pub(super) struct Waiting {
    /// Its number.
    pub id: u64,
    /// The track it would be, its turns planned.
    pub path: Path,
    /// Its most demanding turn, if that fails the route check.
    pub too_tight: Option<helm_math::TightestTurn>,
}

/// The track of an offer, its turns planned with `radius_m` (0: corners);
/// `None` for an offer that is no route (another layout, too few or too many
/// waypoints, a value that is not a number, two waypoints at one place).
pub(super) fn path_of(o: &RouteOffer, radius_m: f64) -> Option<Path> {
    let n = o.count as usize;
    let usable = o.layout_version == LAYOUT_VERSION
        && o.id > 0
        && (2..=MAX_ROUTE_WAYPOINTS.min(MAX_WAYPOINTS)).contains(&n)
        && o.waypoints_m[..n].iter().flatten().all(|v| v.is_finite());
    if !usable {
        return None;
    }
    let mut radii = [0.0; MAX_WAYPOINTS];
    radii[1..n - 1].fill(radius_m);
    Path::new(&o.waypoints_m[..n])
        .ok()
        .map(|p| p.with_turn_radii(&radii[..n]))
}

/// Scripted route `r` as the offer numbered `id`.
pub(super) fn scripted_offer(r: &ScriptedRoute, id: u64) -> RouteOffer {
    let mut o = crate::process::route_offer(id, &r.waypoints_m);
    // Zero-padded UTF-8: cut at a character's boundary, one byte left for the end.
    let mut n = r.name.len().min(o.name.len() - 1);
    while !r.name.is_char_boundary(n) {
        n -= 1;
    }
    o.name[..n].copy_from_slice(&r.name.as_bytes()[..n]);
    o
}

/// The scripted routes in time order (their numbers are their places in it,
/// from 1), and how many of them come before `start_s`.
pub(super) fn scripted(routes: &[ScriptedRoute], start_s: f64) -> (Vec<ScriptedRoute>, usize) {
    let mut v = routes.to_vec();
    v.sort_by(|a, b| a.at_s.total_cmp(&b.at_s));
    let before = v.iter().take_while(|r| r.at_s < start_s).count();
    (v, before)
}

impl Steering {
    /// Offers the scripted routes due at state `s`, as the bridge offers a
    /// plotter's.
    pub(super) fn offer_scripted(&mut self, s: &ShipState, emit: &mut dyn FnMut(PilotEvent)) {
        while let Some(r) = self
            .scripted
            .get(self.next_scripted)
            .filter(|r| r.at_s <= s.t_s)
        {
            let o = scripted_offer(r, self.next_scripted as u64 + 1);
            self.next_scripted += 1;
            self.offer(&o, s, emit);
        }
    }

    /// A route offered at state `s`: kept for the operator (announced through
    /// the pilot) if it is one; a loop without a pilot has nobody to accept it.
    pub fn offer(&mut self, o: &RouteOffer, s: &ShipState, emit: &mut dyn FnMut(PilotEvent)) {
        let Some(path) = path_of(o, self.cfg.live_route_turn_radius_m) else {
            return;
        };
        let Some(p) = self.pilot.as_mut() else {
            return;
        };
        let too_tight = self.cfg.live_route_check.and_then(|c| {
            c.failing(
                &path,
                &self.cfg.control.design_model,
                self.cfg.rudder_limit_rad,
            )
        });
        self.waiting = Some(Waiting {
            id: o.id,
            path,
            too_tight,
        });
        let mut send = pilot_wire::numbered(&mut self.events, s.sequence, Origin::NONE, emit);
        p.offer(o.id, o.count, s.t_s, &mut send);
    }

    /// Whether accepting a route must be refused before the pilot hears of it:
    /// a turn that fails the route check; in track control, the ship too far
    /// from it or off its course.
    pub(super) fn route_refusal(&self, command: Command, s: &ShipState) -> Option<pilot::Refusal> {
        let Command::AcceptRoute { route } = command else {
            return None;
        };
        let w = self.waiting.filter(|w| w.id == route)?;
        let p = self.pilot.as_ref()?;
        if let Some(t) = w.too_tight {
            return Some(pilot::Refusal::TurnTooTight {
                waypoint: t.waypoint as u32 + 1,
                rudder_share: t.rudder_share,
            });
        }
        if p.mode() != Mode::Track {
            return None;
        }
        let candidate = self.controller.with_path(w.path);
        p.track_refusal(&super::seen_on(&candidate, false, s))
    }

    /// After the pilot accepted route `route`: it is the track from now on,
    /// taken up where the ship is at the next step of track control.
    pub(super) fn take_route(&mut self, route: u64) {
        if let Some(w) = self.waiting.filter(|w| w.id == route) {
            self.controller = self.controller.with_path(w.path);
            self.tracking = false;
            self.route = w.id;
            self.waiting = None;
        }
    }

    /// The route waiting and the route in force, for the command sample.
    pub(super) fn routes(&self) -> (u64, u64) {
        let offered = self.pilot.as_ref().and_then(Pilot::offered).unwrap_or(0);
        (offered, self.route)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_scripted_route_keeps_its_waypoints_and_a_name_cut_at_a_character() {
        let r = ScriptedRoute {
            at_s: 0.0,
            // 30 bytes, then a two-byte character across the 31-byte limit.
            name: format!("{}ø and more", "x".repeat(30)),
            waypoints_m: vec![[0.0, 0.0], [100.0, 50.0]],
        };
        let o = scripted_offer(&r, 3);
        assert_eq!((o.id, o.count), (3, 2));
        assert_eq!(o.waypoints_m[1], [100.0, 50.0]);
        let end = o.name.iter().position(|b| *b == 0).unwrap();
        assert_eq!(std::str::from_utf8(&o.name[..end]).unwrap(), "x".repeat(30));
    }
}
