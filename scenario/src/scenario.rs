//! A loaded, validated scenario and the three process configurations it makes.

use std::path::{Path, PathBuf};

use control_proc::process::ControllerProcessConfig;
use control_proc::{ControllerConfig, ControllerKind, ShipFacts};
use helm_config::{Bound, ConfigError, Validator};
use observer_proc::process::ObserverProcessConfig;
use plant_proc::process::PlantProcessConfig;
use plant_proc::process::{BridgeProcessConfig, NmeaShipConfig, PlantSlot};
use plant_proc::{BodyVelocity, IntegrationSettings, PlantState, Ship};
use sensor_bridge::BridgeConfig;
use sha2::{Digest, Sha256};

use crate::file::{PlantSource, ScenarioFile};

/// A loaded, validated scenario.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Where it came from.
    pub path: PathBuf,
    /// The file.
    pub file: ScenarioFile,
    /// The ship.
    pub ship: Ship,
    /// SHA-256 of the scenario text, the ship text, the route file's text and any
    /// overrides, hex.
    pub hash: String,
    /// The controller configuration with the selected design model.
    pub control: ControllerConfig,
    /// The ship file, resolved.
    pub ship_path: PathBuf,
    /// The bridge's settings, complete, when the plant is the bridge.
    pub bridge: Option<BridgeConfig>,
    /// What a program should tell its user about how the file was read (tables
    /// an older file lacked, filled with their documented defaults).
    pub notices: Vec<String>,
    /// The route `guidance.waypoints_m` was filled from, if the file names one.
    pub route: Option<crate::route::LoadedRoute>,
    /// The radius of the turn planned at each waypoint (m; 0: a corner), before
    /// fitting it between the legs (`[guidance.turns]`).
    pub turn_radii_m: Vec<f64>,
    /// The radius of every turn of a route offered while the loop runs (m; 0:
    /// corners), by the same plan.
    pub live_route_turn_radius_m: f64,
    /// The route check of those routes and of the scenario's own
    /// (`Scenario::route_check_of`; none: corners).
    pub live_route_check: Option<control_proc::RouteCheck>,
}

/// The documented defaults of the tables added to the format after the first
/// scenarios were written: an older file that lacks one still loads, and says so.
const LATER_TABLES: &str = include_str!("../../scenarios/section-defaults.toml");

/// A file a scenario names under `key` (its ship, its route): relative to the
/// scenario's folder; when it is not there and names a shipped file
/// (`ships/kvlcc2.toml`), that one, so a scenario written anywhere (`supervisor
/// scenario new`) can name the shipped ships and routes.
pub(crate) fn beside_or_shipped(
    scenario: &Path,
    name: &Path,
    key: &str,
) -> Result<PathBuf, ConfigError> {
    let beside = scenario.parent().unwrap_or(Path::new(".")).join(name);
    if beside.exists() || name.is_absolute() {
        return Ok(beside);
    }
    match helm_config::shipped::key_of(name) {
        Some(k) => helm_config::shipped::locate(&Path::new("scenarios").join(k)),
        None => Err(ConfigError::NotFound {
            path: name.to_path_buf(),
            tried: beside.display().to_string(),
            hint: format!(
                "`{key}` in {} is relative to that file's folder",
                scenario.display()
            ),
        }),
    }
}

impl Scenario {
    /// Loads and validates `path`; the ship path is resolved against its folder.
    pub fn load(path: &Path) -> Result<Scenario, ConfigError> {
        Scenario::load_with(path, &[])
    }

