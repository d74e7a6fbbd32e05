//! The GPU voxelizer (`guide::voxelize`, `shaders/voxelize.wgsl`)
//! against the exact CPU oracle `voxel::voxelize`: the shipped scenes at their
//! own dims and at 32^3, and hand-made hard cases (slivers, tiny and
//! degenerate triangles, axis-aligned triangles, triangles in voxel faces and
//! in the grid's faces, emitters, a triangle spanning the grid, random
//! batches); and that the explanations of differences reject real ones.
//!
//! Everything runs with the per-voxel triangle/box test in f32 and, where the
//! device has `SHADER_F64` (lavapipe does), in f64. What rounding may explain is
//! `common::voxel_oracle`'s (its module docs).

mod common;

use common::shipped;
use common::voxel_oracle::*;
use guide::Precision;
use guide::voxelize::DEFAULT_SUPERSAMPLE;
use voxel::{EMITTER, OCCUPIED, VoxelGrid, voxelize};

/// A shipped scene against the oracle at its own dims and at 32^3, in every precision, at the
/// default supersampling and at 8.
fn scene_case(name: &str, expect_dims: [u32; 3]) {
    let scene = shipped(name);
    assert_eq!(scene.settings.voxel_dims, expect_dims, "{name}: the scene's voxel dims");
    let tris: Vec<Tri> = scene.triangles.iter().map(|t| (t.p, scene.is_emissive(t))).collect();
    let grid = VoxelGrid::for_scene(&scene).unwrap();
    for dims in [expect_dims, [32, 32, 32]] {
        let g = VoxelGrid::new(grid.bounds, dims).unwrap();
        let cpu = voxelize(&g, tris.iter().copied());
        for p in precisions() {
            for s in [DEFAULT_SUPERSAMPLE, 8] {
                let (tags, stats, tolerated) = check_with(name, &g, &tris, &cpu, s, p);
                eprintln!(
                    "{name} dims {dims:?} {p:?} supersample {s}: {} triangles, {} occupied, {} \
                     emitter voxels, {tolerated} tolerated differences; pass {} ({:?}, target {:?})",
                    stats.triangles,
                    tags.count_with(OCCUPIED),
                    tags.count_with(EMITTER),
                    stats.pass_ms().map_or("n/a".into(), |ms| format!("{ms:.3} ms")),
                    stats.timings.source,
                    stats.target_size
                );
                assert!(tags.count_with(OCCUPIED) > 0 && tags.count_with(EMITTER) > 0);
            }
        }
    }
}

#[test]
fn cornell_wall_matches_the_oracle() {
    scene_case("cornell-wall", [13, 18, 13]);
}

#[test]
fn underwater_matches_the_oracle() {
    scene_case("underwater", [11, 11, 11]);
}

#[test]
fn triangles_in_voxel_faces_tag_both_sides() {
    let g = grid4();
    let tris: Vec<Tri> = vec![
        // In z = 2, general position inside the face plane.
        ([v(0.3, 0.2, 2.0), v(2.7, 0.4, 2.0), v(0.5, 1.6, 2.0)], false),
        // In x = 1, edges on y = 1 and z = 3 planes.
        ([v(1.0, 1.0, 0.5), v(1.0, 1.0, 3.0), v(1.0, 3.5, 3.0)], false),
        // In y = 3: a full voxel face (both triangles of a quad).
        ([v(1.0, 3.0, 1.0), v(2.0, 3.0, 1.0), v(2.0, 3.0, 2.0)], false),
        ([v(1.0, 3.0, 1.0), v(2.0, 3.0, 2.0), v(1.0, 3.0, 2.0)], false),
        // In z = 1 with its hypotenuse through the voxel corners (2, 2), (1, 3), (3, 1).
        ([v(0.0, 0.0, 1.0), v(4.0, 0.0, 1.0), v(0.0, 4.0, 1.0)], false),
        // A voxel edge as a degenerate triangle: x = 2, y = 2, z in [0.5, 3.5].
        ([v(2.0, 2.0, 0.5), v(2.0, 2.0, 3.5), v(2.0, 2.0, 1.0)], false),
        // One vertex exactly on a voxel corner, the rest in one voxel.
        ([v(2.0, 2.0, 2.0), v(2.4, 2.3, 2.6), v(2.7, 2.1, 2.2)], false),
        // Only a vertex touches voxel corner (3, 3, 3) from outside the voxel (2, 2, 2).
        ([v(3.0, 3.0, 3.0), v(3.9, 3.2, 3.5), v(3.4, 3.8, 3.1)], false),
    ];
    check_each("grid4 face triangles", &g, &tris);
    // The oracle tags both sides: check that the test exercises it.
    let both = voxelize(&g, [tris[0]]);
    assert!(both.has([0, 0, 1], OCCUPIED) && both.has([0, 0, 2], OCCUPIED));

    let g = odd_grid();
    let (x2, y1, y3, z4) = (pl(&g, 0, 2), pl(&g, 1, 1), pl(&g, 1, 3), pl(&g, 2, 4));
    let (x5, z1, z7) = (pl(&g, 0, 5), pl(&g, 2, 1), pl(&g, 2, 7));
    let tris: Vec<Tri> = vec![
        ([v(-1.0, 0.5, z4), v(1.5, 0.7, z4), v(0.1, 1.8, z4)], false),
        ([v(x2, 0.3, -0.5), v(x2, 1.7, 0.4), v(x2, 0.9, 3.1)], false),
        ([v(x2, y1, z1), v(x5, y1, z1), v(x5, y3, z7)], false),
        ([v(0.0, y3, 0.0), v(1.9, y3, 0.1), v(0.4, y3, 2.9)], false),
        ([v(x2, y1, z4), v(x5, y3, z4), v(x2, y3, z4)], true),
    ];
    check_each("odd-grid face triangles", &g, &tris);
}

