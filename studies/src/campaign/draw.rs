//! What one run of a campaign sails: a draw made from (seed, run index) alone,
//! so that any shard of a campaign draws exactly the runs a whole campaign would.

use std::path::{Path, PathBuf};

use helm_config::{read_toml, ConfigError, Validator};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// The campaign file (`scenarios/campaign.toml`).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CampaignFile {
    /// The scenario the draws change, relative to this file.
    pub base_scenario: PathBuf,
    /// The path.
    pub path: PathRanges,
    /// Where the ship starts.
    pub start: StartRanges,
    /// Weather and current.
    pub sea: SeaRanges,
    /// Plant against design model.
    pub mismatch: MismatchRanges,
    /// How runs are judged.
    pub judge: Judge,
    /// `key=value` overrides of the base scenario applied to every draw, before
    /// the draw's own (`campaign --set` adds to them), e.g. the paper's
    /// controllers' guidance law.
    #[serde(default)]
    pub base_set: Vec<String>,
    /// The sensors' quality, in a campaign that also sails every controller
    /// through the base scenario's sensors (absent: exact states only).
    #[serde(default)]
    pub sensors: Option<SensorRanges>,
}

/// The sensors' quality drawn per run, over the base scenario's `[nmea_ship]`
/// sensors and its bridge.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorRanges {
    /// A factor on every noise figure of the sensors, and on the navigation
    /// filter's and the plausibility gates' figures for them (both follow the
    /// sensors' datasheet, so the drawn quality).
    pub noise_factor: [f64; 2],
    /// Measurement to wire (ms).
    pub latency_ms: [f64; 2],
    /// Each sentence lost with this probability.
    pub dropout_probability: [f64; 2],
}

/// Waypoint paths.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathRanges {
    /// Number of waypoints, inclusive.
    pub waypoints: [usize; 2],
    /// Leg length (m).
    pub leg_m: [f64; 2],
    /// Turn magnitude (deg).
    pub turn_deg: [f64; 2],
}

/// The start.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartRanges {
    /// Distance along the first leg (m).
    pub along_m: f64,
    /// Offset across it (m).
    pub cross_m: [f64; 2],
    /// Heading error (deg).
    pub heading_error_deg: [f64; 2],
    /// Surge (m/s).
    pub u_mps: f64,
}

/// Weather and current.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SeaRanges {
    /// Beaufort number, inclusive.
    pub beaufort: [u8; 2],
    /// Current speed (m/s).
    pub current_mps: [f64; 2],
}

/// Model mismatch.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MismatchRanges {
    /// Largest relative change of the four linear hull derivatives.
    pub hull_fraction: f64,
    /// Largest relative change of the rudder area.
    pub rudder_area_fraction: f64,
}

/// How runs are judged.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Judge {
    /// The speed the run's duration is planned for (m/s).
    pub speed_for_duration_mps: f64,
    /// A run that ends further than this from the path is lost (m).
    pub lost_distance_m: f64,
    /// The extent of a turn for its metrics (m): from this far before the
    /// waypoint, abeam on the leg in, to this far along the leg out, however far
    /// off the path the ship is meanwhile.
    pub turn_window_m: f64,
}

impl Judge {
    /// What a track is measured with.
    pub fn limits(&self) -> crate::track::measure::Limits {
        crate::track::measure::Limits {
            turn_window_m: self.turn_window_m,
            lost_distance_m: self.lost_distance_m,
        }
    }
}

