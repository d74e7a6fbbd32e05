//! Bench inputs: the project's scenes once they exist, a generated stand-in of the same
//! triangle count until then.

use glam::Vec3;
use scene::Triangle;
use std::path::PathBuf;

/// The two scenes the project renders, with the triangle counts the stand-ins get.
pub const SCENES: [(&str, usize); 2] = [("cornell-wall", 5_300), ("underwater", 103_000)];

/// Triangles of `scenes/<name>.glb` if that file exists and loads, else a bumpy height field
/// of `fallback_triangles` triangles. Returns a label saying which.
pub fn bench_mesh(name: &str, fallback_triangles: usize) -> (String, Vec<Triangle>) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes")
        .join(format!("{name}.glb"));
    if path.exists() {
        match scene::load(&path, &scene::LoadOptions::default()) {
            Ok(s) => return (format!("{name}.glb"), s.triangles),
            Err(e) => eprintln!("{e}; using a generated mesh instead"),
        }
    }
    (
        format!("{name}-heightfield-{fallback_triangles}"),
        height_field(fallback_triangles),
    )
}

/// A tessellated height field with Gaussian bumps and ripples over [-5, 5]^2, `n` triangles
/// (rounded down to even), in a grid as close to square as `n / 2` allows.
pub fn height_field(n: usize) -> Vec<Triangle> {
    let quads = (n / 2).max(1);
    let mut nx = (quads as f64).sqrt() as usize;
    while !quads.is_multiple_of(nx) {
        nx -= 1;
    }
    let nz = quads / nx;
    let bumps: Vec<(f32, f32, f32, f32)> = (0..24)
        .map(|i| {
            let f = i as f32;
            (
                (f * 2.39).sin() * 4.0,
                (f * 1.73).cos() * 4.0,
                0.2 + 0.1 * (f * 0.7).sin().abs(),
                0.3 + 0.8 * (f * 3.1).sin().abs(),
            )
        })
        .collect();
    let h = |x: f32, z: f32| {
        let mut y = 0.05 * (3.0 * x).sin() * (2.0 * z).cos();
        for &(bx, bz, r, a) in &bumps {
            let d2 = (x - bx).powi(2) + (z - bz).powi(2);
            y += a * (-d2 / (2.0 * r * r * 4.0)).exp();
        }
        y
    };
    let p = |i: usize, j: usize| {
        let x = -5.0 + 10.0 * i as f32 / nx as f32;
        let z = -5.0 + 10.0 * j as f32 / nz as f32;
        Vec3::new(x, h(x, z), z)
    };
    let tri = |a: Vec3, b: Vec3, c: Vec3| {
        let n = (b - a).cross(c - a).normalize_or_zero();
        Triangle {
            p: [a, b, c],
            n: [n; 3],
            material: 0,
        }
    };
    let mut tris = Vec::with_capacity(2 * quads);
    for i in 0..nx {
        for j in 0..nz {
            let (p00, p10, p01, p11) = (p(i, j), p(i + 1, j), p(i, j + 1), p(i + 1, j + 1));
            tris.push(tri(p00, p11, p10));
            tris.push(tri(p00, p01, p11));
        }
    }
    tris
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
