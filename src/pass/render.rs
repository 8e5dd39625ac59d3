//! Pass 2, rendering (DESIGN.md §3): camera rays walk the medium; for each piece of each
//! segment with optical depth tau, starting at transmittance T,
//!   L_c += T * albedo * (1 - exp(-tau)) * C_c(v) * (Ls_c(x, -d) + Ld_c(x', -d)),   T *= exp(-tau),
//! per channel c, with C(v) the scattering colour of the value at the piece's midpoint x
//! (exact for a constant colour and for bands, whose edges end pieces), which is exact when
//! Ls is constant on the piece (Ls is taken at the piece's midpoint x);
//! Ld is the direct single scattering from suns and lamps at the piece's median collision
//! point x' ([`NodeShadows`]); on leaving, L += T * background. The render may use its own absorption (kappa_render).
//! A ray stops once T < 1e-9 (what it would still add is below 1e-9 of the background or of
//! the brightest in-scattering it meets).

use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use rayon::prelude::*;

use glam::DVec3;

use super::direct::DirectLight;
use super::illumination::Illumination;
use super::limits::T_CUTOFF;
use super::node_shadows::NodeShadows;
use super::share::Part;
use super::streams::stream_rng;
use crate::accel::Ray;
use crate::camera::Camera;
use crate::colour::Rgb;
use crate::image::Image;
use crate::optics::depth::{interception, median_depth};
use crate::optics::medium::{Coefficients, Medium, NodeWeights};
use crate::optics::phase::Phase;
use crate::surface::store::SurfaceStore;
use crate::surface::{SurfaceHit, Surfaces};
use rand::Rng;
use rand::rngs::StdRng;

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RenderSettings {
    pub spp: u32,
    /// Radiance seen by rays that leave everything (W / (m^2 sr)).
    pub background: Rgb,
    pub seed: u64,
    /// Adaptive sampling's tolerance ([`smooth_pixels`] above one sample per pixel,
    /// [`centre_samples`] at one); None: every pixel takes spp samples.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub adaptive: Option<f64>,
    /// The rows this process renders, interleaved ([`Part::owns`]); the other rows are left
    /// 0, so that the images of all the parts add up to the whole one.
    #[serde(skip)]
    pub rows: Part,
}

#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct RenderStats {
    pub camera_rays: u64,
    /// The seed of the pixels' random streams.
    pub seed: u64,
    pub seconds: f64,
    /// With adaptive sampling: the pixels that took every sample (the others kept their
    /// centre sample; at one sample per pixel, the traced ones).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub refined_pixels: Option<u64>,
    /// With adaptive sampling: the pixels whose centre sample was interpolated from the
    /// lattice around it instead of traced ([`centre_samples`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub interpolated_pixels: Option<u64>,
    /// The progress callback asked to stop: rows after that are black, the image is to be
    /// discarded.
    #[serde(skip)]
    pub stopped: bool,
}

/// What pass 2 needs to shade surfaces: Lambertian radiance R / pi * (direct irradiance by
/// shadow rays through the medium to every sun and lamp + the irradiance pass 1 stored).
pub struct SurfaceShading<'a> {
    pub surfaces: &'a Surfaces,
    pub store: Option<&'a SurfaceStore>,
    pub direct: DirectLight<'a>,
    /// How far shadow rays start off the surface (m).
    pub offset: f64,
}

