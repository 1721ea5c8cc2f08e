#![allow(clippy::expect_used, clippy::unwrap_used)] // tests may panic on broken fixtures
//! Physical checks of the plant: equilibrium, symmetry, environment signs,
//! determinism. Each can fail if a sign, a frame or a formula is wrong.

mod common;

use common::*;
use plant_proc::{Environment, Ship};

#[test]
fn straight_running_at_equilibrium_stays_straight_and_at_speed() {
    let ship = kvlcc2();
    let mut p = plant(&ship, Environment::calm());
    let u0 = ship.design_speed_mps();
    run(&mut p, 2400, 0.0); // 20 minutes
    let s = p.state();
    assert!(
        (s.velocity.u_mps - u0).abs() < 1e-6,
        "u drifted to {}",
        s.velocity.u_mps
    );
    assert!(s.velocity.v_mps.abs() < 1e-9 && s.velocity.r_radps.abs() < 1e-12);
    assert!(s.y_m.abs() < 1e-6 && s.heading_rad.abs() < 1e-12);
    assert!((s.x_m - u0 * 1200.0).abs() < 1e-3, "ran {} m", s.x_m);
}

#[test]
fn positive_rudder_turns_to_starboard() {
    let ship = kvlcc2();
    let mut p = plant(&ship, Environment::calm());
    run(&mut p, 120, 10f64.to_radians());
    assert!(p.state().velocity.r_radps > 0.0);
    assert!(p.state().heading_rad > 0.0);
}

/// With the propeller-induced asymmetries removed (C_2 and gamma_R equal for both
/// signs) a port turn must be the exact mirror of a starboard turn.
#[test]
fn symmetric_coefficients_give_mirror_turns() {
    let sets = [
        "propeller.wake_c2_beta_neg=1.6".to_string(),
        "rudder.gamma_r_beta_neg=0.64".to_string(),
    ];
    let ship = Ship::load(&ship_path("kvlcc2.toml"), &sets, None).expect("loads");
    let mut stbd = plant(&ship, Environment::calm());
    let mut port = plant(&ship, Environment::calm());
    for _ in 0..1200 {
        let a = stbd.step(35f64.to_radians()).state;
        let b = port.step(-35f64.to_radians()).state;
        assert!((a.heading_rad + b.heading_rad).abs() < 1e-9);
        assert!((a.y_m + b.y_m).abs() < 1e-6);
        assert!((a.x_m - b.x_m).abs() < 1e-6);
        assert!((a.velocity.u_mps - b.velocity.u_mps).abs() < 1e-9);
    }
}

#[test]
fn real_coefficients_give_nearly_mirror_turns() {
    let ship = kvlcc2();
    let mut stbd = plant(&ship, Environment::calm());
    let mut port = plant(&ship, Environment::calm());
    run(&mut stbd, 1200, 35f64.to_radians());
    run(&mut port, 1200, -35f64.to_radians());
    let (a, b) = (stbd.state(), port.state());
    let rel = (a.heading_rad + b.heading_rad).abs() / a.heading_rad.abs();
    assert!(rel < 0.05, "heading asymmetry {rel}");
    assert!(
        rel > 0.0,
        "the sign-dependent C_2 and gamma_R must show some asymmetry"
    );
}

const HEAD_WIND: &str = r#"
[wind]
model = "blendermann"
speed_mps = 20.0
direction_from_deg = 0.0
"#;

#[test]
fn head_wind_slows_the_ship() {
    let ship = kvlcc2();
    let mut calm = plant(&ship, Environment::calm());
    let mut windy = plant(&ship, environment(&ship, HEAD_WIND));
    run(&mut calm, 1200, 0.0);
    run(&mut windy, 1200, 0.0);
    assert!(windy.state().velocity.u_mps < calm.state().velocity.u_mps - 0.05);
    // Head wind is symmetric: no sideways push or yaw.
    assert!(windy.state().y_m.abs() < 1e-6);
}

#[test]
fn wind_from_starboard_pushes_to_port() {
    let ship = kvlcc2();
    for model in ["blendermann", "isherwood"] {
        let env = environment(
            &ship,
            &format!("[wind]\nmodel = \"{model}\"\nspeed_mps = 20.0\ndirection_from_deg = 90.0\n"),
        );
        let mut p = plant(&ship, env);
        let first = p.step(0.0);
        assert!(
            first.environment.wind.forces.y_n < 0.0,
            "{model}: Y_W = {}",
            first.environment.wind.forces.y_n
        );
        run(&mut p, 240, 0.0);
        assert!(
            p.state().velocity.v_mps < 0.0,
            "{model}: sway {}",
            p.state().velocity.v_mps
        );
    }
}

#[test]
fn beam_current_carries_the_ship_sideways_at_current_speed() {
    let ship = kvlcc2();
    let mut calm = plant(&ship, Environment::calm());
    let env = environment(
        &ship,
        "[current]\nspeed_mps = 0.5\ndirection_to_deg = 90.0\n",
    );
    let mut drifted = plant(&ship, env);
    for _ in 0..1200 {
        let a = calm.step(5f64.to_radians()).state;
        let b = drifted.step(5f64.to_radians()).state;
        // Relative velocities and heading are untouched by a uniform current...
        assert_eq!(a.velocity, b.velocity);
        assert_eq!(a.heading_rad, b.heading_rad);
        // ...and the position moves with the water: 0.5 m/s to the east.
        assert!((b.y_m - a.y_m - 0.5 * a.t_s).abs() < 1e-6);
        assert!((b.x_m - a.x_m).abs() < 1e-6);
    }
    let (ug, vg) = drifted.ground_velocity();
    let v = drifted.state().velocity;
    assert!(((ug - v.u_mps).powi(2) + (vg - v.v_mps).powi(2)).sqrt() - 0.5 < 1e-9);
}

