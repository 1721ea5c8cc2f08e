//! Beaufort numbers as a sea state: mean wind speed and probable wave height
//! (WMO Beaufort scale), peak period from the Pierson-Moskowitz relation.

/// Mid-range 10 m wind speed (m/s) and probable significant wave height (m) for
/// Beaufort 0..=12 (WMO scale; the heights are the "probable" column).
const BEAUFORT: [(f64, f64); 13] = [
    (0.1, 0.0),
    (0.9, 0.1),
    (2.5, 0.2),
    (4.4, 0.6),
    (6.7, 1.0),
    (9.4, 2.0),
    (12.3, 3.0),
    (15.5, 4.0),
    (19.0, 5.5),
    (22.6, 7.0),
    (26.5, 9.0),
    (30.6, 11.5),
    (35.0, 14.0),
];

/// A sea state derived from a Beaufort number.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BeaufortSea {
    /// Mean wind speed at 10 m (m/s).
    pub wind_speed_mps: f64,
    /// Significant wave height (m).
    pub significant_height_m: f64,
    /// Spectral peak period (s), from omega_p = 0.40 sqrt(g / H_s) (fully developed PM sea).
    pub peak_period_s: f64,
}

/// Looks up Beaufort `number` (0..=12); `None` outside the scale.
pub fn beaufort(number: u8, gravity_mps2: f64) -> Option<BeaufortSea> {
    let (wind, hs) = *BEAUFORT.get(usize::from(number))?;
    let peak_period_s = if hs > 0.0 {
        2.0 * std::f64::consts::PI / (0.40 * (gravity_mps2 / hs).sqrt())
    } else {
        0.0
    };
    Some(BeaufortSea {
        wind_speed_mps: wind,
        significant_height_m: hs,
        peak_period_s,
    })
}
