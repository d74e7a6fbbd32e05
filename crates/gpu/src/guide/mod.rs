//! The guide-building GPU passes (DESIGN.md, method steps 3-7). So far:
//! [`voxelize`], voxel tags by rasterization, checked against the exact CPU
//! oracle `voxel::voxelize`.

pub mod voxelize;

pub use voxelize::{
    GpuTags, GpuVoxelizer, Precision, VoxTriangle, VoxelizeParams, VoxelizeSettings, VoxelizeStats,
};

// Guide passes after voxelization (RSM, inject + caustics, radiance volume + mips, cone
// tracing into records); the entry point is `build::build_guide`.
pub mod build;
pub mod cone;
pub mod inject;
pub mod rsm;
pub mod volume;
