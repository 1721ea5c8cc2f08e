//! Standard manoeuvres (IMO MSC.137(76) definitions, docs/design/ship-model.md):
//! turning circle and zig-zag, run on the plant library in calm water.

use plant_proc::{Environment, IntegrationSettings, MmgModel, Plant, Ship};
use serde::Serialize;

/// Side of the first rudder order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Side {
    /// Rudder to port first (turn to port, heading decreases).
    Port,
    /// Rudder to starboard first (turn to starboard, heading increases).
    Starboard,
}

impl Side {
    /// +1 for starboard (positive rudder in the MMG convention), -1 for port.
    pub fn sign(self) -> f64 {
        match self {
            Side::Port => -1.0,
            Side::Starboard => 1.0,
        }
    }
}

/// How a manoeuvre is run.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct ManoeuvreSetup {
    /// Approach speed through the water (m/s).
    pub approach_speed_mps: f64,
    /// Integration settings.
    pub integration: IntegrationSettings,
    /// Give up after this simulated time (s).
    pub max_time_s: f64,
}

impl ManoeuvreSetup {
    /// Design speed, the given step, 0.1 m/s speed guard, 4000 s limit.
    pub fn standard(ship: &Ship, step_s: f64) -> Self {
        ManoeuvreSetup {
            approach_speed_mps: ship.design_speed_mps(),
            integration: IntegrationSettings {
                step_s,
                speed_floor_mps: 0.1,
            },
            max_time_s: 4000.0,
        }
    }
}

/// One logged instant.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Sample {
    /// Time since the rudder order (s).
    pub t_s: f64,
    /// North of the start point (m).
    pub x_m: f64,
    /// East of the start point (m).
    pub y_m: f64,
    /// Heading change from the approach course (deg, continuous).
    pub heading_deg: f64,
    /// Actual rudder angle (deg).
    pub rudder_deg: f64,
    /// Rudder command (deg).
    pub command_deg: f64,
    /// Speed through the water (m/s).
    pub speed_mps: f64,
    /// Yaw rate (deg/s).
    pub yaw_rate_dps: f64,
    /// Yaw acceleration (rad/s^2), from the equations of motion.
    pub yaw_accel_radps2: f64,
}

/// Every assumption behind a manoeuvre result, printed with it.
#[derive(Debug, Clone, Serialize)]
pub struct Assumptions {
    /// Ship name.
    pub ship: String,
    /// Rudder variant.
    pub rudder_variant: String,
    /// L_pp (m).
    pub length_pp_m: f64,
    /// Approach speed (m/s).
    pub approach_speed_mps: f64,
    /// Propeller revolutions from the straight-running equilibrium (rpm), held constant.
    pub propeller_rpm: f64,
    /// Steering gear rate (deg/s).
    pub rudder_rate_dps: f64,
    /// Steering gear limit (deg).
    pub rudder_limit_deg: f64,
    /// Integrator.
    pub integrator: &'static str,
    /// Integration step (s).
    pub step_s: f64,
    /// x'_P.
    pub x_p_over_lpp: f64,
    /// Wake model.
    pub wake_model: &'static str,
    /// Yaw radius of gyration over L_pp.
    pub yaw_gyration_radius_over_lpp: f64,
    /// Water density (kg/m^3).
    pub water_density_kgpm3: f64,
    /// Environment.
    pub environment: &'static str,
    /// Rudder execution.
    pub rudder_execution: &'static str,
}

fn assumptions(plant: &Plant, setup: &ManoeuvreSetup) -> Assumptions {
    let ship = plant.model().ship();
    let p = &ship.file.principal;
    Assumptions {
        ship: ship.name.clone(),
        rudder_variant: ship.rudder_variant.clone(),
        length_pp_m: p.length_pp_m,
        approach_speed_mps: setup.approach_speed_mps,
        propeller_rpm: plant.propeller_rps() * 60.0,
        rudder_rate_dps: plant.gear().max_rate_radps().to_degrees(),
        rudder_limit_deg: plant.gear().max_angle_rad().to_degrees(),
        integrator: "fixed-step RK4, rudder linear within a step",
        step_s: setup.integration.step_s,
        x_p_over_lpp: ship.file.propeller.x_p_over_lpp,
        wake_model: "Yasukawa-Yoshimura 2015: (1-w_P)/(1-w_P0) = 1 + [1-exp(-C1|beta_P|)](C2-1)",
        yaw_gyration_radius_over_lpp: p.yaw_gyration_radius_over_lpp,
        water_density_kgpm3: p.water_density_kgpm3,
        environment: "calm water, no wind, no current",
        rudder_execution: "ordered at t = 0 from midships, moves at the gear rate",
    }
}

fn new_plant(ship: &Ship, setup: &ManoeuvreSetup) -> Plant {
    let model = MmgModel::new(ship.clone(), setup.integration.speed_floor_mps);
    Plant::at_equilibrium(
        model,
        Environment::calm(),
        setup.integration,
        setup.approach_speed_mps,
        0.0,
    )
}

