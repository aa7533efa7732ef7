//! Sums of per-particle terms into cell fields that do not depend on the order of the terms: the
//! void fraction's solid volume and the momentum exchange (SPEC §4), on any number of threads and
//! split over any number of processes.
//!
//! Floating-point addition is not associative, so a cell's `Σ_p x_p` depends on the order of its
//! terms. Here each term is rounded once to a binary fixed point, `x ≈ n 2^{−E}` with `n` an
//! integer, and the integers are added exactly. The exponent `E` is the same for every term of a
//! field: it is chosen from the number of terms `N` and the largest magnitude `X` among them, both
//! exact (a count and a maximum do not depend on the order), so that `N X 2^E < 2^83`. The sum is
//! then exact, and each term is off by at most `2^{−E} ≤ 2^{−82} N X`: about `1e-20` of the largest
//! term for a bed of 30 000 particles, and `2e-17` for `1e8`, below the `1.1e-16` of a double's own
//! rounding.
//!
//! An integer `n` is held as two limbs, `n = h 2^32 + l` with `0 ≤ l ≤ 2^32`, each summed in an
//! `i64`: `|Σ h| < 2^52` and `Σ l ≤ N 2^32` cannot overflow for fewer than `2^31` terms, and
//! processes add their limbs with the message-passing library's own integer sum
//! ([`ProcessGroup::sum_each`]), which is exact too.

use crate::process_group::ProcessGroup;
use rayon::prelude::*;

/// The binary fixed point `2^{−E}` of one field's terms.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FixedPoint {
    /// `2^E`.
    scale: f64,
    /// `2^{−E}`.
    unit: f64,
    /// Whether a term was not finite: every sum is then NaN, for the guards to report.
    poisoned: bool,
}

/// `2^e` for `−1022 ≤ e ≤ 1023`.
fn power_of_two(e: i32) -> f64 {
    f64::from_bits(((e + 1023) as u64) << 52)
}

/// Largest exponent of [`FixedPoint::scale`]: its inverse stays a normal number.
const LARGEST_EXPONENT: i32 = 1000;

/// Bits of the sum's magnitude: `N X 2^E < 2^SUM_BITS`.
const SUM_BITS: i32 = 83;

impl FixedPoint {
    /// The fixed point for `count` terms, none larger in magnitude than `largest` (infinite when
    /// a term is not finite): `E = 83 − e` with `N X < 2^e`, at most 1000 (and at least −1006,
    /// for the largest double and `2^64` terms).
    pub fn for_terms(count: u64, largest: f64) -> Self {
        if !largest.is_finite() {
            // The terms are added as zeros (a NaN limb converts to 0), so no limb overflows.
            return Self {
                scale: 0.0,
                unit: 1.0,
                poisoned: true,
            };
        }
        // `N X < 2^e` with `X < 2^(e_X)` (one more than the binary exponent of a normal `X`) and
        // `N < 2^(e_N)`, in integers, so that no product of huge values overflows.
        let e_largest = ((largest.to_bits() >> 52) & 0x7ff) as i32 - 1022;
        let e_count = (u64::BITS - count.leading_zeros()) as i32;
        let exponent = (SUM_BITS - e_largest - e_count).min(LARGEST_EXPONENT);
        Self {
            scale: power_of_two(exponent),
            unit: power_of_two(-exponent),
            poisoned: false,
        }
    }

    /// The limbs `(h, l)` of `x` rounded to this fixed point: `x 2^E ≈ h 2^32 + l`, with `h` the
    /// integer part of `x 2^{E−32}` and `|l| < 2^32`, each truncated towards zero by one
    /// conversion instruction (`|x 2^{E−32}| < 2^51`, which the bound keeps, fits an `i64`).
    /// `x 2^E − h 2^32` is exact (the low bits of `x 2^E`), so the only rounding is `l`'s, by
    /// less than one unit.
    #[inline]
    fn limbs(self, x: f64) -> (i64, i64) {
        const LIMB: f64 = 4_294_967_296.0;
        let scaled = x * self.scale;
        let high = (scaled * (1.0 / LIMB)) as i64;
        let low = scaled - high as f64 * LIMB;
        (high, low as i64)
    }

    /// The double nearest the sum with limbs `(h, l)`.
    #[inline]
    fn value(self, high: i64, low: i64) -> f64 {
        if self.poisoned {
            return f64::NAN;
        }
        // Carry the low limb's excess into the high one (a floor division by 2^32): then
        // `0 ≤ l < 2^32` and `|h| < 2^52`, so both convert exactly and their sum is rounded once.
        let (high, low) = (high + (low >> 32), low & 0xffff_ffff);
        (high as f64 * 4_294_967_296.0 + low as f64) * self.unit
    }
}

