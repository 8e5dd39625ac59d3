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
//! The interpolation error is second order in the cell size times the curvature of tau_l.

use glam::DVec3;
use rayon::prelude::*;

use super::direct::{DirectLight, Incidence};
use super::flight::optical_depth;
use crate::accel::Ray;
use crate::light::Light;
use crate::optics::medium::{Medium, NodeWeights};
use crate::optics::phase::Phase;

/// Optical depth beyond which a node counts as fully shadowed (exp(-50) ~ 2e-22).
const DEPTH_LIMIT: f64 = 50.0;

/// The optical depth from every node to each sun and lamp.
#[derive(Debug, Clone)]
pub struct NodeShadows {
    lights: Vec<(Light, Vec<f32>)>,
    /// Shadow rays traced (one per used node and light).
    pub shadow_rays: u64,
}

impl NodeShadows {
    /// One shadow ray per used node and sun or lamp, in parallel (each node on its own, so
    /// the result does not depend on the number of threads).
    pub fn build(medium: &dyn Medium, direct: &DirectLight) -> NodeShadows {
        let sites = medium.node_sites();
        let used = sites.iter().filter(|n| n.is_some()).count() as u64;
        let mut lights = Vec::new();
        for light in direct.lights {
            if matches!(light, Light::Sky { .. }) {
                continue;
            }
            let depth: Vec<f32> = sites
                .par_iter()
                .map(|site| {
                    let Some(site) = site else { return 0.0 };
                    let start = site.start();
                    let Some(incidence) = Incidence::of(light, start) else {
                        return 0.0;
                    };
                    if direct.blocked(start, &incidence) {
                        return f32::INFINITY;
                    }
                    if direct.sigma_t <= 0.0 {
                        return 0.0;
                    }
                    let shadow = Ray::new(start, incidence.toward);
                    let tau = optical_depth(
                        medium,
                        direct.sigma_t,
                        shadow,
                        (0.0, incidence.distance),
                        Some(site.cell),
                        DEPTH_LIMIT,
                    );
                    if tau > DEPTH_LIMIT {
                        f32::INFINITY
                    } else {
                        tau as f32
                    }
                })
                .collect();
            lights.push((*light, depth));
        }
        let shadow_rays = used * lights.len() as u64;
        NodeShadows {
            lights,
            shadow_rays,
        }
    }

    /// Shadows read back (see [`super::illumination::Illumination::load`]).
    pub fn from_depths(lights: Vec<(Light, Vec<f32>)>) -> NodeShadows {
        NodeShadows {
            lights,
            shadow_rays: 0,
        }
    }

    /// Each sun and lamp with the optical depth from every node to it (0 for unused nodes).
    pub fn optical_depths(&self) -> impl Iterator<Item = (&Light, &[f32])> {
        self.lights.iter().map(|(l, d)| (l, d.as_slice()))
    }

    /// Whether there is any sun or lamp.
    pub fn is_empty(&self) -> bool {
        self.lights.is_empty()
    }

    /// sum_l p(-w_l . w_eye) E_l(x) exp(-tau_l(x)) at x in the cell whose node weights are
    /// `weights`, seen along unit `toward_eye` (W / m^2 / sr per unit sigma_s path).
    pub fn in_scattered(
        &self,
        phase: &Phase,
        weights: &NodeWeights,
        x: DVec3,
        toward_eye: DVec3,
    ) -> f64 {
        let mut total = 0.0;
        for (light, depth) in &self.lights {
            let Some(incidence) = Incidence::of(light, x) else {
                continue;
            };
            if incidence.irradiance <= 0.0 {
                continue;
            }
            let blocked = weights.iter().any(|(n, _)| depth[n as usize].is_infinite());
            let transmittance = if blocked {
                weights
                    .iter()
                    .map(|(n, w)| w * (-f64::from(depth[n as usize])).exp())
                    .sum()
            } else {
                (-weights.interpolate(depth)).exp()
            };
            total += phase.value(-incidence.toward.dot(toward_eye))
                * incidence.irradiance
                * transmittance;
        }
        total
    }

    pub fn memory_bytes(&self) -> usize {
        self.lights.iter().map(|(_, d)| d.capacity() * 4).sum()
    }
}