impl SurfaceShading<'_> {
    /// Irradiance from the suns and lamps at p with unit normal n (facing the viewer):
    /// sum of cos(theta) E T over the lights (see [`DirectLight`]).
    pub fn direct_irradiance(&self, medium: &dyn Medium, p: DVec3, n: DVec3) -> Rgb {
        let mut total = Rgb::BLACK;
        self.direct.for_each(
            medium,
            p + n * self.offset,
            None,
            |w| n.dot(w) > 0.0,
            |w, e| total += n.dot(w) * e,
        );
        total
    }

    /// The radiance leaving the surface hit toward the ray's origin.
    pub fn radiance(&self, medium: &dyn Medium, hit: &SurfaceHit, ray: &Ray) -> Rgb {
        let geometric = self.surfaces.triangle(hit.triangle).normal();
        let (n, side) = if geometric.dot(ray.direction) < 0.0 {
            (geometric, 0)
        } else {
            (-geometric, 1)
        };
        let p = ray.at(hit.t);
        let stored = self
            .store
            .map_or(Rgb::BLACK, |s| s.irradiance(self.surfaces, hit, side));
        (self.surfaces.reflectance(hit) / std::f64::consts::PI)
            * (self.direct_irradiance(medium, p, n) + stored)
    }
}

/// What camera rays gather in the medium: the in-scattered radiance of pass 1's store (light
/// that has scattered or bounced before), and the direct single scattering from suns and
/// lamps with the phase function.
#[derive(Debug, Clone, Copy, Default)]
pub struct Gather<'a> {
    pub store: Option<&'a Illumination>,
    pub direct: Option<(&'a NodeShadows, Phase)>,
}

/// One camera ray's estimate, split as the display needs it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// All the radiance arriving along the ray.
    pub radiance: Rgb,
    /// The part the haze scattered toward the eye before any surface.
    pub haze: Rgb,
    /// The transmittance to the background: the weight of the background radiance in
    /// `radiance` (0 where a surface blocks the ray).
    pub see_through: Rgb,
}

/// The radiance arriving at the ray's origin from along it: the medium up to the first
/// surface, then the surface, or the background.
pub fn radiance(
    medium: &dyn Medium,
    coefficients: Coefficients,
    gather: Gather,
    shading: Option<&SurfaceShading>,
    background: Rgb,
    ray: Ray,
) -> Sample {
    let hit = shading.and_then(|s| s.surfaces.intersect(&ray, 0.0, f64::INFINITY));
    let t_end = hit.map_or(f64::INFINITY, |h| h.t);
    let transfer = medium.transfer();
    let sigma_t = coefficients.sigma_t();
    // Absorption that differs by channel: each channel's own depth, attenuation and albedo
    // (exact per channel); grey, the one channel's for all three.
    let chromatic = !coefficients.is_grey();
    let sigma_t_rgb = coefficients.sigma_t_rgb();
    let albedo = sigma_t_rgb.map(|st| {
        if st > 0.0 {
            coefficients.sigma / st
        } else {
            0.0
        }
    });
    let speed = ray.speed();
    let toward_eye = -ray.direction / speed;
    let mut stored = gather.store.map(|store| store.along(toward_eye));
    let direct = gather.direct.map(|(shadows, phase)| {
        shadows.along(
            phase,
            toward_eye,
            medium,
            shading.map(|shading| shading.surfaces),
        )
    });
    let mut l = Rgb::BLACK;
    let mut t = Rgb::WHITE;
    if sigma_t_rgb.max() > 0.0 {
        medium.walk(ray, 0.0, t_end, None, &mut |s| {
            let length = (s.t_out - s.t_in) * speed;
            transfer.for_each_piece(s.v_in, s.v_out, |piece| {
                let depth =
                    |st: f64| st * length * (piece.s1 - piece.s0) * piece.mean_density(transfer);
                let tau = depth(sigma_t);
                let taus = if chromatic {
                    sigma_t_rgb.map(depth)
                } else {
                    Rgb::grey(tau)
                };
                if taus.max() <= 0.0 {
                    return ControlFlow::Continue(());
                }
                let optics = PieceOptics::of(tau);
                let (interacting, attenuation) = if chromatic {
                    let each = taus.0.map(PieceOptics::of);
                    (
                        Rgb(each.map(|o| o.interacting)),
                        Rgb(each.map(|o| o.attenuation)),
                    )
                } else {
                    (Rgb::grey(optics.interacting), Rgb::grey(optics.attenuation))
                };
                let s_mid = 0.5 * (piece.s0 + piece.s1);
                let ls = stored.as_mut().map_or(Rgb::BLACK, |stored| {
                    let mid = s.t_in + s_mid * (s.t_out - s.t_in);
                    stored.at(ray.at(mid))
                });
                // (Direct light needs sigma > 0, and so tau > 0.)
                let ld = direct
                    .as_ref()
                    .filter(|_| tau > 0.0)
                    .map_or(Rgb::BLACK, |direct| {
                        let at_depth = |depth: f64| {
                            let fraction = piece.invert(transfer, depth / (sigma_t * length));
                            let t = s.t_in + fraction * (s.t_out - s.t_in);
                            let x = ray.at(t);
                            direct.at(s.tet, &NodeWeights::on_segment(medium, s, t, x), x)
                        };
                        let parts = direct_parts(tau);
                        if parts == 1 {
                            return at_depth(optics.median());
                        }
                        // The interception-weighted mean over equal parts in depth.
                        let part = PieceOptics::of(tau / parts as f64);
                        let mut sum = Rgb::BLACK;
                        let mut reaching = 1.0;
                        for i in 0..parts {
                            let depth = tau * i as f64 / parts as f64 + part.median();
                            sum += at_depth(depth) * (reaching * part.interacting);
                            reaching *= part.attenuation;
                        }
                        sum * (1.0 / optics.interacting)
                    });
                let colour = transfer.colour(s.v_in + s_mid * (s.v_out - s.v_in));
                l += ((t * albedo * interacting) * colour) * (ls + ld);
                t *= attenuation;
                if t.max() < T_CUTOFF {
                    t = Rgb::BLACK;
                    return ControlFlow::Break(());
                }
                ControlFlow::Continue(())
            })
        });
    }
    let haze = l;
    if t == Rgb::BLACK {
        return Sample {
            radiance: l,
            haze,
            see_through: Rgb::BLACK,
        };
    }
    match (hit, shading) {
        (Some(hit), Some(shading)) => Sample {
            radiance: l + t * shading.radiance(medium, &hit, &ray),
            haze,
            see_through: Rgb::BLACK,
        },
        _ => Sample {
            radiance: l + t * background,
            haze,
            see_through: t,
        },
    }
}

