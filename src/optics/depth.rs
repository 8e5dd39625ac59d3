//! What an optical depth tau does to the light that crosses it (DESIGN.md §1): the
//! interception probability
//!   Pi(tau) = 1 - exp(-tau),
//! and the median depth, before which half of Pi lies,
//!   tau_m = -ln(1 - Pi / 2) = tau / 2 - ln cosh(tau / 2),
//! both without cancellation for thin pieces (Pi = tau, tau_m = tau / 2 to first order).
//!
//! Pass 2 needs both for nearly every piece of every camera ray, and nearly all of those
//! pieces are thin (on `dipole_L`, 94 % of them below tau = 0.01 and all but 1 in 30,000 below
//! 0.05). Below [`THIN`] they are therefore their Taylor polynomials, which cost a few
//! multiplications where libm's `expm1` and `log1p` cost a call each; from [`THIN`] on they
//! are those calls. The polynomials are cut where the first term left out is below 2^-57 of
//! the sum, so they agree with libm to within 1 ulp (unit test).

/// The depth below which [`interception`] and [`median_depth`] use their polynomials.
pub const THIN: f64 = 1.0 / 16.0;

/// Pi(tau) = 1 - exp(-tau) for tau >= 0, exact to rounding: below [`THIN`] the Taylor
/// polynomial sum_{k=1..9} (-1)^(k+1) tau^k / k! by Horner's rule (the first term left out,
/// tau^10 / 10!, is below 4.2e-18 of the sum there), above it -expm1(-tau).
#[inline]
pub fn interception(tau: f64) -> f64 {
    debug_assert!(tau >= 0.0 || tau.is_nan(), "a negative optical depth {tau}");
    if tau < THIN {
        // Horner's rule, innermost term first: c_k = (-1)^(k+1) / k!.
        const C: [f64; 9] = [
            1.0,
            -1.0 / 2.0,
            1.0 / 6.0,
            -1.0 / 24.0,
            1.0 / 120.0,
            -1.0 / 720.0,
            1.0 / 5040.0,
            -1.0 / 40320.0,
            1.0 / 362_880.0,
        ];
        let mut sum = C[8];
        for c in C[..8].iter().rev() {
            sum = c + tau * sum;
        }
        tau * sum
    } else {
        -(-tau).exp_m1()
    }
}

/// The median depth tau_m of a piece of depth tau >= 0, whose interception probability is
/// `pi` = [`interception`]`(tau)`: 1 - exp(-tau_m) = pi / 2. Below [`THIN`], with x = tau / 2,
///   tau_m = x - ln cosh x = x - x^2/2 + x^4/12 - x^6/45 + 17 x^8/2520 - 31 x^10/14175
/// (the first term left out, 691 x^12 / 935550, is below 3e-20 of the sum there); above it
/// -ln(1 - pi / 2) by log1p.
#[inline]
pub fn median_depth(tau: f64, pi: f64) -> f64 {
    debug_assert!(tau >= 0.0 || tau.is_nan(), "a negative optical depth {tau}");
    if tau < THIN {
        let x = 0.5 * tau;
        let y = x * x;
        let even =
            y * y * (1.0 / 12.0 - y * (1.0 / 45.0 - y * (17.0 / 2520.0 - y * (31.0 / 14175.0))));
        x - 0.5 * y + even
    } else {
        -(-0.5 * pi).ln_1p()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Depths from 1e-300 to well past THIN, densest about THIN, where the two ways meet.
    fn depths() -> impl Iterator<Item = f64> {
        let geometric =
            std::iter::successors(Some(1e-300), |t| Some(t * 1.05)).take_while(|&t| t < 2.0);
        let about_thin = (-2000..=2000).map(|i| THIN * (1.0 + f64::from(i) * 1e-4));
        geometric.chain(about_thin)
    }

    /// |a - b| in units of the spacing of doubles at b (normal, non-zero): 2^e EPSILON for
    /// 2^e <= |b| < 2^(e+1).
    fn ulps(a: f64, b: f64) -> f64 {
        let binade = f64::from_bits(b.abs().to_bits() & 0x7ff0_0000_0000_0000);
        (a - b).abs() / (binade * f64::EPSILON)
    }

    /// Both polynomials agree with libm to within its rounding, from 1e-300 to THIN and on
    /// both sides of it: here at most 1 ulp apart, where 1.5 is allowed. A wrong coefficient
    /// fails this, and so does either polynomial without its last term (Pi then 6 ulps off
    /// at THIN, the median depth 2).
    #[test]
    fn the_thin_polynomials_agree_with_libm() {
        let (mut worst_pi, mut worst_median) = (0.0_f64, 0.0_f64);
        let mut thin = 0;
        for tau in depths() {
            let libm_pi = -(-tau).exp_m1();
            let pi = interception(tau);
            let libm_median = -(-0.5 * libm_pi).ln_1p();
            let median = median_depth(tau, pi);
            worst_pi = worst_pi.max(ulps(pi, libm_pi));
            worst_median = worst_median.max(ulps(median, libm_median));
            thin += usize::from(tau < THIN);
        }
        assert!(thin > 15_000, "{thin} depths below THIN");
        assert!(worst_pi <= 1.5, "Pi off libm by {worst_pi} ulps");
        assert!(
            worst_median <= 1.5,
            "the median depth off libm by {worst_median} ulps"
        );
    }

    /// Half the interception probability lies before the median depth,
    /// 1 - exp(-tau_m) = Pi / 2, to a few ulps; tau_m is in (0, tau), tau / 2 for thin pieces;
    /// an opaque piece intercepts everything, its median at ln 2.
    #[test]
    fn half_the_interception_lies_before_the_median_depth() {
        for tau in depths() {
            let pi = interception(tau);
            let median = median_depth(tau, pi);
            let half = interception(median);
            assert!(ulps(half, 0.5 * pi) <= 4.0, "{tau}: {half} vs {}", 0.5 * pi);
            assert!(median > 0.0 && median < tau, "{tau}: median {median}");
            if tau < 1e-8 {
                assert!((median / tau - 0.5).abs() < 1e-8, "{tau}: {}", median / tau);
            }
            if tau < 1e-17 {
                assert_eq!(pi, tau, "{tau}");
            }
        }
        let opaque = interception(f64::INFINITY);
        assert_eq!(opaque, 1.0);
        assert!((median_depth(f64::INFINITY, opaque) - std::f64::consts::LN_2).abs() < 1e-15);
    }
}
