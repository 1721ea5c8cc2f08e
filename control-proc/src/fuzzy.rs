//! Mamdani fuzzy smoothing gain rho_hat (docs/design/controller.md): inputs e_y and
//! e_psi normalised to [-1, 1], five triangular sets each with shoulders at the
//! ends; output on [0, 1] with five triangular sets VS..VL; min for AND, min
//! implication, max aggregation, centroid defuzzification.
//!
//! The centroid is computed exactly: the aggregated membership is piecewise
//! linear, so integrating it between its breakpoints is exact and cheap (no grid).

use serde::{Deserialize, Serialize};

/// Output sets in order VS, S, M, L, VL.
const VS: usize = 0;
const S: usize = 1;
const M: usize = 2;
const L: usize = 3;
const VL: usize = 4;

/// The paper's rule table: rows e_y (NB..PB), columns e_psi (NB..PB).
pub const RULES: [[usize; 5]; 5] = [
    [VL, VL, L, L, M],
    [VL, L, M, S, S],
    [L, M, VS, M, L],
    [S, S, M, L, VL],
    [M, L, L, VL, VL],
];

/// Peaks of the output sets on [0, 1]; each set is a triangle of half-width 0.25
/// (VS and VL are halves, cut at the domain ends).
const OUT_PEAK: [f64; 5] = [0.0, 0.25, 0.5, 0.75, 1.0];
const OUT_HALF_WIDTH: f64 = 0.25;

/// Configuration of the fuzzy gain.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FuzzyConfig {
    /// Cross-track error that maps to +-1 (m); larger errors are clipped.
    pub e_y_scale_m: f64,
    /// Heading error that maps to +-1 (deg).
    pub e_psi_scale_deg: f64,
    /// rho_hat = rho_max x the defuzzified output (same unit as s_dot, rad/s).
    pub rho_max: f64,
}

/// Memberships of a normalised input in NB, NS, Z, PS, PB (peaks at -1, -0.5, 0,
/// 0.5, 1; shoulders beyond +-1).
pub fn input_memberships(x: f64) -> [f64; 5] {
    let x = x.clamp(-1.0, 1.0);
    let mut mu = [0.0; 5];
    for (k, m) in mu.iter_mut().enumerate() {
        let peak = -1.0 + 0.5 * k as f64;
        *m = (1.0 - (x - peak).abs() / 0.5).max(0.0);
    }
    mu
}

/// Membership of y in output set j.
pub fn output_membership(j: usize, y: f64) -> f64 {
    if !(0.0..=1.0).contains(&y) {
        return 0.0;
    }
    (1.0 - (y - OUT_PEAK[j]).abs() / OUT_HALF_WIDTH).max(0.0)
}

/// Firing strength of each output set: max over the rules that conclude it of
/// min(mu_ey, mu_epsi).
pub fn firing(e_y_norm: f64, e_psi_norm: f64) -> [f64; 5] {
    let my = input_memberships(e_y_norm);
    let mp = input_memberships(e_psi_norm);
    let mut w = [0.0f64; 5];
    // At most two sets of each input fire; a rule with an input at 0 fires at
    // 0 and leaves its output's strength as it was.
    for (i, row) in RULES.iter().enumerate() {
        if my[i] <= 0.0 {
            continue;
        }
        for (j, &out) in row.iter().enumerate() {
            if mp[j] > 0.0 {
                w[out] = w[out].max(my[i].min(mp[j]));
            }
        }
    }
    w
}

/// Aggregated output membership at y for firing strengths `w`.
pub fn aggregated(w: &[f64; 5], y: f64) -> f64 {
    (0..5)
        .filter(|&j| w[j] > 0.0)
        .map(|j| w[j].min(output_membership(j, y)))
        .fold(0.0, f64::max)
}

