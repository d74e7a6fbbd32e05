//! What the GPU voxelizer is handed that it must not voxelize: non-finite triangles (skipped
//! and counted, the rest as the oracle tags them), no triangles at all (empty tags), and bad
//! settings (supersampling 0, a target beyond the adapter's texture limit), which are errors.

mod common;

use common::voxel_oracle::{grid4, v, voxelizer};
use glam::Vec3;
use gpu::testing::ctx;
use guide::voxelize::{VOX_TRI_EMISSIVE, pack_triangles};
use guide::{GpuVoxelizer, Precision, VoxelizeSettings};
use scene::Aabb;
use voxel::{VoxelGrid, VoxelTags, voxelize};

#[test]
fn non_finite_triangles_are_skipped_and_empty_input_is_empty() {
    let g = grid4();
    let c = ctx();
    let good = ([v(0.5, 0.5, 0.5), v(3.5, 0.5, 0.5), v(0.5, 3.5, 1.5)], false);
    let bad = [
        ([v(f32::NAN, 0.5, 0.5), v(3.5, 0.5, 0.5), v(0.5, 3.5, 1.5)], true),
        ([v(1.0, 1.0, 1.0), v(f32::INFINITY, 0.5, 0.5), v(0.5, 3.5, 1.5)], true),
    ];
    let (tags, stats) = voxelizer(4, Precision::Auto).run(c, &g, [good, bad[0], bad[1]]).unwrap();
    assert_eq!((stats.triangles, stats.skipped), (1, 2));
    let tags = tags.read(c).unwrap();
    assert!(tags.diff(&voxelize(&g, [good])).is_empty());
    let (tags, stats) = voxelizer(4, Precision::Auto).run(c, &g, []).unwrap();
    assert_eq!(stats.triangles, 0);
    assert_eq!(tags.read(c).unwrap(), VoxelTags::new(g.dims));
    let (packed, skipped) = pack_triangles([good, bad[0]]);
    assert_eq!(skipped, 1);
    assert_eq!(packed[0].flags & VOX_TRI_EMISSIVE, 0);
}

#[test]
fn bad_settings_are_errors() {
    let settings = VoxelizeSettings { supersample: 0, ..Default::default() };
    let e = match GpuVoxelizer::new(ctx(), settings) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("supersample 0 accepted"),
    };
    assert!(e.contains("supersample 0"), "{e}");
    // A target beyond the adapter's texture limit.
    let side = ctx().limits.max_texture_dimension_2d;
    let dims = [side / 16 + 1, 1, 1];
    let g = VoxelGrid::new(Aabb::new(Vec3::ZERO, Vec3::ONE), dims).unwrap();
    let e = match voxelizer(16, Precision::F32).run(ctx(), &g, []) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("oversized target accepted"),
    };
    assert!(e.contains("max_texture_dimension_2d"), "{e}");
}
