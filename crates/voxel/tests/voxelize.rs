mod common;

use std::collections::BTreeSet;

use common::{overlap_exact, overlap_reference};
use glam::Vec3;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use scene::{Aabb, Camera, Material, MaterialKind, Scene, Settings, Triangle};
use voxel::{EMITTER, OCCUPIED, VoxelGrid, VoxelTags, triangle_voxels, voxelize, voxelize_scene};

/// [0, 4]^3 in 4^3 voxels: planes at the integers.
fn grid4() -> VoxelGrid {
    VoxelGrid::new(Aabb::new(Vec3::ZERO, Vec3::splat(4.0)), [4, 4, 4]).unwrap()
}

fn v(x: f32, y: f32, z: f32) -> Vec3 {
    Vec3::new(x, y, z)
}

fn one(grid: &VoxelGrid, t: [Vec3; 3]) -> VoxelTags {
    voxelize(grid, [(t, false)])
}

fn tagged(tags: &VoxelTags) -> BTreeSet<[u32; 3]> {
    tags.iter().filter(|&(_, b)| b != 0).map(|(c, _)| c).collect()
}

/// Every voxel of `xs` x `ys` x `zs`.
fn boxes(xs: &[u32], ys: &[u32], zs: &[u32]) -> BTreeSet<[u32; 3]> {
    let mut s = BTreeSet::new();
    for &x in xs {
        for &y in ys {
            for &z in zs {
                s.insert([x, y, z]);
            }
        }
    }
    s
}

/// Brute force over every voxel with an independent overlap test.
fn reference(grid: &VoxelGrid, t: &[Vec3; 3], overlap: fn(&[Vec3; 3], &Aabb) -> bool) -> BTreeSet<[u32; 3]> {
    (0..grid.count()).map(|i| grid.coords(i)).filter(|&c| overlap(t, &grid.voxel_bounds(c))).collect()
}

#[test]
fn triangle_on_a_voxel_face_tags_both_sides() {
    let g = grid4();
    // In the plane z = 2; its footprint covers cells (0..=2, 0) and (0..=1, 1) in x, y.
    let t = [v(0.5, 0.25, 2.0), v(2.5, 0.25, 2.0), v(0.5, 1.75, 2.0)];
    let mut want = boxes(&[0, 1, 2], &[0], &[1, 2]);
    want.extend(boxes(&[0, 1], &[1], &[1, 2]));
    assert_eq!(tagged(&one(&g, t)), want);

    // With an edge on the line y = 1, z = 2: the four voxels around that line, on both
    // sides of x = 1 as well.
    let t = [v(0.5, 1.0, 2.0), v(1.5, 1.0, 2.0), v(1.0, 1.5, 2.0)];
    assert_eq!(tagged(&one(&g, t)), boxes(&[0, 1], &[0, 1], &[1, 2]));

    // On the grid's own min and max faces only the layer inside is tagged.
    let t = [v(0.5, 0.5, 0.0), v(1.5, 0.5, 0.0), v(0.5, 1.5, 0.0)];
    assert_eq!(tagged(&one(&g, t)), boxes(&[0, 1], &[0, 1], &[0]));
    let t = [v(0.5, 0.5, 4.0), v(1.5, 0.5, 4.0), v(0.5, 1.5, 4.0)];
    assert_eq!(tagged(&one(&g, t)), boxes(&[0, 1], &[0, 1], &[3]));
}

#[test]
fn small_triangles() {
    let g = grid4();
    let t = [v(1.2, 2.3, 3.1), v(1.7, 2.4, 3.6), v(1.3, 2.9, 3.4)];
    assert_eq!(tagged(&one(&g, t)), boxes(&[1], &[2], &[3]));

    // A plane can meet at most 7 of the 8 open octants around a point, so a small triangle
    // crossing x = 2, y = 2 and z = 2 near the corner (2, 2, 2) tags 7 voxels: this one lies
    // in x + y + z = 6.25 and misses voxel (1, 1, 1) ...
    let t = [v(2.75, 1.75, 1.75), v(1.75, 2.75, 1.75), v(1.75, 1.75, 2.75)];
    let mut want = boxes(&[1, 2], &[1, 2], &[1, 2]);
    want.remove(&[1, 1, 1]);
    assert_eq!(tagged(&one(&g, t)), want);
    // ... and only one through the corner itself (x + y + z = 6, the corner is its centroid)
    // tags all 8, voxel (1, 1, 1) by that single point.
    let t = [v(2.75, 1.625, 1.625), v(1.625, 2.75, 1.625), v(1.625, 1.625, 2.75)];
    assert_eq!(tagged(&one(&g, t)), boxes(&[1, 2], &[1, 2], &[1, 2]));
    // Shifted by one f32 ulp below the corner, voxel (2, 2, 2) is lost instead.
    let d = 1.625 - f32::EPSILON;
    let t = [v(2.75, d, d), v(d, 2.75, d), v(d, d, 2.75)];
    let mut want = boxes(&[1, 2], &[1, 2], &[1, 2]);
    want.remove(&[2, 2, 2]);
    assert_eq!(tagged(&one(&g, t)), want);
}

