//! The committed scenes are what the generator makes, and what the poster describes.
use glam::Vec3;
use scene::{LoadOptions, MaterialKind};
use std::path::PathBuf;

fn scenes_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenes")
}

#[test]
fn committed_scenes_match_a_fresh_generation() {
    for (name, make) in scene::builtin::SCENES {
        let path = scenes_dir().join(format!("{name}.glb"));
        let committed = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let fresh = make().to_glb();
        assert!(
            committed == fresh,
            "{} differs from a fresh generation: run `cargo xtask scenes`",
            path.display()
        );
        assert_eq!(fresh, make().to_glb(), "generation is not deterministic");
    }
}

fn load(name: &str) -> scene::Scene {
    scene::load(&scenes_dir().join(format!("{name}.glb")), &LoadOptions::default()).unwrap()
}

fn within_10_percent(n: usize, target: usize) -> bool {
    (n as f64 - target as f64).abs() <= 0.1 * target as f64
}

#[test]
fn cornell_wall_as_in_the_poster() {
    let s = load("cornell-wall");
    assert!(within_10_percent(s.triangles.len(), 5306), "{} triangles", s.triangles.len());
    assert_eq!(s.settings.voxel_dims, [13, 18, 13]);
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    let albedo = |n: &str| s.materials.iter().find(|m| m.name == n).unwrap().albedo.to_array();
    assert_eq!(albedo("white"), [0.75; 3]);
    assert_eq!(albedo("red"), [0.63, 0.065, 0.05]);
    assert_eq!(albedo("green"), [0.14, 0.45, 0.09]);
    // The emitter is over the right half (x > 0), facing down.
    for e in &s.emitters {
        let t = &s.triangles[e.triangle as usize];
        assert!(t.p.iter().all(|p| p.x > 0.05), "emitter not over the right half");
        assert!(t.geometric_normal().y < -0.99);
    }
    // A centre wall at x = 0 reaching floor to ceiling.
    let wall: Vec<_> = s.triangles.iter().filter(|t| t.p.iter().all(|p| p.x.abs() < 0.02)).collect();
    assert!(
        wall.iter().any(|t| t.p.iter().any(|p| p.y == 0.0))
            && wall.iter().any(|t| t.p.iter().any(|p| p.y == 2.0))
    );
}

#[test]
fn underwater_as_in_the_poster() {
    let s = load("underwater");
    assert!(within_10_percent(s.triangles.len(), 102_974), "{} triangles", s.triangles.len());
    assert_eq!(s.settings.voxel_dims, [11, 11, 11]);
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    let water = s.materials.iter().position(|m| m.kind == MaterialKind::Dielectric).expect("water");
    assert!((s.materials[water].ior - 1.33).abs() < 1e-6);
    let water_y: Vec<f32> =
        s.triangles.iter().filter(|t| t.material as usize == water).flat_map(|t| t.p.map(|p| p.y)).collect();
    let (lo, hi) = water_y.iter().fold((f32::MAX, f32::MIN), |(a, b), &y| (a.min(y), b.max(y)));
    assert!(hi - lo > 0.1 && hi - lo < 1.0, "the surface is wavy: {lo}..{hi}");
    // The emitter is above the water, the camera below it.
    let ey = s.triangles[s.emitters[0].triangle as usize].p[0].y;
    assert!(ey > hi && s.camera.position.y < lo);
}

/// The nearest triangle a ray hits, either face (Moller-Trumbore): (distance, triangle index).
fn nearest_hit(s: &scene::Scene, o: Vec3, d: Vec3) -> Option<(f32, usize)> {
    let mut best: Option<(f32, usize)> = None;
    for (i, t) in s.triangles.iter().enumerate() {
        let (e1, e2) = (t.p[1] - t.p[0], t.p[2] - t.p[0]);
        let q = d.cross(e2);
        let det = e1.dot(q);
        if det.abs() < 1e-12 {
            continue;
        }
        let r = o - t.p[0];
        let u = r.dot(q) / det;
        let w = r.cross(e1);
        let v = d.dot(w) / det;
        let dist = e2.dot(w) / det;
        if u >= 0.0 && v >= 0.0 && u + v <= 1.0 && dist > 1e-4 && best.is_none_or(|(b, _)| dist < b) {
            best = Some((dist, i));
        }
    }
    best
}

