//! Direct light from suns and lamps by shadow rays (the sky has none: it arrives through
//! pass 1, or as the radiance an escaping path sees). For each light: the unit direction w
//! toward it, and the irradiance it delivers on a plane facing it, E for a sun and
//! I(-w) / r^2 for a lamp, times the exact transmittance of the shadow ray through the
//! medium; zero when a surface blocks it. A coloured light delivers that times its colour C
//! per channel, and where absorption differs by channel each has its own transmittance.

use glam::DVec3;

use super::flight::transmittance;
use super::limits::T_CUTOFF;
use crate::accel::Ray;
use crate::colour::Rgb;
use crate::light::Light;
use crate::optics::medium::Medium;
use crate::surface::Surfaces;

pub struct DirectLight<'a> {
    pub lights: &'a [Light],
    pub surfaces: Option<&'a Surfaces>,
    /// Extinction at rho = 1 along the light's paths (the smallest channel's).
    pub sigma_t: f64,
    /// What each channel's extinction exceeds it by (0 where absorption is grey).
    pub extra: Rgb,
}

/// A sun or lamp as seen from a point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Incidence {
    /// Unit direction from the point toward the light.
    pub toward: DVec3,
    /// Distance to the light (infinite for a sun).
    pub distance: f64,
    /// Irradiance on a plane facing the light, before the medium: E, or I(-w) / r^2.
    pub irradiance: f64,
}

impl Incidence {
    /// The light seen from `point`; None for a sky, and for a lamp at the point itself.
    pub fn of(light: &Light, point: DVec3) -> Option<Incidence> {
        match *light {
            Light::Sun {
                direction,
                irradiance,
                ..
            } => Some(Incidence {
                toward: -DVec3::from(direction).normalize(),
                distance: f64::INFINITY,
                irradiance,
            }),
            Light::Lamp { position, .. } | Light::Goniometric { position, .. } => {
                let to = DVec3::from(position) - point;
                let distance = to.length();
                (distance > 0.0).then(|| {
                    let toward = to / distance;
                    Incidence {
                        toward,
                        distance,
                        irradiance: light.intensity_toward(-toward) / (distance * distance),
                    }
                })
            }
            Light::Sky { .. } => None,
        }
    }
}

/// Whether one of `surfaces` lies between `start` and the light seen as `incidence`.
pub fn surface_between(surfaces: Option<&Surfaces>, start: DVec3, incidence: &Incidence) -> bool {
    let shadow = Ray::new(start, incidence.toward);
    surfaces.is_some_and(|s| {
        s.intersect(&shadow, 0.0, incidence.distance * (1.0 - 1e-9))
            .is_some()
    })
}

impl DirectLight<'_> {
    /// Whether a surface lies between `start` and the light.
    pub fn blocked(&self, start: DVec3, incidence: &Incidence) -> bool {
        surface_between(self.surfaces, start, incidence)
    }

    /// Calls `visit(w, E T C)` for every sun and lamp seen from `start` for which `wanted(w)`
    /// holds (checked before any shadow ray is traced). `cell`: a cell of the medium known to
    /// hold `start` (a collision's), so the shadow rays need not locate it.
    pub fn for_each(
        &self,
        medium: &dyn Medium,
        start: DVec3,
        cell: Option<u32>,
        wanted: impl Fn(DVec3) -> bool,
        mut visit: impl FnMut(DVec3, Rgb),
    ) {
        for light in self.lights {
            let Some(incidence) = Incidence::of(light, start) else {
                continue;
            };
            if incidence.irradiance <= 0.0
                || !wanted(incidence.toward)
                || self.blocked(start, &incidence)
            {
                continue;
            }
            let shadow = Ray::new(start, incidence.toward);
            let through = |sigma_t: f64| {
                transmittance(
                    medium,
                    sigma_t,
                    shadow,
                    (0.0, incidence.distance),
                    cell,
                    T_CUTOFF,
                )
            };
            let t = if self.extra == Rgb::BLACK {
                Rgb::grey(if self.sigma_t > 0.0 {
                    through(self.sigma_t)
                } else {
                    1.0
                })
            } else {
                // One shadow ray at the least positive extinction; the other channels see
                // its transmittance raised to their ratio to it (its cut-off holds for them).
                let sigma_t = Rgb::grey(self.sigma_t) + self.extra;
                let least = sigma_t
                    .0
                    .into_iter()
                    .filter(|&s| s > 0.0)
                    .fold(f64::INFINITY, f64::min);
                let base = through(least);
                sigma_t.map(|s| if s > 0.0 { base.powf(s / least) } else { 1.0 })
            };
            if t.max() > 0.0 {
                visit(
                    incidence.toward,
                    (incidence.irradiance * t) * light.colour(),
                );
            }
        }
    }
}
