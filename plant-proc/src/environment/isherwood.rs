//! Isherwood (1972) wind coefficients, as tabulated in MSS `isherwood72.m`
//! (docs/design/ship-model.md). Rows every 10 deg of apparent wind angle from 0 (head) to 180.

/// A0..A6 (surge). The 3.14 in the 150 deg row is Isherwood's coefficient, not pi.
#[allow(clippy::approx_constant)]
const A: [[f64; 7]; 19] = [
    [2.152, -5.00, 0.243, -0.164, 0.0, 0.0, 0.0],
    [1.714, -3.33, 0.145, -0.121, 0.0, 0.0, 0.0],
    [1.818, -3.97, 0.211, -0.143, 0.0, 0.0, 0.033],
    [1.965, -4.81, 0.243, -0.154, 0.0, 0.0, 0.041],
    [2.333, -5.99, 0.247, -0.190, 0.0, 0.0, 0.042],
    [1.726, -6.54, 0.189, -0.173, 0.348, 0.0, 0.048],
    [0.913, -4.68, 0.0, -0.104, 0.482, 0.0, 0.052],
    [0.457, -2.88, 0.0, -0.068, 0.346, 0.0, 0.043],
    [0.341, -0.91, 0.0, -0.031, 0.0, 0.0, 0.032],
    [0.355, 0.0, 0.0, 0.0, -0.247, 0.0, 0.018],
    [0.601, 0.0, 0.0, 0.0, -0.372, 0.0, -0.020],
    [0.651, 1.29, 0.0, 0.0, -0.582, 0.0, -0.031],
    [0.564, 2.54, 0.0, 0.0, -0.748, 0.0, -0.024],
    [-0.142, 3.58, 0.0, 0.047, -0.700, 0.0, -0.028],
    [-0.677, 3.64, 0.0, 0.069, -0.529, 0.0, -0.032],
    [-0.723, 3.14, 0.0, 0.064, -0.475, 0.0, -0.032],
    [-2.148, 2.56, 0.0, 0.081, 0.0, 1.27, -0.027],
    [-2.707, 3.97, -0.175, 0.126, 0.0, 1.81, 0.0],
    [-2.529, 3.76, -0.174, 0.128, 0.0, 1.55, 0.0],
];

/// B0..B6 (sway).
const B: [[f64; 7]; 19] = [
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.096, 0.22, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.176, 0.71, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.225, 1.38, 0.0, 0.023, 0.0, -0.29, 0.0],
    [0.329, 1.82, 0.0, 0.043, 0.0, -0.59, 0.0],
    [1.164, 1.26, 0.121, 0.0, -0.242, -0.95, 0.0],
    [1.163, 0.96, 0.101, 0.0, -0.177, -0.88, 0.0],
    [0.916, 0.53, 0.069, 0.0, 0.0, -0.65, 0.0],
    [0.844, 0.55, 0.082, 0.0, 0.0, -0.54, 0.0],
    [0.889, 0.0, 0.138, 0.0, 0.0, -0.66, 0.0],
    [0.799, 0.0, 0.155, 0.0, 0.0, -0.55, 0.0],
    [0.797, 0.0, 0.151, 0.0, 0.0, -0.55, 0.0],
    [0.996, 0.0, 0.184, 0.0, -0.212, -0.66, 0.34],
    [1.014, 0.0, 0.191, 0.0, -0.280, -0.69, 0.44],
    [0.784, 0.0, 0.166, 0.0, -0.209, -0.53, 0.38],
    [0.536, 0.0, 0.176, -0.029, -0.163, 0.0, 0.27],
    [0.251, 0.0, 0.106, -0.022, 0.0, 0.0, 0.0],
    [0.125, 0.0, 0.046, -0.012, 0.0, 0.0, 0.0],
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
];