#[test]
fn head_seas_resist_and_beam_seas_push_downwave() {
    let ship = kvlcc2();
    let head = environment(&ship, "[waves]\nspectrum = \"jonswap\"\nsignificant_height_m = 3.0\npeak_period_s = 9.0\ndirection_from_deg = 0.0\n");
    let f = plant(&ship, head).step(0.0).environment.waves;
    assert!(f.x_n < 0.0, "head seas X = {}", f.x_n);
    assert!(f.y_n.abs() < 1e-6 * f.x_n.abs());
    let beam = environment(&ship, "[waves]\nspectrum = \"ittc\"\nsignificant_height_m = 3.0\npeak_period_s = 9.0\ndirection_from_deg = 270.0\n");
    let f = plant(&ship, beam).step(0.0).environment.waves;
    assert!(
        f.y_n > 0.0,
        "waves from port must push to starboard, Y = {}",
        f.y_n
    );
}

const FULL_SEA: &str = r#"
seed = 7
beaufort = 6
[wind]
model = "blendermann"
direction_from_deg = 30.0
gusts = true
[waves]
spectrum = "jonswap"
direction_from_deg = 40.0
components = 50
oscillating = true
[current]
speed_mps = 0.4
direction_to_deg = 120.0
"#;

#[test]
fn same_seed_gives_identical_bits_and_another_seed_does_not() {
    let ship = kvlcc2();
    let trace = |text: &str| {
        let mut p = plant(&ship, environment(&ship, text));
        (0..800)
            .map(|k| p.step(((k / 100) as f64 - 3.5).to_radians() * 4.0).state)
            .collect::<Vec<_>>()
    };
    let a = trace(FULL_SEA);
    let b = trace(FULL_SEA);
    assert!(a
        .iter()
        .zip(&b)
        .all(|(x, y)| x.x_m.to_bits() == y.x_m.to_bits()
            && x.heading_rad.to_bits() == y.heading_rad.to_bits()
            && x.velocity.v_mps.to_bits() == y.velocity.v_mps.to_bits()));
    let c = trace(&FULL_SEA.replace("seed = 7", "seed = 8"));
    assert_ne!(a.last().map(|s| s.y_m), c.last().map(|s| s.y_m));
}

#[test]
fn restoring_a_saved_state_resumes_exactly() {
    let ship = kvlcc2();
    let mut p = plant(&ship, environment(&ship, FULL_SEA));
    run(&mut p, 300, 0.1);
    let saved = *p.state();
    let mut q = p.clone();
    run(&mut p, 300, -0.1);
    q.set_state(saved);
    run(&mut q, 300, -0.1);
    assert_eq!(p.state(), q.state());
}

#[test]
fn realised_wave_spectrum_has_the_requested_height() {
    let ship = kvlcc2();
    for spectrum in ["jonswap", "ittc"] {
        let env = environment(&ship, &format!(
            "[waves]\nspectrum = \"{spectrum}\"\nsignificant_height_m = 4.0\npeak_period_s = 10.0\ndirection_from_deg = 0.0\ncomponents = 200\n"
        ));
        let m0 = env.waves.as_ref().map(|w| w.realised_m0()).unwrap_or(0.0);
        let hs = 4.0 * m0.sqrt();
        assert!((hs - 4.0).abs() < 0.2, "{spectrum}: realised H_s = {hs}");
    }
}

#[test]
fn beaufort_fills_missing_values_and_explicit_values_win() {
    let ship = kvlcc2();
    let env = environment(&ship, "beaufort = 6\n[waves]\nspectrum = \"jonswap\"\ndirection_from_deg = 0.0\ncomponents = 200\n");
    let hs = 4.0
        * env
            .waves
            .as_ref()
            .map(|w| w.realised_m0())
            .unwrap_or(0.0)
            .sqrt();
    assert!((hs - 3.0).abs() < 0.2, "Bf 6 gives H_s {hs}");
    let env = environment(
        &ship,
        "beaufort = 6\n[wind]\nmodel = \"isherwood\"\nspeed_mps = 2.0\ndirection_from_deg = 0.0\n",
    );
    let w = env.wind.as_ref().map(|w| w.speed_at(0.0)).unwrap_or(0.0);
    assert_eq!(w, 2.0);
}

#[test]
fn gusts_vary_around_the_mean() {
    let ship = kvlcc2();
    let env = environment(&ship, "[wind]\nmodel = \"blendermann\"\nspeed_mps = 15.0\ndirection_from_deg = 0.0\ngusts = true\ngust_components = 60\n");
    let wind = env.wind.as_ref().expect("wind");
    let xs: Vec<f64> = (0..20000).map(|k| wind.speed_at(k as f64)).collect();
    let mean = xs.iter().sum::<f64>() / xs.len() as f64;
    let sd = (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / xs.len() as f64).sqrt();
    assert!((mean - 15.0).abs() < 1.0, "mean {mean}");
    assert!(sd > 0.3 && sd < 4.0, "gust standard deviation {sd}");
}