fn sample(plant: &Plant, command_rad: f64, yaw_accel: f64) -> Sample {
    let s = plant.state();
    let v = s.velocity;
    Sample {
        t_s: s.t_s,
        x_m: s.x_m,
        y_m: s.y_m,
        heading_deg: s.heading_rad.to_degrees(),
        rudder_deg: s.rudder_rad.to_degrees(),
        command_deg: command_rad.to_degrees(),
        speed_mps: (v.u_mps * v.u_mps + v.v_mps * v.v_mps).sqrt(),
        yaw_rate_dps: v.r_radps.to_degrees(),
        yaw_accel_radps2: yaw_accel,
    }
}

/// Runs `plant` with a command law until `done` or the time limit; logs every step.
fn run(
    plant: &mut Plant,
    setup: &ManoeuvreSetup,
    mut command: impl FnMut(&Sample) -> f64,
    mut done: impl FnMut(&Sample) -> bool,
) -> Vec<Sample> {
    let mut log = vec![sample(plant, 0.0, 0.0)];
    while plant.state().t_s < setup.max_time_s {
        let Some(last) = log.last() else { break };
        let cmd = command(last);
        let report = plant.step(cmd);
        if let Some(prev) = log.last_mut() {
            prev.yaw_accel_radps2 = report.acceleration.r_radps;
            prev.command_deg = cmd.to_degrees();
        }
        let s = sample(plant, cmd, 0.0);
        let stop = done(&s);
        log.push(s);
        if stop {
            break;
        }
    }
    log
}

/// First crossing of |heading change| >= `deg`, linearly interpolated: (t, x, y).
fn crossing(log: &[Sample], deg: f64) -> Option<(f64, f64, f64)> {
    log.windows(2).find_map(|w| {
        let (a, b) = (w[0].heading_deg.abs(), w[1].heading_deg.abs());
        (a < deg && b >= deg).then(|| {
            let f = (deg - a) / (b - a);
            let lerp = |p: f64, q: f64| p + f * (q - p);
            (
                lerp(w[0].t_s, w[1].t_s),
                lerp(w[0].x_m, w[1].x_m),
                lerp(w[0].y_m, w[1].y_m),
            )
        })
    })
}

/// Turning-circle indices (lengths in L_pp).
#[derive(Debug, Clone, Serialize)]
pub struct TurningResult {
    /// Rudder angle ordered (deg, magnitude).
    pub rudder_deg: f64,
    /// Side of the turn.
    pub side: Side,
    /// Advance at 90 deg heading change.
    #[serde(rename = "advance_L")]
    pub advance_l: f64,
    /// Transfer at 90 deg.
    #[serde(rename = "transfer_L")]
    pub transfer_l: f64,
    /// Tactical diameter (transfer at 180 deg).
    #[serde(rename = "tactical_diameter_L")]
    pub tactical_diameter_l: f64,
    /// Steady turning diameter, 2 U / |r| averaged over 540-720 deg.
    #[serde(rename = "steady_turning_diameter_L")]
    pub steady_turning_diameter_l: f64,
    /// Steady speed over approach speed.
    pub speed_loss_ratio: f64,
    /// Steady yaw rate magnitude (deg/s).
    pub steady_yaw_rate_dps: f64,
    /// Time to 90 deg heading change (s).
    pub time_to_90_deg_s: f64,
    /// Time to 180 deg (s).
    pub time_to_180_deg_s: f64,
    /// Assumptions.
    pub assumptions: Assumptions,
    /// Time series (skipped in JSON).
    #[serde(skip)]
    pub log: Vec<Sample>,
}

/// Errors of a manoeuvre that did not complete.
#[derive(Debug, thiserror::Error)]
pub enum ManoeuvreError {
    /// The heading never reached a needed value within the time limit.
    #[error(
        "heading never reached {needed_deg} deg within {limit_s} s (reached {reached_deg:.1} deg)"
    )]
    DidNotTurn {
        /// Heading change needed.
        needed_deg: f64,
        /// Heading change reached.
        reached_deg: f64,
        /// Time limit.
        limit_s: f64,
    },
}

