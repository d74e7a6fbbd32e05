//! The guide (ARCHITECTURE.md § 3): the GPU passes that turn a scene into irradiance records,
//! one module per pass, each with the WGSL file of its name in `shaders/`: [`voxelize`] (voxel
//! tags by rasterization, checked against the exact CPU oracle `voxel::voxelize`; its second
//! run over the non-dielectric triangles is the opacity pass), [`rsm`] (reflective shadow maps
//! and the CPU emitter grouping), [`inject`] (flux injection), [`caustics`], [`volume`] (the
//! radiance volume and its mips), [`cone`] (cone tracing into the packed 4-bit records) and
//! [`record_totals`] (the records' axis-masked totals the tracer binds). [`build`] runs them
//! in order; [`builder`] is the one path from a scene to a guided renderer.
//!
//! This crate sits above `tracer`: the passes bind the tracer's scene buffers (group 0 of
//! `shaders/scene.wgsl`) and the caustics pass traces the tracer's BVH.

pub mod voxelize;

pub use voxelize::{
    GpuTags, GpuVoxelizer, Precision, VoxTriangle, VoxelizeParams, VoxelizeSettings, VoxelizeStats,
};

pub mod build;
pub mod builder;
pub mod cone;
pub mod inject;
pub mod record_totals;
pub mod rsm;
pub mod volume;

pub use build::{Guide, GuideBuilder, GuideSettings, PassTiming, SceneBuffers};
pub use builder::{Builder, Built, EmitterPolicy, GuideError, guiding};

/// A compute-stage buffer binding of the guide passes' explicit bind group layouts.
pub(crate) fn buffer_entry(binding: u32, ty: wgpu::BufferBindingType) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer { ty, has_dynamic_offset: false, min_binding_size: None },
        count: None,
    }
}