    /// Like [`Scenario::load`], with `key=value` overrides applied to the scenario.
    pub fn load_with(path: &Path, overrides: &[String]) -> Result<Scenario, ConfigError> {
        let (mut file, filled): (ScenarioFile, _) =
            helm_config::read_toml_filling(path, overrides, LATER_TABLES)?;
        let bridge = match file.plant.map(|p| p.source) {
            Some(PlantSource::Bridge) => {
                let mut b = BridgeConfig::with_table(file.bridge.as_ref(), path)?;
                b.resolve_paths(path.parent().unwrap_or(Path::new(".")));
                Some(b)
            }
            _ => None,
        };
        let route = crate::route::resolve(path, &mut file, bridge.as_ref())?;
        let mut notices: Vec<String> = filled
            .iter()
            .map(|k| {
                format!(
                    "{}: no [{k}] table (the file is older than it); using the defaults in scenarios/section-defaults.toml",
                    path.display()
                )
            })
            .collect();
        let ship_path = beside_or_shipped(path, &file.ship, "ship")?;
        let ship = Ship::load(&ship_path, &[], file.rudder_variant.as_deref())?;
        validate(path, &file)?;
        // The environment's own checks, here so that a bad value is refused before
        // anything is started, not by the plant process after.
        plant_proc::Environment::new(&file.environment, &ship, path)?;
        if let Some(p) = file.plant {
            let max = ship.file.steering_gear.max_angle_deg;
            Validator { path }.within(
                "plant.stale_input_rudder_deg",
                p.stale_input_rudder_deg,
                Bound::key("-steering_gear.max_angle_deg (ship)", -max),
                Bound::key("steering_gear.max_angle_deg (ship)", max),
            )?;
        }
        let mut h = Sha256::new();
        let route_path = route.as_ref().map(|r| r.path.as_path());
        for p in [Some(path), Some(ship_path.as_path()), route_path]
            .into_iter()
            .flatten()
        {
            let text = std::fs::read(p).map_err(|source| ConfigError::Io {
                path: p.to_path_buf(),
                source,
            })?;
            h.update(&text);
        }
        for o in overrides {
            h.update(o.as_bytes());
        }
        let hash = h.finalize().iter().map(|b| format!("{b:02x}")).collect();
        let design_model =
            *file
                .design_models
                .get(&file.design_model)
                .ok_or_else(|| ConfigError::Invalid {
                    path: path.to_path_buf(),
                    key: "design_model".into(),
                    value: file.design_model.clone(),
                    expected: format!("one of {:?}", file.design_models.keys().collect::<Vec<_>>()),
                })?;
        let c = &file.control;
        let law = guidance_law(path, &file.guidance, ship.length_m())?;
        let control = ControllerConfig {
            surface: c.surface,
            law,
            design_model,
            reaching: c.reaching,
            smc: c.smc,
            adaptive: c.adaptive,
            fuzzy: c.fuzzy,
            helm: c.helm,
            rudder_filter: c.rudder_filter,
        };
        let planned = crate::turns::plan(path, &file, &route, &ship, &design_model)?;
        notices.extend(planned.notices);
        Ok(Scenario {
            path: path.to_path_buf(),
            file,
            ship,
            hash,
            control,
            ship_path,
            bridge,
            notices,
            route,
            turn_radii_m: planned.radii_m,
            live_route_turn_radius_m: planned.live_radius_m,
            live_route_check: planned.live_check,
        })
    }

    /// Checks what a run needs beyond the file itself: a bridge's replay log is
    /// a non-empty regular file. Not part of loading, so that a scenario can be
    /// read (for its reference page, say) where its log is absent.
    pub fn check_for_run(&self) -> Result<(), ConfigError> {
        match &self.bridge {
            Some(b) => b.check_replay(&self.path),
            None => Ok(()),
        }
    }

    /// Plant steps per control period.
    pub fn plant_steps_per_period(&self) -> usize {
        let t = &self.file.timing;
        (t.control_period_s / t.plant_step_s).round() as usize
    }

    /// Control periods in `duration_s` of ship time.
    pub fn periods(&self, duration_s: f64) -> u64 {
        (duration_s / self.file.timing.control_period_s).round() as u64
    }

    /// The plant process's configuration for a run of `periods` control periods.
    pub fn plant_config(&self, periods: u64) -> PlantProcessConfig {
        let f = &self.file;
        let i = &f.initial;
        PlantProcessConfig {
            ship_file: self.ship_path.clone(),
            rudder_variant: f.rudder_variant.clone(),
            environment: f.environment.clone(),
            integration: IntegrationSettings {
                step_s: f.timing.plant_step_s,
                speed_floor_mps: f.timing.speed_floor_mps,
            },
            initial: PlantState {
                t_s: 0.0,
                x_m: i.x_m,
                y_m: i.y_m,
                heading_rad: i.heading_deg.to_radians(),
                velocity: BodyVelocity {
                    u_mps: i.u_mps,
                    v_mps: i.v_mps,
                    r_radps: i.r_dps.to_radians(),
                },
                rudder_rad: i.rudder_deg.to_radians(),
            },
            propeller_rps: i.propeller_rpm / 60.0,
            steps_per_period: self.plant_steps_per_period() as u32,
            slot: PlantSlot::fresh(periods, Default::default()),
        }
    }