#[test]
fn triangle_spanning_the_grid_matches_clipping() {
    // Non-cubic, with integer planes so the exact reference applies.
    let g = VoxelGrid::new(Aabb::new(Vec3::ZERO, v(13.0, 18.0, 13.0)), [13, 18, 13]).unwrap();
    let t = [v(0.0625, 0.125, 0.5), v(12.9375, 17.5, 6.25), v(3.0, 16.8125, 12.875)];
    let got = tagged(&one(&g, t));
    assert!(got.len() > 200, "{} voxels", got.len());
    assert_eq!(got, reference(&g, &t, overlap_exact));
    assert_eq!(triangle_voxels(&g, &t).into_iter().collect::<BTreeSet<_>>(), got);

    // Planes that are not exact in f32, against f64 clipping.
    let g = VoxelGrid::padded(Aabb::new(v(-1.3, 0.2, -0.7), v(2.1, 3.3, 1.9)), [11, 11, 11]).unwrap();
    let t = [v(-1.3, 0.2, -0.7), v(2.1, 1.9, 0.4), v(0.3, 3.3, 1.9)];
    assert_eq!(tagged(&one(&g, t)), reference(&g, &t, overlap_reference));
}

#[test]
fn degenerate_triangles_tag_what_the_segment_or_point_touches() {
    let g = grid4();
    // Collinear, along x in the line y = 1, z = 2.5: both sides of y = 1.
    let t = [v(0.5, 1.0, 2.5), v(2.5, 1.0, 2.5), v(1.5, 1.0, 2.5)];
    assert_eq!(tagged(&one(&g, t)), boxes(&[0, 1, 2], &[0, 1], &[2]));
    // Collinear, diagonal, two vertices equal.
    let t = [v(0.5, 0.5, 0.5), v(3.5, 2.0, 1.25), v(3.5, 2.0, 1.25)];
    let got = tagged(&one(&g, t));
    assert_eq!(got, reference(&g, &t, overlap_exact));
    assert!(got.contains(&[0, 0, 0]) && got.contains(&[3, 1, 1]) && !got.contains(&[3, 0, 0]));
    // Points: inside, on a face, on a line, at an interior corner, at the grid's max corner.
    assert_eq!(tagged(&one(&g, [v(2.5, 1.5, 3.5); 3])), boxes(&[2], &[1], &[3]));
    assert_eq!(tagged(&one(&g, [v(2.0, 1.5, 3.5); 3])), boxes(&[1, 2], &[1], &[3]));
    assert_eq!(tagged(&one(&g, [v(2.0, 1.5, 3.0); 3])), boxes(&[1, 2], &[1], &[2, 3]));
    assert_eq!(tagged(&one(&g, [v(2.0, 2.0, 2.0); 3])), boxes(&[1, 2], &[1, 2], &[1, 2]));
    assert_eq!(tagged(&one(&g, [v(4.0, 4.0, 4.0); 3])), boxes(&[3], &[3], &[3]));
    // Outside the grid and non-finite: nothing, no panic.
    assert!(tagged(&one(&g, [v(4.5, 1.0, 1.0); 3])).is_empty());
    assert!(tagged(&one(&g, [v(0.5, 0.5, 0.5), v(1.0, f32::NAN, 1.0), v(2.0, 2.0, 2.0)])).is_empty());
    assert!(tagged(&one(&g, [v(0.5, 0.5, 0.5), v(1.0, f32::INFINITY, 1.0), v(2.0, 2.0, 2.0)])).is_empty());
}

#[test]
fn emitters_are_tagged_and_flags_accumulate() {
    let g = grid4();
    let a = [v(0.5, 0.5, 0.5), v(1.5, 0.5, 0.5), v(0.5, 0.7, 0.5)];
    let b = [v(0.6, 0.6, 0.6), v(0.9, 0.6, 0.6), v(0.6, 0.9, 0.6)];
    let c = [v(2.5, 0.5, 0.5), v(2.9, 0.5, 0.5), v(2.5, 0.9, 0.5)];
    let tags = voxelize(&g, [(a, false), (b, true), (c, true)]);
    assert_eq!(tags.get([0, 0, 0]), OCCUPIED | EMITTER);
    assert_eq!(tags.get([1, 0, 0]), OCCUPIED);
    assert_eq!(tags.get([2, 0, 0]), OCCUPIED | EMITTER);
    assert_eq!(tags.count_with(OCCUPIED), 3);
    assert_eq!(tags.count_with(EMITTER), 2);
}