/// The optical depth of a piece beyond which its direct light is taken at more than one
/// point: on a cube's jittered 6^3 lattice with tau up to 1.2 per piece, one median point per
/// piece left the direct light 0.56 % too dark on average against its closed form.
const DIRECT_DEPTH_STEP: f64 = 0.1;

/// How many parts of equal optical depth a piece of depth tau is cut into for its direct
/// light: ceil(tau / [`DIRECT_DEPTH_STEP`]), 1 to 16, each taken at its median collision
/// point and weighted by its interception probability, T_i (1 - exp(-tau / k)).
fn direct_parts(tau: f64) -> usize {
    ((tau / DIRECT_DEPTH_STEP).ceil() as usize).clamp(1, 16)
}

/// What a piece of optical depth tau > 0 does to a camera ray, from one interception
/// probability ([`interception`]).
#[derive(Debug, Clone, Copy, PartialEq)]
struct PieceOptics {
    tau: f64,
    /// 1 - exp(-tau), without cancellation for thin pieces.
    interacting: f64,
    /// exp(-tau), as 1 minus the above: within 2^-54 of it, so within 6e-8 relative where
    /// exp(-tau) >= T_CUTOFF (below that the ray stops either way).
    attenuation: f64,
}

impl PieceOptics {
    fn of(tau: f64) -> PieceOptics {
        let interacting = interception(tau);
        PieceOptics {
            tau,
            interacting,
            attenuation: 1.0 - interacting,
        }
    }

    /// The optical depth from the piece's start to its median collision point, where half
    /// of the interception probability lies before ([`median_depth`]). Only the direct light
    /// needs it, so it is not computed with the rest.
    fn median(&self) -> f64 {
        median_depth(self.tau, self.interacting)
    }
}

