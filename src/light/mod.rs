//! Light sources and their emission sampling (DESIGN.md §3). Every photon of a light carries
//! the same power, so emission is sampled in proportion to the emitted radiant intensity.
//!
//! - Sun (global parallel light): travels along `direction`, irradiance E (W/m^2) on a plane
//!   perpendicular to it. Photons start on a disc of the scene's bounding-sphere radius R,
//!   perpendicular to the direction, outside the sphere: power E pi R^2.
//! - Lamp (local light): intensity I (W/sr) at a point, isotropic (power 4 pi I) or a spot
//!   with axis a, cone half-angle c and falloff I cos^n(alpha) inside the cone (the paper's
//!   goniometric distribution): power 2 pi I (1 - cos^(n+1) c) / (n + 1).
//! - Sky: uniform radiance L from every direction. Photons start on the bounding sphere with
//!   cosine-weighted inward directions: power L pi 4 pi R^2 (what a uniform environment sends
//!   into the sphere).
//!
//! - Goniometric lamp (`--lamp-ies`): intensity I(w) tabulated by direction from an IES
//!   file ([`goniometric`]), aimed along an axis with a roll about it, in the file's candela
//!   times a scale (W/sr per cd): power scale int I dOmega.
//!
//! Every light has a colour C (linear RGB, white by default) that scales its power per
//! channel: a sun of irradiance E and colour C delivers E C_c in channel c. Photons are
//! emitted in proportion to the grey power (E, I or L without the colour) and carry C.

pub mod goniometric;

use std::f64::consts::PI;
use std::sync::Arc;

use glam::DVec3;
use rand::Rng;

use crate::colour::Rgb;
use crate::optics::directions::{
    direction_around, orthonormal_basis, sample_cosine, sample_sphere,
};

/// A sphere that contains everything lit: the field (and, later, the surfaces).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SceneSphere {
    pub center: DVec3,
    pub radius: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Spot {
    /// Unit axis of the cone.
    pub axis: [f64; 3],
    /// Half-angle of the cone, degrees.
    pub angle: f64,
    /// Falloff exponent n of cos^n(alpha).
    pub exponent: f64,
}

#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum Light {
    Sun {
        direction: [f64; 3],
        irradiance: f64,
        /// The light's colour (scene files: `color`; white when absent, and not written).
        #[serde(default = "white", skip_serializing_if = "is_white")]
        color: Rgb,
    },
    Lamp {
        position: [f64; 3],
        intensity: f64,
        spot: Option<Spot>,
        #[serde(default = "white", skip_serializing_if = "is_white")]
        color: Rgb,
    },
    Sky {
        radiance: f64,
        #[serde(default = "white", skip_serializing_if = "is_white")]
        color: Rgb,
    },
    /// A lamp whose intensity an IES file tabulates (`table`, read from `file` when the
    /// scene is resolved; its checksum is what scene files and headers keep of it).
    Goniometric {
        position: [f64; 3],
        file: std::path::PathBuf,
        /// The file's nadir (gamma = 0) points along it.
        axis: [f64; 3],
        /// Degrees about the axis from the reference direction to the file's C = 0.
        roll: f64,
        /// W/sr per cd of the file.
        scale: f64,
        #[serde(default = "white", skip_serializing_if = "is_white")]
        color: Rgb,
        #[serde(default)]
        checksum: u64,
        #[serde(skip)]
        table: Option<Arc<goniometric::Intensities>>,
    },
}

/// The scale of a goniometric lamp by default: 1/683 W/sr per cd (the luminous efficacy of
/// 555 nm light), so a file's candela become radiant intensity.
pub const CANDELA_TO_WATT_PER_SR: f64 = 1.0 / 683.0;

fn white() -> Rgb {
    Rgb::WHITE
}

fn is_white(c: &Rgb) -> bool {
    *c == Rgb::WHITE
}

/// The total radiance of the skies among `lights` (what an escaping ray sees of them), per
/// channel: sum of L C.
pub fn sky_radiance(lights: &[Light]) -> Rgb {
    lights
        .iter()
        .map(|l| {
            if let Light::Sky { radiance, color } = l {
                *radiance * *color
            } else {
                Rgb::BLACK
            }
        })
        .fold(Rgb::BLACK, |a, b| a + b)
}

impl Light {
    /// The light's colour.
    pub fn colour(&self) -> Rgb {
        match *self {
            Light::Sun { color, .. }
            | Light::Lamp { color, .. }
            | Light::Sky { color, .. }
            | Light::Goniometric { color, .. } => color,
        }
    }

