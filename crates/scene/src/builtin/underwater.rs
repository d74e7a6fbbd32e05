//! A seabed with rocks under a wavy water surface (smooth dielectric, IOR 1.33), lit by a small
//! bright sun and a dim sky above the water, seen by a camera under water: the caustics on the seabed are
//! what guiding must find. Poster: 102,974 triangles, 11 x 11 x 11 voxels.

use super::mesh::{MeshData, hash01};
use crate::types::{Camera, Settings};
use crate::write::{GltfBuilder, MaterialDesc};
use glam::{Mat3, Vec3};

const HALF: f32 = 5.0;
const SEABED_N: u32 = 160;
const WATER_N: u32 = 160;
const WATER_LEVEL: f32 = 3.0;
/// Side of the square sun, metres. The seabed sees the sun only through the water, where
/// next-event estimation cannot reach it, so its light arrives on paths whose BSDF (or guide)
/// sample happens to hit it after refraction: the variance scales with 1 / its solid angle.
/// At 0.6 m the 1024-spp reference was still mostly fireflies (relMSE floor 0.15 at
/// 128 x 128); 1.5 m cuts the variance 6.5-fold and still focuses visible caustics.
const SUN_SIDE: f32 = 1.5;
/// Radiance times area of the sun, kept whatever its side: the 0.6 m sun's 800 x 0.36 m²
/// (288 W/sr), so the shipped 1.5 m sun has radiance 128.
const SUN_POWER: f32 = 288.0;

fn seabed_height(x: f32, z: f32) -> f32 {
    0.25 * (0.7 * x).sin() * (0.5 * z + 0.4).cos()
        + 0.1 * (1.9 * x + 0.3).sin() * (1.7 * z).sin()
        + 0.04 * (4.3 * x - 3.1 * z).sin()
}

/// (amplitude, wave vector x, wave vector z, phase): a sum of sines, gentle enough that the
/// surface never folds, steep enough to focus light into caustics a few metres below.
const WAVES: [(f32, f32, f32, f32); 4] =
    [(0.08, 1.3, 0.4, 0.0), (0.06, -0.5, 1.7, 1.1), (0.035, 2.9, -1.6, 2.3), (0.02, -3.7, -3.1, 0.7)];

fn water(x: f32, z: f32) -> (f32, f32, f32) {
    WAVES.iter().fold((WATER_LEVEL, 0.0, 0.0), |(h, dx, dz), &(a, kx, kz, ph)| {
        let arg = kx * x + kz * z + ph;
        (h + a * arg.sin(), dx + a * kx * arg.cos(), dz + a * kz * arg.cos())
    })
}

/// The shipped scene: the 1.5 m sun.
pub fn underwater() -> GltfBuilder {
    underwater_with_sun(SUN_SIDE)
}

/// The scene with a sun of side `side` metres and the same power, for measuring how guiding
/// fares as the sun and its caustics get sharper (`examples/underwater_sun.rs`).
pub fn underwater_with_sun(side: f32) -> GltfBuilder {
    let mut b = GltfBuilder::new();
    let sand = b.material(&MaterialDesc::Diffuse { name: "sand".into(), albedo: Vec3::new(0.76, 0.7, 0.52) });
    let rock =
        b.material(&MaterialDesc::Diffuse { name: "rock".into(), albedo: Vec3::new(0.36, 0.34, 0.31) });
    let glass = b.material(&MaterialDesc::Dielectric { name: "water".into(), ior: 1.33 });
    let light = b.material(&MaterialDesc::Emitter {
        name: "sun".into(),
        color: Vec3::new(1.0, 0.95, 0.85),
        strength: SUN_POWER / (side * side),
        double_sided: false,
    });
    let sky = b.material(&MaterialDesc::Emitter {
        name: "sky".into(),
        color: Vec3::new(0.55, 0.75, 1.0),
        strength: 0.5,
        double_sided: false,
    });

    // Both sheets face +y: s runs along +x and t along -z, and x cross -z = +y.
    let corner = |s: f32, t: f32| (-HALF + 2.0 * HALF * s, HALF - 2.0 * HALF * t);
    let seabed = MeshData::grid(SEABED_N, SEABED_N, |s, t| {
        let (x, z) = corner(s, t);
        let e = 1e-3;
        let dx = (seabed_height(x + e, z) - seabed_height(x - e, z)) / (2.0 * e);
        let dz = (seabed_height(x, z + e) - seabed_height(x, z - e)) / (2.0 * e);
        (Vec3::new(x, seabed_height(x, z), z), Vec3::new(-dx, 1.0, -dz).normalize())
    });
    b.mesh("seabed", &seabed.positions, Some(&seabed.normals), &seabed.indices, sand);

    let rocks = [(-1.6, -1.0, 0.7, 0.3), (1.9, 0.6, 0.55, 1.7), (0.3, -2.6, 0.9, 4.1)];
    for (k, &(x, z, r, spin)) in rocks.iter().enumerate() {
        let seed = 1000 * (k as u32 + 1);
        let m = MeshData::icosphere(2, |d| {
            let bump = hash01(
                seed + (d.x * 7.0 + 11.0) as u32 * 131
                    + (d.y * 7.0 + 11.0) as u32 * 17
                    + (d.z * 7.0 + 11.0) as u32,
            );
            r * (0.85 + 0.3 * bump)
        });
        let squash = Mat3::from_diagonal(Vec3::new(1.0, 0.6, 1.0));
        let m = m.transformed(
            Mat3::from_rotation_y(spin) * squash,
            Vec3::new(x, seabed_height(x, z) + 0.1 * r, z),
        );
        b.mesh(&format!("rock {}", k + 1), &m.positions, Some(&m.normals), &m.indices, rock);
    }

    let surface = MeshData::grid(WATER_N, WATER_N, |s, t| {
        let (x, z) = corner(s, t);
        let (h, dx, dz) = water(x, z);
        (Vec3::new(x, h, z), Vec3::new(-dx, 1.0, -dz).normalize())
    });
    b.mesh("water surface", &surface.positions, Some(&surface.normals), &surface.indices, glass);

    // A small bright sun (sharp caustics) and a dim sky above it (the light that reaches the
    // seabed diffusely through the water); both face down.
    let q = side;
    let e = MeshData::quad(Vec3::new(-q / 2.0, 10.0, -q / 2.0), Vec3::X * q, Vec3::Z * q, 1);
    b.mesh("sun", &e.positions, Some(&e.normals), &e.indices, light);
    let s = MeshData::quad(Vec3::new(-HALF, 10.5, -HALF), Vec3::X * 2.0 * HALF, Vec3::Z * 2.0 * HALF, 1);
    b.mesh("sky", &s.positions, Some(&s.normals), &s.indices, sky);

    let cam =
        Camera::look_at(Vec3::new(0.0, 1.3, 4.3), Vec3::new(0.0, -0.6, -1.5), Vec3::Y, 55f32.to_radians());
    b.camera("camera", &cam, 1.0);
    b.settings(&Settings { voxel_dims: [11, 11, 11], max_depth: 66, reference_spp: 4096 });
    b
}
