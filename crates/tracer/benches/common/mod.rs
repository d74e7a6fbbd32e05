//! Bench inputs: the project's two shipped scenes.

use glam::Vec3;
use scene::Triangle;
use std::path::PathBuf;

/// The two scenes the project renders.
pub const SCENES: [&str; 2] = ["cornell-wall", "underwater"];

/// `scenes/<name>.glb`, loaded.
#[allow(dead_code)]
pub fn load(name: &str) -> scene::Scene {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenes").join(format!("{name}.glb"));
    scene::load(&path, &scene::LoadOptions::default()).unwrap_or_else(|e| panic!("{e}"))
}

/// The scene's triangles, labelled by file name.
#[allow(dead_code)]
pub fn bench_mesh(name: &str) -> (String, Vec<Triangle>) {
    (format!("{name}.glb"), load(name).triangles)
}

/// `n` deterministic rays from points in the middle 60% of the triangles' bounding box in
/// quasi-random directions (t is unbounded; closed scenes hit with almost every ray).
#[allow(dead_code)]
pub fn rays(tris: &[Triangle], n: usize) -> Vec<(Vec3, Vec3)> {
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for t in tris {
        for p in t.p {
            lo = lo.min(p);
            hi = hi.max(p);
        }
    }
    // Additive recurrences (R2/R3-like sequences) give well-spread, reproducible points.
    let frac = |i: usize, a: f64| ((0.5 + a * i as f64).fract()) as f32;
    (0..n)
        .map(|i| {
            let u = Vec3::new(frac(i, 0.8191725), frac(i, 0.6710436), frac(i, 0.5497005));
            let o = lo + (hi - lo) * (0.2 + 0.6 * u);
            let z = 2.0 * frac(i, 0.7548777) - 1.0;
            let phi = std::f32::consts::TAU * frac(i, 0.5698403);
            let r = (1.0 - z * z).max(0.0).sqrt();
            (o, Vec3::new(r * phi.cos(), r * phi.sin(), z))
        })
        .collect()
}
