//! The reference (DESIGN.md §4): an unbiased volumetric path tracer on the same mesh, medium,
//! lights, sky and surfaces, sharing the walk, the exact free flights, the phase functions and
//! the shadow rays with the two-pass method, so the two differ only in the method.
//!
//! From the camera, a path flies exact free paths sampled with the scattering coefficient
//! sigma_s and carries the absorption as a weight, beta *= exp(-kappa int rho ds) (the paper's
//! volume attenuation), so pure absorption is exact and no path is lost to it. On a segment
//! that leaves the scene, the light passing through it is added at once (weight exp(-tau_s))
//! and the collision is forced into the medium (weight 1 - exp(-tau_s)): in thin haze every
//! path scatters instead of most escaping unscattered. At a surface it
//! reflects with probability R, cosine-weighted (else it ends). Paths with beta < 0.05 play
//! Russian roulette (survive with probability beta / 0.05 at beta = 0.05): unbiased.
//! At each scattering and each surface point, next-event estimation adds the suns and lamps:
//!   in the medium   p(w . d) E T      (w toward the light, d the path's direction),
//!   on a surface    R / pi cos E T.
//! A path that leaves everything sees the background if it is the camera ray, else the sky
//! (suns and lamps are delta lights: only next-event estimation reaches them). The camera
//! segment uses the render-pass absorption like pass 2; later segments the physical one.
//! Absorption that differs by channel needs nothing more: it is a weight already,
//! exp(-kappa_c / sigma tau_s) per channel.
//!
//! Colour: the throughput beta is per channel. Free flights and the roulette at a surface use
//! the grey extinction and the largest channel of the reflectance R, so paths are the same in
//! every channel; a scattering multiplies beta by the medium's colour C(v) at the collision,
//! a surviving reflection by R / max R, and the roulette of low throughput looks at beta's
//! largest channel (a white scene keeps its grey bits: x / x = 1 exactly).

use std::cell::RefCell;

use rand::Rng;
use rand::rngs::StdRng;

use super::direct::DirectLight;
use super::flight::{collide_in, forced_depth, sample_collision, transmittance};
use super::limits::MAX_SCATTERINGS;
use super::render::{RenderSettings, RenderStats, Sample, render_pixels};
use crate::accel::{Ray, Segment};
use crate::camera::Camera;
use crate::colour::Rgb;
use crate::image::Image;
use crate::optics::depth::interception;
use crate::optics::directions::{direction_around, sample_cosine};
use crate::optics::medium::{Coefficients, Medium};
use crate::optics::phase::Phase;
use crate::surface::Surfaces;

thread_local! {
    /// The segments of the open flight a thread's path is on, kept between paths so that
    /// recording them allocates nothing once grown.
    static OPEN_FLIGHT: RefCell<Vec<Segment>> = const { RefCell::new(Vec::new()) };
}

pub struct PathTracer<'a> {
    pub medium: &'a dyn Medium,
    pub coefficients: Coefficients,
    /// Coefficients of the camera segment (`--kappa-render`).
    pub render_coefficients: Coefficients,
    pub phase: Phase,
    pub direct: DirectLight<'a>,
    pub surfaces: Option<&'a Surfaces>,
    /// Radiance escaping secondary paths see (the sky's).
    pub sky: Rgb,
    /// How far paths leave a surface (m).
    pub offset: f64,
}

