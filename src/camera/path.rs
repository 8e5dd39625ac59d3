//! Many cameras from one or a few: an orbit about the focal point, and a path through key
//! cameras sampled at evenly spaced times.
//!
//! Orbit: camera i of n is the first rotated by 360 i / n degrees about the axis through the
//! focal point along view up (counterclockwise seen from the tip of view up), so every frame
//! keeps the distance and the elevation; camera 0 is the first, unchanged.
//!
//! Path: keys at times t_0 < ... < t_m (given, or 0, 1, ..., m); frame j of n lies at
//! t = t_0 + (t_m - t_0) j / (n - 1). Between keys k and k + 1, at u = (t - t_k) /
//! (t_{k+1} - t_k), position and focal point follow the uniform Catmull-Rom spline through
//! the keys' points (the end keys doubled), which passes through every key:
//!   p(u) = 0.5 (2 P_k + (P_{k+1} - P_{k-1}) u + (2 P_{k-1} - 5 P_k + 4 P_{k+1} - P_{k+2}) u^2
//!          + (3 P_k - P_{k-1} - 3 P_{k+1} + P_{k+2}) u^3);
//! view up, the view angle and the parallel scale are interpolated linearly (view up then
//! normalised). A key camera is reproduced exactly at its own time.

use glam::{DQuat, DVec3};

use super::Camera;

/// `n` cameras orbiting `first`'s focal point about its view up.
pub fn orbit(first: &Camera, n: usize) -> Vec<Camera> {
    let axis = DVec3::from(first.view_up).normalize();
    let focal = DVec3::from(first.focal_point);
    let arm = DVec3::from(first.position) - focal;
    (0..n)
        .map(|i| {
            if i == 0 {
                return *first;
            }
            let angle = std::f64::consts::TAU * i as f64 / n as f64;
            let position = focal + DQuat::from_axis_angle(axis, angle) * arm;
            Camera {
                position: position.to_array(),
                ..*first
            }
        })
        .collect()
}

/// A key camera of a path and its time (None: keys evenly spaced).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Key {
    pub camera: Camera,
    pub time: Option<f64>,
}

/// `frames` cameras along the path through `keys` (at least one; times, if any key has one,
/// on every key and increasing: checked by the caller that reads them).
pub fn along(keys: &[Key], frames: usize) -> Vec<Camera> {
    let times: Vec<f64> = if keys.iter().all(|k| k.time.is_some()) {
        keys.iter().map(|k| k.time.unwrap_or_default()).collect()
    } else {
        (0..keys.len()).map(|i| i as f64).collect()
    };
    let (t0, t1) = (times[0], times[times.len() - 1]);
    (0..frames)
        .map(|j| {
            let t = match j {
                0 => t0,
                _ if j == frames - 1 => t1,
                _ => t0 + (t1 - t0) * j as f64 / (frames - 1) as f64,
            };
            at_time(keys, &times, t)
        })
        .collect()
}

/// The camera at time `t` of the path.
fn at_time(keys: &[Key], times: &[f64], t: f64) -> Camera {
    let last = keys.len() - 1;
    // The segment [k, k + 1] holding t (the last key's own time: that key).
    let k = times[..last].iter().rposition(|&s| s <= t).unwrap_or(0);
    if k == last || times[k] == t {
        return keys[k].camera;
    }
    if t >= times[last] {
        return keys[last].camera;
    }
    let u = (t - times[k]) / (times[k + 1] - times[k]);
    let [a, b, c, d] = [k.saturating_sub(1), k, k + 1, (k + 2).min(last)].map(|i| &keys[i].camera);
    let spline = |f: fn(&Camera) -> [f64; 3]| {
        let [p0, p1, p2, p3] = [a, b, c, d].map(|cam| DVec3::from(f(cam)));
        (0.5 * (2.0 * p1
            + (p2 - p0) * u
            + (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) * (u * u)
            + (3.0 * p1 - p0 - 3.0 * p2 + p3) * (u * u * u)))
            .to_array()
    };
    let lerp = |x: f64, y: f64| x + (y - x) * u;
    let up = DVec3::from(b.view_up).lerp(DVec3::from(c.view_up), u);
    Camera {
        position: spline(|cam| cam.position),
        focal_point: spline(|cam| cam.focal_point),
        view_up: up.normalize_or(DVec3::from(b.view_up)).to_array(),
        view_angle: lerp(b.view_angle, c.view_angle),
        parallel_scale: match (b.parallel_scale, c.parallel_scale) {
            (Some(x), Some(y)) => Some(lerp(x, y)),
            (x, y) => {
                if u < 0.5 {
                    x
                } else {
                    y
                }
            }
        },
        width: b.width,
        height: b.height,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn camera(position: [f64; 3]) -> Camera {
        Camera {
            position,
            focal_point: [1.0, 2.0, 3.0],
            view_up: [0.0, 0.0, 1.0],
            view_angle: 30.0,
            parallel_scale: None,
            width: 8,
            height: 8,
        }
    }

    #[test]
    fn an_orbit_keeps_distance_and_elevation_and_starts_at_the_view() {
        let first = camera([1.0, -2.0, 5.0]);
        let frames = orbit(&first, 8);
        assert_eq!(frames[0], first);
        let focal = DVec3::from(first.focal_point);
        for (i, c) in frames.iter().enumerate() {
            let arm = DVec3::from(c.position) - focal;
            assert!((arm.length() - (4.0f64.powi(2) + 2.0f64.powi(2)).sqrt()).abs() < 1e-12);
            assert!(
                (arm.z - 2.0).abs() < 1e-12,
                "frame {i}: elevation {}",
                arm.z
            );
            assert_eq!(c.focal_point, first.focal_point);
        }
        // A quarter turn, counterclockwise seen from above: from -y of the focal point to +x.
        let quarter = DVec3::from(frames[2].position) - focal;
        assert!(
            (quarter - DVec3::new(4.0, 0.0, 2.0)).length() < 1e-12,
            "{quarter}"
        );
    }

    #[test]
    fn a_path_passes_through_its_keys() {
        let keys = [
            camera([0.0, -5.0, 0.0]),
            camera([5.0, 0.0, 1.0]),
            camera([0.0, 5.0, 2.0]),
        ]
        .map(|camera| Key { camera, time: None });
        let frames = along(&keys, 5);
        assert_eq!(frames.len(), 5);
        assert_eq!(frames[0], keys[0].camera);
        assert_eq!(frames[2], keys[1].camera);
        assert_eq!(frames[4], keys[2].camera);
        // Between keys: on the spline, not on the chord (the chord's midpoint is (2.5, -2.5)).
        let mid = DVec3::from(frames[1].position);
        assert!(mid.x > 2.5 && mid.y < -2.5, "{mid}");
        // Times place the keys: key 1 at 0.9 of the way, so frame 2 of 5 is before it.
        let timed = [0.0, 0.9, 1.0].map(Some);
        let keys: Vec<Key> = keys
            .iter()
            .zip(timed)
            .map(|(k, time)| Key { time, ..*k })
            .collect();
        let frames = along(&keys, 11);
        assert_eq!(frames[9].position, keys[1].camera.position);
        assert_eq!(frames[10], keys[2].camera);
        assert_eq!(along(&keys[..1], 3), vec![keys[0].camera; 3]);
    }
}