/// C0..C5 (yaw).
const C: [[f64; 6]; 19] = [
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.0596, 0.061, 0.0, 0.0, 0.0, -0.074],
    [0.1106, 0.204, 0.0, 0.0, 0.0, -0.170],
    [0.2258, 0.245, 0.0, 0.0, 0.0, -0.380],
    [0.2017, 0.457, 0.0, 0.0067, 0.0, -0.472],
    [0.1759, 0.573, 0.0, 0.0118, 0.0, -0.523],
    [0.1925, 0.480, 0.0, 0.0115, 0.0, -0.546],
    [0.2133, 0.315, 0.0, 0.0081, 0.0, -0.526],
    [0.1827, 0.254, 0.0, 0.0053, 0.0, -0.443],
    [0.2627, 0.0, 0.0, 0.0, 0.0, -0.508],
    [0.2102, 0.0, -0.0195, 0.0, 0.0335, -0.492],
    [0.1567, 0.0, -0.0258, 0.0, 0.0497, -0.457],
    [0.0801, 0.0, -0.0311, 0.0, 0.0740, -0.396],
    [-0.0189, 0.0, -0.0488, 0.0101, 0.1128, -0.420],
    [0.0256, 0.0, -0.0422, 0.0100, 0.0889, -0.463],
    [0.0552, 0.0, -0.0381, 0.0109, 0.0689, -0.476],
    [0.0881, 0.0, -0.0306, 0.0091, 0.0366, -0.415],
    [0.0851, 0.0, -0.0122, 0.0025, 0.0, -0.220],
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
];

/// The ship's geometric regressors, fixed for a ship: 2A_L/L^2, 2A_F/B^2, L/B, S/L,
/// C/L, and M (surge) or A_SS/A_L (sway).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IsherwoodShip {
    pub(crate) lateral: f64,
    pub(crate) frontal: f64,
    pub(crate) slenderness: f64,
    pub(crate) perimeter: f64,
    pub(crate) centroid: f64,
    pub(crate) masts: f64,
    pub(crate) superstructure: f64,
}

impl IsherwoodShip {
    /// Regressors from the windage geometry (L = L_oa).
    pub fn new(w: &crate::ship::WindageConfig, beam_m: f64) -> Self {
        let l = w.length_oa_m;
        IsherwoodShip {
            lateral: 2.0 * w.lateral_area_m2 / (l * l),
            frontal: 2.0 * w.frontal_area_m2 / (beam_m * beam_m),
            slenderness: l / beam_m,
            perimeter: w.lateral_perimeter_m / l,
            centroid: w.lateral_centroid_from_bow_m / l,
            masts: w.mast_groups,
            superstructure: w.superstructure_lateral_area_m2 / w.lateral_area_m2,
        }
    }

    /// (C_X, C_Y, C_N) for the relative wind angle `gamma_rw_rad` (0 = head wind,
    /// positive from port, MSS/Fossen convention).
    pub fn coefficients(&self, gamma_rw_rad: f64) -> (f64, f64, f64) {
        let deg = gamma_rw_rad.abs().to_degrees().min(180.0);
        let pos = deg / 10.0;
        let i = (pos.floor() as usize).min(17);
        let frac = pos - i as f64;
        let g = [
            1.0,
            self.lateral,
            self.frontal,
            self.slenderness,
            self.perimeter,
            self.centroid,
        ];
        let row = |k: usize| {
            let ax = A[k];
            let bx = B[k];
            let cx = C[k];
            let cxv =
                -(ax[..6].iter().zip(g).map(|(a, x)| a * x).sum::<f64>() + ax[6] * self.masts);
            let cyv = bx[..6].iter().zip(g).map(|(b, x)| b * x).sum::<f64>()
                + bx[6] * self.superstructure;
            let cnv = cx.iter().zip(g).map(|(c, x)| c * x).sum::<f64>();
            (cxv, cyv, cnv)
        };
        let (x0, y0, n0) = row(i);
        let (x1, y1, n1) = row(i + 1);
        let sign = gamma_rw_rad.signum();
        (
            x0 + frac * (x1 - x0),
            sign * (y0 + frac * (y1 - y0)),
            sign * (n0 + frac * (n1 - n0)),
        )
    }
}
