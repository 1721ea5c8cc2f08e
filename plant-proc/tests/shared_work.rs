#![allow(clippy::expect_used, clippy::unwrap_used)] // tests may panic on broken fixtures
//! Work the plant does once instead of again (the state sample's acceleration
//! reused as the next step's first stage, a wind speed kept and shared by the
//! runs through the same wind) must leave every result as it was, to the bit.

mod common;

use common::*;
use plant_proc::{Plant, PlantState};

const SEA: &str = r#"
seed = 7
beaufort = 6
[wind]
model = "blendermann"
direction_from_deg = 30.0
gusts = true
gust_components = 30
[waves]
spectrum = "jonswap"
direction_from_deg = 40.0
components = 20
oscillating = true
[current]
speed_mps = 0.5
direction_to_deg = 120.0
"#;

fn bits(s: &PlantState) -> [u64; 8] {
    [
        s.t_s,
        s.x_m,
        s.y_m,
        s.heading_rad,
        s.velocity.u_mps,
        s.velocity.v_mps,
        s.velocity.r_radps,
        s.rudder_rad,
    ]
    .map(f64::to_bits)
}

/// A rudder order that keeps the gear moving, so each stage sees a new angle.
fn order(k: usize) -> f64 {
    (0.2 * (k as f64 * 0.013).sin()).clamp(-0.6, 0.6)
}

#[test]
fn asking_for_the_acceleration_changes_nothing_and_is_the_first_stage() {
    let ship = kvlcc2();
    let env = environment(&ship, SEA);
    let (mut asked, mut not_asked) = (plant(&ship, env.clone()), plant(&ship, env.clone()));
    for k in 0..600 {
        let a = asked.acceleration_now();
        // A plant built at this very state has no memory of earlier steps.
        let fresh = Plant::new(
            asked.model().clone(),
            env.clone(),
            *asked.settings(),
            asked.propeller_rps(),
            *asked.state(),
        );
        let f = fresh.acceleration_now();
        assert_eq!(
            [a.u_mps, a.v_mps, a.r_radps].map(f64::to_bits),
            [f.u_mps, f.v_mps, f.r_radps].map(f64::to_bits),
            "step {k}"
        );
        let (x, y) = (asked.step(order(k)), not_asked.step(order(k)));
        assert_eq!(bits(&x.state), bits(&y.state), "step {k}");
        assert_eq!(x.acceleration, y.acceleration, "step {k}");
    }
}

#[test]
fn a_state_set_from_outside_is_not_mistaken_for_the_last_one() {
    let ship = kvlcc2();
    let env = environment(&ship, SEA);
    let mut p = plant(&ship, env.clone());
    let start = *p.state();
    p.acceleration_now();
    for k in 0..50 {
        p.step(order(k));
    }
    let later = *p.state();
    let a = p.acceleration_now();
    p.set_state(start);
    let b = p.acceleration_now();
    assert_ne!(
        a, b,
        "the acceleration of the state set, not of the one left"
    );
    p.set_state(later);
    assert_eq!(p.acceleration_now(), a);
}

#[test]
fn runs_through_a_kept_wind_sail_as_runs_that_compute_it() {
    let ship = kvlcc2();
    let env = environment(&ship, SEA);
    let steps = 800;
    let times = Plant::wind_times(0.0, settings().step_s, steps);
    let kept = env.clone().with_wind_tabulated(times.clone());
    // Every kept time is asked by a plant; the wind there is the computed one.
    for &t in times.iter().step_by(37) {
        assert_eq!(
            kept.wind_speed_mps(t).to_bits(),
            env.wind_speed_mps(t).to_bits()
        );
    }
    // Two runs share one table (the second reads what the first kept), one
    // computes every gust sum; past the table's end both compute.
    let mut runs = [
        plant(&ship, kept.clone()),
        plant(&ship, kept),
        plant(&ship, env),
    ];
    for k in 0..steps + 100 {
        let s: Vec<_> = runs
            .iter_mut()
            .map(|p| {
                p.acceleration_now();
                bits(&p.step(order(k)).state)
            })
            .collect();
        assert!(s[0] == s[2] && s[1] == s[2], "step {k}");
    }
}
