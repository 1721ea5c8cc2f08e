//! Guidance plus the three sliding-mode controllers (docs/design/controller.md).

use helm_math::{
    GuidanceLaw, GuidedSurface, NomotoModel, Path, PathErrors, SlidingSurface, SwitchRule,
};
use serde::{Deserialize, Serialize};

use crate::fuzzy::FuzzyConfig;
use crate::helm::{self, HelmConfig, HelmMemory, ShipFacts};
use crate::rudder_filter::RudderFilter;

mod track_view;
pub use track_view::TrackView;

/// Which controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum ControllerKind {
    /// Fixed gains h and rho.
    Smc,
    /// Adaptive h_hat, fuzzy rho_hat.
    Afsmc,
    /// AF-SMC with the FTDO estimate subtracted.
    AfsmcFtdo,
    /// helmsman's own: integral LOS on the course, turn anticipation, pole
    /// placement on the design model ([`crate::helm`]).
    Helm,
}

impl ControllerKind {
    /// The paper's three, in its order.
    pub const PAPER: [ControllerKind; 3] = [
        ControllerKind::Smc,
        ControllerKind::Afsmc,
        ControllerKind::AfsmcFtdo,
    ];

    /// All four: the paper's and `helm`.
    pub const ALL: [ControllerKind; 4] = [
        ControllerKind::Smc,
        ControllerKind::Afsmc,
        ControllerKind::AfsmcFtdo,
        ControllerKind::Helm,
    ];

    /// The controller named `name` ([`ControllerKind::name`]), if any.
    pub fn from_name(name: &str) -> Option<ControllerKind> {
        ControllerKind::ALL.into_iter().find(|k| k.name() == name)
    }

    /// The name used on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            ControllerKind::Smc => "smc",
            ControllerKind::Afsmc => "afsmc",
            ControllerKind::AfsmcFtdo => "afsmc-ftdo",
            ControllerKind::Helm => "helm",
        }
    }
}

/// The reaching law s_dot = -k_s s - h sw(s) - rho tanh(s / eps).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ReachingLaw {
    /// Proportional rate k_s (1/s).
    pub k_s_per_s: f64,
    /// Width of the tanh smoothing eps (rad, the unit of s).
    pub eps: f64,
    /// Boundary layer Phi for sw(s) = sat(s / Phi) (rad); 0 = the paper's sgn(s).
    pub boundary_layer: f64,
}

/// Fixed gains of the plain SMC.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SmcGains {
    /// Switching gain h (rad/s).
    pub h: f64,
    /// Smoothing gain rho (rad/s).
    pub rho: f64,
}

/// Adaptive law h_hat_dot = eta |s| - sigma (h_hat - h_min), projected on [h_min, h_max].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct AdaptiveGain {
    /// Adaptation rate eta (1/s^2 per rad of |s|... i.e. h_hat units per rad s).
    pub eta: f64,
    /// Lower bound h_min (rad/s).
    pub h_min: f64,
    /// Upper bound h_max (rad/s).
    pub h_max: f64,
    /// Initial h_hat(0) (rad/s).
    pub h_initial: f64,
    /// Leakage sigma (1/s); 0 = the paper's law.
    pub leakage_per_s: f64,
}

/// Everything a controller needs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ControllerConfig {
    /// Sliding surface.
    pub surface: SlidingSurface,
    /// The paper's controllers' guidance law (helm has its own).
    #[serde(default)]
    pub law: GuidanceLaw,
    /// Design model.
    pub design_model: NomotoModel,
    /// Reaching law.
    pub reaching: ReachingLaw,
    /// SMC gains.
    pub smc: SmcGains,
    /// Adaptive gain (AF-SMC, AF-SMC+FTDO).
    pub adaptive: AdaptiveGain,
    /// Fuzzy smoothing gain (AF-SMC, AF-SMC+FTDO).
    pub fuzzy: FuzzyConfig,
    /// helmsman's own controller.
    pub helm: HelmConfig,
    /// The rudder filter of all four (off: the laws as they are).
    #[serde(default)]
    pub rudder_filter: RudderFilter,
}

impl ControllerConfig {
    /// The surface `kind` reports to the observer and the trajectory: with the
    /// configured law for the paper's three, the paper's own for helm (whose
    /// guidance is its own and whose surface terms only feed the observer).
    pub fn surface_for(&self, kind: ControllerKind) -> GuidedSurface {
        GuidedSurface {
            surface: self.surface,
            law: if kind == ControllerKind::Helm {
                GuidanceLaw::CrossTrack
            } else {
                self.law
            },
        }
    }
}

