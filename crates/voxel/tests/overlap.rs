//! The separating axis test against polygon clipping, on random pairs.
mod common;

use common::{EXACT_FALLBACKS, overlap_big, overlap_exact, overlap_reference};
use glam::Vec3;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use scene::Aabb;
use std::sync::atomic::Ordering::Relaxed;
use voxel::triangle_box_overlap;

/// Triangles and boxes on a 1/16 lattice (the reference is exact on a finer one).
const STEP: f32 = 16.0;

fn lattice_point(rng: &mut Pcg64, lo: i32, hi: i32) -> Vec3 {
    Vec3::from_array(std::array::from_fn(|_| rng.random_range(lo..=hi) as f32 / STEP))
}

/// A random triangle on a coarse lattice: proper, sliver, segment or point, often with
/// coordinates shared with the box so that faces, edges and corners touch exactly.
fn lattice_triangle(rng: &mut Pcg64, b: &Aabb) -> [Vec3; 3] {
    let mut t = [0; 3].map(|_| lattice_point(rng, -16, 80));
    for v in &mut t {
        for k in 0..3 {
            match rng.random_range(0..6) {
                0 => v[k] = b.min[k],
                1 => v[k] = b.max[k],
                _ => {}
            }
        }
    }
    match rng.random_range(0..10) {
        0 => t[2] = t[1],                       // two equal
        1 => t = [t[0]; 3],                     // point
        2 => t[2] = t[0] + 2.0 * (t[1] - t[0]), // collinear, third outside the segment
        3 => t[2] = 0.5 * (t[0] + t[1]),        // collinear, third between (on the lattice
        _ => {}                                 //   only if the midpoint is; checked below)
    }
    t
}

fn on_lattice(t: &[Vec3; 3]) -> bool {
    t.iter().all(|v| v.to_array().iter().all(|&c| (c * STEP).fract() == 0.0))
}

#[test]
fn agrees_with_exact_clipping_on_a_lattice() {
    let mut rng = Pcg64::seed_from_u64(11);
    let (mut hits, mut misses, mut touches, mut degenerate) = (0, 0, 0, 0);
    for _ in 0..60_000 {
        let a = lattice_point(&mut rng, 0, 64);
        let d = Vec3::from_array(std::array::from_fn(|_| rng.random_range(1..=24) as f32 / STEP));
        let b = Aabb::new(a, a + d);
        let t = lattice_triangle(&mut rng, &b);
        if !on_lattice(&t) {
            continue;
        }
        let want = overlap_exact(&t, &b);
        assert_eq!(triangle_box_overlap(&t, &b), want, "triangle {t:?} box {b:?}");
        if (hits + misses) % 16 == 0 {
            // The slow exact reference (used where f64 clipping is unsure) agrees too.
            assert_eq!(overlap_big(&t, &b), want, "triangle {t:?} box {b:?}");
        }
        if want {
            hits += 1;
            // Overlapping the box but not the box shrunk by 1/256: touching or nearly so.
            let s = Vec3::splat(1.0 / 256.0);
            touches += !overlap_exact(&t, &Aabb::new(b.min + s, b.max - s)) as i32;
        } else {
            misses += 1;
        }
        degenerate += ((t[1] - t[0]).cross(t[2] - t[0]) == Vec3::ZERO) as i32;
    }
    assert!(hits > 10_000 && misses > 10_000, "hits {hits} misses {misses}");
    assert!(touches > 2_000, "touching cases {touches}");
    assert!(degenerate > 5_000, "degenerate cases {degenerate}");
}

#[test]
fn agrees_with_clipping_on_random_floats() {
    let mut rng = Pcg64::seed_from_u64(12);
    let (mut hits, mut misses) = (0, 0);
    for i in 0..60_000 {
        let v = |rng: &mut Pcg64| Vec3::new(rng.random(), rng.random(), rng.random()) * 3.0 - 1.0;
        let a = v(&mut rng);
        let b = Aabb::new(a, a + 0.05 + 1.2 * Vec3::new(rng.random(), rng.random(), rng.random()));
        let mut t = [v(&mut rng), v(&mut rng), v(&mut rng)];
        if i % 4 == 0 {
            // Small triangles next to the box, often just touching it.
            let c = b.center() + (b.extent() * 0.5 + 0.02) * (v(&mut rng) - 0.5).signum();
            t = t.map(|p| c + 0.05 * p);
        }
        if i % 3 == 0 {
            // A box face through a vertex: touching when the rest of the triangle is outside.
            let k = rng.random_range(0..3);
            let m = t.iter().map(|p| p[k]).fold(f32::INFINITY, f32::min);
            let w = b.extent()[k];
            let b2 = Aabb { min: b.min.with_elem(k, m - w), max: b.max.with_elem(k, m) };
            let want = overlap_reference(&t, &b2);
            assert_eq!(triangle_box_overlap(&t, &b2), want, "triangle {t:?} box {b2:?}");
        }
        let want = overlap_reference(&t, &b);
        assert_eq!(triangle_box_overlap(&t, &b), want, "triangle {t:?} box {b:?}");
        if want { hits += 1 } else { misses += 1 }
    }
    assert!(hits > 5_000 && misses > 5_000, "hits {hits} misses {misses}");
    // Touching cases (vertex on a box face) are decided by exact clipping.
    let exact = EXACT_FALLBACKS.load(Relaxed);
    assert!(exact > 500, "{exact} cases needed exact clipping");
}

trait WithElem {
    fn with_elem(self, k: usize, v: f32) -> Self;
}

impl WithElem for Vec3 {
    fn with_elem(mut self, k: usize, v: f32) -> Self {
        self[k] = v;
        self
    }
}