/// Renders the image by pass 2: see [`render_pixels`] for the sampling of each pixel.
pub fn render(
    medium: &dyn Medium,
    coefficients: Coefficients,
    gather: Gather,
    shading: Option<&SurfaceShading>,
    camera: &Camera,
    settings: &RenderSettings,
    progress: &(dyn Fn(u64) -> bool + Sync),
) -> (Image, RenderStats) {
    render_pixels(camera, settings, 0x05ee_d0f9_a552, progress, |ray, _| {
        radiance(
            medium,
            coefficients,
            gather,
            shading,
            settings.background,
            ray,
        )
    })
}

/// Every pixel's mean of `settings.spp` estimates `estimate(ray, rng)`: spp = 1 is one ray
/// through the pixel centre, more is stratified jitter on a ceil(sqrt(spp)) grid in the pixel.
/// Rows in parallel, one random stream per pixel (from the seed and `salt`), so the image does
/// not depend on the number of threads. The image's haze and see-through planes are the
/// means of the samples' `haze` (its largest channel) and `see_through`. `progress(n)` is
/// told of each row of n pixels done; once it returns false, the rows not yet begun are
/// left black and the stats say `stopped`.
///
/// Only the rows of `settings.rows` are rendered (the others are 0), except that adaptive
/// sampling at spp = 1 traces every lattice it needs, then keeps those rows alone.
///
/// With `settings.adaptive = Some(tol)` and spp = 1, a pixel's centre sample is traced or,
/// where the lattice around it is smooth, interpolated ([`centre_samples`]); traced ones are
/// the bits of the render without `adaptive`. With more, every pixel is first sampled once
/// at its centre, and a pixel keeps that one sample where it is smooth
/// ([`smooth_pixels`]): the others take their spp samples exactly as without `adaptive`, so
/// they are the same bits.
pub fn render_pixels(
    camera: &Camera,
    settings: &RenderSettings,
    salt: u64,
    progress: &(dyn Fn(u64) -> bool + Sync),
    estimate: impl Fn(Ray, &mut StdRng) -> Sample + Sync,
) -> (Image, RenderStats) {
    let start = Instant::now();
    let (w, h) = (camera.width, camera.height);
    let spp = settings.spp.max(1);
    let grid = f64::from(spp).sqrt().ceil() as u32;
    let stopped = AtomicBool::new(false);
    // One pixel's mean of n samples: radiance, haze, see-through.
    let pixel = |x: usize, y: usize, n: u32| -> [f32; 7] {
        let mut rng = stream_rng(settings.seed ^ salt, (y * w + x) as u64);
        let mut sum = Rgb::BLACK;
        let (mut haze, mut see_through) = (Rgb::BLACK, Rgb::BLACK);
        for s in 0..n {
            let (jx, jy) = if n == 1 {
                (0.5, 0.5)
            } else {
                let (i, j) = (s % grid, s / grid);
                (
                    (f64::from(i) + rng.random::<f64>()) / f64::from(grid),
                    (f64::from(j) + rng.random::<f64>()) / f64::from(grid),
                )
            };
            let sample = estimate(camera.ray(x as f64 + jx, y as f64 + jy), &mut rng);
            sum += sample.radiance;
            haze += sample.haze;
            see_through += sample.see_through;
        }
        let n = f64::from(n);
        let ([r, g, b], [tr, tg, tb]) = (
            (sum / n).0.map(|c| c as f32),
            (see_through / n).0.map(|c| c as f32),
        );
        [r, g, b, (haze / n).max() as f32, tr, tg, tb]
    };
    // Tells the progress of n more pixels done; false once it has asked to stop.
    let advance = |n: u64| {
        if !progress(n) {
            stopped.store(true, Ordering::Relaxed);
        }
        !stopped.load(Ordering::Relaxed)
    };
    // Rows of `value(x, y)` in parallel (those of `share`; the others are 0), `report`ing
    // each row to the progress.
    let rows = |value: &(dyn Fn(usize, usize) -> [f32; 7] + Sync), share: Part, report: bool| {
        (0..h)
            .into_par_iter()
            .map(|y| {
                if stopped.load(Ordering::Relaxed) || !share.owns(y as u64) {
                    return vec![[0.0; 7]; w];
                }
                let row: Vec<[f32; 7]> = (0..w).map(|x| value(x, y)).collect();
                advance(if report { w as u64 } else { 0 });
                row
            })
            .collect::<Vec<_>>()
            .concat()
    };
    let (pixels, camera_rays, refined, interpolated) = match settings.adaptive {
        None => (
            rows(&|x, y| pixel(x, y, spp), settings.rows, true),
            (w * h) as u64 * u64::from(spp),
            None,
            None,
        ),
        Some(tol) if spp == 1 => {
            let (mut centres, traced) = centre_samples(w, h, tol, &|x, y| pixel(x, y, 1), &advance);
            for (y, row) in centres.chunks_mut(w.max(1)).enumerate() {
                if !settings.rows.owns(y as u64) {
                    row.fill([0.0; 7]);
                }
            }
            let interpolated = (w * h) as u64 - traced;
            (centres, traced, Some(traced), Some(interpolated))
        }
        Some(tol) => {
            // Every row's centres (a pixel is smooth by its neighbours'), then the share's.
            let centres = rows(&|x, y| pixel(x, y, 1), Part::WHOLE, false);
            let smooth = smooth_pixels(&centres, w, h, tol);
            let pixels = rows(
                &|x, y| {
                    if smooth[y * w + x] {
                        centres[y * w + x]
                    } else {
                        pixel(x, y, spp)
                    }
                },
                settings.rows,
                true,
            );
            let refined = smooth.iter().filter(|s| !**s).count() as u64;
            (
                pixels,
                (w * h) as u64 + refined * u64::from(spp),
                Some(refined),
                None,
            )
        }
    };
    let image = Image {
        width: w,
        height: h,
        pixels: pixels.iter().flat_map(|p| [p[0], p[1], p[2]]).collect(),
        haze: pixels.iter().map(|p| p[3]).collect(),
        see_through: pixels.iter().flat_map(|p| [p[4], p[5], p[6]]).collect(),
    };
    let stats = RenderStats {
        camera_rays,
        seed: settings.seed,
        seconds: start.elapsed().as_secs_f64(),
        refined_pixels: refined,
        interpolated_pixels: interpolated,
        stopped: stopped.into_inner(),
    };
    (image, stats)
}

