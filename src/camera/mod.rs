//! The camera, in ParaView's terms: position, focal point, view up, and either the vertical
//! view angle (degrees, perspective) or the parallel scale (half the view's height in
//! metres, parallel projection). Pixel (x, y) has x to the right and y down from the
//! top-left corner; pixel centres are at half-integers. [`path`] makes many cameras of one:
//! orbits and paths through key cameras.

pub mod path;

use glam::DVec3;

use crate::accel::Ray;
use crate::geometry::Bounds;

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Camera {
    pub position: [f64; 3],
    pub focal_point: [f64; 3],
    pub view_up: [f64; 3],
    /// The vertical view angle of a perspective camera (degrees).
    pub view_angle: f64,
    /// Parallel projection with this half-height of the view (m); None: perspective.
    pub parallel_scale: Option<f64>,
    pub width: usize,
    pub height: usize,
}

/// The orthonormal frame a camera looks along.
struct Frame {
    forward: DVec3,
    right: DVec3,
    up: DVec3,
}

impl Camera {
    /// A perspective camera in front of the bounds (-y side), a little above, looking at
    /// their centre with z up, at the distance where the bounding sphere, grown by
    /// `margin`, fills the view angle of 30 deg.
    pub fn framing(bounds: Bounds, margin: f64, width: usize, height: usize) -> Camera {
        let center = bounds.center();
        let radius = 0.5 * bounds.diagonal().length();
        let view_angle: f64 = 30.0;
        let half = 0.5 * view_angle.to_radians();
        let aspect = (width as f64 / height as f64).min(1.0);
        let distance = margin * radius / (half.tan() * aspect).atan().sin();
        let toward = DVec3::new(0.0, -1.0, 0.35).normalize();
        Camera {
            position: (center + toward * distance).to_array(),
            focal_point: center.to_array(),
            view_up: [0.0, 0.0, 1.0],
            view_angle,
            parallel_scale: None,
            width,
            height,
        }
    }

    fn frame(&self) -> Frame {
        let forward = (DVec3::from(self.focal_point) - DVec3::from(self.position)).normalize();
        let right = forward.cross(DVec3::from(self.view_up)).normalize();
        Frame {
            forward,
            right,
            up: right.cross(forward),
        }
    }

    /// The ray through image point (x, y) in pixels, with a unit direction. Perspective:
    /// from the position through the point's place on the image plane at distance 1,
    /// (sx, sy) = ((2x/w - 1) tan(a/2) w/h, (1 - 2y/h) tan(a/2)). Parallel: along the view
    /// direction from the position moved by (sx, sy) s (w/h, 1) with sx, sy in [-1, 1].
    pub fn ray(&self, x: f64, y: f64) -> Ray {
        let Frame { forward, right, up } = self.frame();
        let origin = DVec3::from(self.position);
        let aspect = self.width as f64 / self.height as f64;
        // The half-height of the view at distance 1 (perspective) or at the camera (parallel).
        let half = match self.parallel_scale {
            None => (0.5 * self.view_angle.to_radians()).tan(),
            Some(scale) => scale,
        };
        let sx = (2.0 * x / self.width as f64 - 1.0) * half * aspect;
        let sy = (1.0 - 2.0 * y / self.height as f64) * half;
        match self.parallel_scale {
            None => Ray::new(origin, (forward + right * sx + up * sy).normalize()),
            Some(_) => Ray::new(origin + right * sx + up * sy, forward),
        }
    }

    /// Checks the camera can form an image.
    pub fn validate(&self) -> crate::Result<()> {
        let forward = DVec3::from(self.focal_point) - DVec3::from(self.position);
        let bad = |why: &str| Err(crate::Error::Usage(format!("camera: {why}")));
        if self.width == 0 || self.height == 0 {
            return bad("the image size must be at least 1x1");
        }
        if !DVec3::from(self.position).is_finite() || !DVec3::from(self.view_up).is_finite() {
            return bad("the position and view up must be finite");
        }
        if forward.length() == 0.0 || !forward.is_finite() {
            return bad("the focal point equals the position");
        }
        if forward.cross(DVec3::from(self.view_up)).length() == 0.0 {
            return bad("the view-up vector is parallel to the view direction");
        }
        if !(1e-6..180.0).contains(&self.view_angle) {
            return bad("the view angle must lie in (0, 180) degrees");
        }
        if self
            .parallel_scale
            .is_some_and(|s| !(s > 0.0 && s.is_finite()))
        {
            return bad("the parallel scale must be finite and > 0");
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn camera(parallel_scale: Option<f64>) -> Camera {
        Camera {
            position: [0.0, -5.0, 0.0],
            focal_point: [0.0, 0.0, 0.0],
            view_up: [0.0, 0.0, 1.0],
            view_angle: 90.0,
            parallel_scale,
            width: 200,
            height: 100,
        }
    }

    /// The corners of the view: a perspective camera of 90 degrees sees 1 m up at 1 m (and
    /// 2 m across, twice the height); a parallel one of scale 0.5 starts its corner rays
    /// 0.5 m up and 1 m across, all along the view direction.
    #[test]
    fn rays_reach_the_corners_of_the_view() {
        let p = camera(None).ray(200.0, 0.0);
        let expected = DVec3::new(2.0, 1.0, 1.0).normalize();
        assert!(
            (p.direction - expected).length() < 1e-12,
            "{:?}",
            p.direction
        );
        assert_eq!(p.origin, DVec3::new(0.0, -5.0, 0.0));
        let o = camera(Some(0.5)).ray(200.0, 0.0);
        assert!((o.origin - DVec3::new(1.0, -5.0, 0.5)).length() < 1e-12);
        assert_eq!(o.direction, DVec3::new(0.0, 1.0, 0.0));
        let centre = camera(Some(0.5)).ray(100.0, 50.0);
        assert_eq!(centre.origin, DVec3::new(0.0, -5.0, 0.0));
        assert!(camera(Some(0.0)).validate().is_err());
        assert!(camera(Some(f64::NAN)).validate().is_err());
        assert!(camera(Some(2.0)).validate().is_ok());
    }
}
