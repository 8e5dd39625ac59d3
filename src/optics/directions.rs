//! Directions about an axis, and the two direction samplers beside the phase functions, each
//! a sample/pdf pair (solid-angle densities, 1/sr):
//! - cosine-weighted about a unit normal n: mu = sqrt(u1), phi = 2 pi u2, so
//!   pdf(w) = max(0, n . w) / pi (a Lambertian surface's bounce, the sky's inward rays);
//! - uniform on the sphere: mu = 2 u1 - 1, phi = 2 pi u2, so pdf(w) = 1 / (4 pi).
//!
//! Each sampler draws mu first, then phi, from the same generator.

use std::f64::consts::PI;

use glam::DVec3;
use rand::Rng;

/// An orthonormal basis (t, b) perpendicular to unit n (Duff et al. 2017).
pub fn orthonormal_basis(n: DVec3) -> (DVec3, DVec3) {
    let sign = 1f64.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    (
        DVec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x),
        DVec3::new(b, sign + n.y * n.y * a, -n.y),
    )
}

/// The unit direction with cosine mu to axis n and azimuth phi around it.
pub fn direction_around(n: DVec3, mu: f64, phi: f64) -> DVec3 {
    let (t, b) = orthonormal_basis(n);
    let r = (1.0 - mu * mu).max(0.0).sqrt();
    (t * (r * phi.cos()) + b * (r * phi.sin()) + n * mu).normalize()
}

/// A direction cosine-weighted about unit n: pdf [`cosine_pdf`].
pub fn sample_cosine(n: DVec3, rng: &mut impl Rng) -> DVec3 {
    let mu = rng.random::<f64>().sqrt();
    direction_around(n, mu, 2.0 * PI * rng.random::<f64>())
}

/// The density of [`sample_cosine`]: max(0, n . w) / pi.
pub fn cosine_pdf(n: DVec3, w: DVec3) -> f64 {
    n.dot(w).max(0.0) / PI
}

/// A direction uniform on the sphere: pdf [`SPHERE_PDF`].
pub fn sample_sphere(rng: &mut impl Rng) -> DVec3 {
    let mu = 2.0 * rng.random::<f64>() - 1.0;
    direction_around(DVec3::Z, mu, 2.0 * PI * rng.random::<f64>())
}

/// The density of [`sample_sphere`]: 1 / (4 pi).
pub const SPHERE_PDF: f64 = 1.0 / (4.0 * PI);