impl PathTracer<'_> {
    /// One path's estimate of the radiance arriving along `ray` (its origin is the eye),
    /// split for the display: the haze's part is what follows a first collision in the
    /// medium, the see-through the weight of the background in the estimate.
    pub fn radiance(&self, ray: Ray, background: Rgb, rng: &mut StdRng) -> Sample {
        let mut l = Rgb::BLACK;
        let mut see_through = Rgb::BLACK;
        // The radiance gathered before the path's first collision in the medium, if it had one.
        let mut before_haze = None;
        let mut beta = Rgb::WHITE;
        let (mut origin, mut d) = (ray.origin, ray.direction.normalize());
        let mut hint = None;
        for depth in 0..=MAX_SCATTERINGS {
            let coefficients = if depth == 0 {
                self.render_coefficients
            } else {
                self.coefficients
            };
            let (sigma, kappa) = (coefficients.sigma, coefficients.kappa_rgb());
            let ray = Ray::new(origin, d);
            let hit = self
                .surfaces
                .and_then(|s| s.intersect(&ray, 0.0, f64::INFINITY));
            let t_surface = hit.map_or(f64::INFINITY, |h| h.t);
            let environment = if depth == 0 { background } else { self.sky };
            let collision = if sigma > 0.0 && hit.is_none() {
                // An open segment: add the light that passes through it, exp(-tau_s) of it,
                // and force the collision into the medium with weight 1 - exp(-tau_s)
                // (forced collisions: every path scatters in thin haze). One walk records
                // the segment; the collision is sampled in the record.
                let forced = OPEN_FLIGHT.with_borrow_mut(|segments| {
                    let tau_total =
                        self.medium
                            .record_flight(sigma, ray, f64::INFINITY, hint, segments);
                    let passing = kappa.map(|k| (-(1.0 + k / sigma) * tau_total).exp());
                    l += (beta * passing) * environment;
                    if depth == 0 {
                        see_through += beta * passing;
                    }
                    let scattered = interception(tau_total);
                    if scattered <= 0.0 {
                        return None;
                    }
                    let target = forced_depth(rng.random(), scattered);
                    let transfer = self.medium.transfer();
                    let (collision, _, tau_s) = collide_in(segments, transfer, sigma, ray, target);
                    // None where rounding put the target past the medium's end.
                    collision.map(|c| (c, scattered, tau_s))
                });
                let Some((collision, scattered, tau_s)) = forced else {
                    break;
                };
                beta *= kappa.map(|k| scattered * (-k / sigma * tau_s).exp());
                Some(collision)
            } else if sigma > 0.0 {
                let target = -(1.0 - rng.random::<f64>()).ln();
                let (collision, _, tau_s) =
                    sample_collision(self.medium, sigma, ray, (0.0, t_surface), hint, target);
                beta *= kappa.map(|k| (-k / sigma * tau_s).exp());
                collision
            } else {
                if coefficients.is_grey() {
                    if kappa.0[0] > 0.0 {
                        let k = kappa.0[0];
                        beta *= transmittance(self.medium, k, ray, (0.0, t_surface), hint, 0.0);
                    }
                } else {
                    beta *= kappa
                        .map(|k| transmittance(self.medium, k, ray, (0.0, t_surface), hint, 0.0));
                }
                None
            };
            let largest = beta.max();
            if largest < 0.05 {
                if rng.random::<f64>() * 0.05 >= largest {
                    break;
                }
                beta = (beta / largest) * 0.05;
            }
            if let Some(c) = collision {
                if depth == 0 {
                    before_haze = Some(l);
                }
                let x = ray.at(c.t);
                // The scattering keeps C(v) of each channel, the light from the suns and
                // lamps included.
                beta *= self.medium.transfer().colour(c.value);
                self.direct.for_each(
                    self.medium,
                    x,
                    Some(c.cell),
                    |_| true,
                    |w, e| l += (beta * self.phase.value(w.dot(d))) * e,
                );
                // Light arrives along w_in with p(w_in . (-d)); the path continues along -w_in.
                let mu = self.phase.sample_mu(rng.random(), rng.random());
                d = -direction_around(-d, mu, 2.0 * std::f64::consts::PI * rng.random::<f64>());
                origin = x;
                hint = Some(c.cell);
                continue;
            }
            if let (Some(hit), Some(surfaces)) = (hit, self.surfaces) {
                let geometric = surfaces.triangle(hit.triangle).normal();
                let n = if geometric.dot(d) < 0.0 {
                    geometric
                } else {
                    -geometric
                };
                let p = ray.at(hit.t) + n * self.offset;
                let r = surfaces.reflectance(&hit);
                self.direct.for_each(
                    self.medium,
                    p,
                    None,
                    |w| n.dot(w) > 0.0,
                    |w, e| l += ((beta * r) / std::f64::consts::PI * n.dot(w)) * e,
                );
                let survival = r.max();
                if rng.random::<f64>() >= survival {
                    break;
                }
                beta *= r / survival;
                d = sample_cosine(n, rng);
                origin = p;
                hint = None;
                continue;
            }
            if sigma > 0.0 {
                break; // what passes through an open segment is already added
            }
            if depth == 0 {
                see_through += beta;
            }
            l += beta * environment;
            break;
        }
        Sample {
            radiance: l,
            haze: before_haze.map_or(Rgb::BLACK, |before| l - before),
            see_through,
        }
    }

    /// The image, spp paths per pixel (sampled as pass 2 samples its pixels).
    pub fn render(
        &self,
        camera: &Camera,
        settings: &RenderSettings,
        progress: &(dyn Fn(u64) -> bool + Sync),
    ) -> (Image, RenderStats) {
        render_pixels(camera, settings, 0x7a7e_5eed, progress, |ray, rng| {
            self.radiance(ray, settings.background, rng)
        })
    }
}