impl CampaignFile {
    /// Reads and checks the campaign file at `path`.
    pub fn load(path: &Path) -> Result<CampaignFile, ConfigError> {
        let f: CampaignFile = read_toml(path)?;
        let v = Validator { path };
        let [lo, hi] = f.path.waypoints;
        v.range("path.waypoints", lo as f64, 2.0, hi as f64)?;
        v.range("path.waypoints", hi as f64, lo as f64, 32.0)?;
        v.range("path.leg_m", f.path.leg_m[0], 100.0, f.path.leg_m[1])?;
        v.range("path.turn_deg", f.path.turn_deg[0], 0.0, f.path.turn_deg[1])?;
        v.range(
            "path.turn_deg",
            f.path.turn_deg[1],
            f.path.turn_deg[0],
            170.0,
        )?;
        v.range("start.along_m", f.start.along_m, 0.0, f.path.leg_m[0])?;
        v.range("start.u_mps", f.start.u_mps, 0.1, 20.0)?;
        v.range(
            "sea.beaufort",
            f64::from(f.sea.beaufort[1]),
            f64::from(f.sea.beaufort[0]),
            12.0,
        )?;
        v.range(
            "sea.current_mps",
            f.sea.current_mps[0],
            0.0,
            f.sea.current_mps[1],
        )?;
        v.range("sea.current_mps", f.sea.current_mps[1], 0.0, 5.0)?;
        v.range("mismatch.hull_fraction", f.mismatch.hull_fraction, 0.0, 0.9)?;
        v.range(
            "mismatch.rudder_area_fraction",
            f.mismatch.rudder_area_fraction,
            0.0,
            0.9,
        )?;
        v.positive(
            "judge.speed_for_duration_mps",
            f.judge.speed_for_duration_mps,
            20.0,
        )?;
        v.positive("judge.lost_distance_m", f.judge.lost_distance_m, 1e5)?;
        v.positive("judge.turn_window_m", f.judge.turn_window_m, 1e4)?;
        if let Some(r) = &f.sensors {
            let pair = |key: &str, [lo, hi]: [f64; 2], min: f64, max: f64| {
                v.range(key, lo, min, hi)?;
                v.range(key, hi, lo, max)
            };
            // A noise of zero would make the filter's measurement noise zero.
            pair("sensors.noise_factor", r.noise_factor, 0.1, 10.0)?;
            pair("sensors.latency_ms", r.latency_ms, 0.0, 2000.0)?;
            pair(
                "sensors.dropout_probability",
                r.dropout_probability,
                0.0,
                0.5,
            )?;
        }
        Ok(f)
    }
}

/// One run's draw.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Draw {
    /// Run index.
    pub index: u64,
    /// Waypoints [north, east] (m).
    pub waypoints_m: Vec<[f64; 2]>,
    /// Initial offset from the first leg (m, positive to starboard).
    pub cross_m: f64,
    /// Initial heading error (deg).
    pub heading_error_deg: f64,
    /// Beaufort number.
    pub beaufort: u8,
    /// Wind from (deg).
    pub wind_from_deg: f64,
    /// Waves from (deg).
    pub waves_from_deg: f64,
    /// Current speed (m/s).
    pub current_mps: f64,
    /// Current setting to (deg).
    pub current_to_deg: f64,
    /// Factors on hull.y_v, hull.y_r, hull.n_v, hull.n_r.
    pub hull_factors: [f64; 4],
    /// Factor on rudder.area_m2.
    pub rudder_area_factor: f64,
    /// Seed of the environment's own draws (wave and gust phases).
    pub environment_seed: u64,
    /// The sensors' quality, in a campaign through the sensors.
    #[serde(default)]
    pub sensors: Option<SensorDraw>,
}

/// One run's sensors.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SensorDraw {
    /// Factor on every noise figure ([`SensorRanges::noise_factor`]).
    pub noise_factor: f64,
    /// Latency (ms).
    pub latency_ms: f64,
    /// Each sentence lost with this probability.
    pub dropout_probability: f64,
    /// Seed of the sensors' noise and losses.
    pub seed: u64,
}

fn uniform(rng: &mut ChaCha8Rng, [lo, hi]: [f64; 2]) -> f64 {
    if hi > lo {
        rng.gen_range(lo..hi)
    } else {
        lo
    }
}