    /// The planned path: the waypoints with the turns of `[guidance.turns]`.
    pub fn path(&self) -> helm_math::Path {
        // Loading checked the waypoints.
        helm_math::Path::new(&self.file.guidance.waypoints_m)
            .unwrap_or_else(|e| panic!("a loaded scenario's path: {e}"))
            .with_turn_radii(&self.turn_radii_m)
    }

    /// The controller process's configuration.
    pub fn controller_config(&self, kind: ControllerKind, periods: u64) -> ControllerProcessConfig {
        ControllerProcessConfig {
            kind,
            control: self.control,
            waypoints_m: self.file.guidance.waypoints_m.clone(),
            turn_radii_m: self.turn_radii_m.clone(),
            switching: self.file.guidance.switching,
            rudder_limit_rad: self.ship.file.steering_gear.max_angle_deg.to_radians(),
            ship: ShipFacts {
                length_m: self.ship.file.principal.length_pp_m,
                rudder_rate_limit_radps: self.ship.file.steering_gear.max_rate_dps.to_radians(),
            },
            period_s: self.file.timing.control_period_s,
            periods,
            initial_delta_hat: self.file.observer.initial_estimate,
            stale_input_rudder_rad: self.stale_input_rudder_deg().to_radians(),
            start_sequence: 0,
            resume: None,
            pilot: self.file.pilot.clone(),
            resume_pilot_mode: None,
            resume_pilot_events: 0,
            resume_route: None,
            resume_route_id: 0,
            live_route_turn_radius_m: self.live_route_turn_radius_m,
            live_route_check: self.live_route_check,
        }
    }

    /// Where the ship state comes from.
    pub fn plant_source(&self) -> PlantSource {
        self.file.plant.map_or(PlantSource::Sim, |p| p.source)
    }

    /// The controller's rudder while an input is stale (deg). Without a `[plant]`
    /// table the plant is simulated and its inputs are never stale, so the value is
    /// never used; midships is the safe choice all the same.
    pub fn stale_input_rudder_deg(&self) -> f64 {
        self.file.plant.map_or(0.0, |p| p.stale_input_rudder_deg)
    }

    /// The NMEA ship's configuration (with an `[nmea_ship]` table). It sails until
    /// the supervisor ends it after the loop, so the bridge never sees the ship
    /// vanish first.
    pub fn nmea_ship_config(&self) -> Option<NmeaShipConfig> {
        let n = self.file.nmea_ship.as_ref()?;
        Some(NmeaShipConfig {
            plant: self.plant_config(0),
            sensors: n.sensors.clone(),
            serve: n.serve.clone(),
            orders_udp_port: n.orders_udp_port,
            duration_s: None,
        })
    }

    /// The NMEA ship's sensors read by this scenario's bridge, for the offline
    /// twin of its hardware-in-the-loop run; an error names what is missing.
    pub fn sensing(&self) -> Result<crate::Sensing, String> {
        let (Some(n), Some(b)) = (&self.file.nmea_ship, &self.bridge) else {
            return Err(
                "sailing through the sensors needs an [nmea_ship] table and plant.source = \"bridge\" (scenarios/paper-hil.toml has both)"
                    .into(),
            );
        };
        crate::Sensing::new(&n.sensors, b, self.file.initial.rudder_deg.to_radians())
            .map_err(|e| format!("nmea_ship.sensors: {e}"))
    }

    /// The bridge process's configuration (with `plant.source = "bridge"`).
    pub fn bridge_config(&self, periods: u64) -> Option<BridgeProcessConfig> {
        Some(BridgeProcessConfig {
            bridge: self.bridge.clone()?,
            initial_order_rad: self.file.initial.rudder_deg.to_radians(),
            safe_order_rad: self.stale_input_rudder_deg().to_radians(),
            slot: PlantSlot::fresh(periods, Default::default()),
        })
    }