#[test]
fn triangles_in_the_grid_faces() {
    for g in [grid4(), odd_grid()] {
        let (lo, hi) = (g.bounds.min, g.bounds.max);
        let c = g.bounds.center();
        let e = g.bounds.extent();
        let tris: Vec<Tri> = vec![
            // Covering the min z face and the max x face completely.
            ([v(lo.x, lo.y, lo.z), v(hi.x, lo.y, lo.z), v(hi.x, hi.y, lo.z)], false),
            ([v(lo.x, lo.y, lo.z), v(hi.x, hi.y, lo.z), v(lo.x, hi.y, lo.z)], false),
            ([v(hi.x, lo.y, lo.z), v(hi.x, hi.y, lo.z), v(hi.x, c.y, hi.z)], true),
            // Part of the max y face, sticking out of the grid.
            ([v(c.x, hi.y, c.z), v(hi.x + e.x, hi.y, c.z), v(c.x, hi.y, hi.z + 0.5 * e.z)], false),
            // Just outside the max z face: tags nothing.
            (
                [
                    v(lo.x, lo.y, f32::from_bits(hi.z.to_bits() + 1)),
                    v(hi.x, lo.y, f32::from_bits(hi.z.to_bits() + 1)),
                    v(c.x, hi.y, f32::from_bits(hi.z.to_bits() + 1)),
                ],
                false,
            ),
            // Touching the grid only at its corner `hi`, from outside.
            ([hi, hi + v(1.0, 0.2, 0.3), hi + v(0.4, 1.0, 0.1)], false),
            // Along the min x / min y grid edge.
            ([v(lo.x, lo.y, lo.z), v(lo.x, lo.y, hi.z), v(lo.x, lo.y, c.z)], false),
            // Entirely outside.
            ([lo - e, lo - 0.5 * e, lo - v(0.1, 0.9, 0.3) * e], false),
        ];
        check_each(&format!("grid faces of {:?}", g.dims), &g, &tris);
    }
}

#[test]
fn axis_aligned_triangles() {
    let mut r = Rand::new(1);
    for g in [grid4(), odd_grid()] {
        let b = g.bounds;
        let mut tris = Vec::new();
        for axis in 0..3 {
            for n in 0..6 {
                // Right triangles with legs along the other two axes, at a random depth.
                let (a1, a2) = ((axis + 1) % 3, (axis + 2) % 3);
                let mut p = r.point_in(&b);
                let mut q = p;
                let mut s = p;
                let scale = if n < 3 { 0.1 } else { 0.6 };
                q[a1] += r.range(-1.0, 1.0) * scale * b.extent()[a1];
                s[a2] += r.range(-1.0, 1.0) * scale * b.extent()[a2];
                if n == 5 {
                    // At a plane.
                    let i = 1 + (r.f() * (g.dims[axis] - 1) as f32) as u32;
                    for t in [&mut p, &mut q, &mut s] {
                        t[axis] = g.plane(axis, i);
                    }
                }
                tris.push(([p, q, s], n % 2 == 0));
            }
        }
        check_each(&format!("axis-aligned in {:?}", g.dims), &g, &tris);
    }
}