/// The share of the image's mean brightness below which differences do not count: what
/// [`smooth_pixels`] and [`centre_samples`] compare with in dark parts of the image; also
/// the floor of the see-through fractions' differences.
pub const ADAPTIVE_FLOOR: f64 = 0.01;

/// The spacing in pixels of the coarsest lattice of centre samples that adaptive sampling
/// traces ([`centre_samples`]).
pub const LATTICE_SPACING: usize = 8;

/// Whether two centre samples agree within `tol`: for each channel k of the radiance and, if
/// `planes`, of the haze and see-through planes too,
///   |a_k - b_k| <= tol * max(a_k, b_k, f),
/// with f = `floor` (a radiance) for the radiance and the haze, and [`ADAPTIVE_FLOOR`] for the
/// see-through fractions. With tol = 0 they agree only where they are equal.
fn agree(a: &[f32; 7], b: &[f32; 7], tol: f64, floor: f64, planes: bool) -> bool {
    (0..if planes { 7 } else { 3 }).all(|k| {
        let (a, b) = (f64::from(a[k]), f64::from(b[k]));
        let f = if k < 4 { floor } else { ADAPTIVE_FLOOR };
        (a - b).abs() <= tol * a.max(b).max(f)
    })
}

/// [`ADAPTIVE_FLOOR`] times the samples' mean largest channel of radiance.
fn brightness_floor(samples: &[[f32; 7]]) -> f64 {
    let sum: f64 = samples
        .iter()
        .map(|p| f64::from(p[0].max(p[1]).max(p[2])))
        .sum();
    ADAPTIVE_FLOOR * sum / samples.len().max(1) as f64
}

