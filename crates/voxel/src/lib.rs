//! Voxel grid, voxel tags and the exact CPU voxelizer, the oracle for the GPU voxelizer.
mod exact;
mod grid;
mod overlap;
mod tags;
mod voxelize;

pub use grid::{GridError, VoxelGrid, coords, linear_index};
pub use overlap::triangle_box_overlap;
pub use tags::{ALL, CAUSTIC, EMITTER, EMPTY, LIT, OCCUPIED, TagLengthError, VoxelTags, describe};
pub use voxelize::{triangle_voxels, voxelize, voxelize_scene};
