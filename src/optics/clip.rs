//! Selection in space, as ParaView's Clip does: the haze is kept inside the intersection of
//! half-spaces (`--clip-plane`, each keeping the side its normal points to, and `--clip-box`,
//! six of them) and is 0 outside. The region is convex, so a ray meets it in one interval,
//!   t in [max over planes with n.d > 0 of -s/(n.d), min over planes with n.d < 0 of -s/(n.d)],
//! s = n.(o - p) for the ray o + t d and the plane through p with normal n (a plane the ray
//! runs parallel to keeps all of it or none). Media walk only that interval, so a tet that
//! straddles a plane is cut exactly where the ray crosses it (the value is linear along the
//! cut segment as along any other).

use glam::DVec3;

use crate::accel::Ray;
use crate::error::{Error, Result};
use crate::hash::Fnv1a;

/// The points x with (x - point) . normal >= 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HalfSpace {
    pub point: DVec3,
    pub normal: DVec3,
}

/// The intersection of half-spaces the haze is kept in.
#[derive(Debug, Clone, PartialEq)]
pub struct ClipRegion {
    planes: Vec<HalfSpace>,
}

impl ClipRegion {
    /// A region from half-spaces, each with a finite point and a finite non-zero normal
    /// (normalised here). None where there are none.
    pub fn new(planes: Vec<HalfSpace>) -> Result<Option<ClipRegion>> {
        let mut kept = Vec::with_capacity(planes.len());
        for (i, h) in planes.into_iter().enumerate() {
            let length = h.normal.length();
            if !(h.point.is_finite() && h.normal.is_finite() && length > 0.0) {
                return Err(Error::Usage(format!(
                    "clip plane {}: point {} and normal {}: both finite, the normal not zero",
                    i + 1,
                    h.point,
                    h.normal
                )));
            }
            kept.push(HalfSpace {
                point: h.point,
                normal: h.normal / length,
            });
        }
        Ok((!kept.is_empty()).then_some(ClipRegion { planes: kept }))
    }

    /// The six half-spaces of the box [min, max] (min < max on every axis).
    pub fn box_planes(min: DVec3, max: DVec3) -> Result<Vec<HalfSpace>> {
        if !(min.is_finite() && max.is_finite() && min.cmplt(max).all()) {
            return Err(Error::Usage(format!(
                "clip box {min} to {max}: finite corners, the first below the second on every axis"
            )));
        }
        Ok([DVec3::X, DVec3::Y, DVec3::Z]
            .into_iter()
            .flat_map(|axis| {
                [
                    HalfSpace {
                        point: min,
                        normal: axis,
                    },
                    HalfSpace {
                        point: max,
                        normal: -axis,
                    },
                ]
            })
            .collect())
    }

    pub fn planes(&self) -> &[HalfSpace] {
        &self.planes
    }

    /// The part of [t_min, t_max] along `ray` inside the region (see the module doc); None
    /// where the ray misses it there.
    #[inline]
    pub fn span(&self, ray: &Ray, mut t_min: f64, mut t_max: f64) -> Option<(f64, f64)> {
        for h in &self.planes {
            let s = h.normal.dot(ray.origin - h.point);
            let d = h.normal.dot(ray.direction);
            if d > 0.0 {
                t_min = t_min.max(-s / d);
            } else if d < 0.0 {
                t_max = t_max.min(-s / d);
            } else if s < 0.0 {
                return None;
            }
        }
        (t_min < t_max).then_some((t_min, t_max))
    }

    /// Whether p lies in the region.
    pub fn contains(&self, p: DVec3) -> bool {
        self.planes.iter().all(|h| h.normal.dot(p - h.point) >= 0.0)
    }

    /// Adds the planes to a fingerprint.
    pub fn hash_into(&self, hash: &mut Fnv1a) {
        for h in &self.planes {
            for v in [h.point, h.normal] {
                hash.f64(v.x).f64(v.y).f64(v.z);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The span is where the ray's points lie in every half-space: checked against the
    /// points themselves along random rays through a box and two slanted planes.
    #[test]
    fn a_ray_s_span_is_where_its_points_are_inside() {
        let mut planes =
            ClipRegion::box_planes(DVec3::new(-1.0, -0.5, 0.0), DVec3::new(1.0, 0.5, 2.0)).unwrap();
        planes.push(HalfSpace {
            point: DVec3::new(0.2, 0.0, 0.0),
            normal: DVec3::new(1.0, 1.0, 0.3),
        });
        let region = ClipRegion::new(planes).unwrap().unwrap();
        let mut rng = rand::rngs::StdRng::seed_from_u64(4);
        let mut inside_some = 0;
        for _ in 0..2000 {
            let origin = DVec3::new(rng.random(), rng.random(), rng.random()) * 6.0 - 3.0;
            let direction = DVec3::new(rng.random(), rng.random(), rng.random()) - 0.5;
            let ray = Ray::new(origin, direction);
            let span = region.span(&ray, 0.0, 10.0);
            for k in 0..=400 {
                let t = f64::from(k) * 0.025;
                let inside = region.contains(ray.at(t));
                let in_span = span.is_some_and(|(a, b)| t >= a && t <= b);
                let near_end =
                    span.is_some_and(|(a, b)| (t - a).abs() < 1e-9 || (t - b).abs() < 1e-9);
                assert!(inside == in_span || near_end, "{ray:?} t {t}: {span:?}");
            }
            inside_some += usize::from(span.is_some());
        }
        assert!(inside_some > 50, "{inside_some} rays meet the region");
        // Parallel to a plane: all of the ray or none of it.
        let axis = Ray::new(DVec3::new(0.0, 0.0, 1.0), DVec3::X);
        assert_eq!(region.span(&axis, -5.0, 5.0).map(|s| s.1), Some(1.0));
        let outside = Ray::new(DVec3::new(0.0, 0.0, 3.0), DVec3::X);
        assert_eq!(region.span(&outside, -5.0, 5.0), None);
    }

    #[test]
    fn bad_planes_and_boxes_are_refused() {
        let flat = HalfSpace {
            point: DVec3::ZERO,
            normal: DVec3::ZERO,
        };
        assert!(ClipRegion::new(vec![flat]).is_err());
        assert!(ClipRegion::box_planes(DVec3::ONE, DVec3::ZERO).is_err());
        assert!(ClipRegion::box_planes(DVec3::ZERO, DVec3::new(1.0, 0.0, 1.0)).is_err());
        assert_eq!(ClipRegion::new(Vec::new()).unwrap(), None);
    }
}
