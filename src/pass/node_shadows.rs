//! Direct single scattering for pass 2: light that reaches a point of the medium straight
//! from a sun or lamp. pass 1 stores only light that has scattered or bounced before, as it
//! does on surfaces, and pass 2 adds, for each piece of a camera ray with optical depth tau
//! starting at transmittance T,
//!   L += T albedo (1 - exp(-tau)) sum_l p(-w_l . w_eye) E_l(x) exp(-tau_l(x)),
//! at the piece's median collision point x (where the optical depth from the piece's start is
//! ln 2 - ln(1 + exp(-tau)), half of the piece's interception probability), with E_l the
//! light's irradiance before the medium (exact at x) and tau_l(x) the optical depth from x to
//! the light. tau_l is computed once per node by a shadow ray with exact transmittance
//! (infinite where a surface blocks it), started a hair inside a cell of the node (the limit
//! from inside, also for a node on the boundary whose ray runs along a boundary face), and
//! interpolated in each cell like the field, so
//! shadows in the haze have the mesh's resolution, not the optical voxels'. Where a node of
//! the cell is blocked, exp(-tau_l) is interpolated instead (a soft edge one cell wide).
//! The interpolation error is second order in the cell size times the curvature of tau_l,
//! which is large where the light grazes the medium's boundary (tau_l grows as the square
//! root of the depth below a terminator) and where a shadow's edge crosses a cell. There the
//! interpolation is replaced: every cell is tested once at its centre, c, against an exact
//! shadow ray, and where |exp(-tau_l(c)) - interpolated| > [`REFINE_TOLERANCE`] the cell is
//! refined for that light: pass 2 traces an exact shadow ray from each of its points. On a
//! uniform ball under a sun this removed a ring along the silhouette 1.9 % too bright (at
//! albedo 0.1, where almost all light is single-scattered).

use glam::DVec3;

use crate::colour::Rgb;
use rayon::prelude::*;

use super::direct::{DirectLight, Incidence, surface_between};
use super::share::{Part, Together};
use crate::accel::Ray;
use crate::light::Light;
use crate::optics::medium::{Medium, NodeWeights};
use crate::optics::phase::Phase;
use crate::surface::Surfaces;

/// Optical depth beyond which a node counts as fully shadowed (exp(-50) ~ 2e-22).
const DEPTH_LIMIT: f64 = 50.0;

/// How far (in transmittance) the interpolation may miss an exact shadow ray at a cell's
/// centre before the cell is refined (see the module's notes).
pub const REFINE_TOLERANCE: f64 = 0.01;

/// The optical depth from every node to each sun and lamp, and the cells where pass 2 traces
/// exact shadow rays instead.
#[derive(Debug, Clone)]
pub struct NodeShadows {
    lights: Vec<(Light, Vec<f32>)>,
    /// Per light, one bit per cell of the medium: set where the cell is refined.
    refined: Vec<Vec<u64>>,
    /// Pass 1's sampling extinction at density 1, which the depths are of.
    sigma_t: f64,
    /// sigma_t,c / sigma_t per channel: the depths are pass 1's sampling extinction's, and a
    /// channel that absorbs more sees them scaled (white where absorption is grey).
    ratio: Rgb,
    /// Shadow rays traced from the nodes: one per used node and light (0 for depths read
    /// back).
    pub shadow_rays: u64,
    /// Shadow rays traced from cells' centres to test the interpolation: one per tested cell
    /// and light.
    pub cell_tests: u64,
    /// Cells refined, summed over the lights.
    pub refined_cells: u64,
}

impl NodeShadows {
    /// One shadow ray per used node and sun or lamp, in parallel (each node on its own, so
    /// the result does not depend on the number of threads).
    pub fn build(medium: &dyn Medium, direct: &DirectLight) -> NodeShadows {
        NodeShadows::build_together(medium, direct, None)
    }