/// The largest magnitude among `values`, infinite when one is not finite (for
/// [`FixedPoint::for_terms`]).
#[inline]
pub fn largest_magnitude(values: impl IntoIterator<Item = f64>) -> f64 {
    values
        .into_iter()
        .map(|x| if x.is_finite() { x.abs() } else { f64::INFINITY })
        .fold(0.0, f64::max)
}

/// The fixed point of a field whose terms are spread over several processes: from every
/// process's `count` and `largest` (exact collectives), or this process's alone.
pub fn shared_fixed_point(count: u64, largest: f64, group: Option<&dyn ProcessGroup>) -> FixedPoint {
    match group {
        Some(g) => FixedPoint::for_terms(g.sum(count), g.max(largest)),
        None => FixedPoint::for_terms(count, largest),
    }
}

/// `K` fields over the cells of a grid, summed exactly: each component `k` on its own
/// [`FixedPoint`].
#[derive(Clone, Debug)]
pub struct ExactCells<const K: usize> {
    points: [FixedPoint; K],
    /// Limbs by cell, then component: `h` and `l` of each.
    limbs: Vec<[(i64, i64); K]>,
}

impl<const K: usize> ExactCells<K> {
    /// Zero sums over `cells` cells, component `k` on `points[k]`.
    pub fn new(cells: usize, points: [FixedPoint; K]) -> Self {
        Self {
            points,
            limbs: vec![[(0, 0); K]; cells],
        }
    }

    /// Add the term `values` to cell `cell`.
    #[inline]
    pub fn add(&mut self, cell: usize, values: [f64; K]) {
        let limbs = &mut self.limbs[cell];
        for k in 0..K {
            let (h, l) = self.points[k].limbs(values[k]);
            limbs[k].0 += h;
            limbs[k].1 += l;
        }
    }

    /// The sums of the terms `add` makes of every item of `items`, on every thread: each thread
    /// sums a run of at least `fewest` items, and their sums are merged (exact, so the same bits
    /// for any number of threads). Below `fewest` items a thread's run would not pay for zeroing
    /// and merging its grid of sums.
    pub fn of_items<T: Sync>(
        cells: usize,
        points: [FixedPoint; K],
        items: &[T],
        fewest: usize,
        add: impl Fn(&mut Self, &T) + Sync,
    ) -> Self {
        let per_thread = items.len().div_ceil(rayon::current_num_threads()).max(fewest.max(1));
        items
            .par_chunks(per_thread)
            .map(|run| {
                let mut sums = Self::new(cells, points);
                for item in run {
                    add(&mut sums, item);
                }
                sums
            })
            .reduce_with(|mut a, b| {
                a.merge(&b);
                a
            })
            .unwrap_or_else(|| Self::new(cells, points))
    }

    /// Add the sums of `other` (the same cells and fixed points), for example a thread's.
    pub fn merge(&mut self, other: &Self) {
        for (mine, theirs) in self.limbs.iter_mut().zip(&other.limbs) {
            for k in 0..K {
                mine[k].0 += theirs[k].0;
                mine[k].1 += theirs[k].1;
            }
        }
    }

    /// Add every process's sums to this one's, so that every process holds the sums over all the
    /// terms (exact, in any order); nothing without a group.
    pub fn gather(&mut self, group: Option<&dyn ProcessGroup>) {
        let Some(group) = group else {
            return;
        };
        let flat: Vec<i64> = self.limbs.iter().flat_map(|cell| cell.iter().flat_map(|&(h, l)| [h, l])).collect();
        let total = group.sum_each(&flat);
        for (cell, sums) in self.limbs.iter_mut().zip(total.chunks_exact(2 * K)) {
            for k in 0..K {
                cell[k] = (sums[2 * k], sums[2 * k + 1]);
            }
        }
    }

    /// The sum of component `k` in cell `cell`.
    #[inline]
    pub fn value(&self, cell: usize, k: usize) -> f64 {
        let (h, l) = self.limbs[cell][k];
        self.points[k].value(h, l)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A reproducible spread of terms over 7 cells, of both signs and over 12 decades.
    fn terms(n: usize) -> Vec<(usize, f64)> {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        (0..n)
            .map(|_| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                let unit = (state >> 11) as f64 / (1u64 << 53) as f64;
                let sign = if state & 1 == 0 { 1.0 } else { -1.0 };
                ((state % 7) as usize, sign * 10f64.powf(12.0 * unit - 6.0))
            })
            .collect()
    }

    fn summed(terms: &[(usize, f64)], point: FixedPoint) -> ExactCells<1> {
        let mut cells = ExactCells::new(7, [point]);
        for &(c, x) in terms {
            cells.add(c, [x]);
        }
        cells
    }

