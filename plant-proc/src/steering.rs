//! Steering gear (docs/design/ship-model.md): command saturation, rate limit, optional servo
//! time constant and dead band.

use serde::{Deserialize, Serialize};

use crate::ship::SteeringGearConfig;

/// Steering gear limits in SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SteeringGear {
    max_angle_rad: f64,
    max_rate_radps: f64,
    time_constant_s: f64,
    dead_band_rad: f64,
}

/// What the gear did in one step.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct GearStep {
    /// Rudder angle at the end of the step (rad).
    pub rudder_rad: f64,
    /// Command after saturation (rad).
    pub command_rad: f64,
    /// The command was outside +-max angle and was clipped.
    pub saturated: bool,
    /// The rate limit bounded the motion in this step.
    pub rate_limited: bool,
}

impl SteeringGear {
    /// Converts the degree-based configuration.
    pub fn new(cfg: &SteeringGearConfig) -> Self {
        SteeringGear {
            max_angle_rad: cfg.max_angle_deg.to_radians(),
            max_rate_radps: cfg.max_rate_dps.to_radians(),
            time_constant_s: cfg.time_constant_s,
            dead_band_rad: cfg.dead_band_deg.to_radians(),
        }
    }

    /// Largest rudder angle (rad).
    pub fn max_angle_rad(&self) -> f64 {
        self.max_angle_rad
    }

    /// Largest rudder rate (rad/s).
    pub fn max_rate_radps(&self) -> f64 {
        self.max_rate_radps
    }

    /// Moves the rudder from `rudder_rad` towards `command_rad` over `dt_s`.
    ///
    /// With a servo time constant the unconstrained motion is the exact first-order
    /// response over the step, then limited to the rate; without one the rudder runs
    /// at full rate until it reaches the command (the SIMMAN/MSS gear).
    pub fn step(&self, rudder_rad: f64, command_rad: f64, dt_s: f64) -> GearStep {
        let saturated = command_rad.abs() > self.max_angle_rad;
        let command = command_rad.clamp(-self.max_angle_rad, self.max_angle_rad);
        let error = command - rudder_rad;
        if error.abs() <= self.dead_band_rad {
            return GearStep {
                rudder_rad,
                command_rad: command,
                saturated,
                rate_limited: false,
            };
        }
        let wanted = if self.time_constant_s > 0.0 {
            error * (1.0 - (-dt_s / self.time_constant_s).exp())
        } else {
            error
        };
        let max_move = self.max_rate_radps * dt_s;
        let rate_limited = wanted.abs() > max_move;
        let moved = wanted.clamp(-max_move, max_move);
        GearStep {
            rudder_rad: (rudder_rad + moved).clamp(-self.max_angle_rad, self.max_angle_rad),
            command_rad: command,
            saturated,
            rate_limited,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gear(time_constant_s: f64, dead_band_deg: f64) -> SteeringGear {
        SteeringGear::new(&SteeringGearConfig {
            max_angle_deg: 35.0,
            max_rate_dps: 2.32,
            time_constant_s,
            dead_band_deg,
        })
    }

    #[test]
    fn hard_over_takes_the_solas_time() {
        let g = gear(0.0, 0.0);
        let (mut delta, mut t) = (35f64.to_radians(), 0.0f64);
        while delta > -30f64.to_radians() {
            delta = g.step(delta, -35f64.to_radians(), 0.1).rudder_rad;
            t += 0.1;
        }
        // 65 deg at 2.32 deg/s = 28.0 s (SOLAS II-1/29.3).
        assert!((t - 28.0f64).abs() < 0.15, "took {t} s");
    }

    #[test]
    fn saturates_and_reports() {
        let g = gear(0.0, 0.0);
        let s = g.step(0.0, 50f64.to_radians(), 0.1);
        assert!(s.saturated && s.rate_limited);
        assert!((s.command_rad - 35f64.to_radians()).abs() < 1e-12);
        let mut d = 0.0;
        for _ in 0..1000 {
            d = g.step(d, 50f64.to_radians(), 0.1).rudder_rad;
        }
        assert!((d - 35f64.to_radians()).abs() < 1e-12);
    }

    #[test]
    fn reaches_small_command_without_overshoot() {
        let g = gear(0.0, 0.0);
        let target = 0.1f64.to_radians();
        let s = g.step(0.0, target, 0.5);
        assert_eq!(s.rudder_rad, target);
        assert!(!s.rate_limited && !s.saturated);
    }

    #[test]
    fn servo_lag_is_first_order_when_slow() {
        let g = gear(2.5, 0.0);
        let target = 0.5f64.to_radians();
        let s = g.step(0.0, target, 0.1);
        let expect = target * (1.0 - (-0.1f64 / 2.5).exp());
        assert!((s.rudder_rad - expect).abs() < 1e-15);
    }

    #[test]
    fn dead_band_holds() {
        let g = gear(0.0, 0.5);
        let s = g.step(0.0, 0.3f64.to_radians(), 0.1);
        assert_eq!(s.rudder_rad, 0.0);
    }
}
