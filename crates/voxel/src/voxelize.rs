//! The CPU voxelizer: the oracle the GPU rasterization voxelizer is checked against. Exact
//! (see [`crate::triangle_box_overlap`]) rather than fast; only the voxels in a triangle's
//! bounding box are tested, and a voxel that already has a triangle's bits is not tested again.

use glam::Vec3;
use scene::{Aabb, Scene};

use crate::{EMITTER, OCCUPIED, VoxelGrid, VoxelTags, triangle_box_overlap};

/// Tags OCCUPIED on every voxel a triangle overlaps (closed voxels: geometry on a shared face
/// tags both sides), plus EMITTER for emissive triangles. Triangles with a non-finite
/// coordinate are skipped; geometry outside the grid is ignored.
pub fn voxelize(grid: &VoxelGrid, tris: impl IntoIterator<Item = ([Vec3; 3], bool)>) -> VoxelTags {
    let mut tags = VoxelTags::new(grid.dims);
    for (p, emissive) in tris {
        let flags = if emissive { OCCUPIED | EMITTER } else { OCCUPIED };
        for_each_candidate(grid, &p, |c, overlaps| {
            if tags.get(c) & flags != flags && overlaps() {
                tags.insert(c, flags);
            }
        });
    }
    tags
}

/// [`voxelize`] of every scene triangle, EMITTER where its material emits.
pub fn voxelize_scene(grid: &VoxelGrid, scene: &Scene) -> VoxelTags {
    voxelize(grid, scene.triangles.iter().map(|t| (t.p, scene.is_emissive(t))))
}

/// The voxels one triangle overlaps, in linear order; for explaining a GPU/CPU difference.
pub fn triangle_voxels(grid: &VoxelGrid, tri: &[Vec3; 3]) -> Vec<[u32; 3]> {
    let mut out = Vec::new();
    for_each_candidate(grid, tri, |c, overlaps| {
        if overlaps() {
            out.push(c);
        }
    });
    out
}

/// Calls `visit` for each voxel in the triangle's bounding box, in linear order, with the
/// (costly) overlap test as a closure so the caller can skip it.
fn for_each_candidate(grid: &VoxelGrid, p: &[Vec3; 3], mut visit: impl FnMut([u32; 3], &dyn Fn() -> bool)) {
    if !p.iter().all(|v| v.is_finite()) {
        return;
    }
    let tb = Aabb::new(p[0].min(p[1]).min(p[2]), p[0].max(p[1]).max(p[2]));
    let Some((lo, hi)) = grid.voxels_touching(&tb) else {
        return;
    };
    for z in lo[2]..=hi[2] {
        for y in lo[1]..=hi[1] {
            for x in lo[0]..=hi[0] {
                let c = [x, y, z];
                visit(c, &|| triangle_box_overlap(p, &grid.voxel_bounds(c)));
            }
        }
    }
}
