//! Chi-square goodness of fit of the free-flight samplers through a tet mesh: collisions
//! sampled by walking ([`sample_collision`], the flights after a scattering) and forced
//! into a recorded flight ([`collide_in`], the first flights of pass 1 and of the path
//! tracer), binned along the ray, against the exact probabilities of a linear field under a
//! windowed transfer. The exact optical depth is computed here in closed form from the
//! field's formula, not by the walk; an escape is a bin of its own; cells expecting fewer
//! than 5 are pooled; the p-value comes from the regularised incomplete gamma function,
//! with a Sidak correction over the cases. A sampler 5 % off in its depth fails.

mod common;

use common::{Linear, chi_square_p};
use glam::DVec3;
use meshhaze::accel::{MeshIndex, Ray};
use meshhaze::field::{Outside, Scale, Transfer};
use meshhaze::optics::medium::{Medium, TetMedium};
use meshhaze::pass::flight::{collide_in, forced_depth, sample_collision};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// Equal stretches of the ray's passage through the cube the collisions are binned in.
const BINS: usize = 24;

/// Collisions sampled per case.
const SAMPLES: usize = 100_000;

/// The field's transfer window.
const WINDOW: (f64, f64) = (1.0, 3.0);

/// The field: v = a . (x - c) + 2 over the unit cube, from 0.5 to 3.5, around the window
/// [1, 3].
fn field() -> Linear {
    Linear {
        a: DVec3::new(1.5, -1.0, 0.5),
        b: 2.0,
        origin: DVec3::splat(0.5),
    }
}

/// The parameters [t0, t1] where the ray is in the unit cube ahead of its origin (slabs).
fn passage(ray: &Ray) -> Option<(f64, f64)> {
    let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
    for axis in 0..3 {
        let (o, d) = (ray.origin[axis], ray.direction[axis]);
        if d == 0.0 {
            if !(0.0..=1.0).contains(&o) {
                return None;
            }
            continue;
        }
        let (a, b) = ((0.0 - o) / d, (1.0 - o) / d);
        t0 = t0.max(a.min(b));
        t1 = t1.min(a.max(b));
    }
    (t0 < t1).then_some((t0, t1))
}

/// The exact optical depth of [ta, tb] (inside the cube): sigma_t |d| int rho(v(t)) dt,
/// with v(t) = v(o) + (a . d) t and rho 0 below the window, (v - lo) / (hi - lo) in it, and
/// 1 (clamp) or 0 (cut) above it. The stretch is split where v crosses lo and hi; rho is
/// linear on each part, whose integral is its length times its mean.
fn exact_depth(linear: &Linear, clamp: bool, sigma_t: f64, ray: &Ray, ta: f64, tb: f64) -> f64 {
    let (lo, hi) = WINDOW;
    let v0 = linear.value(ray.origin);
    let slope = linear.a.dot(ray.direction);
    let v = |t: f64| v0 + slope * t;
    let mut cuts = vec![ta, tb];
    if slope != 0.0 {
        cuts.extend(
            [(lo - v0) / slope, (hi - v0) / slope]
                .into_iter()
                .filter(|&t| t > ta && t < tb),
        );
    }
    cuts.sort_by(f64::total_cmp);
    let rho = |value: f64| {
        if value < lo {
            0.0
        } else if value > hi {
            if clamp { 1.0 } else { 0.0 }
        } else {
            (value - lo) / (hi - lo)
        }
    };
    // Within the window rho is (v - lo) / (hi - lo) also at a part's ends, where v crosses
    // lo or hi (rounding may put v a hair outside).
    let inside = |value: f64| ((value - lo) / (hi - lo)).clamp(0.0, 1.0);
    let integral: f64 = cuts
        .windows(2)
        .map(|w| {
            let (p, q) = (w[0], w[1]);
            let middle = rho(v(0.5 * (p + q)));
            // Linear on the part: its mean is the mean of its ends, where it is not 0 or 1.
            let mean = if middle == 0.0 || middle == 1.0 {
                middle
            } else {
                0.5 * (inside(v(p)) + inside(v(q)))
            };
            (q - p) * mean
        })
        .sum();
    sigma_t * ray.direction.length() * integral
}

/// The probabilities of the bins of [t0, t1] (and of no collision there, last) for a
/// flight from the ray's origin, exp(-tau(t_k)) - exp(-tau(t_k+1)); for a forced collision
/// (no escape), the same divided by 1 - exp(-tau(t1)).
fn expected(
    linear: &Linear,
    clamp: bool,
    sigma_t: f64,
    ray: &Ray,
    (t0, t1): (f64, f64),
    forced: bool,
) -> Vec<f64> {
    let edge = |k: usize| t0 + (t1 - t0) * k as f64 / BINS as f64;
    let survival = |k: usize| (-exact_depth(linear, clamp, sigma_t, ray, t0, edge(k))).exp();
    let mut p: Vec<f64> = (0..BINS).map(|k| survival(k) - survival(k + 1)).collect();
    let escape = survival(BINS);
    if forced {
        let total = 1.0 - escape;
        p.iter_mut().for_each(|x| *x /= total);
        p.push(0.0);
    } else {
        p.push(escape);
    }
    p
}