/// Which pixels are smooth, from one centre sample each (`centres`, w x h): a pixel is
/// smooth where its radiance [`agree`]s with each of its 8 neighbours' in the image, the
/// floor f being [`ADAPTIVE_FLOOR`] times the image's mean largest channel. Across a smooth
/// pixel the radiance varies by less than tol of itself between neighbouring centres, so its
/// centre sample is within about tol of its mean over the pixel; edges, the haze's thin parts
/// and the floor's far edge are not smooth and take every sample.
pub fn smooth_pixels(centres: &[[f32; 7]], w: usize, h: usize, tol: f64) -> Vec<bool> {
    let (xs, ys): (Vec<usize>, Vec<usize>) = ((0..w).collect(), (0..h).collect());
    let floor = brightness_floor(centres);
    smooth_on_lattice(centres, w, (&xs, &ys), |a, b| {
        agree(a, b, tol, floor, false)
    })
}

/// For each point (xs[i], ys[j]) of a lattice over an image `w` wide, row by row, whether it
/// agrees (`agree`) with each of its 8 neighbours on the lattice.
fn smooth_on_lattice(
    image: &[[f32; 7]],
    w: usize,
    (xs, ys): (&[usize], &[usize]),
    agree: impl Fn(&[f32; 7], &[f32; 7]) -> bool + Sync,
) -> Vec<bool> {
    let at = |i: usize, j: usize| &image[ys[j] * w + xs[i]];
    (0..xs.len() * ys.len())
        .into_par_iter()
        .map(|k| {
            let (i, j) = (k % xs.len(), k / xs.len());
            (j.saturating_sub(1)..(j + 2).min(ys.len())).all(|nj| {
                (i.saturating_sub(1)..(i + 2).min(xs.len())).all(|ni| agree(at(i, j), at(ni, nj)))
            })
        })
        .collect()
}

/// The lattice of spacing s along an axis of n > 0 pixels: 0, s, 2s, ... and n - 1.
fn lattice(s: usize, n: usize) -> Vec<usize> {
    let mut at: Vec<usize> = (0..n).step_by(s).collect();
    if at.last() != Some(&(n - 1)) {
        at.push(n - 1);
    }
    at
}

/// The lattice points around x: (i, j) with at[i] <= x <= at[j] and j = i where x is one.
fn around(at: &[usize], x: usize) -> (usize, usize) {
    let j = at.partition_point(|&a| a < x);
    if at[j] == x { (j, j) } else { (j - 1, j) }
}

