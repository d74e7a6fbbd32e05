//! The guide-building GPU passes (DESIGN.md, method steps 3-7). So far:
//! [`voxelize`], voxel tags by rasterization, checked against the exact CPU
//! oracle `voxel::voxelize`.

pub mod voxelize;

pub use voxelize::{
    GpuTags, GpuVoxelizer, Precision, VoxTriangle, VoxelizeParams, VoxelizeSettings, VoxelizeStats,
};