    /// [`NodeShadows::build`] shared among processes (`together`): each traces the nodes and
    /// tests the cells of its part (interleaved, [`Part::owns`]) and the results are added,
    /// the same bits as one process's.
    pub fn build_together(
        medium: &dyn Medium,
        direct: &DirectLight,
        together: Option<&dyn Together>,
    ) -> NodeShadows {
        let part = together.map_or(Part::WHOLE, |t| t.part());
        let sites = medium.node_sites();
        let used = sites.iter().filter(|n| n.is_some()).count() as u64;
        let mut lights = Vec::new();
        for light in direct.lights {
            if matches!(light, Light::Sky { .. }) {
                continue;
            }
            let mut depth: Vec<f32> = sites
                .par_iter()
                .enumerate()
                .map(|(node, site)| {
                    let Some(site) = site.as_ref().filter(|_| part.owns(node as u64)) else {
                        return 0.0;
                    };
                    depth_to(
                        medium,
                        direct.surfaces,
                        direct.sigma_t,
                        light,
                        site.start(),
                        site.cell,
                    ) as f32
                })
                .collect();
            if let Some(together) = together {
                together.add_floats(&mut depth);
            }
            lights.push((light.clone(), depth));
        }
        let shadow_rays = used * lights.len() as u64;
        let mut shadows = NodeShadows::from_depths(lights);
        shadows.shadow_rays = shadow_rays;
        shadows.for_medium(medium, direct, together)
    }

    /// Depths alone, for grey absorption and without refined cells until the build finds
    /// them (or [`NodeShadows::with_refined`] gives those read back with them).
    pub fn from_depths(lights: Vec<(Light, Vec<f32>)>) -> NodeShadows {
        NodeShadows {
            refined: vec![Vec::new(); lights.len()],
            lights,
            sigma_t: 0.0,
            ratio: WHITE_RATIO,
            shadow_rays: 0,
            cell_tests: 0,
            refined_cells: 0,
        }
    }

    /// The depths made ready for pass 2 through `medium` and `direct`: seen through its
    /// absorption per channel, with the cells where the interpolation misses an exact shadow
    /// ray at their centre refined (one shadow ray per cell and light whose nodes' depths
    /// differ, in parallel, each cell on its own).
    /// Shared among processes as [`NodeShadows::build_together`] shares the nodes.
    fn for_medium(
        mut self,
        medium: &dyn Medium,
        direct: &DirectLight,
        together: Option<&dyn Together>,
    ) -> NodeShadows {
        let part = together.map_or(Part::WHOLE, |t| t.part());
        self.sigma_t = direct.sigma_t;
        let centres = medium.cell_centres();
        for ((light, depth), refined) in self.lights.iter().zip(&mut self.refined) {
            let tested: Vec<(bool, bool)> = centres
                .par_iter()
                .enumerate()
                .map(|(cell, &centre)| {
                    if !part.owns(cell as u64) {
                        return (false, false);
                    }
                    let weights = medium.node_weights(cell as u32, centre);
                    // Equal depths at every corner: a cell in the light's full view (or in the
                    // shadow of a uniform layer); a kink's ridge between corners of equal
                    // depth is tested.
                    let first = depth[weights.nodes[0] as usize];
                    if weights.iter().all(|(n, _)| depth[n as usize] == first) {
                        return (false, false);
                    }
                    let interpolated = transmittance(&weights, depth, 1.0);
                    let exact = exact_transmittance(
                        medium,
                        direct.surfaces,
                        direct.sigma_t,
                        light,
                        centre,
                        cell as u32,
                    );
                    (true, (exact - interpolated).abs() > REFINE_TOLERANCE)
                })
                .collect();
            let mut counts = [
                tested.iter().filter(|t| t.0).count() as u64,
                tested.iter().filter(|t| t.1).count() as u64,
            ];
            *refined = vec![0u64; centres.len().div_ceil(64)];
            for (cell, _) in tested.iter().enumerate().filter(|(_, t)| t.1) {
                refined[cell / 64] |= 1 << (cell % 64);
            }
            if let Some(together) = together {
                // Each cell's bit is set by one process alone: the sum of the words is
                // their union.
                together.add_counts(refined);
                together.add_counts(&mut counts);
            }
            self.cell_tests += counts[0];
            self.refined_cells += counts[1];
        }
        self.with_absorption(direct)
    }

    /// Shadows read back with their refined cells (one word list per light), made ready for
    /// pass 2 through `direct` without testing any cell again.
    pub fn with_refined(mut self, refined: Vec<Vec<u64>>) -> NodeShadows {
        self.refined_cells = refined
            .iter()
            .flatten()
            .map(|w| u64::from(w.count_ones()))
            .sum();
        self.refined = refined;
        self
    }

    /// Read-back shadows made ready for pass 2 through `direct`: its extinction and its
    /// absorption per channel (the refined cells came with them).
    pub fn for_saved(mut self, direct: &DirectLight) -> NodeShadows {
        self.sigma_t = direct.sigma_t;
        self.with_absorption(direct)
    }

