//! Exact quantiles over rows read again and again, in memory that does not
//! grow with the number of rows: a radix selection on the bits of each value.
//!
//! A quantile by the nearest rank is the `k`-th smallest value of its group.
//! Mapping each `f64` to a `u64` whose order is `f64::total_cmp`'s, the `k`-th
//! smallest is found a digit at a time, most significant first: one pass counts
//! the values of each group, then each pass counts, among the values whose
//! leading digits are those found so far, how many have each next digit, and
//! keeps the digit where the running count reaches `k`. Six passes of 11 bits
//! settle all 64, so the answer is the value itself, not an estimate, and the
//! memory is 2,048 counters per query whatever the number of rows.

use crate::campaign::rows::Rows;
use crate::campaign::RunRow;

/// Bits settled by each pass.
const DIGIT_BITS: u32 = 11;

/// The key of `x` whose unsigned order is `f64::total_cmp`'s.
fn key(x: f64) -> u64 {
    let b = x.to_bits();
    if b >> 63 == 1 {
        !b
    } else {
        b | (1 << 63)
    }
}

/// The value of a key made by [`key`].
fn value(k: u64) -> f64 {
    f64::from_bits(if k >> 63 == 1 { k & !(1 << 63) } else { !k })
}

/// One quantile being settled.
struct Query {
    group: usize,
    /// The rank sought among the values that share `prefix` (1-based).
    rank: u64,
    /// The leading bits settled so far, and how many.
    prefix: u64,
    known: u32,
    counts: Vec<u64>,
}

impl Query {
    /// The width of the next digit.
    fn width(&self) -> u32 {
        DIGIT_BITS.min(64 - self.known)
    }

    fn matches(&self, k: u64) -> bool {
        self.known == 0 || k >> (64 - self.known) == self.prefix
    }

    fn digit(&self, k: u64) -> usize {
        let w = self.width();
        ((k >> (64 - self.known - w)) & ((1 << w) - 1)) as usize
    }

    /// Keeps the digit where the running count reaches the rank.
    fn settle(&mut self) {
        let w = self.width();
        let mut below = 0;
        for (d, &c) in self.counts.iter().enumerate() {
            if below + c >= self.rank {
                self.rank -= below;
                self.prefix = (self.prefix << w) | d as u64;
                self.known += w;
                break;
            }
            below += c;
        }
        self.counts.iter_mut().for_each(|c| *c = 0);
    }
}

/// What each row gives: `(group, value)` pairs through the callback.
pub type Values<'a> = &'a dyn Fn(&RunRow, &mut dyn FnMut(usize, f64));

/// The quantiles `queries` (group, q in 0..=1) of the values `values` gives
/// for each of `rows`, by the nearest rank with NaN left out (as
/// [`crate::campaign::summary::quantile`] on all of them at once): NaN for a
/// group without a value. `groups` bounds the group numbers.
pub fn quantiles(
    rows: &dyn Rows,
    groups: usize,
    queries: &[(usize, f64)],
    values: Values<'_>,
) -> anyhow::Result<Vec<f64>> {
    let mut n = vec![0u64; groups];
    rows.each(&mut |r| {
        values(r, &mut |g, x| {
            if !x.is_nan() {
                n[g] += 1;
            }
        });
        Ok(())
    })?;
    let mut live: Vec<Query> = queries
        .iter()
        .filter(|(g, _)| n[*g] > 0)
        .map(|&(group, q)| Query {
            group,
            rank: ((q * n[group] as f64).ceil() as u64).clamp(1, n[group]),
            prefix: 0,
            known: 0,
            counts: vec![0; 1 << DIGIT_BITS],
        })
        .collect();
    // The queries of each group, so a value is offered only to its own.
    let mut of_group: Vec<Vec<usize>> = vec![Vec::new(); groups];
    for (i, q) in live.iter().enumerate() {
        of_group[q.group].push(i);
    }
    while live.first().is_some_and(|q| q.known < 64) {
        rows.each(&mut |r| {
            values(r, &mut |g, x| {
                if x.is_nan() {
                    return;
                }
                let k = key(x);
                for &i in &of_group[g] {
                    let q = &mut live[i];
                    if q.matches(k) {
                        let d = q.digit(k);
                        q.counts[d] += 1;
                    }
                }
            });
            Ok(())
        })?;
        live.iter_mut().for_each(Query::settle);
    }
    let mut settled = live.into_iter();
    Ok(queries
        .iter()
        .map(|(g, _)| {
            if n[*g] == 0 {
                f64::NAN
            } else {
                settled.next().map_or(f64::NAN, |q| value(q.prefix))
            }
        })
        .collect())
}

#[cfg(test)]
mod tests {
    #![allow(clippy::disallowed_methods, clippy::expect_used, clippy::unwrap_used)]
    use super::*;
    use crate::campaign::summary::quantile;
    use proptest::prelude::*;

    #[test]
    fn keys_keep_the_order_of_total_cmp_and_read_back() {
        let xs = [
            f64::NEG_INFINITY,
            -1e300,
            -1.0,
            -f64::MIN_POSITIVE,
            -0.0,
            0.0,
            f64::MIN_POSITIVE,
            1.0,
            1e300,
            f64::INFINITY,
        ];
        for w in xs.windows(2) {
            assert!(key(w[0]) < key(w[1]), "{} {}", w[0], w[1]);
        }
        for x in xs {
            assert_eq!(value(key(x)).to_bits(), x.to_bits());
        }
    }

    /// Rows whose only use here is to carry their index to `values`.
    fn rows(n: usize) -> Vec<RunRow> {
        let r = crate::campaign::rows::tests::a_row();
        (0..n)
            .map(|i| {
                let mut r = r.clone();
                r.draw.index = i as u64;
                r
            })
            .collect()
    }

    proptest! {
        #[test]
        fn quantiles_are_those_of_sorting_every_value(
            xs in prop::collection::vec(
                prop_oneof![
                    -1e6f64..1e6,
                    Just(0.0), Just(-0.0), Just(f64::NAN),
                    Just(f64::INFINITY), Just(f64::NEG_INFINITY), Just(3.5),
                ],
                0..300,
            ),
            qs in prop::collection::vec(0.0f64..=1.0, 1..4),
        ) {
            // Two groups: each value in group (index % 2), and all in group 2.
            let rows = rows(xs.len());
            let values = |r: &RunRow, emit: &mut dyn FnMut(usize, f64)| {
                let i = r.draw.index as usize;
                emit(i % 2, xs[i]);
                emit(2, xs[i]);
            };
            let queries: Vec<(usize, f64)> =
                (0..3).flat_map(|g| qs.iter().map(move |&q| (g, q))).collect();
            let got = quantiles(&rows, 3, &queries, &values).unwrap();
            for (&(g, q), v) in queries.iter().zip(got) {
                let mine: Vec<f64> = xs
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| g == 2 || i % 2 == g)
                    .map(|(_, x)| *x)
                    .collect();
                let want = quantile(&mine, q);
                prop_assert_eq!(v.to_bits(), want.to_bits(), "group {} q {}", g, q);
            }
        }
    }
}