/// The draw of run `index` of the campaign seeded `seed`: its own ChaCha stream,
/// so it does not depend on which other runs are drawn.
pub fn draw(f: &CampaignFile, seed: u64, index: u64) -> Draw {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(index);
    let n = rng.gen_range(f.path.waypoints[0]..=f.path.waypoints[1]);
    let mut direction = rng.gen_range(0.0..360.0f64);
    let mut points = vec![[0.0, 0.0]];
    for leg in 0..n - 1 {
        if leg > 0 {
            let turn = uniform(&mut rng, f.path.turn_deg);
            direction += if rng.gen_bool(0.5) { turn } else { -turn };
        }
        let length = uniform(&mut rng, f.path.leg_m);
        let [x, y] = points[leg];
        let (s, c) = direction.to_radians().sin_cos();
        points.push([x + length * c, y + length * s]);
    }
    let h = f.mismatch.hull_fraction;
    let r = f.mismatch.rudder_area_fraction;
    Draw {
        index,
        waypoints_m: points,
        cross_m: uniform(&mut rng, f.start.cross_m),
        heading_error_deg: uniform(&mut rng, f.start.heading_error_deg),
        beaufort: rng.gen_range(f.sea.beaufort[0]..=f.sea.beaufort[1]),
        wind_from_deg: rng.gen_range(0.0..360.0),
        waves_from_deg: rng.gen_range(0.0..360.0),
        current_mps: uniform(&mut rng, f.sea.current_mps),
        current_to_deg: rng.gen_range(0.0..360.0),
        hull_factors: [0; 4].map(|_| uniform(&mut rng, [1.0 - h, 1.0 + h])),
        rudder_area_factor: uniform(&mut rng, [1.0 - r, 1.0 + r]),
        // A TOML integer is an i64.
        environment_seed: rng.gen_range(0..=i64::MAX as u64),
        // Drawn last: a campaign without sensors draws what it always drew.
        sensors: f.sensors.map(|r| SensorDraw {
            noise_factor: uniform(&mut rng, r.noise_factor),
            latency_ms: uniform(&mut rng, r.latency_ms),
            dropout_probability: uniform(&mut rng, r.dropout_probability),
            seed: rng.gen_range(0..=i64::MAX as u64),
        }),
    }
}

impl Draw {
    /// Length of the path (m).
    pub fn path_length_m(&self) -> f64 {
        self.waypoints_m
            .windows(2)
            .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
            .sum()
    }

    /// The scenario overrides (`key = value`) that make the base scenario sail it.
    pub fn scenario_overrides(&self, f: &CampaignFile) -> Vec<String> {
        let [x0, y0] = self.waypoints_m[0];
        let [x1, y1] = self.waypoints_m[1];
        let phi = (y1 - y0).atan2(x1 - x0);
        let (s, c) = phi.sin_cos();
        let (along, cross) = (f.start.along_m, self.cross_m);
        let wps: Vec<String> = self
            .waypoints_m
            .iter()
            .map(|[x, y]| format!("[{x:.1}, {y:.1}]"))
            .collect();
        let duration = self.path_length_m() / f.judge.speed_for_duration_mps * 1.3 + 300.0;
        vec![
            format!("guidance.waypoints_m = [{}]", wps.join(", ")),
            format!("initial.x_m = {}", x0 + along * c - cross * s),
            format!("initial.y_m = {}", y0 + along * s + cross * c),
            format!(
                "initial.heading_deg = {}",
                phi.to_degrees() + self.heading_error_deg
            ),
            format!("initial.u_mps = {}", f.start.u_mps),
            format!("duration_s = {}", (duration / 10.0).ceil() * 10.0),
            format!("environment.seed = {}", self.environment_seed),
            format!("environment.beaufort = {}", self.beaufort),
            format!(
                "environment.wind.direction_from_deg = {}",
                self.wind_from_deg
            ),
            format!(
                "environment.waves.direction_from_deg = {}",
                self.waves_from_deg
            ),
            format!("environment.current.speed_mps = {}", self.current_mps),
            format!(
                "environment.current.direction_to_deg = {}",
                self.current_to_deg
            ),
        ]
    }

    /// The ship-file overrides of the plant's mismatch, from its `base` values
    /// (`hull.y_v`, `hull.y_r`, `hull.n_v`, `hull.n_r`, `rudder.area_m2`).
    pub fn ship_overrides(&self, base: &[f64; 5]) -> Vec<String> {
        let keys = [
            "hull.y_v",
            "hull.y_r",
            "hull.n_v",
            "hull.n_r",
            "rudder.area_m2",
        ];
        let factors = [
            self.hull_factors[0],
            self.hull_factors[1],
            self.hull_factors[2],
            self.hull_factors[3],
            self.rudder_area_factor,
        ];
        keys.iter()
            .zip(base.iter().zip(factors))
            .map(|(k, (b, f))| format!("{k} = {}", b * f))
            .collect()
    }
}