#[test]
fn voxelize_scene_uses_materials_and_the_scene_grid() {
    let mat = |name: &str, emission: f32| Material {
        name: name.into(),
        kind: MaterialKind::Diffuse,
        albedo: Vec3::splat(0.5),
        emission: Vec3::splat(emission),
        two_sided_emission: false,
        ior: 1.5,
    };
    let tri = |p: [Vec3; 3], material| Triangle { p, n: [Vec3::Z; 3], material };
    let floor = tri([v(0.0, 0.0, 0.0), v(3.5, 0.0, 0.0), v(0.0, 3.5, 0.0)], 0);
    let lamp = tri([v(3.25, 3.25, 4.0), v(4.0, 3.25, 4.0), v(4.0, 4.0, 4.0)], 1);
    let scene = Scene {
        triangles: vec![floor, lamp],
        materials: vec![mat("floor", 0.0), mat("lamp", 10.0)],
        emitters: vec![],
        camera: Camera::look_at(v(2.0, 2.0, 10.0), Vec3::splat(2.0), Vec3::Y, 1.0),
        bounds: Aabb::new(Vec3::ZERO, Vec3::splat(4.0)),
        settings: Settings { voxel_dims: [4, 4, 4], ..Settings::default() },
        warnings: vec![],
    };
    let g = VoxelGrid::for_scene(&scene).unwrap();
    assert_eq!(g.dims, [4, 4, 4]);
    let tags = voxelize_scene(&g, &scene);
    // The floor is in the (padded) bottom layer only, in the 10 cells with x + y <= 3.
    assert_eq!(tags.count_with(OCCUPIED), 10 + 1);
    assert_eq!(tags.count_with(EMITTER), 1);
    assert_eq!(tags.get([3, 3, 3]), OCCUPIED | EMITTER);
    assert_eq!(tags.get([0, 0, 0]), OCCUPIED);
    assert_eq!(tags.get([3, 0, 0]), OCCUPIED);
    assert_eq!(tags.get([0, 0, 1]), 0);
}

fn random_triangle(rng: &mut Pcg64, g: &VoxelGrid) -> [Vec3; 3] {
    let b = g.bounds;
    let point = |rng: &mut Pcg64| {
        b.min - 0.1 * b.extent() + Vec3::from_array(std::array::from_fn(|_| rng.random())) * 1.2 * b.extent()
    };
    let mut t = [point(rng), point(rng), point(rng)];
    match rng.random_range(0..8) {
        // Small: within about a voxel.
        0 | 1 => {
            let c = t[0];
            let s = g.voxel_size() * rng.random_range(0.05..1.5);
            t = t.map(|p| c + (p - b.min) / b.extent() * s);
        }
        // Vertices on planes.
        2 => {
            for p in &mut t {
                for k in 0..3 {
                    if rng.random_bool(0.5) {
                        p[k] = g.plane(k, rng.random_range(0..=g.dims[k]));
                    }
                }
            }
        }
        // Degenerate.
        3 => t[2] = t[0] + rng.random::<f32>() * (t[1] - t[0]),
        4 => t = [t[0]; 3],
        _ => {}
    }
    t
}

/// Every voxel whose closed box holds a point of the triangle must be tagged: vertices, edge
/// midpoints and random barycentric points, taken in f64 (where vertices and midpoints are
/// exact). Sampling only bounds the tagged set from below, so the tagged set is also checked
/// against f64 clipping.
#[test]
fn property_sampled_points_are_tagged_and_nothing_else() {
    let mut rng = Pcg64::seed_from_u64(3);
    let grids = [
        VoxelGrid::padded(Aabb::new(v(-0.3, 0.0, -2.0), v(5.1, 7.9, 3.3)), [13, 18, 13]).unwrap(),
        VoxelGrid::new(Aabb::new(Vec3::ZERO, Vec3::splat(11.0)), [11, 11, 11]).unwrap(),
    ];
    let mut total = 0;
    for i in 0..3000 {
        let g = &grids[i % 2];
        let t = random_triangle(&mut rng, g);
        let tags = one(g, t);
        let p: [[f64; 3]; 3] = t.map(|x| x.to_array().map(f64::from));
        let mut samples = vec![p[0], p[1], p[2]];
        for (a, b) in [(0, 1), (1, 2), (2, 0)] {
            samples.push(std::array::from_fn(|k| 0.5 * (p[a][k] + p[b][k])));
        }
        for _ in 0..64 {
            let (mut u, mut w): (f64, f64) = (rng.random(), rng.random());
            if u + w > 1.0 {
                (u, w) = (1.0 - u, 1.0 - w);
            }
            samples
                .push(std::array::from_fn(|k| p[0][k] + u * (p[1][k] - p[0][k]) + w * (p[2][k] - p[0][k])));
        }
        for s in &samples {
            // Per axis, the voxels whose closed extent holds the coordinate (two on a plane).
            let holding: [Vec<u32>; 3] = std::array::from_fn(|k| {
                (0..g.dims[k])
                    .filter(|&i| g.plane(k, i) as f64 <= s[k] && s[k] <= g.plane(k, i + 1) as f64)
                    .collect()
            });
            for c in boxes(&holding[0], &holding[1], &holding[2]) {
                assert_ne!(tags.get(c), 0, "triangle {t:?}: sample {s:?} is in voxel {c:?}");
            }
        }
        let got = tagged(&tags);
        assert_eq!(got, reference(g, &t, overlap_reference), "triangle {t:?}");
        total += got.len();
    }
    assert!(total > 20_000, "{total} voxels tagged in all");
}
