//! Scene fixtures shared by the guide's test files: materials, quads and boxes, a scene from
//! parts, and the shipped scenes; the build harness (`build`), the voxelizer's checks against
//! its oracle (`voxel_oracle`) and the triangle/box test kernel's case (`tri_box`).
#![allow(dead_code)]

pub mod build;
pub mod tri_box;
pub mod voxel_oracle;

use std::path::PathBuf;

use glam::Vec3;
use scene::{Camera, Material, MaterialKind, Scene, Settings, Triangle};

pub fn diffuse(name: &str, albedo: f32) -> Material {
    Material {
        name: name.into(),
        kind: MaterialKind::Diffuse,
        albedo: Vec3::splat(albedo),
        emission: Vec3::ZERO,
        two_sided_emission: false,
        ior: 1.0,
    }
}

pub fn emitter(name: &str, radiance: f32) -> Material {
    Material { emission: Vec3::splat(radiance), ..diffuse(name, 0.0) }
}

pub fn glass(ior: f32) -> Material {
    Material { kind: MaterialKind::Dielectric, ior, ..diffuse("glass", 0.0) }
}

/// Two triangles over `o + s u + t v` (s, t in [0, 1]), facing `u x v`.
pub fn quad(o: Vec3, u: Vec3, v: Vec3, m: u32, out: &mut Vec<Triangle>) {
    let n = u.cross(v).normalize();
    for p in [[o, o + u, o + u + v], [o, o + u + v, o + v]] {
        out.push(Triangle { p, n: [n; 3], material: m });
    }
}

/// A closed box, faces outward (or inward).
pub fn cuboid(lo: Vec3, hi: Vec3, inward: bool, m: u32, out: &mut Vec<Triangle>) {
    let d = hi - lo;
    let (x, y, z) = (Vec3::X * d.x, Vec3::Y * d.y, Vec3::Z * d.z);
    let faces = [
        (Vec3::new(hi.x, lo.y, lo.z), y, z),
        (lo, z, y),
        (Vec3::new(lo.x, hi.y, lo.z), z, x),
        (lo, x, z),
        (Vec3::new(lo.x, lo.y, hi.z), x, y),
        (lo, y, x),
    ];
    for (o, u, v) in faces {
        if inward { quad(o, v, u, m, out) } else { quad(o, u, v, m, out) }
    }
}

pub fn make_scene(triangles: Vec<Triangle>, materials: Vec<Material>, dims: [u32; 3]) -> Scene {
    let camera = Camera::look_at(Vec3::new(0.0, 1.0, 5.0), Vec3::ZERO, Vec3::Y, 0.7);
    Scene::from_parts(triangles, materials, camera, Settings { voxel_dims: dims, ..Settings::default() })
}

pub fn shipped(name: &str) -> Scene {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("../../scenes/{name}.glb"));
    scene::load(&path, &scene::LoadOptions::default()).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}