    /// Emitted grey power (W) into the scene sphere: channel c emits this times C_c. For a
    /// goniometric lamp, the bound its sampler allots photons by, scale int M dOmega >= its
    /// power scale int I dOmega (its photons carry I / M, so what they emit is the power).
    pub fn power(&self, sphere: SceneSphere) -> f64 {
        match *self {
            Light::Sun { irradiance, .. } => irradiance * PI * sphere.radius * sphere.radius,
            Light::Lamp {
                intensity,
                spot: None,
                ..
            } => 4.0 * PI * intensity,
            Light::Lamp {
                intensity,
                spot: Some(spot),
                ..
            } => {
                let c = spot.angle.to_radians().cos();
                2.0 * PI * intensity * (1.0 - c.powf(spot.exponent + 1.0)) / (spot.exponent + 1.0)
            }
            Light::Sky { radiance, .. } => radiance * PI * 4.0 * PI * sphere.radius * sphere.radius,
            Light::Goniometric {
                scale, ref table, ..
            } => table.as_ref().map_or(0.0, |t| scale * t.sampled_total()),
        }
    }

    /// A goniometric lamp's frame: its unit aim a and the directions u (C = 0) and
    /// v (C = 90) about it. C = 0 lies along world +x projected across the aim (+y for an
    /// aim within 0.9 of +-x), turned by the roll; C rises counterclockwise seen from behind
    /// the lamp looking along its aim (v = u x a), as LM-63 counts it seen from above a
    /// downward lamp: aimed down, C = 90 lies along +y.
    fn aim_frame(axis: [f64; 3], roll: f64) -> (DVec3, DVec3, DVec3) {
        let a = DVec3::from(axis).normalize();
        let reference = if a.x.abs() < 0.9 { DVec3::X } else { DVec3::Y };
        let t = (reference - a * reference.dot(a)).normalize();
        let b = t.cross(a);
        let (s, c) = roll.to_radians().sin_cos();
        let u = t * c + b * s;
        (a, u, u.cross(a))
    }

    /// A lamp's radiant intensity (W/sr) along the unit direction w leaving it.
    pub fn intensity_toward(&self, w: DVec3) -> f64 {
        match *self {
            Light::Lamp {
                intensity,
                spot: None,
                ..
            } => intensity,
            Light::Lamp {
                intensity,
                spot: Some(spot),
                ..
            } => {
                let mu = w.dot(DVec3::from(spot.axis).normalize());
                if mu >= spot.angle.to_radians().cos() && mu > 0.0 {
                    intensity * mu.powf(spot.exponent)
                } else {
                    0.0
                }
            }
            Light::Goniometric {
                axis,
                roll,
                scale,
                ref table,
                ..
            } => table.as_ref().map_or(0.0, |t| {
                let (a, u, v) = Light::aim_frame(axis, roll);
                let gamma = w.dot(a).clamp(-1.0, 1.0).acos().to_degrees();
                let c = w.dot(v).atan2(w.dot(u)).to_degrees();
                scale * t.candela(gamma, c)
            }),
            _ => 0.0,
        }
    }

    /// A photon's origin, unit direction of travel and weight, distributed in proportion to
    /// emitted power (weight 1), or to a goniometric lamp's sampler with the weight I / M
    /// that makes it so ([`goniometric`]).
    pub fn sample_emission(&self, sphere: SceneSphere, rng: &mut impl Rng) -> (DVec3, DVec3, f64) {
        if let Light::Goniometric {
            position,
            axis,
            roll,
            ref table,
            ..
        } = *self
        {
            let (a, u, v) = Light::aim_frame(axis, roll);
            let sampled = table
                .as_ref()
                .and_then(|t| t.sample(rng.random(), rng.random(), rng.random()));
            let Some((cos_gamma, c, weight)) = sampled else {
                return (DVec3::from(position), a, 0.0);
            };
            let sin_gamma = (1.0 - cos_gamma * cos_gamma).max(0.0).sqrt();
            let d = a * cos_gamma + (u * c.cos() + v * c.sin()) * sin_gamma;
            return (DVec3::from(position), d.normalize(), weight);
        }
        let (origin, direction) = self.sample_uniform_power(sphere, rng);
        (origin, direction, 1.0)
    }