    /// The observer process's configuration.
    pub fn observer_config(&self, periods: u64) -> ObserverProcessConfig {
        ObserverProcessConfig {
            observer: self.file.observer,
            period_s: self.file.timing.control_period_s,
            periods,
            start_sequence: 0,
            resume: None,
            first_state_rudder_rad: None,
        }
    }
}

/// The paper's controllers' law from `[guidance]`, the lookahead in metres.
fn guidance_law(
    path: &Path,
    g: &crate::file::Guidance,
    length_m: f64,
) -> Result<helm_math::GuidanceLaw, ConfigError> {
    use crate::file::LawName;
    use helm_math::GuidanceLaw;
    let v = Validator { path };
    let needed = |key: &str, x: Option<f64>| {
        x.ok_or_else(|| v.expected(key, "a value: the law needs it", "nothing"))
    };
    // Checked whenever given, whichever law is in use: a later `--set` of the
    // law must not meet a bad value.
    if let Some(x) = g.lookahead_ship_lengths {
        v.range("guidance.lookahead_ship_lengths", x, 0.5, 20.0)?;
    }
    if let Some(x) = g.integral_gain {
        v.positive("guidance.integral_gain", x, 10.0)?;
    }
    if let Some(x) = g.integral_limit_m {
        v.positive("guidance.integral_limit_m", x, 1e4)?;
    }
    if g.law == LawName::CrossTrack {
        return Ok(GuidanceLaw::CrossTrack);
    }
    let lookahead = needed("guidance.lookahead_ship_lengths", g.lookahead_ship_lengths)?;
    let lookahead_m = lookahead * length_m;
    if g.law == LawName::Los {
        return Ok(GuidanceLaw::Los { lookahead_m });
    }
    let integral_gain = needed("guidance.integral_gain", g.integral_gain)?;
    let integral_limit_m = needed("guidance.integral_limit_m", g.integral_limit_m)?;
    Ok(GuidanceLaw::Ilos {
        lookahead_m,
        integral_gain,
        integral_limit_m,
    })
}