/// Every pixel's centre sample, traced by `trace(x, y)` or interpolated, and how many were
/// traced. The lattice [`LATTICE_SPACING`] pixels apart (with the last row and column) is
/// traced; then on each lattice of half the spacing, down to every pixel, a new point takes
/// the bilinear interpolation of the coarser lattice's points around it (the corners of its
/// cell, or the ends of the edge it lies on) where each of them is smooth on that lattice
/// (its radiance, haze and see-through [`agree`] with its 8 neighbours' there, f from the
/// coarsest lattice's samples), and is traced otherwise. So a pixel is interpolated only
/// from points that agree within tol with everything one coarse step around them. `advance(n)` is told of each row's n new
/// points (all of them add up to w x h) and stops the work when it returns false.
fn centre_samples(
    w: usize,
    h: usize,
    tol: f64,
    trace: &(dyn Fn(usize, usize) -> [f32; 7] + Sync),
    advance: &(dyn Fn(u64) -> bool + Sync),
) -> (Vec<[f32; 7]>, u64) {
    let mut centres = vec![[0.0f32; 7]; w * h];
    let (mut xs, mut ys) = (lattice(LATTICE_SPACING, w), lattice(LATTICE_SPACING, h));
    let coarsest: Vec<Vec<[f32; 7]>> = ys
        .par_iter()
        .map(|&y| {
            if !advance(0) {
                return Vec::new();
            }
            let row = xs.iter().map(|&x| trace(x, y)).collect();
            advance(xs.len() as u64);
            row
        })
        .collect();
    for (&y, row) in ys.iter().zip(&coarsest) {
        for (&x, value) in xs.iter().zip(row) {
            centres[y * w + x] = *value;
        }
    }
    let mut traced = (xs.len() * ys.len()) as u64;
    let floor = brightness_floor(&coarsest.concat());
    let mut spacing = LATTICE_SPACING;
    while spacing > 1 && advance(0) {
        spacing /= 2;
        let (fine_xs, fine_ys) = (lattice(spacing, w), lattice(spacing, h));
        let smooth = smooth_on_lattice(&centres, w, (&xs, &ys), |a, b| {
            agree(a, b, tol, floor, true)
        });
        let at = |i: usize, j: usize| &centres[ys[j] * w + xs[i]];
        let new: Vec<Vec<(usize, [f32; 7], bool)>> = fine_ys
            .par_iter()
            .map(|&y| {
                if !advance(0) {
                    return Vec::new();
                }
                let (j0, j1) = around(&ys, y);
                let row: Vec<_> = fine_xs
                    .iter()
                    .filter_map(|&x| {
                        let (i0, i1) = around(&xs, x);
                        if i0 == i1 && j0 == j1 {
                            return None;
                        }
                        let corners = [(i0, j0), (i1, j0), (i0, j1), (i1, j1)];
                        if !corners.iter().all(|&(i, j)| smooth[j * xs.len() + i]) {
                            return Some((x, trace(x, y), true));
                        }
                        let share = |v: usize, lo: usize, hi: usize| {
                            if hi == lo {
                                0.0
                            } else {
                                (v - lo) as f64 / (hi - lo) as f64
                            }
                        };
                        let (fx, fy) = (share(x, xs[i0], xs[i1]), share(y, ys[j0], ys[j1]));
                        let mut value = [0.0f32; 7];
                        for (k, v) in value.iter_mut().enumerate() {
                            let edge = |j: usize| {
                                (1.0 - fx) * f64::from(at(i0, j)[k]) + fx * f64::from(at(i1, j)[k])
                            };
                            *v = ((1.0 - fy) * edge(j0) + fy * edge(j1)) as f32;
                        }
                        Some((x, value, false))
                    })
                    .collect();
                advance(row.len() as u64);
                row
            })
            .collect();
        for (&y, row) in fine_ys.iter().zip(&new) {
            for &(x, value, was_traced) in row {
                centres[y * w + x] = value;
                traced += u64::from(was_traced);
            }
        }
        (xs, ys) = (fine_xs, fine_ys);
    }
    (centres, traced)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::AtomicU64;

    /// [`centre_samples`] of `image(x, y)` (in the radiance's three channels) at w x h: the
    /// centres, what it traced, and what it told the progress.
    fn centres_of(
        w: usize,
        h: usize,
        tol: f64,
        image: impl Fn(usize, usize) -> f32 + Sync,
    ) -> (Vec<[f32; 7]>, u64, u64, u64) {
        let (calls, told) = (AtomicU64::new(0), AtomicU64::new(0));
        let trace = |x: usize, y: usize| {
            calls.fetch_add(1, Ordering::Relaxed);
            let v = image(x, y);
            [v, v, v, v, 1.0, 1.0, 1.0]
        };
        let advance = |n: u64| {
            told.fetch_add(n, Ordering::Relaxed);
            true
        };
        let (centres, traced) = centre_samples(w, h, tol, &trace, &advance);
        (centres, traced, calls.into_inner(), told.into_inner())
    }

    /// A linear ramp is interpolated exactly: only the coarsest lattice is traced (sides
    /// not multiples of its spacing), the rest is the ramp to rounding, and the progress is
    /// told of every pixel once.
    #[test]
    fn a_ramp_is_interpolated_from_the_coarsest_lattice() {
        let (w, h) = (45, 30);
        let ramp = |x: usize, y: usize| 1.0 + 0.001 * x as f32 + 0.0005 * y as f32;
        let (centres, traced, calls, told) = centres_of(w, h, 0.02, ramp);
        let lattice = (w.div_ceil(LATTICE_SPACING) + 1) * (h.div_ceil(LATTICE_SPACING) + 1);
        assert_eq!(
            (traced, calls, told),
            (lattice as u64, lattice as u64, (w * h) as u64)
        );
        for y in 0..h {
            for x in 0..w {
                let got = centres[y * w + x];
                assert!((got[0] - ramp(x, y)).abs() < 1e-6, "({x}, {y}): {got:?}");
                assert_eq!(got[4..], [1.0; 3]);
            }
        }
    }

    /// A step is never interpolated across: the centres are the image's, exactly, however
    /// the step falls between the lattice's points, and pixels away from it are interpolated.
    #[test]
    fn a_step_is_traced_where_it_falls() {
        let (w, h) = (64, 40);
        for edge in [5, 8, 13, 31, 32, 63] {
            let step = |x: usize, y: usize| if x + y / 4 < edge { 1.0 } else { 2.0 };
            let (centres, traced, calls, told) = centres_of(w, h, 0.01, step);
            assert_eq!((traced, told), (calls, (w * h) as u64));
            assert!(traced < (w * h) as u64 / 2, "edge {edge}: {traced} traced");
            for y in 0..h {
                for x in 0..w {
                    assert_eq!(centres[y * w + x][0], step(x, y), "edge {edge} ({x}, {y})");
                }
            }
        }
    }

    /// A step in the see-through plane alone (the radiance flat) is traced too: the planes
    /// are never interpolated across an edge the radiance does not show.
    #[test]
    fn a_step_in_the_see_through_plane_is_traced() {
        let (w, h) = (40, 24);
        let through = |x: usize| if x < 13 { 0.0 } else { 1.0 };
        let trace = |x: usize, _y: usize| {
            let t = through(x);
            [1.0, 1.0, 1.0, 0.5, t, t, t]
        };
        let (centres, traced) = centre_samples(w, h, 0.01, &trace, &|_| true);
        assert!(traced < (w * h) as u64 / 2, "{traced} traced");
        for y in 0..h {
            for x in 0..w {
                assert_eq!(centres[y * w + x][4], through(x), "({x}, {y})");
            }
        }
    }

    /// Images of one row or one column, and of one pixel, are sampled whole.
    #[test]
    fn thin_images_are_sampled_whole() {
        for (w, h) in [(1, 1), (1, 17), (23, 1), (2, 9)] {
            let (centres, traced, _, told) = centres_of(w, h, 0.5, |x, y| (x + y) as f32);
            assert_eq!(told, (w * h) as u64);
            assert!(traced >= 1 && traced <= (w * h) as u64);
            for y in 0..h {
                for x in 0..w {
                    assert!((centres[y * w + x][0] - (x + y) as f32).abs() < 1e-5);
                }
            }
        }
    }

    /// The attenuation, 1 minus the interception probability, against exp, from tau = 1e-300
    /// to an opaque piece (the interception probability and the median depth have their own
    /// tests in [`crate::optics::depth`]).
    #[test]
    fn a_piece_s_attenuation_is_one_minus_its_interception() {
        let mut tau = 1e-300;
        while tau < 60.0 {
            let p = PieceOptics::of(tau);
            assert_eq!(p.interacting, interception(tau));
            let exact = (-tau).exp();
            assert!((p.attenuation - exact).abs() <= f64::EPSILON / 2.0, "{tau}");
            if exact >= T_CUTOFF {
                assert!((p.attenuation - exact).abs() <= 6e-8 * exact, "{tau}");
            }
            tau *= 1.7;
        }
        let opaque = PieceOptics::of(f64::INFINITY);
        assert_eq!(
            (opaque.interacting, opaque.attenuation),
            (1.0, 0.0),
            "an opaque piece"
        );
        assert!((opaque.median() - std::f64::consts::LN_2).abs() < 1e-15);
    }
}
