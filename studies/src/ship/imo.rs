//! The IMO Standards for Ship Manoeuvrability (resolution MSC.137(76), 2002),
//! the criteria a simulation can judge: turning ability, initial turning ability
//! and yaw-checking / course-keeping ability. Stopping ability (track reach) needs
//! a crash-astern model the MMG plant does not have, and is not judged.

use helm_report::Table;
use plant_proc::Ship;
use serde::Serialize;

use crate::ship::manoeuvre::{self, ManoeuvreError, ManoeuvreSetup, Side};

/// MSC.137(76) 5.3.1: advance at 35 deg rudder (ship lengths).
pub const ADVANCE_LIMIT_L: f64 = 4.5;
/// MSC.137(76) 5.3.1: tactical diameter at 35 deg rudder (ship lengths).
pub const TACTICAL_DIAMETER_LIMIT_L: f64 = 5.0;
/// MSC.137(76) 5.3.2: track run before a 10 deg heading change at 10 deg rudder (L).
pub const INITIAL_TURNING_LIMIT_L: f64 = 2.5;
/// MSC.137(76) 5.3.3.3: first overshoot of the 20/20 zig-zag (deg).
pub const ZIGZAG20_FIRST_LIMIT_DEG: f64 = 25.0;

/// MSC.137(76) 5.3.3.1-2: the 10/10 zig-zag's overshoot limits (deg), which
/// depend on L/V, the time the ship takes to run its own length (s).
pub fn zigzag10_limits_deg(l_over_v_s: f64) -> (f64, f64) {
    if l_over_v_s < 10.0 {
        (10.0, 25.0)
    } else if l_over_v_s >= 30.0 {
        (20.0, 40.0)
    } else {
        (5.0 + 0.5 * l_over_v_s, 17.5 + 0.75 * l_over_v_s)
    }
}

/// One criterion on one side.
#[derive(Debug, Clone, Serialize)]
pub struct Criterion {
    /// What is judged, with its unit.
    pub criterion: &'static str,
    /// Side of the (first) rudder order.
    pub side: Side,
    /// The ship's value.
    pub value: f64,
    /// The largest value allowed.
    pub limit: f64,
    /// `value <= limit`.
    pub pass: bool,
}

/// Runs the manoeuvres the criteria need, on both sides, and judges each.
pub fn judge(ship: &Ship, setup: &ManoeuvreSetup) -> Result<Vec<Criterion>, ManoeuvreError> {
    let l_over_v = ship.length_m() / setup.approach_speed_mps;
    let (first10, second10) = zigzag10_limits_deg(l_over_v);
    let mut rows = Vec::new();
    for side in [Side::Starboard, Side::Port] {
        let mut push = |criterion, value: f64, limit: f64| {
            rows.push(Criterion {
                criterion,
                side,
                value,
                limit,
                pass: value <= limit,
            })
        };
        let t = manoeuvre::turning(ship, setup, 35.0, side)?;
        push("35 deg turn: advance (L)", t.advance_l, ADVANCE_LIMIT_L);
        push(
            "35 deg turn: tactical diameter (L)",
            t.tactical_diameter_l,
            TACTICAL_DIAMETER_LIMIT_L,
        );
        let z10 = manoeuvre::zigzag(ship, setup, 10.0, 10.0, side)?;
        push(
            "10 deg rudder: track to 10 deg heading change (L)",
            z10.initial_turning_distance_l,
            INITIAL_TURNING_LIMIT_L,
        );
        push(
            "10/10 zig-zag: 1st overshoot (deg)",
            z10.first_overshoot_deg,
            first10,
        );
        push(
            "10/10 zig-zag: 2nd overshoot (deg)",
            z10.second_overshoot_deg,
            second10,
        );
        let z20 = manoeuvre::zigzag(ship, setup, 20.0, 20.0, side)?;
        push(
            "20/20 zig-zag: 1st overshoot (deg)",
            z20.first_overshoot_deg,
            ZIGZAG20_FIRST_LIMIT_DEG,
        );
    }
    Ok(rows)
}

/// The criteria as a Markdown table and a closing verdict line.
pub fn markdown(rows: &[Criterion], l_over_v_s: f64) -> String {
    let mut t = Table::new(["IMO MSC.137(76)", "side", "helmsman", "limit", "result"]);
    for r in rows {
        t.row([
            r.criterion.to_string(),
            format!("{:?}", r.side).to_lowercase(),
            format!("{:.3}", r.value),
            format!("{:.1}", r.limit),
            if r.pass { "pass" } else { "FAIL" }.to_string(),
        ]);
    }
    let passed = rows.iter().filter(|r| r.pass).count();
    let verdict = if passed == rows.len() { "PASS" } else { "FAIL" };
    format!(
        "{}\nIMO MSC.137(76): {verdict} ({passed} of {} criteria met; L/V = {l_over_v_s:.1} s; stopping ability not judged)\n",
        t.markdown(),
        rows.len()
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_zigzag_limits_follow_l_over_v() {
        assert_eq!(zigzag10_limits_deg(5.0), (10.0, 25.0));
        assert_eq!(zigzag10_limits_deg(20.0), (15.0, 32.5));
        assert_eq!(zigzag10_limits_deg(30.0), (20.0, 40.0));
        assert_eq!(zigzag10_limits_deg(45.0), (20.0, 40.0));
    }

    #[test]
    fn a_value_over_its_limit_fails_the_verdict() {
        let row = |value| Criterion {
            criterion: "35 deg turn: advance (L)",
            side: Side::Port,
            value,
            limit: ADVANCE_LIMIT_L,
            pass: value <= ADVANCE_LIMIT_L,
        };
        let text = markdown(&[row(3.0), row(4.6)], 40.0);
        assert!(text.contains("FAIL (1 of 2 criteria met"), "{text}");
        assert!(markdown(&[row(3.0)], 40.0).contains("PASS (1 of 1"));
    }
}
