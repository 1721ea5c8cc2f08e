//! Uniform steady current (docs/design/ship-model.md). The plant integrates velocities relative to
//! the water, so the current enters only the position kinematics and the wind.

/// A uniform current flowing *towards* `direction_to_rad` (clockwise from North).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Current {
    /// Speed (m/s).
    pub speed_mps: f64,
    /// Direction the water flows to (rad, clockwise from North).
    pub direction_to_rad: f64,
}

impl Current {
    /// Earth-frame velocity (north, east) in m/s.
    pub fn earth_velocity(&self) -> (f64, f64) {
        let (s, c) = self.direction_to_rad.sin_cos();
        (self.speed_mps * c, self.speed_mps * s)
    }

    /// Body-frame components (u_c, v_c) for heading `psi_rad`:
    /// u_c = V_c cos(beta_c - psi), v_c = V_c sin(beta_c - psi).
    pub fn body_velocity(&self, psi_rad: f64) -> (f64, f64) {
        let (s, c) = (self.direction_to_rad - psi_rad).sin_cos();
        (self.speed_mps * c, self.speed_mps * s)
    }
}
