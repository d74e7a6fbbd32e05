use glam::Vec3;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use scene::Aabb;
use voxel::{GridError, VoxelGrid};

fn grid(min: [f32; 3], max: [f32; 3], dims: [u32; 3]) -> VoxelGrid {
    VoxelGrid::new(Aabb::new(Vec3::from(min), Vec3::from(max)), dims).unwrap()
}

#[test]
fn index_coords_round_trip_x_fastest() {
    let g = grid([0.0; 3], [1.0; 3], [13, 18, 13]);
    assert_eq!(g.count(), 13 * 18 * 13);
    for i in 0..g.count() {
        let c = g.coords(i);
        assert!(c[0] < 13 && c[1] < 18 && c[2] < 13);
        assert_eq!(g.linear_index(c), i);
    }
    assert_eq!(g.linear_index([1, 0, 0]), 1);
    assert_eq!(g.linear_index([0, 1, 0]), 13);
    assert_eq!(g.linear_index([0, 0, 1]), 13 * 18);
    assert_eq!(g.coords(g.count() - 1), [12, 17, 12]);
}

#[test]
fn voxel_of_faces_outside_and_nan() {
    let g = grid([-2.0, 0.0, 1.0], [2.0, 3.0, 2.0], [4, 3, 2]);
    assert_eq!(g.voxel_of(Vec3::new(-1.5, 0.5, 1.25)), Some([0, 0, 0]));
    assert_eq!(g.voxel_of(Vec3::new(0.5, 2.5, 1.75)), Some([2, 2, 1]));
    // Min face and min corner belong to the first voxel.
    assert_eq!(g.voxel_of(Vec3::new(-2.0, 0.0, 1.0)), Some([0, 0, 0]));
    assert_eq!(g.voxel_of(Vec3::new(-2.0, 1.5, 1.5)), Some([0, 1, 1]));
    // Max face and max corner belong to the last voxel.
    assert_eq!(g.voxel_of(Vec3::new(2.0, 3.0, 2.0)), Some([3, 2, 1]));
    assert_eq!(g.voxel_of(Vec3::new(0.5, 3.0, 1.5)), Some([2, 2, 1]));
    // An interior plane belongs to the voxel above it.
    assert_eq!(g.voxel_of(Vec3::new(0.0, 1.0, 1.5)), Some([2, 1, 1]));
    // Just outside, far outside, NaN.
    let above = f32::from_bits(2.0f32.to_bits() + 1);
    assert_eq!(g.voxel_of(Vec3::new(above, 1.0, 1.5)), None);
    assert_eq!(g.voxel_of(Vec3::new(0.0, -1e-7, 1.5)), None);
    assert_eq!(g.voxel_of(Vec3::new(0.0, 1.0, 100.0)), None);
    assert_eq!(g.voxel_of(Vec3::new(0.0, f32::NAN, 1.5)), None);
    assert_eq!(g.voxel_of(Vec3::new(f32::INFINITY, 1.0, 1.5)), None);
    // Clamped.
    assert_eq!(g.voxel_of_clamped(Vec3::new(-100.0, 100.0, 1.6)), [0, 2, 1]);
    assert_eq!(g.voxel_of_clamped(Vec3::new(f32::NAN, 1.5, 1.0)), [0, 1, 0]);
}

#[test]
fn non_cubic_voxels() {
    let g = grid([0.0, 0.0, 0.0], [1.0, 6.0, 0.5], [4, 3, 2]);
    assert_eq!(g.voxel_size(), Vec3::new(0.25, 2.0, 0.25));
    let b = g.voxel_bounds([1, 2, 1]);
    assert_eq!(b, Aabb::new(Vec3::new(0.25, 4.0, 0.25), Vec3::new(0.5, 6.0, 0.5)));
    assert_eq!(g.voxel_center([1, 2, 1]), Vec3::new(0.375, 5.0, 0.375));
    assert_eq!(g.voxel_of(Vec3::new(0.3, 3.9, 0.3)), Some([1, 1, 1]));
}

#[test]
fn voxels_tile_the_bounds_and_voxel_of_agrees_with_voxel_bounds() {
    let mut rng = Pcg64::seed_from_u64(1);
    // Bounds whose planes are not exact in f32.
    let g = grid([-1.3, 0.1, 2.7], [2.9, 0.7, 9.1], [7, 13, 11]);
    for k in 0..3 {
        assert_eq!(g.plane(k, 0), g.bounds.min[k]);
        assert_eq!(g.plane(k, g.dims[k]), g.bounds.max[k]);
        for i in 0..g.dims[k] {
            assert!(g.plane(k, i) < g.plane(k, i + 1));
        }
    }
    for i in 0..g.count() {
        let c = g.coords(i);
        let b = g.voxel_bounds(c);
        assert_eq!(g.voxel_of(b.min), Some(c), "a voxel owns its min corner");
        assert_eq!(g.voxel_of(g.voxel_center(c)), Some(c));
    }
    for _ in 0..20_000 {
        let t = Vec3::new(rng.random(), rng.random(), rng.random());
        // Points on planes too: snap one coordinate to a plane now and then.
        let mut p = g.bounds.min + t * g.bounds.extent();
        if rng.random_bool(0.3) {
            let k = rng.random_range(0..3);
            p[k] = g.plane(k, rng.random_range(0..=g.dims[k]));
        }
        let c = g.voxel_of(p).unwrap();
        let b = g.voxel_bounds(c);
        assert!(b.min.cmple(p).all() && p.cmple(b.max).all(), "{p} not in voxel {c:?} = {b:?}");
        for k in 0..3 {
            // Half-open except the last voxel.
            assert!(p[k] < b.max[k] || c[k] == g.dims[k] - 1);
        }
    }
}