#[test]
fn thin_slivers() {
    let mut r = Rand::new(2);
    for g in [grid4(), odd_grid()] {
        let b = g.bounds;
        let mut tris = Vec::new();
        for width in [1e-2f32, 1e-4, 1e-7, 0.0] {
            for _ in 0..5 {
                let a = r.point_in(&b);
                let dir = r.unit();
                let len = r.range(0.3, 1.0) * b.extent().length();
                let side = dir.cross(r.unit()).normalize();
                let t = r.range(0.0, 1.0);
                let p1 = a + dir * len;
                // Apex near the long edge: a "cap"; and a "needle" (two vertices close).
                tris.push(([a, p1, a + dir * len * t + side * width * len], false));
                tris.push(([a, p1, p1 + side * width * len], true));
            }
        }
        check_each(&format!("slivers in {:?}", g.dims), &g, &tris);
    }
}

#[test]
fn tiny_and_degenerate_triangles() {
    let mut r = Rand::new(3);
    for g in [grid4(), odd_grid()] {
        let b = g.bounds;
        let vs = g.voxel_size();
        let mut tris = Vec::new();
        for size in [1e-2f32, 1e-4, 1e-6] {
            for i in 0..4 {
                let mut a = r.point_in(&b);
                if i == 1 {
                    // A vertex on a voxel corner.
                    let c = g.voxel_of(a).unwrap();
                    a = g.voxel_bounds(c).min;
                } else if i == 2 {
                    // A vertex on a voxel edge.
                    let c = g.voxel_of(a).unwrap();
                    a.x = g.voxel_bounds(c).min.x;
                    a.z = g.voxel_bounds(c).max.z;
                }
                let d = vs * size;
                tris.push(([a, a + r.unit() * d, a + r.unit() * d], i % 2 == 1));
            }
        }
        // Points (on a corner, on a face, inside), segments, repeated vertices.
        let corner = g.voxel_bounds([1, 1, 1]).min;
        let inside = g.voxel_center([2, 1, 3]);
        let mut on_face = inside;
        on_face.y = g.voxel_bounds([2, 1, 3]).max.y;
        tris.push(([corner; 3], false));
        tris.push(([on_face; 3], true));
        tris.push(([inside; 3], false));
        let (p, q) = (r.point_in(&b), r.point_in(&b));
        tris.push(([p, q, p], false));
        tris.push(([p, q, 0.5 * (p + q)], false));
        tris.push(([corner, g.voxel_bounds([2, 3, 2]).max, corner], false));
        check_each(&format!("tiny in {:?}", g.dims), &g, &tris);
    }
}

#[test]
fn emitters_get_their_own_bit() {
    let g = odd_grid();
    let c = g.bounds.center();
    let tris: Vec<Tri> = vec![
        ([c + v(-0.9, -0.5, 0.1), c + v(0.8, -0.4, 0.0), c + v(0.0, 0.6, 0.2)], false),
        ([c + v(-0.9, -0.5, 0.3), c + v(0.8, -0.4, 0.2), c + v(0.0, 0.6, 0.4)], true),
        ([c + v(0.2, -0.8, -1.0), c + v(0.3, 0.7, -1.1), c + v(0.1, 0.1, 1.2)], true),
    ];
    let tags = check("emitters", &g, &tris);
    assert!(tags.count_with(OCCUPIED | EMITTER) > 0);
    assert!(tags.count_with(OCCUPIED) > tags.count_with(EMITTER));
    assert_eq!(tags.bits.iter().filter(|&&b| b == EMITTER).count(), 0, "EMITTER without OCCUPIED");
}

#[test]
fn a_triangle_spanning_the_grid() {
    for g in [grid4(), odd_grid()] {
        let (lo, hi) = (g.bounds.min, g.bounds.max);
        let e = g.bounds.extent();
        let tris: Vec<Tri> = vec![
            // Diagonal through the whole grid, vertices far outside.
            ([lo - e, v(hi.x + e.x, lo.y - e.y, hi.z + e.z), hi + e], false),
            // Through the corners lo, (hi.x, hi.y, lo.z), (lo.x, hi.y, hi.z).
            ([lo, v(hi.x, hi.y, lo.z), v(lo.x, hi.y, hi.z)], true),
            // Big and steep, nearly axis-aligned.
            (
                [
                    lo - 0.2 * e,
                    v(hi.x + 0.2 * e.x, lo.y - 0.2 * e.y, lo.z + 0.01 * e.z),
                    v(lo.x, hi.y + e.y, hi.z - 0.3 * e.z),
                ],
                false,
            ),
        ];
        check_each(&format!("spanning {:?}", g.dims), &g, &tris);
    }
}

