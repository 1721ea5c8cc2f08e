//! # helm-math
//!
//! The one home of the maths that the controller and the observer must agree on
//! (ARCHITECTURE.md): angle wrapping, path errors and segment switching, turns
//! planned as arcs of a radius with the route check of what rudder each needs
//! (`route_check.rs`), and the
//! sliding surface with its A and B terms (docs/design/controller.md, sections 1 and 3).
//! Pure functions and `Copy` data; no allocation.

pub mod arc;
pub mod guided;
pub mod path;
pub mod route_check;
pub mod surface;

pub use arc::{Arc, TrackErrors};
pub use guided::{GuidanceLaw, GuidedSurface};
pub use path::{Path, PathError, PathErrors, SwitchRule, MAX_WAYPOINTS};
pub use route_check::TightestTurn;
pub use surface::{NomotoModel, SlidingSurface};

/// Wraps an angle into (-pi, pi].
pub fn wrap_pi(angle_rad: f64) -> f64 {
    use std::f64::consts::PI;
    let mut a = angle_rad.rem_euclid(2.0 * PI);
    if a > PI {
        a -= 2.0 * PI;
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::f64::consts::PI;

    #[test]
    fn wrap_edges() {
        assert_eq!(wrap_pi(PI), PI);
        assert!((wrap_pi(-PI) - PI).abs() < 1e-15);
        assert!((wrap_pi(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-15);
        assert_eq!(wrap_pi(0.0), 0.0);
    }

    proptest! {
        #[test]
        fn wrap_is_in_range_and_congruent(a in -100.0f64..100.0) {
            let w = wrap_pi(a);
            prop_assert!(w > -PI && w <= PI);
            let k = ((a - w) / (2.0 * PI)).round();
            prop_assert!((a - w - k * 2.0 * PI).abs() < 1e-9);
        }
    }
}