    /// The emission of a light whose photons all carry the same power.
    fn sample_uniform_power(&self, sphere: SceneSphere, rng: &mut impl Rng) -> (DVec3, DVec3) {
        match *self {
            Light::Sun { direction, .. } => {
                let d = DVec3::from(direction).normalize();
                let (t, b) = orthonormal_basis(d);
                let r = sphere.radius * rng.random::<f64>().sqrt();
                let phi = 2.0 * PI * rng.random::<f64>();
                let origin = sphere.center - d * (1.01 * sphere.radius)
                    + (t * phi.cos() + b * phi.sin()) * r;
                (origin, d)
            }
            Light::Lamp { position, spot, .. } => {
                let origin = DVec3::from(position);
                let direction = match spot {
                    None => sample_sphere(rng),
                    Some(spot) => {
                        // pdf of mu proportional to mu^n on [cos c, 1]: invert the CDF.
                        let n1 = spot.exponent + 1.0;
                        let c = spot.angle.to_radians().cos().max(0.0);
                        let mu =
                            (c.powf(n1) + rng.random::<f64>() * (1.0 - c.powf(n1))).powf(1.0 / n1);
                        direction_around(
                            DVec3::from(spot.axis).normalize(),
                            mu,
                            2.0 * PI * rng.random::<f64>(),
                        )
                    }
                };
                (origin, direction)
            }
            Light::Sky { .. } => {
                let outward = sample_sphere(rng);
                let origin = sphere.center + outward * sphere.radius;
                // Cosine-weighted about the inward normal.
                (origin, sample_cosine(-outward, rng))
            }
            Light::Goniometric { .. } => unreachable!("sampled by its table"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand::rngs::StdRng;

    #[test]
    fn the_basis_is_orthonormal() {
        for n in [
            DVec3::Z,
            -DVec3::Z,
            DVec3::X,
            DVec3::new(0.3, -0.5, 0.8).normalize(),
        ] {
            let (t, b) = orthonormal_basis(n);
            for (u, v) in [(t, b), (t, n), (b, n)] {
                assert!(u.dot(v).abs() < 1e-12);
            }
            assert!((t.length() - 1.0).abs() < 1e-12 && (b.length() - 1.0).abs() < 1e-12);
            assert!((t.cross(b) - n).length() < 1e-12, "right-handed");
        }
    }

    #[test]
    fn a_spot_emits_its_power_inside_its_cone_with_cos_n_falloff() {
        let spot = Spot {
            axis: [0.0, 0.0, -1.0],
            angle: 40.0,
            exponent: 3.0,
        };
        let light = Light::Lamp {
            position: [0.0; 3],
            intensity: 2.0,
            spot: Some(spot),
            color: Rgb::WHITE,
        };
        let sphere = SceneSphere {
            center: DVec3::ZERO,
            radius: 1.0,
        };
        let mut rng = StdRng::seed_from_u64(1);
        let n = 200_000;
        let c = 40f64.to_radians().cos();
        let mut mean_mu = 0.0;
        for _ in 0..n {
            let (_, d, _) = light.sample_emission(sphere, &mut rng);
            let mu = -d.z;
            assert!(mu >= c - 1e-12);
            mean_mu += mu / n as f64;
        }
        // Mean of mu under pdf ~ mu^3 on [c, 1]: (4/5) (1 - c^5) / (1 - c^4).
        let expected = 0.8 * (1.0 - c.powi(5)) / (1.0 - c.powi(4));
        assert!((mean_mu - expected).abs() < 3e-3, "{mean_mu} vs {expected}");
        let power = 2.0 * PI * 2.0 * (1.0 - c.powi(4)) / 4.0;
        assert!((light.power(sphere) - power).abs() < 1e-12);
    }

    #[test]
    fn sky_photons_enter_the_sphere_cosine_weighted() {
        let sphere = SceneSphere {
            center: DVec3::new(1.0, 2.0, 3.0),
            radius: 2.0,
        };
        let mut rng = StdRng::seed_from_u64(2);
        let n = 100_000;
        let mut mean_cos = 0.0;
        for _ in 0..n {
            let (o, d, _) = Light::Sky {
                radiance: 1.0,
                color: Rgb::WHITE,
            }
            .sample_emission(sphere, &mut rng);
            assert!(((o - sphere.center).length() - 2.0).abs() < 1e-9);
            let inward = (sphere.center - o).normalize();
            mean_cos += d.dot(inward) / n as f64;
        }
        assert!((mean_cos - 2.0 / 3.0).abs() < 3e-3, "{mean_cos}");
    }
}