fn validate(path: &Path, f: &ScenarioFile) -> Result<(), ConfigError> {
    let v = Validator { path };
    v.positive("duration_s", f.duration_s, 1e6)?;
    if let Some(p) = &f.pilot {
        let bridge = f.plant.is_some_and(|p| p.source == PlantSource::Bridge);
        crate::pilot::validate(&v, p, f.duration_s, bridge)?;
    }
    if let Some(t) = &f.telemetry {
        crate::telemetry::validate(&v, t)?;
    }
    if let Some(p) = &f.plant {
        v.range(
            "plant.stale_input_rudder_deg",
            p.stale_input_rudder_deg,
            -90.0,
            90.0,
        )?;
    }
    let bridge = f.plant.map(|p| p.source) == Some(PlantSource::Bridge);
    v.require(
        f.nmea_ship.is_none() || bridge,
        "nmea_ship",
        "an [nmea_ship] table",
        "only with [plant] source = \"bridge\" (the bridge is what steers the NMEA ship)",
    )?;
    if let Some(n) = &f.nmea_ship {
        n.sensors.validate(path)?;
    }
    v.require(
        f.bridge.is_none() || bridge,
        "bridge",
        "a [bridge] table",
        "only with [plant] source = \"bridge\" (the simulated plant has no sensors)",
    )?;
    let t = &f.timing;
    v.positive("timing.plant_step_s", t.plant_step_s, 5.0)?;
    v.positive("timing.control_period_s", t.control_period_s, 60.0)?;
    v.positive("timing.speed_floor_mps", t.speed_floor_mps, 2.0)?;
    let ratio = t.control_period_s / t.plant_step_s;
    // At most 10,000 plant steps a period: a step of 1e-12 s was accepted once and
    // made one period 1e11 steps long, a run that never ends.
    v.require(
        (ratio - ratio.round()).abs() <= 1e-9 && ratio.round() >= 1.0 && ratio <= 1e4,
        "timing.control_period_s",
        t.control_period_s,
        "a whole multiple of timing.plant_step_s, at most 10,000 of them",
    )?;
    let i = &f.initial;
    for (key, x) in [
        ("initial.x_m", i.x_m),
        ("initial.y_m", i.y_m),
        ("initial.heading_deg", i.heading_deg),
    ] {
        v.finite(key, x)?;
    }
    // A ship's sway and yaw rate, generously: a VLCC's are a fraction of these,
    // and the MMG model's hull forces are not fitted beyond them (a sway of 1e6
    // m/s was accepted once and gave NaN at the second step).
    v.range("initial.v_mps", i.v_mps, -10.0, 10.0)?;
    v.range("initial.r_dps", i.r_dps, -10.0, 10.0)?;
    v.range("initial.u_mps", i.u_mps, 0.0, 20.0)?;
    v.range("initial.rudder_deg", i.rudder_deg, -35.0, 35.0)?;
    v.range("initial.propeller_rpm", i.propeller_rpm, 0.0, 300.0)?;
    let path_error = helm_math::Path::new(&f.guidance.waypoints_m).err();
    v.require(
        path_error.is_none(),
        "guidance.waypoints_m",
        format!("{} points", f.guidance.waypoints_m.len()),
        &path_error.map_or_else(
            || {
                format!(
                    "2 to {} finite [North_m, East_m] points, no two in a row equal",
                    helm_math::MAX_WAYPOINTS
                )
            },
            |e| e.to_string(),
        ),
    )?;
    validate_gains(&v, f)?;
    if let Some(ns) = f.realtime.timer_slack_ns {
        v.range("realtime.timer_slack_ns", ns as f64, 1.0, 1e9)?;
    }
    v.range(
        "realtime.hybrid_spin_us",
        f.realtime.hybrid_spin_us as f64,
        0.0,
        100_000.0,
    )?;
    let m = &f.metrics;
    v.positive("metrics.turn_window_m", m.turn_window_m, 1e5)?;
    v.positive("metrics.settle_band_m", m.settle_band_m, 1e5)?;
    v.positive("metrics.corridor_m", m.corridor_m, 1e5)?;
    Ok(())
}

/// The controller's and the observer's gains of [`validate`].
fn validate_gains(v: &Validator, f: &ScenarioFile) -> Result<(), ConfigError> {
    let c = &f.control;
    v.positive("control.surface.lambda3_s", c.surface.lambda3_s, 1e4)?;
    // s = lambda1 e_y + lambda2 e_psi + lambda3 r: a negative gain turns the
    // surface's dynamics unstable, so all three must be positive.
    v.positive(
        "control.surface.lambda1_per_m",
        c.surface.lambda1_per_m,
        10.0,
    )?;
    v.positive("control.surface.lambda2", c.surface.lambda2, 1e3)?;
    for (name, m) in &f.design_models {
        v.positive(&format!("design_models.{name}.k_per_s"), m.k_per_s, 10.0)?;
        // A time constant shorter than a second is no ship's (a VLCC's is ~60 s),
        // and 1e-12 s was accepted once and made the control law divide to NaN.
        v.range(&format!("design_models.{name}.t_s"), m.t_s, 1.0, 1e5)?;
    }
    v.range(
        "control.reaching.k_s_per_s",
        c.reaching.k_s_per_s,
        0.0,
        100.0,
    )?;
    v.positive("control.reaching.eps", c.reaching.eps, 1e3)?;
    v.range(
        "control.reaching.boundary_layer",
        c.reaching.boundary_layer,
        0.0,
        1e3,
    )?;
    v.range("control.smc.h", c.smc.h, 0.0, 1e3)?;
    v.range("control.smc.rho", c.smc.rho, 0.0, 1e3)?;
    let a = &c.adaptive;
    v.range("control.adaptive.eta", a.eta, 0.0, 1e3)?;
    v.range("control.adaptive.h_min", a.h_min, 0.0, 1e3)?;
    let h_min = Bound::key("control.adaptive.h_min", a.h_min);
    let h_max = Bound::key("control.adaptive.h_max", a.h_max);
    v.within(
        "control.adaptive.h_max",
        a.h_max,
        h_min,
        Bound::key("1000", 1e3),
    )?;
    v.within("control.adaptive.h_initial", a.h_initial, h_min, h_max)?;
    v.range("control.adaptive.leakage_per_s", a.leakage_per_s, 0.0, 10.0)?;
    v.positive("control.fuzzy.e_y_scale_m", c.fuzzy.e_y_scale_m, 1e5)?;
    v.positive(
        "control.fuzzy.e_psi_scale_deg",
        c.fuzzy.e_psi_scale_deg,
        180.0,
    )?;
    v.range("control.fuzzy.rho_max", c.fuzzy.rho_max, 0.0, 1e3)?;
    validate_helm_and_filter(v, c)?;
    validate_observer(v, f)
}

