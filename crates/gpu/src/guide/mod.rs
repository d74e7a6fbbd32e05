//! The guide-building GPU passes (ARCHITECTURE.md § 3). So far:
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

/// A compute-stage buffer binding of the guide passes' explicit bind group layouts.
pub(crate) fn buffer_entry(binding: u32, ty: wgpu::BufferBindingType) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer { ty, has_dynamic_offset: false, min_binding_size: None },
        count: None,
    }
}