#[test]
fn door_ajar_as_designed() {
    let s = load("door-ajar");
    assert!(s.triangles.len() < 300, "{} triangles", s.triangles.len());
    assert_eq!(s.settings.voxel_dims, [13, 8, 20]);
    assert_eq!(s.settings.max_depth, 66);
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    let size = s.bounds.extent() / Vec3::from_array(s.settings.voxel_dims.map(|n| n as f32));
    assert!(size.max_element() / size.min_element() < 1.1, "voxels of {size}");
    for m in &s.materials {
        assert!(m.kind == MaterialKind::Diffuse && m.albedo.max_element() <= 0.8, "{}", m.name);
    }
    // One emitter, a one-sided quad.
    let lights: Vec<_> = s.materials.iter().filter(|m| m.is_emissive()).collect();
    assert!(lights.len() == 1 && !lights[0].two_sided_emission);
    assert_eq!(s.emitters.len(), 2);
    // The dividing wall is z in [-0.1, 0], the camera's room z > 0. The emitter lies beyond the
    // wall facing -z, so every point of the camera's room is behind it: that room gets no
    // direct light, only what bounced in the other room and came through the door.
    for e in &s.emitters {
        let t = &s.triangles[e.triangle as usize];
        assert!(t.p.iter().all(|p| p.z < -0.1), "emitter not beyond the dividing wall");
        assert!(t.geometric_normal().z < -0.99, "emitter not facing away from the wall");
    }
    let cam = s.camera;
    assert!(cam.position.z > 0.0 && cam.position.z < s.bounds.max.z);
    // Rays through a 64 x 64 grid over the image: each hits something (the rooms are closed),
    // none an emitter, and a few pass the gap into the lit room (the camera sees the gap).
    let n = 64;
    let right = cam.forward.cross(cam.up);
    let half = (cam.yfov / 2.0).tan();
    let mut through_gap = 0;
    for j in 0..n {
        for i in 0..n {
            let sx = (2.0 * (i as f32 + 0.5) / n as f32 - 1.0) * half;
            let sy = (1.0 - 2.0 * (j as f32 + 0.5) / n as f32) * half;
            let d = (cam.forward + sx * right + sy * cam.up).normalize();
            let (dist, tri) = nearest_hit(&s, cam.position, d).expect("a camera ray leaves the rooms");
            assert!(!s.is_emissive(&s.triangles[tri]), "the camera sees the emitter");
            through_gap += usize::from((cam.position + dist * d).z < -0.1);
        }
    }
    assert!(through_gap > 0 && through_gap < n * n / 20, "{through_gap} rays through the gap");
}

/// `underwater_with_sun` changes the sun's side and keeps its power: radiance x area, summed
/// over the sun's triangles, is the shipped sun's at every side.
#[test]
fn a_smaller_sun_keeps_the_power() {
    let sun_power = |side: f32| {
        let bytes = scene::builtin::underwater_with_sun(side).to_glb();
        let s = scene::load_bytes(&bytes, std::path::Path::new("underwater.glb"), &LoadOptions::default())
            .expect("the scene loads");
        let sun = s.materials.iter().position(|m| m.name == "sun").expect("a sun");
        let area: f32 = s
            .emitters
            .iter()
            .filter(|e| s.triangles[e.triangle as usize].material as usize == sun)
            .map(|e| e.area)
            .sum();
        (area, s.materials[sun].emission.max_element() * area)
    };
    let (shipped_area, shipped_power) = sun_power(1.5);
    assert!((shipped_area - 2.25).abs() < 1e-5, "the shipped sun is 1.5 m: {shipped_area} m²");
    for side in [0.6f32, 1.0, 3.0] {
        let (area, power) = sun_power(side);
        assert!((area - side * side).abs() < 1e-5 * side * side, "side {side}: area {area}");
        assert!(
            (power / shipped_power - 1.0).abs() < 1e-5,
            "side {side}: power {power} against {shipped_power}"
        );
    }
}
