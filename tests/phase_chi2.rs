//! Chi-square goodness of fit of every phase-function sampler (with the azimuth placed
//! around the incoming direction by the light module's basis), in the style of Mitsuba's
//! test: directions binned in (phi, mu) around w_in on an odd-sized grid, expected counts from
//! the pdf integrated per cell, cells expecting fewer than 5 pooled, p-value from the
//! regularised incomplete gamma function, Sidak correction over the functions tested.

mod common;

use std::f64::consts::PI;

use common::{chi_square_p, gamma_q};
use glam::DVec3;
use meshhaze::optics::directions::{
    SPHERE_PDF, cosine_pdf, direction_around, sample_cosine, sample_sphere,
};
use meshhaze::optics::phase::{Lobe, Phase};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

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

/// p-value of directions with cosines from `sample_mu` (the azimuth uniform) against the
/// density `pdf(mu)`.
fn chi_square(
    sample_mu: impl Fn(&mut StdRng) -> f64,
    pdf: impl Fn(f64) -> f64,
    w_in: DVec3,
    samples: usize,
    seed: u64,
) -> f64 {
    chi_square_directions(
        |rng| {
            let mu = sample_mu(rng);
            direction_around(w_in, mu, 2.0 * PI * rng.random::<f64>())
        },
        pdf,
        w_in,
        samples,
        seed,
    )
}

/// p-value of the directions `sample` draws against a density per steradian that depends on
/// the cosine to `w_in` alone, `pdf(mu)`, binned in (mu, phi) around `w_in`.
fn chi_square_directions(
    sample: impl Fn(&mut StdRng) -> DVec3,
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
        let w = sample(&mut rng);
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
    chi_square_p(&observed, &expected)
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

/// The direction samplers beside the phase functions against their own pdfs: cosine-weighted
/// about a tilted normal (a surface's bounce, the sky's inward rays) and uniform on the
/// sphere (a lamp without a spot, the sky's outer points); and each against the other's pdf,
/// which must fail.
#[test]
fn the_cosine_and_sphere_samplers_pass_a_chi_square_test_against_their_pdfs() {
    let n = DVec3::new(-0.2, 0.7, 0.4).normalize();
    let cosine = |mu: f64| cosine_pdf(n, direction_around(n, mu, 0.3));
    let uniform = |_: f64| SPHERE_PDF;
    let threshold = 1.0 - 0.99f64.powf(0.5);
    let p = chi_square_directions(|rng| sample_cosine(n, rng), cosine, n, 1_000_000, 7);
    assert!(p > threshold, "cosine: p = {p:.3e}");
    let p = chi_square_directions(sample_sphere, uniform, n, 1_000_000, 8);
    assert!(p > threshold, "sphere: p = {p:.3e}");
    // Negative controls.
    let p = chi_square_directions(|rng| sample_cosine(n, rng), uniform, n, 100_000, 9);
    assert!(p < 1e-6, "cosine samples against the sphere's pdf: p = {p}");
    let p = chi_square_directions(sample_sphere, cosine, n, 100_000, 10);
    assert!(p < 1e-6, "sphere samples against the cosine pdf: p = {p}");
    // The pdfs integrate to 1 over the sphere.
    let steps = 100_000;
    let total: f64 = (0..steps)
        .map(|k| {
            let mu = -1.0 + (k as f64 + 0.5) * 2.0 / steps as f64;
            2.0 * PI * cosine(mu) * 2.0 / steps as f64
        })
        .sum();
    assert!((total - 1.0).abs() < 1e-9, "{total}");
    assert!((4.0 * PI * SPHERE_PDF - 1.0).abs() < 1e-15);
}

/// A negative control for every family the renderer uses: each sampler against the pdf of a
/// slightly different function of its family must fail (p < 1e-6), so the test above would
/// notice such an error in any of them.
#[test]
fn a_slightly_wrong_sampler_of_every_family_fails_the_test() {
    let cases: [(Phase, Phase); 3] = [
        (
            Phase::lobe(Lobe::Schlick(0.8)),
            Phase::lobe(Lobe::Schlick(0.78)),
        ),
        (
            Phase::lobe(Lobe::Schlick(-0.5)),
            Phase::lobe(Lobe::Schlick(-0.47)),
        ),
        (
            Phase::schlick_mixture(0.9, 0.8, -0.4).unwrap(),
            Phase::schlick_mixture(0.86, 0.8, -0.4).unwrap(),
        ),
    ];
    for (k, (sampled, claimed)) in cases.iter().enumerate() {
        let p = chi_square(
            |rng| sampled.sample_mu(rng.random(), rng.random()),
            |mu| claimed.value(mu),
            DVec3::new(0.2, 0.9, -0.3).normalize(),
            1_000_000,
            40 + k as u64,
        );
        assert!(p < 1e-6, "{sampled:?} against {claimed:?}: p = {p}");
    }
}

/// A delta lobe (|g| or |k| at 1 - 1e-6 or beyond) passes light straight on (or back):
/// every sample is exactly mu = 1 (or -1), in a mixture with the other lobe's share; a lobe
/// just short of the limit is not a delta (its samples spread).
#[test]
fn delta_lobes_sample_straight_on_or_back_and_nearly_deltas_do_not() {
    let mut rng = StdRng::seed_from_u64(12);
    for (lobe, mu) in [
        (Lobe::HenyeyGreenstein(1.0), 1.0),
        (Lobe::Schlick(-1.0), -1.0),
        (Lobe::Schlick(0.999_999_5), 1.0),
    ] {
        assert!(
            (0..10_000).all(|_| lobe.sample_mu(rng.random()) == mu),
            "{lobe:?}"
        );
    }
    let near = Lobe::Schlick(0.999);
    assert!(
        (0..1_000).any(|_| near.sample_mu(rng.random()) < 0.999),
        "{near:?}"
    );
    // A mixture of a forward delta (share 0.3) and isotropic: 30 % of samples at mu = 1.
    let mixture = Phase::schlick_mixture(0.3, 1.0, 0.0).unwrap();
    let n = 200_000;
    let straight = (0..n)
        .filter(|_| mixture.sample_mu(rng.random(), rng.random()) == 1.0)
        .count() as f64
        / n as f64;
    assert!((straight - 0.3).abs() < 0.005, "{straight}");
}