    /// Each light's refined cells, one bit per cell (as saved).
    pub fn refined_words(&self) -> impl Iterator<Item = &[u64]> {
        self.refined.iter().map(Vec::as_slice)
    }

    /// The same depths seen through `direct`'s absorption per channel.
    fn with_absorption(mut self, direct: &DirectLight) -> NodeShadows {
        self.ratio = if direct.extra == Rgb::BLACK || direct.sigma_t <= 0.0 {
            WHITE_RATIO
        } else {
            (Rgb::grey(direct.sigma_t) + direct.extra) / direct.sigma_t
        };
        self
    }

    /// Each sun and lamp with the optical depth from every node to it (0 for unused nodes).
    pub fn optical_depths(&self) -> impl Iterator<Item = (&Light, &[f32])> {
        self.lights.iter().map(|(l, d)| (l, d.as_slice()))
    }

    /// Whether there is any sun or lamp.
    pub fn is_empty(&self) -> bool {
        self.lights.is_empty()
    }

    /// The direct in-scattering seen along one camera ray toward unit `toward_eye`: a sun's
    /// phase value and irradiance, p(-w_l . w_eye) E_l, do not change along the ray, so they
    /// are found once here (for the first [`KEPT_LIGHTS`] lights) instead of at every point.
    /// `medium` and `surfaces` are those the shadows were made for: refined cells trace
    /// their shadow rays through them.
    pub fn along<'a>(
        &'a self,
        phase: Phase,
        toward_eye: DVec3,
        medium: &'a dyn Medium,
        surfaces: Option<&'a Surfaces>,
    ) -> RayShadows<'a> {
        let mut kept = [Kept::PerPoint; KEPT_LIGHTS];
        for (k, (light, _)) in kept.iter_mut().zip(&self.lights) {
            if let Light::Sun { .. } = light {
                // A sun looks the same from every point.
                *k =
                    seen_from(light, DVec3::ZERO, &phase, toward_eye).map_or(Kept::Dark, Kept::Sun);
            }
        }
        RayShadows {
            shadows: self,
            phase,
            toward_eye,
            kept,
            medium,
            surfaces,
        }
    }

    /// Whether pass 2 traces exact shadow rays toward light `l` in `cell`.
    #[inline]
    fn is_refined(&self, l: usize, cell: u32) -> bool {
        let cell = cell as usize;
        self.refined[l]
            .get(cell / 64)
            .is_some_and(|bits| bits >> (cell % 64) & 1 == 1)
    }

    pub fn memory_bytes(&self) -> usize {
        self.lights
            .iter()
            .map(|(_, d)| d.capacity() * 4)
            .sum::<usize>()
            + self.refined.iter().map(|r| r.capacity() * 8).sum::<usize>()
    }
}

/// Lights whose constant part a camera ray keeps; further lights are evaluated at every point.
const KEPT_LIGHTS: usize = 8;

/// What [`NodeShadows::along`] keeps of a light for one camera ray.
#[derive(Debug, Clone, Copy)]
enum Kept {
    /// p(-w_l . w_eye) E_l of a sun.
    Sun(f64),
    /// A sun that delivers nothing.
    Dark,
    /// A lamp (its direction and irradiance change along the ray), or a light past
    /// [`KEPT_LIGHTS`]: evaluated at every point.
    PerPoint,
}

/// The direct in-scattering along one camera ray (see [`NodeShadows::along`]).
pub struct RayShadows<'a> {
    shadows: &'a NodeShadows,
    phase: Phase,
    toward_eye: DVec3,
    kept: [Kept; KEPT_LIGHTS],
    medium: &'a dyn Medium,
    surfaces: Option<&'a Surfaces>,
}

