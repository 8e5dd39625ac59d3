//! Direct light from suns and lamps by shadow rays (the sky has none: it arrives through
//! pass 1, or as the radiance an escaping path sees). For each light: the unit direction w
//! toward it, and the irradiance it delivers on a plane facing it, E for a sun and
//! I(-w) / r^2 for a lamp, times the exact transmittance of the shadow ray through the
//! medium; zero when a surface blocks it.

use glam::DVec3;

use super::flight::transmittance;
use super::render::T_CUTOFF;
use crate::accel::Ray;
use crate::light::Light;
use crate::optics::medium::Medium;
use crate::surface::Surfaces;

pub struct DirectLight<'a> {
    pub lights: &'a [Light],
    pub surfaces: Option<&'a Surfaces>,
    /// Extinction at rho = 1 along the light's paths.
    pub sigma_t: f64,
}

impl DirectLight<'_> {
    /// Calls `visit(w, E T)` for every sun and lamp seen from `start` for which `wanted(w)`
    /// holds (checked before any shadow ray is traced).
    pub fn for_each(
        &self,
        medium: &dyn Medium,
        start: DVec3,
        wanted: impl Fn(DVec3) -> bool,
        mut visit: impl FnMut(DVec3, f64),
    ) {
        for light in self.lights {
            let (w, distance, irradiance) = match *light {
                Light::Sun {
                    direction,
                    irradiance,
                } => (
                    -DVec3::from(direction).normalize(),
                    f64::INFINITY,
                    irradiance,
                ),
                Light::Lamp { position, .. } => {
                    let to = DVec3::from(position) - start;
                    let distance = to.length();
                    if distance == 0.0 {
                        continue;
                    }
                    let w = to / distance;
                    (
                        w,
                        distance,
                        light.intensity_toward(-w) / (distance * distance),
                    )
                }
                Light::Sky { .. } => continue,
            };
            if irradiance <= 0.0 || !wanted(w) {
                continue;
            }
            let shadow = Ray::new(start, w);
            if self
                .surfaces
                .is_some_and(|s| s.intersect(&shadow, 0.0, distance * (1.0 - 1e-9)).is_some())
            {
                continue;
            }
            let t = if self.sigma_t > 0.0 {
                transmittance(medium, self.sigma_t, shadow, 0.0, distance, T_CUTOFF)
            } else {
                1.0
            };
            if t > 0.0 {
                visit(w, irradiance * t);
            }
        }
    }
}
