//! The rudder filter: a first-order low-pass on the rudder command, for states
//! that come from real sensors. Every law here multiplies the yaw rate by a large
//! gain (the sliding surface's lambda3 = 47.7 s, helm's heading loop T 2 zeta
//! omega / K), so the little noise a navigation filter leaves on the yaw rate
//! still moves the rudder every period. The filter's corner is set relative to
//! the law's own rate (the reaching law's k_s, helm's heading-loop natural
//! frequency), not to a path: a corner twice the loop's rate costs the loop
//! atan(1/2) = 27 deg of phase at its own rate and divides the rudder's response
//! to noise at the control rate by about 1 + 1 / (dt (2 omega)), 100 at 0.1 s.
//! docs/design/controller.md, "On noisy states", has the measurements.

use serde::{Deserialize, Serialize};

/// The `[control.rudder_filter]` table.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RudderFilter {
    /// The filter's corner frequency over the law's own rate; its time constant
    /// is 1 / (this x the rate). 0: no filter (the paper's laws as published).
    pub corner_over_loop_rate: f64,
}

impl RudderFilter {
    /// The command after `demand_rad` is filtered, from the last command
    /// `previous_rad` (none on the first step: the demand as it is), for a law of
    /// rate `loop_rate_per_s` stepped every `dt_s`.
    pub fn apply(
        &self,
        previous_rad: Option<f64>,
        demand_rad: f64,
        loop_rate_per_s: f64,
        dt_s: f64,
    ) -> f64 {
        let corner = self.corner_over_loop_rate * loop_rate_per_s;
        match previous_rad {
            Some(p) if corner > 0.0 && corner.is_finite() => {
                p + dt_s / (1.0 / corner + dt_s) * (demand_rad - p)
            }
            _ => demand_rad,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn off_it_is_the_demand_and_on_it_settles_with_its_time_constant() {
        let off = RudderFilter::default();
        assert_eq!(off.apply(Some(0.1), 0.3, 0.05, 0.1), 0.3);
        // Corner 2 x 0.05 rad/s: a 10 s time constant; after 10 s of a step,
        // 1 - 1/e of the way (to the discretisation's 0.5 %).
        let f = RudderFilter {
            corner_over_loop_rate: 2.0,
        };
        assert_eq!(
            f.apply(None, 0.3, 0.05, 0.1),
            0.3,
            "the first command as asked"
        );
        let mut c = 0.0;
        for _ in 0..100 {
            c = f.apply(Some(c), 1.0, 0.05, 0.1);
        }
        assert!((c - (1.0 - (-1f64).exp())).abs() < 0.005, "{c}");
    }
}
