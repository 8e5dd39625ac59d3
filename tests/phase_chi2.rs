//! Chi-square goodness of fit of every phase-function sampler (with the azimuth placed
//! around the incoming direction by the light module's basis), in the style of Mitsuba's
//! test: directions binned in (phi, mu) around w_in on an odd-sized grid, expected counts from
//! the pdf integrated per cell, cells expecting fewer than 5 pooled, p-value from the
//! regularised incomplete gamma function, Sidak correction over the functions tested.

use std::f64::consts::PI;

use glam::DVec3;
use meshhaze::light::direction_around;
use meshhaze::optics::phase::{Lobe, Phase};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// ln Gamma(x) for x > 0 (Lanczos, g = 7, 9 terms; ~1e-15 relative).
fn ln_gamma(x: f64) -> f64 {
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        return (PI / (PI * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + 7.5;
    for (i, &c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    0.5 * (2.0 * PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// The regularised upper incomplete gamma function Q(a, x) (series for x < a + 1, continued
/// fraction otherwise; Numerical Recipes' gammq).
fn gamma_q(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 1.0;
    }
    let prefactor = (-x + a * x.ln() - ln_gamma(a)).exp();
    if x < a + 1.0 {
        let (mut sum, mut term, mut n) = (1.0 / a, 1.0 / a, a);
        for _ in 0..10_000 {
            n += 1.0;
            term *= x / n;
            sum += term;
            if term.abs() < sum.abs() * 1e-15 {
                break;
            }
        }
        1.0 - sum * prefactor
    } else {
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..10_000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            d = if d.abs() < tiny { tiny } else { d };
            c = b + an / c;
            c = if c.abs() < tiny { tiny } else { c };
            d = 1.0 / d;
            let delta = d * c;
            h *= delta;
            if (delta - 1.0).abs() < 1e-15 {
                break;
            }
        }
        prefactor * h
    }
}

const N_PHI: usize = 11;
const N_MU: usize = 31;

/// p-value of the sampler of `phase` around w_in, from `samples` directions.
fn chi_square_p_value(phase: &Phase, w_in: DVec3, samples: usize, seed: u64) -> f64 {
    chi_square(
        |rng| phase.sample_mu(rng.random(), rng.random()),
        |mu| phase.value(mu),
        w_in,
        samples,
        seed,
    )
}

/// p-value of directions with cosines from `sample_mu` against the density `pdf(mu)`.
fn chi_square(
    sample_mu: impl Fn(&mut StdRng) -> f64,
    pdf: impl Fn(f64) -> f64,
    w_in: DVec3,
    samples: usize,
    seed: u64,
) -> f64 {
    // An azimuth frame around w_in built independently of the sampler's basis.
    let reference = if w_in.x.abs() < 0.9 {
        DVec3::X
    } else {
        DVec3::Y
    };
    let e1 = (reference - w_in * reference.dot(w_in)).normalize();
    let e2 = w_in.cross(e1);
    let mut observed = vec![0f64; N_PHI * N_MU];
    let mut rng = StdRng::seed_from_u64(seed);
    for _ in 0..samples {
        let mu = sample_mu(&mut rng);
        let w = direction_around(w_in, mu, 2.0 * PI * rng.random::<f64>());
        let m = w.dot(w_in).clamp(-1.0, 1.0);
        let phi = w.dot(e2).atan2(w.dot(e1)).rem_euclid(2.0 * PI);
        let i = (((m + 1.0) / 2.0 * N_MU as f64) as usize).min(N_MU - 1);
        let j = ((phi / (2.0 * PI) * N_PHI as f64) as usize).min(N_PHI - 1);
        observed[i * N_PHI + j] += 1.0;
    }
    // Expected: samples * (2 pi / N_PHI) * int over the mu cell of p dmu (Simpson, 2000 steps).
    let mut expected = vec![0f64; N_PHI * N_MU];
    for i in 0..N_MU {
        let (a, b) = (
            -1.0 + 2.0 * i as f64 / N_MU as f64,
            -1.0 + 2.0 * (i + 1) as f64 / N_MU as f64,
        );
        let n = 2000;
        let h = (b - a) / n as f64;
        let integral: f64 = (0..=n)
            .map(|k| {
                let w = if k == 0 || k == n {
                    1.0
                } else if k % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                w * pdf(a + k as f64 * h)
            })
            .sum::<f64>()
            * h
            / 3.0;
        for j in 0..N_PHI {
            expected[i * N_PHI + j] = samples as f64 * (2.0 * PI / N_PHI as f64) * integral;
        }
    }
    // Pool the cells expecting fewer than 5.
    let (mut chi2, mut dof) = (0.0, 0usize);
    let (mut pooled_obs, mut pooled_exp) = (0.0, 0.0);
    for (o, e) in observed.iter().zip(&expected) {
        if *e < 5.0 {
            pooled_obs += o;
            pooled_exp += e;
        } else {
            chi2 += (o - e) * (o - e) / e;
            dof += 1;
        }
    }
    if pooled_exp >= 5.0 {
        chi2 += (pooled_obs - pooled_exp).powi(2) / pooled_exp;
        dof += 1;
    } else if pooled_obs > 0.0 && pooled_exp == 0.0 {
        return 0.0; // samples where the pdf is zero
    }
    let p = gamma_q((dof - 1) as f64 / 2.0, chi2 / 2.0);
    if p < 1e-6 {
        eprintln!("chi2 {chi2:.1}, dof {dof}\nobserved {observed:?}\nexpected {expected:?}");
    }
    p
}

#[test]
fn the_incomplete_gamma_function_matches_known_values() {
    // Q(1, x) = exp(-x); Q(0.5, x) = erfc(sqrt(x)); chi-square with 2 dof at 5.991: 0.05.
    assert!((gamma_q(1.0, 2.0) - (-2f64).exp()).abs() < 1e-12);
    assert!((gamma_q(0.5, 1.0) - 0.157_299_207_050_285_1).abs() < 1e-12);
    assert!((gamma_q(1.0, 5.991_464_547_107_979 / 2.0) - 0.05).abs() < 1e-12);
    // Values from scipy.special.gammaincc.
    for (a, x, q) in [
        (10.0, 25.0, 0.000_221_476_638_248_783_5),
        (3.5, 2.0, 0.779_777_408_475_716),
        (40.0, 30.0, 0.953_746_962_354_157_9),
    ] {
        assert!(
            (gamma_q(a, x) - q).abs() < 1e-12 * q.max(1e-3),
            "Q({a}, {x}) = {} vs {q}",
            gamma_q(a, x)
        );
    }
}

#[test]
fn every_phase_sampler_passes_a_chi_square_test() {
    let phases = [
        Phase::lobe(Lobe::Isotropic),
        Phase::lobe(Lobe::HenyeyGreenstein(0.6)),
        Phase::lobe(Lobe::HenyeyGreenstein(-0.3)),
        Phase::lobe(Lobe::Schlick(0.8)),
        Phase::lobe(Lobe::Schlick(-0.5)),
        Phase::haze(),
        Phase::rayleigh_like(),
    ];
    let alpha: f64 = 0.01;
    let threshold = 1.0 - (1.0 - alpha).powf(1.0 / phases.len() as f64);
    let w_in = DVec3::new(0.3, -0.5, 0.81).normalize();
    for (k, phase) in phases.iter().enumerate() {
        let p = chi_square_p_value(phase, w_in, 1_000_000, 100 + k as u64);
        assert!(
            p > threshold,
            "{phase:?}: p = {p:.3e} below {threshold:.3e}"
        );
    }
}

#[test]
fn a_slightly_wrong_sampler_fails_the_test() {
    // Sampling HG(0.6) against the pdf of HG(0.58): the test must notice.
    let sampled = Lobe::HenyeyGreenstein(0.6);
    let claimed = Lobe::HenyeyGreenstein(0.58);
    let p = chi_square(
        |rng| sampled.sample_mu(rng.random()),
        |mu| claimed.value(mu),
        DVec3::Z,
        1_000_000,
        3,
    );
    assert!(p < 1e-6, "p = {p}");
}
