//! Exact sums of floating-point numbers, whose result does not depend on the order of the
//! terms: each term x is rounded once to a multiple of a power of two q (the quantum),
//! n = round(x / q), and the integers are added exactly in i128; the sum is then rounded
//! once to f64, sum n q. Pass 1 adds its chunks' deposits so, which is what lets any split
//! of the chunks (threads, `--part K/N`, MPI ranks) give the same bits as one run.
//!
//! The quantum is q = 2^(e - 80) for a scale s = 2^e m (1 <= m < 2): x / q is exact (a
//! change of exponent), a term loses at most q / 2 (at most 2^-81 s), and a sum holds up to
//! 2^127 q (2^47 2^e, at least 2^46 s: 7 x 10^13 photons of weight s) before it saturates.

/// Fractional bits kept below a scale's leading bit.
const FRACTION_BITS: i32 = 80;

/// The quantum q = 2^exponent of a set of exact sums.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Quantum {
    pub exponent: i32,
}

impl Quantum {
    /// The quantum for terms of the order of `scale` (positive and finite; any other scale
    /// takes 1).
    pub fn for_scale(scale: f64) -> Quantum {
        let leading = if scale.is_finite() && scale > 0.0 {
            scale.log2().floor() as i32
        } else {
            0
        };
        // Within f64's normal range, so that x / q and n q stay exact scalings.
        Quantum {
            exponent: (leading - FRACTION_BITS).clamp(-900, 900),
        }
    }

    /// round(x / q), saturating (0 for NaN).
    pub fn fixed(self, x: f64) -> i128 {
        scale_by_power_of_two(x, -self.exponent).round() as i128
    }

    /// n q, rounded to f64.
    pub fn value(self, n: i128) -> f64 {
        scale_by_power_of_two(n as f64, self.exponent)
    }
}

/// x 2^k, exact unless it overflows or underflows (k within +-1800).
fn scale_by_power_of_two(x: f64, k: i32) -> f64 {
    let half = k / 2;
    x * f64::powi(2.0, half) * f64::powi(2.0, k - half)
}

/// Exact sums of a number of entries, in one quantum.
#[derive(Debug, Clone, PartialEq)]
pub struct ExactSums {
    pub quantum: Quantum,
    pub sums: Vec<i128>,
}

impl ExactSums {
    pub fn new(quantum: Quantum, entries: usize) -> ExactSums {
        ExactSums {
            quantum,
            sums: vec![0; entries],
        }
    }

    /// Adds x to entry i.
    pub fn add(&mut self, i: usize, x: f64) {
        self.sums[i] = self.sums[i].saturating_add(self.quantum.fixed(x));
    }

    /// Adds another set of sums of the same quantum and size, entry by entry.
    pub fn absorb(&mut self, other: &ExactSums) {
        debug_assert_eq!(self.quantum, other.quantum, "sums of one quantum");
        debug_assert_eq!(self.sums.len(), other.sums.len(), "sums of one size");
        for (a, b) in self.sums.iter_mut().zip(&other.sums) {
            *a = a.saturating_add(*b);
        }
    }

    /// The sums, rounded to f64.
    pub fn values(&self) -> Vec<f64> {
        self.sums.iter().map(|&n| self.quantum.value(n)).collect()
    }

    /// Entry i, rounded to f64.
    pub fn value(&self, i: usize) -> f64 {
        self.quantum.value(self.sums[i])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn a_sum_is_the_same_in_any_order_and_any_grouping() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(7);
        let terms: Vec<f64> = (0..10_000)
            .map(|_| rng.random::<f64>().powi(8) * 3.7)
            .collect();
        let quantum = Quantum::for_scale(3.7);
        let mut forward = ExactSums::new(quantum, 1);
        terms.iter().for_each(|&x| forward.add(0, x));
        let mut backward = ExactSums::new(quantum, 1);
        terms.iter().rev().for_each(|&x| backward.add(0, x));
        // Three groups summed apart, then together.
        let mut grouped = ExactSums::new(quantum, 1);
        for group in terms.chunks(3_333) {
            let mut part = ExactSums::new(quantum, 1);
            group.iter().for_each(|&x| part.add(0, x));
            grouped.absorb(&part);
        }
        assert_eq!(forward, backward);
        assert_eq!(forward, grouped);
        // Plain f64 sums of the same terms differ by order (which is why these exist).
        let plain_forward: f64 = terms.iter().sum();
        let plain_backward: f64 = terms.iter().rev().sum();
        assert_ne!(plain_forward, plain_backward);
        // And the exact sum is within a few ulps of either.
        let exact = forward.value(0);
        assert!(
            (exact - plain_forward).abs() <= 1e-12 * exact,
            "{exact} {plain_forward}"
        );
    }

    #[test]
    fn terms_are_rounded_once_to_the_quantum() {
        let quantum = Quantum::for_scale(1.0);
        assert_eq!(quantum.exponent, -80);
        // A term of the scale's order is exact; one below q / 2 vanishes.
        assert_eq!(quantum.value(quantum.fixed(0.8125)), 0.8125);
        assert_eq!(quantum.fixed(2f64.powi(-82)), 0);
        assert_eq!(quantum.fixed(3.0 * 2f64.powi(-81)), 2);
        assert_eq!(quantum.fixed(f64::NAN), 0);
        assert_eq!(quantum.fixed(f64::INFINITY), i128::MAX);
        // Scales far from 1 keep their relative precision.
        for scale in [1e-250, 3e-9, 2.5e7, 1e250] {
            let q = Quantum::for_scale(scale);
            let x = 0.3 * scale;
            let back = q.value(q.fixed(x));
            assert!(
                (back - x).abs() <= 2f64.powi(-76) * x,
                "{scale}: {x} vs {back}"
            );
        }
        assert_eq!(Quantum::for_scale(0.0).exponent, -80);
        assert_eq!(Quantum::for_scale(f64::NAN).exponent, -80);
    }

    #[test]
    fn sums_saturate_rather_than_wrap() {
        let mut sums = ExactSums::new(Quantum { exponent: 0 }, 1);
        sums.sums[0] = i128::MAX - 1;
        sums.add(0, 5.0);
        assert_eq!(sums.sums[0], i128::MAX);
    }
}
