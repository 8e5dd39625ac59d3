//! Where the default sun goes when the scene leaves it open: so that the haze's shadow
//! falls on the floor beside the haze, seen from the default camera (which frames the
//! haze with room around it, [`crate::camera::Camera::framing`]).
//!
//! The floor is the plane z = z0 of the surfaces' lowest point. The sun travels along
//!   d = (cos(e) h, -sin(e)),   h = (1, 0.4, 0) / |(1, 0.4, 0)|,
//! from the front left, with the elevation e = atan(H / D) clamped to [25, 65] degrees, H
//! the height of the haze's centre above the floor and D the haze's horizontal
//! half-diagonal: the shadow's centre lands D beside the centre's foot, to the right and a
//! little behind as the camera (on the -y side) sees it.

use glam::DVec3;

use crate::geometry::Bounds;

/// The default sun without surfaces: from above and in front of the default camera,
/// travelling along (0.3, 0.5, -1) normalised.
pub const SUN_WITHOUT_FLOOR: [f64; 3] = [0.3, 0.5, -1.0];

/// The elevations the default sun may take (degrees).
const ELEVATION: [f64; 2] = [25.0, 65.0];

/// The direction of travel of the default sun over a floor at z = `floor` (see the module
/// doc), for the haze in `haze`.
pub fn sun_beside(haze: Bounds, floor: f64) -> [f64; 3] {
    let center = haze.center();
    let height = center.z - floor;
    let half = 0.5 * haze.diagonal().truncate().length();
    let beside = half.max(f64::MIN_POSITIVE);
    let elevation = (height / beside)
        .atan()
        .to_degrees()
        .clamp(ELEVATION[0], ELEVATION[1])
        .to_radians();
    let across = DVec3::new(1.0, 0.4, 0.0).normalize();
    (across * elevation.cos() - DVec3::Z * elevation.sin()).to_array()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube(center: DVec3, half: f64) -> Bounds {
        Bounds {
            min: center - DVec3::splat(half),
            max: center + DVec3::splat(half),
        }
    }

    /// The sun's shadow of the haze's centre lands a half-diagonal beside the centre's foot
    /// (within the clamp).
    #[test]
    fn the_shadow_falls_beside_the_haze() {
        let haze = cube(DVec3::new(0.0, 0.0, 1.5), 0.5);
        let sun = DVec3::from(sun_beside(haze, 0.0));
        assert!((sun.length() - 1.0).abs() < 1e-12);
        let foot = haze.center() + sun * (-haze.center().z / sun.z);
        let half = 0.5 * 2f64.sqrt();
        assert!(((foot.truncate().length()) - half).abs() < 1e-9, "{foot}");
        assert!(
            foot.x > 0.0 && foot.y > 0.0,
            "to the right, a little behind: {foot}"
        );
        // Haze on the floor: the lowest elevation is 25 degrees.
        let low = DVec3::from(sun_beside(cube(DVec3::new(0.0, 0.0, 0.05), 0.1), 0.0));
        assert!((low.z + 25f64.to_radians().sin()).abs() < 1e-12, "{low}");
    }
}