impl RayShadows<'_> {
    /// sum_l p(-w_l . w_eye) E_l(x) exp(-tau_l(x)) C_l at x in `cell`, whose node weights at x
    /// are `weights` (W / m^2 / sr per unit sigma_s path), C_l the light's colour; tau_l
    /// interpolated, or exact where the cell is refined for light l.
    #[inline]
    pub fn at(&self, cell: u32, weights: &NodeWeights, x: DVec3) -> Rgb {
        let mut total = Rgb::BLACK;
        for (l, (light, depth)) in self.shadows.lights.iter().enumerate() {
            let factor = match self.kept.get(l).copied().unwrap_or(Kept::PerPoint) {
                Kept::Sun(factor) => factor,
                Kept::Dark => continue,
                Kept::PerPoint => match seen_from(light, x, &self.phase, self.toward_eye) {
                    Some(factor) => factor,
                    None => continue,
                },
            };
            let seen = if self.shadows.is_refined(l, cell) {
                let exact = exact_transmittance(
                    self.medium,
                    self.surfaces,
                    self.shadows.sigma_t,
                    light,
                    x,
                    cell,
                );
                // exp(-r tau) from exp(-tau): 1 exactly leaves grey bits alone.
                self.shadows
                    .ratio
                    .map(|r| factor * if r == 1.0 { exact } else { exact.powf(r) })
            } else if self.shadows.ratio == WHITE_RATIO {
                Rgb::grey(factor * transmittance(weights, depth, 1.0))
            } else {
                self.shadows
                    .ratio
                    .map(|r| factor * transmittance(weights, depth, r))
            };
            total += seen * light.colour();
        }
        total
    }
}

/// p(-w_l . w_eye) E_l of a light seen from x along unit `toward_eye`, before the medium;
/// None where it sends nothing (a sky, a lamp at x itself, no irradiance).
fn seen_from(light: &Light, x: DVec3, phase: &Phase, toward_eye: DVec3) -> Option<f64> {
    let incidence = Incidence::of(light, x)?;
    if incidence.irradiance <= 0.0 {
        return None;
    }
    Some(phase.value(-incidence.toward.dot(toward_eye)) * incidence.irradiance)
}

/// exp(-tau_l(x)) by a shadow ray from x (in `cell`) toward `light`, through the medium with
/// extinction `sigma_t` at density 1: 0 where a surface blocks it or past [`DEPTH_LIMIT`],
/// 1 for a sky or a lamp at x (the caller gives them no light).
fn exact_transmittance(
    medium: &dyn Medium,
    surfaces: Option<&Surfaces>,
    sigma_t: f64,
    light: &Light,
    x: DVec3,
    cell: u32,
) -> f64 {
    (-depth_to(medium, surfaces, sigma_t, light, x, cell)).exp()
}

/// The optical depth tau_l from `start` (in `cell`) to `light` by one exact shadow ray
/// through the medium with extinction `sigma_t` at density 1: infinite where a surface
/// blocks it or past [`DEPTH_LIMIT`], 0 for a sky, a lamp at `start` or sigma_t = 0 (the
/// node shadows' depth and the refined cells' transmittance, exp(-tau_l), both come from it).
fn depth_to(
    medium: &dyn Medium,
    surfaces: Option<&Surfaces>,
    sigma_t: f64,
    light: &Light,
    start: DVec3,
    cell: u32,
) -> f64 {
    let Some(incidence) = Incidence::of(light, start) else {
        return 0.0;
    };
    if surface_between(surfaces, start, &incidence) {
        return f64::INFINITY;
    }
    if sigma_t <= 0.0 {
        return 0.0;
    }
    let tau = medium.optical_depth(
        sigma_t,
        Ray::new(start, incidence.toward),
        (0.0, incidence.distance),
        Some(cell),
        DEPTH_LIMIT,
    );
    if tau > DEPTH_LIMIT {
        f64::INFINITY
    } else {
        tau
    }
}

/// Grey absorption's ratio.
const WHITE_RATIO: Rgb = Rgb::WHITE;