/// What the controller sees of the ship.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ControlInput {
    /// Position north (m).
    pub x_m: f64,
    /// Position east (m).
    pub y_m: f64,
    /// Heading (rad).
    pub heading_rad: f64,
    /// Surge velocity over ground, body axes (m/s).
    pub u_mps: f64,
    /// Sway velocity over ground, body axes (m/s).
    pub v_mps: f64,
    /// Yaw rate (rad/s).
    pub r_radps: f64,
    /// Latest observer estimate of Delta (rad/s); used by AF-SMC+FTDO only.
    pub delta_hat: f64,
}

/// The controller's whole state: copy it to save, `set_state` to resume.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ControllerState {
    /// Active segment.
    pub segment: usize,
    /// Adaptive gain h_hat.
    pub h_hat: f64,
    /// Whether `previous` holds a sample.
    pub has_previous: bool,
    /// The previous step's input: (x, y, heading, r, u, v).
    pub previous: [f64; 6],
    /// Steps taken.
    pub steps: u64,
    /// helm: the integral LOS state y_int (m).
    pub integral_m: f64,
    /// helm: the filtered crab angle (rad).
    pub crab_rad: f64,
    /// helm: the last command (rad), for the rate limit.
    pub command_rad: f64,
}

/// One control step's result.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ControlOutput {
    /// Rudder command after saturation at the rudder limit (rad).
    pub command_rad: f64,
    /// Unsaturated demand (rad).
    pub demand_rad: f64,
    /// The demand exceeded the rudder limit.
    pub saturated: bool,
    /// Path errors on the active segment.
    pub errors: PathErrors,
    /// s (rad).
    pub s: f64,
    /// A (rad/s).
    pub a: f64,
    /// B (1/s).
    pub b: f64,
    /// s now minus s at the previous step, both on the active segment, heading
    /// difference wrapped (rad); valid when `has_increment`.
    pub s_increment: f64,
    /// Whether `s_increment` and `a_previous` are valid (false on the first step).
    pub has_increment: bool,
    /// A of the previous step re-expressed on the active segment (rad/s), so an
    /// observer averaging A over the period sees no jump at a switch.
    pub a_previous: f64,
    /// h (fixed for SMC, h_hat before this step's update otherwise).
    pub h: f64,
    /// rho (fixed for SMC, rho_hat otherwise).
    pub rho: f64,
    /// Delta_hat subtracted (0 unless AF-SMC+FTDO).
    pub delta_hat_used: f64,
    /// h_hat after this step's adaptation (= h for SMC).
    pub h_next: f64,
    /// helm: the desired heading (rad; NaN for the paper's controllers).
    pub heading_desired_rad: f64,
    /// helm: the integral LOS state after this step (m).
    pub integral_m: f64,
    /// helm: the filtered crab angle after this step (rad).
    pub crab_rad: f64,
}

/// A controller: fixed configuration plus a `Copy` state.
#[derive(Debug, Clone, Copy)]
pub struct Controller {
    kind: ControllerKind,
    config: ControllerConfig,
    path: Path,
    switching: SwitchRule,
    rudder_limit_rad: f64,
    ship: ShipFacts,
    state: ControllerState,
    /// helm's wheel-over distances per turn at 1 m/s (empty for the others).
    wheel_overs: helm::WheelOvers,
}

/// sat(x) = x clipped to [-1, 1].
fn sat(x: f64) -> f64 {
    x.clamp(-1.0, 1.0)
}

impl Controller {
    /// A controller at the start of `path`.
    pub fn new(
        kind: ControllerKind,
        config: ControllerConfig,
        path: Path,
        switching: SwitchRule,
        rudder_limit_rad: f64,
        ship: ShipFacts,
    ) -> Self {
        let wheel_overs = if kind == ControllerKind::Helm {
            helm::WheelOvers::new(&path, &config.design_model, &config.helm)
        } else {
            helm::WheelOvers::none()
        };
        Controller {
            kind,
            config,
            path,
            switching,
            rudder_limit_rad,
            ship,
            wheel_overs,
            state: ControllerState {
                h_hat: config.adaptive.h_initial,
                ..ControllerState::default()
            },
        }
    }

    /// The state (to save).
    pub fn state(&self) -> ControllerState {
        self.state
    }

    /// The planned track.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Which controller.
    pub fn kind(&self) -> ControllerKind {
        self.kind
    }

    /// Restores a saved state.
    pub fn set_state(&mut self, state: ControllerState) {
        self.state = state;
    }

