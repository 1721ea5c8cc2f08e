//! WGS-84 latitude and longitude to the loop's local frame (x north, y east, in
//! metres from an origin) and back, exactly: through earth-centred coordinates onto
//! the tangent plane at the origin (the `map_3d` crate), at sea level.

use map_3d::{geodetic2ned, ned2geodetic, Ellipsoid};

/// A tangent plane at an origin on the WGS-84 ellipsoid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalFrame {
    /// Origin latitude (deg).
    pub lat0_deg: f64,
    /// Origin longitude (deg).
    pub lon0_deg: f64,
}

impl LocalFrame {
    /// The frame around (`lat0_deg`, `lon0_deg`).
    pub fn new(lat0_deg: f64, lon0_deg: f64) -> LocalFrame {
        LocalFrame { lat0_deg, lon0_deg }
    }

    /// North and east of the origin (m).
    pub fn to_north_east(&self, lat_deg: f64, lon_deg: f64) -> (f64, f64) {
        let (n, e, _down) = geodetic2ned(
            lat_deg.to_radians(),
            lon_deg.to_radians(),
            0.0,
            self.lat0_deg.to_radians(),
            self.lon0_deg.to_radians(),
            0.0,
            Ellipsoid::WGS84,
        );
        (n, e)
    }

    /// Latitude and longitude (deg) of a point north and east of the origin (m) on
    /// the tangent plane.
    pub fn to_lat_lon(&self, north_m: f64, east_m: f64) -> (f64, f64) {
        // The tangent plane dips below the ellipsoid away from the origin; giving the
        // point its depth keeps the round trip exact and the point at sea level.
        let (lat, lon, _alt) = ned2geodetic(
            north_m,
            east_m,
            self.drop_m(north_m, east_m),
            self.lat0_deg.to_radians(),
            self.lon0_deg.to_radians(),
            0.0,
            Ellipsoid::WGS84,
        );
        (lat.to_degrees(), lon.to_degrees())
    }

    /// How far below the plane the sea surface lies at (north, east): found by two
    /// fixed-point passes, enough for the centimetre at 100 km.
    fn drop_m(&self, north_m: f64, east_m: f64) -> f64 {
        let mut down = 0.0;
        for _ in 0..3 {
            let (_, _, alt) = ned2geodetic(
                north_m,
                east_m,
                down,
                self.lat0_deg.to_radians(),
                self.lon0_deg.to_radians(),
                0.0,
                Ellipsoid::WGS84,
            );
            down += alt;
        }
        down
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // Reference values from pymap3d 3.2.0 `geodetic2ned(lat, lon, 0, lat0, lon0, 0)`
    // (an independent implementation), origin at the first GGA fix of
    // bundg_zeus_9.log.
    const LAT0: f64 = 52.0 + 51.0094 / 60.0;
    const LON0: f64 = 5.0 + 18.8172 / 60.0;
    const CASES: [(f64, f64, f64, f64); 3] = [
        (
            52.84796,
            5.308628333333333,
            -244.44091500104264,
            -336.30271809557627,
        ),
        (
            52.950156666666665,
            5.11362,
            11147.134041328847,
            -13442.876260584055,
        ),
        (-33.8688, 151.2093, 1384984.8293688577, 2972492.66207397),
    ];

    #[test]
    fn north_east_matches_an_independent_implementation() {
        let f = LocalFrame::new(LAT0, LON0);
        for (lat, lon, n, e) in CASES {
            let (gn, ge) = f.to_north_east(lat, lon);
            assert!(
                (gn - n).abs() < 1e-6 && (ge - e).abs() < 1e-6,
                "{lat} {lon}: {gn} {ge}"
            );
        }
    }

    #[test]
    fn origin_is_zero_and_the_round_trip_is_exact() {
        let f = LocalFrame::new(LAT0, LON0);
        let (n, e) = f.to_north_east(LAT0, LON0);
        assert!(n.abs() < 1e-9 && e.abs() < 1e-9);
        for (lat, lon, _, _) in &CASES[..2] {
            let (n, e) = f.to_north_east(*lat, *lon);
            let (la, lo) = f.to_lat_lon(n, e);
            // 1e-9 deg is 0.1 mm.
            assert!(
                (la - lat).abs() < 1e-9 && (lo - lon).abs() < 1e-9,
                "{la} {lo}"
            );
        }
    }
}