#[test]
fn random_batches() {
    let mut r = Rand::new(4);
    for g in [grid4(), odd_grid(), offset_grid(), flat_grid()] {
        let b = g.bounds;
        let big = grown(&b, 0.2 * b.extent().max_element());
        let mut tris = Vec::new();
        for i in 0..400 {
            let a = r.point_in(&big);
            let size = [0.01f32, 0.1, 0.5, 1.5][i % 4] * b.extent().max_element();
            let p1 = a + r.unit() * size * r.f();
            let p2 = a + r.unit() * size * r.f();
            tris.push(([a, p1, p2], i % 7 == 0));
        }
        let tags = check(&format!("random batch in {:?}", g.dims), &g, &tris);
        assert!(tags.count_with(OCCUPIED) > 0);
        let few = &tris[..100];
        let cpu = voxelize(&g, few.iter().copied());
        for p in precisions() {
            for s in [1, 2, 8] {
                check_with(&format!("random batch in {:?}", g.dims), &g, few, &cpu, s, p);
            }
        }
    }
}

/// The tolerance is not vacuous: a difference deep inside or far from a
/// triangle is reported as unexplained, one at rounding distance is not.
#[test]
fn explanations_reject_real_differences() {
    let g = grid4();
    let tri = ([v(0.5, 0.5, 1.0), v(3.5, 0.5, 1.0), v(0.5, 3.5, 1.0)], false);
    let cpu = voxelize(&g, [tri]);
    // In z = 1 it tags the layers z = 0 and z = 1; a missed voxel of either is
    // a real miss (the triangle crosses the voxel's face, not just its edge).
    let mut gpu = cpu.clone();
    gpu.set([1, 1, 0], 0);
    // An over-mark two layers away.
    gpu.insert([1, 1, 3], OCCUPIED);
    // An emitter bit that no emissive triangle explains.
    gpu.insert([0, 0, 1], EMITTER);
    let d = explain(&g, &[tri], &gpu, &cpu, Precision::F32);
    assert_eq!(d.len(), 3);
    assert!(d.iter().all(|d| !d.tolerated), "{}", d[0].text);
    assert!(d[0].text.contains("NOT explained"), "{}", d[0].text);

    // Nudged off the plane z = 1 by a few ulps: the oracle tags only z = 0, and
    // the GPU's exact bounding-box test must agree: no tolerance.
    let z = f32::from_bits(1.0f32.to_bits() - 3);
    let flat = ([v(0.5, 0.5, z), v(3.5, 0.5, z), v(0.5, 3.5, z)], false);
    let cpu = voxelize(&g, [flat]);
    assert!(!cpu.has([0, 0, 1], OCCUPIED) && cpu.has([0, 0, 0], OCCUPIED));
    let mut gpu = cpu.clone();
    gpu.insert([0, 0, 1], OCCUPIED);
    let d = explain(&g, &[flat], &gpu, &cpu, Precision::F32);
    assert!(d.len() == 1 && !d[0].tolerated, "{}", d[0].text);

    // The plane x + y = 2 + 1e-6 passes 7e-7 beside the voxel edge x = y = 1:
    // the oracle leaves voxel [0, 0, 1] out, and an f32 test tagging it is
    // within rounding; a vertex-free miss of a voxel it cuts through deeply is not.
    let e = 2.000001f32;
    let oblique = ([v(e, 0.0, 0.5), v(0.0, e, 0.5), v(e, 0.0, 3.5)], false);
    let cpu = voxelize(&g, [oblique]);
    assert!(!cpu.has([0, 0, 1], OCCUPIED) && cpu.has([1, 0, 1], OCCUPIED));
    let mut gpu = cpu.clone();
    gpu.insert([0, 0, 1], OCCUPIED);
    gpu.set([1, 0, 2], 0);
    let d = explain(&g, &[oblique], &gpu, &cpu, Precision::F32);
    assert_eq!(d.len(), 2);
    assert!(d[0].voxel == [0, 0, 1] && d[0].tolerated, "{}", d[0].text);
    assert!(d[0].text.contains("passes "), "{}", d[0].text);
    assert!(d[1].voxel == [1, 0, 2] && !d[1].tolerated, "{}", d[1].text);
    // 7e-7 is far beyond what the f64 test can get wrong.
    let d = explain(&g, &[oblique], &gpu, &cpu, Precision::F64);
    assert!(!d[0].tolerated, "{}", d[0].text);
}