/// The histogram of collisions at parameters t (None: no collision) over the bins of
/// [t0, t1] and the escape bin.
fn histogram(collisions: impl Iterator<Item = Option<f64>>, (t0, t1): (f64, f64)) -> Vec<f64> {
    let mut counts = vec![0.0; BINS + 1];
    for t in collisions {
        let bin = t.map_or(BINS, |t| {
            (((t - t0) / (t1 - t0) * BINS as f64).floor().max(0.0) as usize).min(BINS - 1)
        });
        counts[bin] += 1.0;
    }
    counts
}

/// The p-value of `SAMPLES` collisions along `ray` through the medium with extinction
/// sigma_t (at rho = 1), by walking or forced into the recorded flight; `depth_error`
/// scales the target depth the sampler is given (1 for the real sampler).
fn p_value(
    medium: &TetMedium,
    hint: Option<u32>,
    (clamp, sigma_t, forced): (bool, f64, bool),
    ray: Ray,
    depth_error: f64,
    seed: u64,
) -> f64 {
    let linear = field();
    let span = passage(&ray).expect("the ray crosses the cube");
    let mut rng = StdRng::seed_from_u64(seed);
    let mut segments = Vec::new();
    let tau = medium.record_flight(sigma_t, ray, f64::INFINITY, hint, &mut segments);
    let interacting = -(-tau).exp_m1();
    let mut forced_misses = 0;
    let collisions: Vec<Option<f64>> = (0..SAMPLES)
        .map(|_| {
            let u = rng.random::<f64>();
            if forced {
                // The production code's forced depth, scaled by the error under test.
                let target = forced_depth(u, interacting) * depth_error;
                let (collision, _, _) =
                    collide_in(&segments, medium.transfer(), sigma_t, ray, target);
                // A forced collision that misses is counted in a cell of its own: it must not
                // happen (its expected count is 0).
                forced_misses += usize::from(collision.is_none() && depth_error == 1.0);
                collision.map(|c| c.t)
            } else {
                let target = -(1.0 - u).ln() * depth_error;
                let whole = (0.0, f64::INFINITY);
                let (collision, _, _) = sample_collision(medium, sigma_t, ray, whole, hint, target);
                collision.map(|c| c.t)
            }
        })
        .collect();
    assert_eq!(forced_misses, 0, "forced collisions that missed the flight");
    let observed = histogram(collisions.into_iter(), span);
    let expected: Vec<f64> = expected(&linear, clamp, sigma_t, &ray, span, forced)
        .iter()
        .map(|p| p * SAMPLES as f64)
        .collect();
    chi_square_p(&observed, &expected)
}

/// Rays from outside the cube and from inside it (their walks start at a located tet); the
/// first and the last pass values below the window and above it, the second above it.
fn rays() -> [Ray; 3] {
    [
        Ray::new(DVec3::new(-0.5, 1.3, -0.1), DVec3::new(1.0, -0.8, 0.6)),
        Ray::new(DVec3::new(0.3, 0.7, 0.4), DVec3::new(0.6, -0.5, 0.45)),
        Ray::new(DVec3::new(0.85, 0.15, 0.9), DVec3::new(-0.7, 0.6, -0.8)),
    ]
}

#[test]
fn the_free_flight_samplers_pass_a_chi_square_test() {
    let mesh = common::jittered_cube().mesh();
    let index = MeshIndex::build(&mesh);
    let field = field().field(&mesh);
    let mut cases = Vec::new();
    for clamp in [true, false] {
        for sigma_t in [1.5, 12.0] {
            for forced in [false, true] {
                cases.push((clamp, sigma_t, forced));
            }
        }
    }
    let rays = rays();
    let alpha: f64 = 0.01;
    let tests = (cases.len() * rays.len()) as f64;
    let threshold = 1.0 - (1.0 - alpha).powf(1.0 / tests);
    for (k, &case) in cases.iter().enumerate() {
        let (clamp, ..) = case;
        let outside = if clamp { Outside::Clamp } else { Outside::Cut };
        let transfer = Transfer::new(WINDOW.0, WINDOW.1, Scale::Linear, outside).unwrap();
        let medium = TetMedium::new(&mesh, &field, &index, transfer);
        for (r, &ray) in rays.iter().enumerate() {
            let hint = index.locator.locate(&mesh, ray.origin);
            let p = p_value(&medium, hint, case, ray, 1.0, (10 * k + r) as u64);
            assert!(
                p > threshold,
                "case {case:?} ray {r}: p = {p:.3e} below {threshold:.3e}"
            );
        }
    }
}

#[test]
fn a_sampler_off_by_five_percent_in_depth_fails_the_test() {
    let mesh = common::jittered_cube().mesh();
    let index = MeshIndex::build(&mesh);
    let field = field().field(&mesh);
    let transfer = Transfer::new(WINDOW.0, WINDOW.1, Scale::Linear, Outside::Clamp).unwrap();
    let medium = TetMedium::new(&mesh, &field, &index, transfer);
    let ray = rays()[0];
    for sigma_t in [1.5, 12.0] {
        for forced in [false, true] {
            // 5 % long (a forced flight then misses too) and 5 % short (it never misses:
            // only the shape of the distribution can tell).
            for error in [1.05, 0.95] {
                let p = p_value(&medium, None, (true, sigma_t, forced), ray, error, 7);
                assert!(
                    p < 1e-6,
                    "sigma_t {sigma_t}, forced {forced}, x{error}: p = {p}"
                );
            }
        }
    }
}