/// Exact centroid of the aggregated membership on [0, 1]; 0.5 if nothing fires
/// (cannot happen with these covering sets, kept total).
pub fn centroid(w: &[f64; 5]) -> f64 {
    // Breakpoints of the piecewise-linear aggregate: set feet and peaks (multiples
    // of 0.25), where a clipped set reaches its clip level, and where neighbouring
    // edges or clip levels cross. Sets that do not fire add none.
    let mut knots = [0.0f64; 32];
    let mut n = 0;
    let mut push = |y: f64| {
        if (0.0..=1.0).contains(&y) && n < knots.len() {
            knots[n] = y;
            n += 1;
        }
    };
    for k in 0..5 {
        push(0.25 * k as f64);
    }
    for j in 0..5 {
        if w[j] <= 0.0 {
            continue;
        }
        let c = OUT_PEAK[j];
        push(c - OUT_HALF_WIDTH * (1.0 - w[j]));
        push(c + OUT_HALF_WIDTH * (1.0 - w[j]));
        if j + 1 < 5 && w[j + 1] > 0.0 {
            // Falling edge of j meets rising edge of j+1 at the midpoint (value 0.5);
            // each clip level meets the other set's edge.
            push(c + 0.5 * OUT_HALF_WIDTH);
            push(c + OUT_HALF_WIDTH * (1.0 - w[j + 1]));
            push(OUT_PEAK[j + 1] - OUT_HALF_WIDTH * (1.0 - w[j]));
        }
    }
    let knots = &mut knots[..n];
    // At most 30 knots, all finite: an insertion sort on `<` is the cheapest.
    for k in 1..knots.len() {
        let y = knots[k];
        let mut m = k;
        while m > 0 && y < knots[m - 1] {
            knots[m] = knots[m - 1];
            m -= 1;
        }
        knots[m] = y;
    }
    // The aggregate over the sets that fire only: one that does not adds 0 to
    // the max, as in `aggregated`.
    let mut fired = [0usize; 5];
    let mut m = 0;
    for j in (0..5).filter(|&j| w[j] > 0.0) {
        fired[m] = j;
        m += 1;
    }
    let fired = &fired[..m];
    let at = |y: f64| {
        fired
            .iter()
            .map(|&j| w[j].min(output_membership(j, y)))
            .fold(0.0, f64::max)
    };
    let (mut area, mut moment) = (0.0, 0.0);
    let mut a = knots[0];
    let mut ma = at(a);
    for &b in &knots[1..] {
        let len = b - a;
        if len > 0.0 {
            let mb = at(b);
            area += 0.5 * (ma + mb) * len;
            moment += len / 6.0 * (a * (2.0 * ma + mb) + b * (ma + 2.0 * mb));
            a = b;
            ma = mb;
        }
    }
    if area > 0.0 {
        moment / area
    } else {
        0.5
    }
}