/// The transmittance to a light at a point with node weights w_i, from the nodes' optical
/// depths tau_i: exp(-sum w_i tau_i), or sum w_i exp(-tau_i) where a node is blocked
/// (tau_i infinite), which keeps the edge of a surface's shadow one cell wide. The depths
/// are read once for the sum and the test of blocking.
/// The depths are scaled by `r` (a channel that absorbs r times more; 1 exactly leaves
/// them, and the bits, as they are).
#[inline]
fn transmittance(weights: &NodeWeights, depth: &[f32], r: f64) -> f64 {
    let mut sum = 0.0;
    let mut blocked = false;
    for (n, w) in weights.iter() {
        let tau = depth[n as usize];
        blocked |= tau.is_infinite();
        sum += w * f64::from(tau);
    }
    if blocked {
        weights
            .iter()
            .map(|(n, w)| w * (-r * f64::from(depth[n as usize])).exp())
            .sum()
    } else {
        (-r * sum).exp()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::light::Spot;

    /// The medium of shadows read back without one: no cell is refined, so nothing walks it.
    struct Unwalked;

    impl Medium for Unwalked {
        fn bounds(&self) -> crate::geometry::Bounds {
            unreachable!("no cell is refined")
        }
        fn transfer(&self) -> &crate::field::Transfer {
            unreachable!("no cell is refined")
        }
        fn walk(
            &self,
            _: Ray,
            _: f64,
            _: f64,
            _: Option<u32>,
            _: &mut dyn FnMut(&crate::accel::Segment) -> std::ops::ControlFlow<()>,
        ) {
            unreachable!("no cell is refined")
        }
        fn fingerprint(&self) -> u64 {
            unreachable!("no cell is refined")
        }
        fn node_sites(&self) -> Vec<Option<crate::optics::medium::NodeSite>> {
            unreachable!("no cell is refined")
        }
        fn node_weights(&self, _: u32, _: DVec3) -> NodeWeights {
            unreachable!("no cell is refined")
        }
    }

    /// The per-point definition that [`RayShadows::at`] keeps part of per ray.
    fn in_scattered(
        shadows: &NodeShadows,
        phase: &Phase,
        weights: &NodeWeights,
        x: DVec3,
        toward_eye: DVec3,
    ) -> Rgb {
        let mut total = Rgb::BLACK;
        for (light, depth) in &shadows.lights {
            let Some(incidence) = Incidence::of(light, x) else {
                continue;
            };
            if incidence.irradiance <= 0.0 {
                continue;
            }
            total += (phase.value(-incidence.toward.dot(toward_eye))
                * incidence.irradiance
                * transmittance(weights, depth, 1.0))
                * light.colour();
        }
        total
    }

    /// Ten lights (past the eight a ray keeps): suns, a dark sun, lamps and a spot, some of
    /// them blocked at a node; every point along many rays gives the definition's bits.
    #[test]
    fn a_ray_keeps_the_suns_constant_part_bit_for_bit() {
        let nodes = 6;
        let lights: Vec<(Light, Vec<f32>)> = (0..10)
            .map(|l| {
                // Coloured lights, and white ones.
                let color = if l < 5 {
                    Rgb([1.0, 0.1 * l as f64, 0.5])
                } else {
                    Rgb::WHITE
                };
                let light = match l % 4 {
                    0 | 3 => Light::Sun {
                        direction: [0.3 - 0.1 * l as f64, -1.0, 0.2 * l as f64],
                        irradiance: if l == 3 { 0.0 } else { 1.5 + l as f64 },
                        color,
                    },
                    1 => Light::Lamp {
                        position: [0.5, 2.0 + l as f64, -0.5],
                        intensity: 4.0,
                        spot: None,
                        color,
                    },
                    _ => Light::Lamp {
                        position: [-1.0, 0.5, 3.0],
                        intensity: 9.0,
                        spot: Some(Spot {
                            axis: [0.2, 0.1, -1.0],
                            angle: 50.0,
                            exponent: 3.0,
                        }),
                        color,
                    },
                };
                let depth = (0..nodes)
                    .map(|n| {
                        if (n + l) % 7 == 0 {
                            f32::INFINITY
                        } else {
                            0.1 * (n * l) as f32
                        }
                    })
                    .collect();
                (light, depth)
            })
            .collect();
        let shadows = NodeShadows::from_depths(lights);
        let phase = Phase::haze();
        let mut compared = 0;
        for r in 0..40 {
            let a = f64::from(r) * 0.7;
            let toward_eye = DVec3::new(a.cos(), (0.3 * a).sin(), a.sin()).normalize();
            let along = shadows.along(phase, toward_eye, &Unwalked, None);
            for i in 0..25 {
                let x = DVec3::new(
                    0.1 * f64::from(i),
                    0.02 * f64::from(r),
                    -0.05 * f64::from(i),
                );
                let mut weights = NodeWeights {
                    count: 4,
                    ..Default::default()
                };
                for k in 0..4 {
                    weights.nodes[k] = ((r as usize + i as usize + k) % nodes) as u32;
                    weights.weights[k] = [0.1, 0.2, 0.3, 0.4][(k + i as usize) % 4];
                }
                let expected = in_scattered(&shadows, &phase, &weights, x, toward_eye);
                let bits = |c: Rgb| c.0.map(f64::to_bits);
                assert_eq!(bits(along.at(0, &weights, x)), bits(expected));
                assert!(expected.min() > 0.0);
                compared += 1;
            }
        }
        assert_eq!(compared, 1000);
    }
}
