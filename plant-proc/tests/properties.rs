#![allow(clippy::expect_used, clippy::unwrap_used)] // tests may panic on broken fixtures
//! Properties that must hold for any input: actuator limits, odd symmetry of the
//! hull forces, finite forces down to rest.

mod common;

use common::kvlcc2;
use plant_proc::mmg::hull::hull_forces;
use plant_proc::{BodyVelocity, MmgModel, SteeringGear};
use proptest::prelude::*;

proptest! {
    #[test]
    fn gear_never_exceeds_its_limits(
        commands in prop::collection::vec(-2.0f64..2.0, 1..200),
        dt in 0.01f64..1.0,
        start in -0.6f64..0.6,
    ) {
        let ship = kvlcc2();
        let gear = SteeringGear::new(&ship.file.steering_gear);
        let max = gear.max_angle_rad();
        let mut delta = start.clamp(-max, max);
        for c in commands {
            let s = gear.step(delta, c, dt);
            prop_assert!(s.rudder_rad.abs() <= max + 1e-12);
            prop_assert!((s.rudder_rad - delta).abs() <= gear.max_rate_radps() * dt + 1e-12);
            prop_assert_eq!(s.saturated, c.abs() > max);
            delta = s.rudder_rad;
        }
    }

    #[test]
    fn hull_sway_and_yaw_are_odd_in_v_and_r(v in -3.0f64..3.0, r in -0.02f64..0.02, u in 0.5f64..9.0) {
        let ship = kvlcc2();
        let c = &ship.file.hull;
        let speed = (u * u + v * v).sqrt();
        let a = hull_forces(c, 1.0, 320.0, v, r, speed, 0.1);
        let b = hull_forces(c, 1.0, 320.0, -v, -r, speed, 0.1);
        prop_assert!((a.y_n + b.y_n).abs() <= 1e-9 * a.y_n.abs().max(1.0));
        prop_assert!((a.n_nm + b.n_nm).abs() <= 1e-9 * a.n_nm.abs().max(1.0));
        prop_assert!((a.x_n - b.x_n).abs() <= 1e-9 * a.x_n.abs().max(1.0));
    }

    #[test]
    fn forces_stay_finite_down_to_rest(u in -0.5f64..10.0, v in -2.0f64..2.0, r in -0.05f64..0.05, d in -0.7f64..0.7, n in 0.0f64..3.0) {
        let model = MmgModel::new(kvlcc2(), 0.1);
        let vel = BodyVelocity { u_mps: u, v_mps: v, r_radps: r };
        let f = model.forces(&vel, d, n).total();
        prop_assert!(f.x_n.is_finite() && f.y_n.is_finite() && f.n_nm.is_finite());
        let a = model.accelerations(&vel, &f);
        prop_assert!(a.u_mps.is_finite() && a.v_mps.is_finite() && a.r_radps.is_finite());
    }
}

#[test]
fn equilibrium_speed_inverts_equilibrium_rps() {
    let model = MmgModel::new(kvlcc2(), 0.1);
    for speed in [2.0, 5.0, 7.97, 10.0] {
        let back = model.equilibrium_speed_mps(model.equilibrium_rps(speed));
        assert!((back - speed).abs() < 1e-9, "{speed} -> {back}");
    }
}