impl FuzzyConfig {
    /// rho_hat for errors e_y (m) and e_psi (rad).
    pub fn rho(&self, e_y_m: f64, e_psi_rad: f64) -> f64 {
        let ey = e_y_m / self.e_y_scale_m;
        let ep = e_psi_rad.to_degrees() / self.e_psi_scale_deg;
        self.rho_max * centroid(&firing(ey, ep))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The straightforward reference: centroid on a uniform grid of `n` points.
    fn grid_centroid(w: &[f64; 5], n: usize) -> f64 {
        let (mut num, mut den) = (0.0, 0.0);
        for i in 0..n {
            let y = i as f64 / (n - 1) as f64;
            let m = aggregated(w, y);
            num += y * m;
            den += m;
        }
        num / den
    }

    #[test]
    fn exact_centroid_matches_a_fine_grid_reference() {
        let mut worst = 0.0f64;
        for i in 0..=24 {
            for j in 0..=24 {
                let (ey, ep) = (-1.2 + 0.1 * i as f64, -1.2 + 0.1 * j as f64);
                let w = firing(ey, ep);
                let d = (centroid(&w) - grid_centroid(&w, 20_001)).abs();
                worst = worst.max(d);
            }
        }
        // The reference grid's own error is O(1/n); 20,001 points: ~1e-5.
        assert!(worst < 5e-5, "worst difference {worst}");
    }

    #[test]
    fn rule_table_is_point_symmetric_only() {
        let mut point = true;
        let (mut mirror_y, mut transpose) = (true, true);
        for i in 0..5 {
            for j in 0..5 {
                point &= RULES[i][j] == RULES[4 - i][4 - j];
                mirror_y &= RULES[i][j] == RULES[4 - i][j];
                transpose &= RULES[i][j] == RULES[j][i];
            }
        }
        assert!(point && !mirror_y && !transpose);
        for (ey, ep) in [(0.3, 0.7), (-0.8, 0.2), (0.55, -0.45)] {
            let a = centroid(&firing(ey, ep));
            let b = centroid(&firing(-ey, -ep));
            assert!((a - b).abs() < 1e-12, "rho({ey},{ep}) = {a} vs {b}");
        }
    }

    #[test]
    fn output_span_and_diverging_errors_get_more() {
        let min = centroid(&firing(0.0, 0.0));
        let max = centroid(&firing(1.0, 1.0));
        assert!((min - 1.0 / 12.0).abs() < 1e-12, "{min}"); // centroid of VS alone
        assert!((max - 11.0 / 12.0).abs() < 1e-12, "{max}");
        // Same sign (moving away from the path) is larger than opposite sign.
        assert!(centroid(&firing(0.5, 0.5)) > centroid(&firing(0.5, -0.5)));
    }

    /// The inference as first written: every rule, every set, a full sort. The
    /// cheaper one must give the same bits, as the results pages promise.
    fn firing_every_rule(e_y_norm: f64, e_psi_norm: f64) -> [f64; 5] {
        let (my, mp) = (input_memberships(e_y_norm), input_memberships(e_psi_norm));
        let mut w = [0.0f64; 5];
        for (i, row) in RULES.iter().enumerate() {
            for (j, &out) in row.iter().enumerate() {
                w[out] = w[out].max(my[i].min(mp[j]));
            }
        }
        w
    }

    fn centroid_every_set(w: &[f64; 5]) -> f64 {
        let every = |y: f64| {
            (0..5)
                .map(|j| w[j].min(output_membership(j, y)))
                .fold(0.0, f64::max)
        };
        let mut knots = vec![0.0, 0.25, 0.5, 0.75, 1.0];
        for j in (0..5).filter(|&j| w[j] > 0.0) {
            let c = OUT_PEAK[j];
            knots.push(c - OUT_HALF_WIDTH * (1.0 - w[j]));
            knots.push(c + OUT_HALF_WIDTH * (1.0 - w[j]));
            if j + 1 < 5 && w[j + 1] > 0.0 {
                knots.push(c + 0.5 * OUT_HALF_WIDTH);
                knots.push(c + OUT_HALF_WIDTH * (1.0 - w[j + 1]));
                knots.push(OUT_PEAK[j + 1] - OUT_HALF_WIDTH * (1.0 - w[j]));
            }
        }
        knots.retain(|y| (0.0..=1.0).contains(y));
        knots.sort_unstable_by(f64::total_cmp);
        let (mut area, mut moment) = (0.0, 0.0);
        let (mut a, mut ma) = (knots[0], every(knots[0]));
        for &b in &knots[1..] {
            let len = b - a;
            if len > 0.0 {
                let mb = every(b);
                area += 0.5 * (ma + mb) * len;
                moment += len / 6.0 * (a * (2.0 * ma + mb) + b * (ma + 2.0 * mb));
                a = b;
                ma = mb;
            }
        }
        if area > 0.0 {
            moment / area
        } else {
            0.5
        }
    }

    proptest::proptest! {
        #[test]
        fn the_cheap_inference_is_the_full_one_to_the_bit(
            ey in -1.5f64..1.5, ep in -1.5f64..1.5, grid in 0usize..6
        ) {
            // Half the cases on the sets' own peaks and feet, where ties are.
            let (ey, ep) = if grid > 2 {
                ((ey * 4.0).round() / 4.0, (ep * 4.0).round() / 4.0)
            } else {
                (ey, ep)
            };
            let w = firing(ey, ep);
            proptest::prop_assert_eq!(w.map(f64::to_bits), firing_every_rule(ey, ep).map(f64::to_bits));
            proptest::prop_assert_eq!(centroid(&w).to_bits(), centroid_every_set(&w).to_bits());
        }
    }
}