    /// One control step of length `dt_s`.
    pub fn step(&mut self, input: &ControlInput, dt_s: f64) -> ControlOutput {
        let c = self.config;
        // The surface terms for every controller (helm's with the paper's law):
        // the observer updates on them, and the trajectory shows them.
        let surf = self.surface();
        let segment = self.next_segment(input);
        if segment != self.state.segment && matches!(surf.law, GuidanceLaw::Ilos { .. }) {
            self.state.integral_m = self.carried_integral(self.state.segment, segment);
        }
        self.state.segment = segment;
        // helm steers the planned track, arcs included; the paper's three the
        // polyline they were published for. Without arcs the two are the same.
        let (e, curvature_per_m) = if self.kind == ControllerKind::Helm {
            let ramp_m = helm::ramp_m(input.u_mps.hypot(input.v_mps), &c.design_model);
            let pose = (input.x_m, input.y_m, input.heading_rad);
            let t = self.path.eased_errors(segment, pose, ramp_m);
            (t.errors, t.curvature_per_m)
        } else {
            let e = self
                .path
                .errors(segment, input.x_m, input.y_m, input.heading_rad);
            (e, 0.0)
        };
        let (y_prev, y_int) = self.advance_integral(&surf, (&e, input), dt_s);
        let s = surf.s(e.cross_m, e.heading_error_rad, input.r_radps, y_int);
        let a = surf.a_term(
            &c.design_model,
            (input.u_mps, input.v_mps),
            (e.cross_m, e.heading_error_rad),
            input.r_radps,
            y_int,
        );
        let b = surf.b_term(&c.design_model);
        let (s_increment, a_previous) =
            self.increment(&surf, segment, (&e, input), (a, y_prev, y_int));
        let has_increment = self.state.has_previous;
        let mut out = ControlOutput {
            errors: e,
            s,
            a,
            b,
            s_increment,
            has_increment,
            a_previous,
            heading_desired_rad: f64::NAN,
            ..ControlOutput::default()
        };
        if self.kind == ControllerKind::Helm {
            self.helm_step(input, &mut out, curvature_per_m, dt_s);
        } else {
            self.paper_step(input, &mut out, dt_s);
        }
        let st = &mut self.state;
        st.previous = [
            input.x_m,
            input.y_m,
            input.heading_rad,
            input.r_radps,
            input.u_mps,
            input.v_mps,
        ];
        st.has_previous = true;
        st.command_rad = out.command_rad;
        st.steps += 1;
        out
    }

    /// The surface and law the observer and the paper's reaching law work on.
    pub fn surface(&self) -> GuidedSurface {
        self.config.surface_for(self.kind)
    }

    /// The ILOS integral taken to the next leg: it stands for the drift across the
    /// old leg, of which y cos(phi_new - phi_old) lies across the new one (a 90 deg
    /// turn starts the new leg from zero instead of steering the old correction).
    fn carried_integral(&self, from: usize, to: usize) -> f64 {
        let phi = |i: usize| self.path.errors(i, 0.0, 0.0, 0.0).direction_rad;
        self.state.integral_m * helm_math::wrap_pi(phi(to) - phi(from)).cos()
    }

    /// The ILOS integral (paper's controllers): (the value step k-1 used, the one
    /// this step uses), updated with this step's error. It holds while the last
    /// command was at the rudder limit and outside |e_y| <= the limit (anti-windup).
    fn advance_integral(
        &mut self,
        surf: &GuidedSurface,
        (e, input): (&PathErrors, &ControlInput),
        dt_s: f64,
    ) -> (f64, f64) {
        let before = self.state.integral_m;
        let GuidanceLaw::Ilos {
            integral_gain,
            integral_limit_m,
            ..
        } = surf.law
        else {
            return (before, before);
        };
        let saturated =
            self.state.has_previous && self.state.command_rad.abs() >= self.rudder_limit_rad;
        if saturated || e.cross_m.abs() > integral_limit_m {
            return (before, before);
        }
        let rate = surf.integral_rate(input.u_mps, input.v_mps, e.cross_m, before);
        let bound = integral_limit_m / integral_gain.max(1e-12);
        let now = (before + dt_s * rate).clamp(-bound, bound);
        self.state.integral_m = now;
        (before, now)
    }

    /// The segment to steer on: the scenario's switching rule for the paper's
    /// controllers, the wheel-over point for `helm`.
    fn next_segment(&self, input: &ControlInput) -> usize {
        if self.kind == ControllerKind::Helm {
            helm::advance(
                (&self.path, &self.wheel_overs),
                self.state.segment,
                (input.x_m, input.y_m),
                input.u_mps.hypot(input.v_mps),
                &self.config.design_model,
                &self.config.helm,
            )
        } else {
            self.path
                .advance(self.state.segment, self.switching, input.x_m, input.y_m)
        }
    }

