//! Orbit and fly controls. The viewer starts on the scene's camera exactly (so its first
//! image is `render`'s) and only hands the renderer a camera built here after a move.

use glam::{Quat, Vec3};
use scene::Camera;

/// Eye, view direction and the distance to the point that a drag orbits around.
pub struct Controller {
    position: Vec3,
    forward: Vec3,
    /// The world axis that stays up (the one nearest the scene camera's up).
    up: Vec3,
    /// Distance from the eye to the orbit pivot along `forward`.
    pivot: f32,
    yfov: f32,
    /// Scene size: steps scale with it so that every scene flies alike.
    scale: f32,
}

/// Radians per pixel dragged.
const ORBIT_PER_PIXEL: f32 = 0.008;
/// Fraction of the scene's diagonal per key press and per wheel line.
const FLY_STEP: f32 = 0.02;
const DOLLY_STEP: f32 = 0.05;
/// Largest |cos| between the view direction and up: orbiting stops short of the poles, where
/// the look-at frame would flip.
const MAX_POLE_COS: f32 = 0.995;

impl Controller {
    pub fn new(cam: &Camera, bounds: &scene::Aabb) -> Controller {
        let axes = [Vec3::X, Vec3::Y, Vec3::Z];
        let nearest = |v: Vec3| axes.into_iter().max_by(|a, b| a.dot(v).abs().total_cmp(&b.dot(v).abs()));
        let axis = nearest(cam.up).unwrap_or(Vec3::Y);
        let up = if axis.dot(cam.up) < 0.0 { -axis } else { axis };
        let scale = bounds.extent().length().max(1e-3);
        // Orbit around the scene's centre as seen along the view direction.
        let ahead = (bounds.center() - cam.position).dot(cam.forward);
        let pivot = if ahead > 0.05 * scale { ahead } else { 0.5 * scale };
        Controller { position: cam.position, forward: cam.forward, up, pivot, yfov: cam.yfov, scale }
    }

    pub fn camera(&self) -> Camera {
        let up =
            if self.forward.dot(self.up).abs() > 0.999 { self.up.any_orthonormal_vector() } else { self.up };
        Camera::look_at(self.position, self.position + self.forward, up, self.yfov)
    }

    fn right(&self) -> Vec3 {
        self.forward.cross(self.up).normalize_or(Vec3::X)
    }

    /// Turns the eye around the pivot: `dx` pixels about the up axis, `dy` about the right.
    pub fn orbit(&mut self, dx: f32, dy: f32) {
        let centre = self.position + self.forward * self.pivot;
        let yaw = Quat::from_axis_angle(self.up, -dx * ORBIT_PER_PIXEL);
        let pitch = Quat::from_axis_angle(self.right(), -dy * ORBIT_PER_PIXEL);
        let pitched = pitch * self.forward;
        let forward = yaw * if pitched.dot(self.up).abs() < MAX_POLE_COS { pitched } else { self.forward };
        self.forward = forward.normalize();
        self.position = centre - self.forward * self.pivot;
    }

    /// Moves eye and pivot together: `x` right, `y` up (the world axis), `z` forward, in steps.
    pub fn fly(&mut self, x: f32, y: f32, z: f32) {
        let step = FLY_STEP * self.scale;
        self.position += (self.right() * x + self.up * y + self.forward * z) * step;
    }

    /// Moves the eye towards the pivot by `lines` wheel lines (away when negative); the pivot
    /// is pushed ahead rather than passed.
    pub fn dolly(&mut self, lines: f32) {
        let d = lines * DOLLY_STEP * self.scale;
        self.position += self.forward * d;
        self.pivot = (self.pivot - d).max(0.05 * self.scale);
    }
}

/// A camera as `--camera EX,EY,EZ,TX,TY,TZ,FOV_DEGREES` (what `render` takes).
pub fn as_argument(cam: &Camera, target: Vec3) -> String {
    let p = cam.position;
    format!("{},{},{},{},{},{},{}", p.x, p.y, p.z, target.x, target.y, target.z, cam.yfov.to_degrees())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn start() -> Controller {
        let cam = Camera::look_at(Vec3::new(0.0, 1.0, 5.0), Vec3::new(0.0, 1.0, 0.0), Vec3::Y, 0.8);
        Controller::new(&cam, &scene::Aabb::new(Vec3::splat(-1.0), Vec3::new(1.0, 2.0, 1.0)))
    }

    #[test]
    fn orbit_keeps_the_pivot_and_its_distance() {
        let mut c = start();
        let centre = c.position + c.forward * c.pivot;
        c.orbit(120.0, -40.0);
        assert!((c.position + c.forward * c.pivot - centre).length() < 1e-4);
        assert!((c.position - centre).length() - c.pivot < 1e-4);
        assert!(c.camera().up.y > 0.0, "stays upright");
    }

    #[test]
    fn orbit_stops_short_of_the_pole() {
        let mut c = start();
        for _ in 0..100 {
            c.orbit(0.0, 50.0);
        }
        assert!(c.forward.dot(Vec3::Y).abs() < MAX_POLE_COS);
        assert!(c.camera().forward.is_finite() && c.camera().up.is_finite());
    }

    #[test]
    fn fly_and_dolly_move_along_the_view() {
        let mut c = start();
        let p0 = c.position;
        c.fly(0.0, 0.0, 1.0);
        assert!(c.position.z < p0.z && (c.position.x - p0.x).abs() < 1e-6);
        c.fly(1.0, 0.0, 0.0);
        assert!(c.position.x > p0.x, "right is +x when looking down -z");
        let pivot = c.pivot;
        c.dolly(1.0);
        assert!(c.pivot < pivot);
    }

    #[test]
    fn argument_round_trips_through_the_cli_parser() {
        let c = start().camera();
        let parsed = crate::cli::parse_camera(&as_argument(&c, c.position + c.forward)).unwrap();
        assert!(
            (parsed.forward - c.forward).length() < 1e-5 && (parsed.position - c.position).length() < 1e-5
        );
    }
}