#[test]
fn voxels_touching_reaches_both_sides_of_a_plane() {
    let g = grid([0.0; 3], [4.0; 3], [4, 4, 4]);
    let r = |min: [f32; 3], max: [f32; 3]| g.voxels_touching(&Aabb::new(Vec3::from(min), Vec3::from(max)));
    assert_eq!(r([1.0, 0.5, 0.5], [1.0, 0.5, 0.5]), Some(([0, 0, 0], [1, 0, 0])));
    assert_eq!(r([0.5, 1.5, 2.5], [2.0, 1.5, 4.0]), Some(([0, 1, 2], [2, 1, 3])));
    assert_eq!(r([-5.0; 3], [5.0; 3]), Some(([0; 3], [3; 3])));
    assert_eq!(r([4.0; 3], [5.0; 3]), Some(([3; 3], [3; 3])));
    assert_eq!(r([-1.0; 3], [0.0; 3]), Some(([0; 3], [0; 3])));
    assert_eq!(r([4.5, 0.0, 0.0], [5.0, 1.0, 1.0]), None);
    assert_eq!(r([f32::NAN, 0.0, 0.0], [1.0, 1.0, 1.0]), None);
}

#[test]
fn constructor_errors() {
    let b = Aabb::new(Vec3::ZERO, Vec3::ONE);
    assert_eq!(VoxelGrid::new(b, [4, 0, 4]), Err(GridError::ZeroDim { dims: [4, 0, 4] }));
    assert!(VoxelGrid::new(b, [4, 0, 4]).unwrap_err().to_string().contains("at least 1 voxel"));
    assert_eq!(
        VoxelGrid::new(b, [1 << 16, 1 << 16, 2]),
        Err(GridError::TooManyVoxels { dims: [1 << 16, 1 << 16, 2] })
    );
    let flat = Aabb::new(Vec3::ZERO, Vec3::new(1.0, 0.0, 1.0));
    assert!(matches!(VoxelGrid::new(flat, [2, 2, 2]), Err(GridError::EmptyExtent { .. })));
    let nan = Aabb::new(Vec3::ZERO, Vec3::new(1.0, f32::NAN, 1.0));
    assert!(matches!(VoxelGrid::new(nan, [2, 2, 2]), Err(GridError::NonFiniteBounds { .. })));
    assert!(matches!(VoxelGrid::padded(nan, [2, 2, 2]), Err(GridError::NonFiniteBounds { .. })));
    assert!(matches!(VoxelGrid::padded(Aabb::EMPTY, [2, 2, 2]), Err(GridError::EmptyExtent { .. })));
    assert!(matches!(VoxelGrid::padded(b, [2, 0, 2]), Err(GridError::ZeroDim { .. })));
}

#[test]
fn padding_puts_the_bounds_inside_even_when_flat() {
    let b = Aabb::new(Vec3::new(-1.0, 2.0, 1000.0), Vec3::new(3.0, 2.0, 1000.0));
    let g = VoxelGrid::padded(b, [8, 3, 5]).unwrap();
    assert!(g.bounds.min.cmplt(b.min).all() && g.bounds.max.cmpgt(b.max).all());
    // Relative padding: 1e-4 of the largest extent (4) ...
    assert!((b.min.x - g.bounds.min.x - 4e-4).abs() < 1e-6);
    assert!(g.voxel_of(b.min).is_some() && g.voxel_of(b.max).is_some());
    // ... but never less than a few ulps of the coordinates (1e5 has an ulp of 0.0078, so a
    // pad of 1e-4 alone would round away).
    let far = Aabb::new(Vec3::new(1e5, 0.0, 0.0), Vec3::new(1e5, 1.0, 1.0));
    let g = VoxelGrid::padded(far, [2, 2, 2]).unwrap();
    assert!(g.bounds.min.x < 1e5 && g.bounds.max.x > 1e5);
    // A single point still gets a grid.
    let p = Aabb::new(Vec3::splat(0.5), Vec3::splat(0.5));
    let g = VoxelGrid::padded(p, [1, 1, 1]).unwrap();
    assert!((g.bounds.extent() - Vec3::splat(2e-5)).abs().max_element() < 1e-7);
}