    /// The increment of s since the previous step and A one step ago, both with
    /// the previous sample re-expressed on the current segment, so a switch
    /// injects no step into the increment or into the mean of A.
    fn increment(
        &self,
        g: &GuidedSurface,
        segment: usize,
        (e, input): (&PathErrors, &ControlInput),
        (a, y_prev, y_int): (f64, f64, f64),
    ) -> (f64, f64) {
        if !self.state.has_previous {
            return (0.0, a);
        }
        let c = &self.config;
        let [px, py, ppsi, pr, pu, pv] = self.state.previous;
        let pe = self.path.errors(segment, px, py, ppsi);
        (
            g.increment(
                [pe.cross_m, pe.heading_error_rad, pr, y_prev],
                [e.cross_m, e.heading_error_rad, input.r_radps, y_int],
            ),
            g.a_term(
                &c.design_model,
                (pu, pv),
                (pe.cross_m, pe.heading_error_rad),
                pr,
                y_prev,
            ),
        )
    }

    /// The paper's reaching law on s, with its gains and their adaptation.
    fn paper_step(&mut self, input: &ControlInput, out: &mut ControlOutput, dt_s: f64) {
        let c = &self.config;
        let st = &mut self.state;
        let s = out.s;
        let (h, rho) = match self.kind {
            ControllerKind::Smc => (c.smc.h, c.smc.rho),
            _ => (
                st.h_hat,
                c.fuzzy
                    .rho(out.errors.cross_m, out.errors.heading_error_rad),
            ),
        };
        let delta_hat_used = if self.kind == ControllerKind::AfsmcFtdo {
            input.delta_hat
        } else {
            0.0
        };
        let sw = if c.reaching.boundary_layer > 0.0 {
            sat(s / c.reaching.boundary_layer)
        } else {
            s.signum() * f64::from(u8::from(s != 0.0))
        };
        let demand = (-c.reaching.k_s_per_s * s
            - h * sw
            - rho * (s / c.reaching.eps).tanh()
            - out.a
            - delta_hat_used)
            / out.b;
        if self.kind != ControllerKind::Smc {
            let g = &c.adaptive;
            let h_dot = g.eta * s.abs() - g.leakage_per_s * (st.h_hat - g.h_min);
            st.h_hat = (st.h_hat + h_dot * dt_s).clamp(g.h_min, g.h_max);
        }
        out.command_rad = c.rudder_filter.apply(
            st.has_previous.then_some(st.command_rad),
            demand.clamp(-self.rudder_limit_rad, self.rudder_limit_rad),
            c.reaching.k_s_per_s,
            dt_s,
        );
        out.demand_rad = demand;
        out.saturated = demand.abs() > self.rudder_limit_rad;
        out.h = h;
        out.rho = rho;
        out.delta_hat_used = delta_hat_used;
        out.h_next = if self.kind == ControllerKind::Smc {
            h
        } else {
            st.h_hat
        };
        out.integral_m = st.integral_m;
    }

    /// The helm law ([`helm`]), its rudder limits, and its integral's anti-windup.
    fn helm_step(
        &mut self,
        input: &ControlInput,
        out: &mut ControlOutput,
        curvature_per_m: f64,
        dt_s: f64,
    ) {
        let c = &self.config;
        let st = &mut self.state;
        let seen = helm::Seen {
            cross_m: out.errors.cross_m,
            direction_rad: out.errors.direction_rad,
            curvature_per_m,
            heading_rad: input.heading_rad,
            u_mps: input.u_mps,
            v_mps: input.v_mps,
            r_radps: input.r_radps,
        };
        let memory = HelmMemory {
            integral_m: st.integral_m,
            crab_rad: st.crab_rad,
        };
        let d = helm::demand(&seen, &memory, &c.design_model, &c.helm, &self.ship, dt_s);
        let previous = st.has_previous.then_some(st.command_rad);
        let filtered = c
            .rudder_filter
            .apply(previous, d.demand_rad, d.loop_rate_per_s, dt_s);
        let (command, limited) =
            helm::limit(filtered, previous, self.rudder_limit_rad, &self.ship, dt_s);
        let kept = if limited { d.frozen } else { d.next };
        st.integral_m = kept.integral_m;
        st.crab_rad = kept.crab_rad;
        out.command_rad = command;
        out.demand_rad = d.demand_rad;
        out.saturated = d.demand_rad.abs() > self.rudder_limit_rad;
        out.h = st.h_hat;
        out.h_next = st.h_hat;
        out.heading_desired_rad = d.heading_desired_rad;
        out.integral_m = kept.integral_m;
        out.crab_rad = kept.crab_rad;
    }
}