/// `[control.helm]` and `[control.rudder_filter]`.
fn validate_helm_and_filter(
    v: &Validator,
    c: &crate::file::ControlSection,
) -> Result<(), ConfigError> {
    let h = &c.helm;
    v.range(
        "control.helm.lookahead_ship_lengths",
        h.lookahead_ship_lengths,
        0.5,
        20.0,
    )?;
    v.range("control.helm.integral_gain", h.integral_gain, 0.0, 10.0)?;
    v.range(
        "control.helm.integral_limit_m",
        h.integral_limit_m,
        0.0,
        1e4,
    )?;
    v.range(
        "control.helm.heading_speed_ratio",
        h.heading_speed_ratio,
        0.5,
        20.0,
    )?;
    v.range("control.helm.heading_damping", h.heading_damping, 0.1, 3.0)?;
    v.range("control.helm.crab_filter_s", h.crab_filter_s, 0.0, 1e3)?;
    v.range("control.helm.turn_rudder_deg", h.turn_rudder_deg, 1.0, 90.0)?;
    // Below 0.1 the filter is slower than the loop by ten: the loop is no longer
    // the one designed; 0 turns it off.
    let corner = c.rudder_filter.corner_over_loop_rate;
    v.require(
        corner == 0.0 || (corner.is_finite() && (0.1..=1e3).contains(&corner)),
        "control.rudder_filter.corner_over_loop_rate",
        corner,
        "0 (off) or a number in [0.1, 1000]",
    )?;
    Ok(())
}

/// `[observer]`.
fn validate_observer(v: &Validator, f: &ScenarioFile) -> Result<(), ConfigError> {
    let o = &f.observer;
    // The observer integrates its rates explicitly over sub-steps: a rate times
    // the sub-step beyond 1 diverges (a = 1e6 was accepted once and gave NaN).
    let sub_step_s = f.timing.control_period_s / f64::from(o.substeps.max(1));
    for (key, x) in [
        ("observer.a", o.a),
        ("observer.p", o.p),
        ("observer.k1", o.k1),
        ("observer.k2", o.k2),
        ("observer.k3", o.k3),
        ("observer.k4", o.k4),
    ] {
        if !(x.is_finite() && x > 0.0 && x * sub_step_s <= 1.0) {
            return Err(v.expected(
                key,
                &format!(
                    "a finite number in (0, {}] (1/s): observer.substeps / timing.control_period_s, beyond which the sub-steps diverge",
                    1.0 / sub_step_s
                ),
                x,
            ));
        }
    }
    for (key, x) in [("observer.n", o.n), ("observer.vartheta", o.vartheta)] {
        // The paper's are of order 1; 1e6 was accepted once and gave NaN.
        v.positive(key, x, 100.0)?;
    }
    v.range("observer.gamma", o.gamma, 1e-6, 1.0 - 1e-6)?;
    v.range("observer.alpha0", o.alpha0, 1e-6, 1.0 - 1e-6)?;
    v.range("observer.beta0", o.beta0, 1.0 + 1e-6, 10.0)?;
    v.range("observer.substeps", f64::from(o.substeps), 1.0, 1000.0)?;
    // Delta_hat(0) is a yaw acceleration; 1 rad/s^2 is far beyond any ship's (1e6
    // was accepted once and gave NaN at the fourth step).
    v.range("observer.initial_estimate", o.initial_estimate, -1.0, 1.0)?;
    Ok(())
}
