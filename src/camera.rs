//! The pinhole camera, in ParaView's terms: position, focal point, view up and the vertical
//! view angle (degrees). Pixel (x, y) has x to the right and y down from the top-left
//! corner; pixel centres are at half-integers.

use glam::DVec3;

use crate::accel::Ray;
use crate::geometry::Bounds;

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Camera {
    pub position: [f64; 3],
    pub focal_point: [f64; 3],
    pub view_up: [f64; 3],
    pub view_angle: f64,
    pub width: usize,
    pub height: usize,
}

impl Camera {
    /// A camera in front of the bounds (-y side), a little above, looking at their centre
    /// with z up, at the distance where the bounding sphere fills the view angle of 30 deg.
    pub fn framing(bounds: Bounds, width: usize, height: usize) -> Camera {
        let center = bounds.center();
        let radius = 0.5 * bounds.diagonal().length();
        let view_angle: f64 = 30.0;
        let half = 0.5 * view_angle.to_radians();
        let aspect = (width as f64 / height as f64).min(1.0);
        let distance = 1.05 * radius / (half.tan() * aspect).atan().sin();
        let toward = DVec3::new(0.0, -1.0, 0.35).normalize();
        Camera {
            position: (center + toward * distance).to_array(),
            focal_point: center.to_array(),
            view_up: [0.0, 0.0, 1.0],
            view_angle,
            width,
            height,
        }
    }

    /// The ray through image point (x, y) in pixels, with a unit direction.
    pub fn ray(&self, x: f64, y: f64) -> Ray {
        let origin = DVec3::from(self.position);
        let forward = (DVec3::from(self.focal_point) - origin).normalize();
        let right = forward.cross(DVec3::from(self.view_up)).normalize();
        let up = right.cross(forward);
        let tan_half = (0.5 * self.view_angle.to_radians()).tan();
        let aspect = self.width as f64 / self.height as f64;
        let sx = (2.0 * x / self.width as f64 - 1.0) * tan_half * aspect;
        let sy = (1.0 - 2.0 * y / self.height as f64) * tan_half;
        Ray::new(origin, (forward + right * sx + up * sy).normalize())
    }

    /// Checks the camera can form an image.
    pub fn validate(&self) -> crate::Result<()> {
        let forward = DVec3::from(self.focal_point) - DVec3::from(self.position);
        let bad = |why: &str| Err(crate::Error::Usage(format!("camera: {why}")));
        if self.width == 0 || self.height == 0 {
            return bad("the image size must be at least 1x1");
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
        Ok(())
    }
}