    /// The defining property: the same bits in any order of the terms, and when the terms are
    /// split between two holders whose sums are merged (two threads, or two processes).
    #[test]
    fn the_sum_does_not_depend_on_the_order_or_the_split() {
        let t = terms(5000);
        let point = FixedPoint::for_terms(t.len() as u64, largest_magnitude(t.iter().map(|&(_, x)| x)));
        let forward = summed(&t, point);
        let mut reversed_terms = t.clone();
        reversed_terms.reverse();
        let reversed = summed(&reversed_terms, point);
        let mut split = summed(&t[..1234], point);
        split.merge(&summed(&t[1234..], point));
        for c in 0..7 {
            let bits = forward.value(c, 0).to_bits();
            assert_eq!(bits, reversed.value(c, 0).to_bits(), "cell {c}");
            assert_eq!(bits, split.value(c, 0).to_bits(), "cell {c}");
        }
    }

    /// Against an exact reference: each term rounds to the fixed point by less than one unit
    /// (`l`, exact before it, is truncated to an integer), so a cell of `m` terms is within `m`
    /// units of the exact sum, plus the last rounding to a double (half an ulp of the result).
    #[test]
    fn each_cell_is_the_exact_sum_within_the_stated_rounding() {
        let t = terms(5000);
        let point = FixedPoint::for_terms(t.len() as u64, largest_magnitude(t.iter().map(|&(_, x)| x)));
        let cells = summed(&t, point);
        for c in 0..7 {
            let members: Vec<f64> = t.iter().filter(|&&(cell, _)| cell == c).map(|&(_, x)| x).collect();
            let exact = exact_sum(&members);
            let allowed = members.len() as f64 * point.unit + exact.abs() * f64::EPSILON;
            let got = cells.value(c, 0);
            assert!((got - exact).abs() <= allowed, "cell {c}: {got} against {exact}, allowed {allowed}");
        }
    }

    /// The exact sum of doubles, rounded once: the terms lie between 1e-6 and 1e6 in magnitude,
    /// so each is an integer multiple of 2^−80 below 2^100, and 5 000 of them sum exactly in an
    /// `i128` at that fixed point; the one rounding is the conversion of the total to a double.
    fn exact_sum(values: &[f64]) -> f64 {
        let fine = 2f64.powi(80);
        let total: i128 = values
            .iter()
            .map(|&x| {
                let scaled = x * fine;
                assert_eq!(scaled.fract(), 0.0, "{x} is a multiple of 2^-80");
                scaled as i128
            })
            .sum();
        total as f64 / fine
    }

    /// A term that is not finite makes every sum NaN, so the stability guards see the fault.
    #[test]
    fn a_term_that_is_not_finite_poisons_the_sums() {
        let largest = largest_magnitude([1.0, f64::NAN, 3.0]);
        assert_eq!(largest, f64::INFINITY);
        let point = FixedPoint::for_terms(3, largest);
        let mut cells = ExactCells::new(2, [point]);
        for x in [1.0, f64::NAN, 1e300, f64::INFINITY, -1e300] {
            cells.add(0, [x]);
        }
        assert!(cells.value(0, 0).is_nan() && cells.value(1, 0).is_nan());
    }

    /// Terms of one value add up to their exact sum: 10 000 terms of 0.1 give the double nearest
    /// 10 000 times 0.1's double (1000), where a running double sum drifts by about 1.6e-10.
    #[test]
    fn many_equal_terms_sum_exactly() {
        let n = 10_000;
        let point = FixedPoint::for_terms(n, 0.1);
        let mut cells = ExactCells::new(1, [point]);
        for _ in 0..n {
            cells.add(0, [0.1]);
        }
        assert_eq!(cells.value(0, 0), 1000.0);
        let exact = 1000.0;
        let running: f64 = (0..n).map(|_| 0.1).sum();
        assert!((running - exact).abs() > 1e-11, "the running sum's drift this test is about");
    }

    /// Terms near the largest double, too many for their product with the count to be a double,
    /// still sum without overflowing the limbs: 20 000 terms of 1e300 give 2e304.
    #[test]
    fn huge_terms_do_not_overflow() {
        let n = 20_000;
        let point = FixedPoint::for_terms(n, 1e300);
        let mut cells = ExactCells::new(1, [point]);
        for _ in 0..n {
            cells.add(0, [1e300]);
        }
        assert!((cells.value(0, 0) / 2e304 - 1.0).abs() < 1e-15, "{}", cells.value(0, 0));
    }

    /// Zero terms and no terms give zero.
    #[test]
    fn no_terms_give_zero() {
        let point = FixedPoint::for_terms(0, 0.0);
        let cells = ExactCells::new(3, [point, point]);
        assert_eq!(cells.value(2, 1), 0.0);
    }
}