/// Turning circle with `rudder_deg` to `side`.
pub fn turning(
    ship: &Ship,
    setup: &ManoeuvreSetup,
    rudder_deg: f64,
    side: Side,
) -> Result<TurningResult, ManoeuvreError> {
    let mut plant = new_plant(ship, setup);
    let cmd = side.sign() * rudder_deg.to_radians();
    let log = run(&mut plant, setup, |_| cmd, |s| s.heading_deg.abs() >= 720.0);
    let l = ship.length_m();
    let reached = log.last().map_or(0.0, |s| s.heading_deg.abs());
    let fail = |needed_deg| ManoeuvreError::DidNotTurn {
        needed_deg,
        reached_deg: reached,
        limit_s: setup.max_time_s,
    };
    let (t90, x90, y90) = crossing(&log, 90.0).ok_or_else(|| fail(90.0))?;
    let (t180, _, y180) = crossing(&log, 180.0).ok_or_else(|| fail(180.0))?;
    if reached < 720.0 {
        return Err(fail(720.0));
    }
    let steady: Vec<&Sample> = log
        .iter()
        .filter(|s| (540.0..=720.0).contains(&s.heading_deg.abs()))
        .collect();
    let n = steady.len().max(1) as f64;
    let mean_speed = steady.iter().map(|s| s.speed_mps).sum::<f64>() / n;
    let mean_radius = steady
        .iter()
        .map(|s| s.speed_mps / s.yaw_rate_dps.abs().to_radians())
        .sum::<f64>()
        / n;
    let mean_rate = steady.iter().map(|s| s.yaw_rate_dps.abs()).sum::<f64>() / n;
    Ok(TurningResult {
        rudder_deg,
        side,
        advance_l: x90 / l,
        transfer_l: y90.abs() / l,
        tactical_diameter_l: y180.abs() / l,
        steady_turning_diameter_l: 2.0 * mean_radius / l,
        speed_loss_ratio: mean_speed / setup.approach_speed_mps,
        steady_yaw_rate_dps: mean_rate,
        time_to_90_deg_s: t90,
        time_to_180_deg_s: t180,
        assumptions: assumptions(&plant, setup),
        log,
    })
}

/// Zig-zag indices.
#[derive(Debug, Clone, Serialize)]
pub struct ZigzagResult {
    /// Rudder angle (deg).
    pub rudder_deg: f64,
    /// Check heading (deg).
    pub check_deg: f64,
    /// Side of the first rudder order.
    pub side: Side,
    /// First overshoot (deg).
    pub first_overshoot_deg: f64,
    /// Second overshoot (deg).
    pub second_overshoot_deg: f64,
    /// Third overshoot (deg).
    pub third_overshoot_deg: f64,
    /// Distance run (track length) until the heading changed by the check angle,
    /// in L_pp (IMO initial turning ability uses the 10 deg case).
    #[serde(rename = "initial_turning_distance_L")]
    pub initial_turning_distance_l: f64,
    /// Time from the first to the third rudder execution (s): one full period.
    pub period_s: f64,
    /// Assumptions.
    pub assumptions: Assumptions,
    /// Time series (skipped in JSON).
    #[serde(skip)]
    pub log: Vec<Sample>,
}

/// Standard zig-zag: `rudder_deg` to `side` first, counter-rudder whenever the
/// heading change reaches `check_deg` (equal to the rudder angle for the IMO tests).
pub fn zigzag(
    ship: &Ship,
    setup: &ManoeuvreSetup,
    rudder_deg: f64,
    check_deg: f64,
    side: Side,
) -> Result<ZigzagResult, ManoeuvreError> {
    let mut plant = new_plant(ship, setup);
    let rudder = rudder_deg.to_radians();
    let mut sign = side.sign();
    // Times of rudder orders: t = 0, then each counter-rudder.
    let executes = std::cell::RefCell::new(vec![0.0]);
    let half_step_s = 0.5 * setup.integration.step_s;
    let log = run(
        &mut plant,
        setup,
        |s| {
            // Order the counter-rudder at the step boundary nearest to the instant the
            // heading reaches the check angle, not always the one after it: that keeps
            // the result within a few hundredths of a degree of a fine step.
            let predicted = s.heading_deg + half_step_s * s.yaw_rate_dps;
            if sign * predicted >= check_deg {
                sign = -sign;
                executes.borrow_mut().push(s.t_s);
            }
            sign * rudder
        },
        // Five counter-rudders cover the first three overshoots.
        |_| executes.borrow().len() > 5,
    );
    let executes = executes.into_inner();
    let first_sign = side.sign();
    let excursion = |from: f64, to: f64, dir: f64| {
        log.iter()
            .filter(|s| s.t_s >= from && s.t_s <= to)
            .map(|s| dir * s.heading_deg)
            .fold(f64::NEG_INFINITY, f64::max)
            - check_deg
    };
    if executes.len() < 4 {
        let reached = log.iter().map(|s| s.heading_deg.abs()).fold(0.0, f64::max);
        return Err(ManoeuvreError::DidNotTurn {
            needed_deg: check_deg,
            reached_deg: reached,
            limit_s: setup.max_time_s,
        });
    }
    let mut track = 0.0;
    let mut initial = f64::NAN;
    for w in log.windows(2) {
        track += ((w[1].x_m - w[0].x_m).powi(2) + (w[1].y_m - w[0].y_m).powi(2)).sqrt();
        if w[1].heading_deg.abs() >= check_deg {
            initial = track;
            break;
        }
    }
    let end = log.last().map_or(0.0, |s| s.t_s);
    let third_end = executes.get(4).copied().unwrap_or(end);
    Ok(ZigzagResult {
        rudder_deg,
        check_deg,
        side,
        first_overshoot_deg: excursion(executes[1], executes[2], first_sign),
        second_overshoot_deg: excursion(executes[2], executes[3], -first_sign),
        third_overshoot_deg: excursion(executes[3], third_end, first_sign),
        initial_turning_distance_l: initial / ship.length_m(),
        period_s: executes[3] - executes[1],
        assumptions: assumptions(&plant, setup),
        log,
    })
}
