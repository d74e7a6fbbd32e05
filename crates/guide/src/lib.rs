//! The guide (ARCHITECTURE.md § 3): the GPU passes that turn a scene into irradiance records,
//! one module per pass, each with the WGSL file of its name in `shaders/`: [`voxelize`] (voxel
//! tags by rasterization, checked against the exact CPU oracle `voxel::voxelize`), [`opacity`]
//! (the voxelizer again over the non-dielectric triangles), [`rsm`] (reflective shadow maps and
//! the CPU emitter grouping), [`inject`] (flux injection), [`caustics`], [`volume`] (the
//! radiance volume and its mips), [`cone`] (cone tracing into the packed 4-bit records) and
//! [`record_totals`] (the records' axis-masked totals the tracer binds); [`learn`] is the
//! learning guide, which keeps refining the records from the path tracer's own samples, and
//! [`kernel_choice`] decides frame by frame whether its renderer samples it. Each pass of a build
//! is a unit that owns its pipeline, bind group and `encode` ([`schedule::Pass`]);
//! [`build::GuideBuilder::build`] lists them in order and [`schedule::run`] times each in its
//! named span. [`builder`] is the one path from a scene to a guided renderer.
//!
//! This crate sits above `tracer`: the passes bind the tracer's scene buffers (group 0 of
//! `shaders/scene.wgsl`) and the caustics pass traces the tracer's BVH.

pub mod voxelize;

pub use voxelize::{
    GpuTags, GpuVoxelizer, Precision, VoxTriangle, VoxelizeParams, VoxelizeSettings, VoxelizeStats,
};

pub mod build;
pub mod builder;
pub mod caustics;
pub mod cone;
pub mod inject;
pub mod kernel_choice;
pub mod learn;
pub mod opacity;
pub mod record_totals;
pub mod rsm;
pub mod schedule;
pub mod volume;

pub use build::{Guide, GuideBuilder, GuideSettings, PassTiming, SceneBuffers};
pub use builder::{Builder, Built, EmitterPolicy, GuideError, guiding};
pub use kernel_choice::KernelChoice;
pub use learn::{LearnSettings, Learner};

/// A compute-stage buffer binding of the guide passes' explicit bind group layouts.
pub(crate) fn buffer_entry(binding: u32, ty: wgpu::BufferBindingType) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer { ty, has_dynamic_offset: false, min_binding_size: None },
        count: None,
    }
}

/// Workgroup grid for `groups` workgroups: x up to 65535, then rows.
pub(crate) fn grid2d(groups: u64) -> (u32, u32) {
    if groups == 0 {
        return (0, 0);
    }
    let x = groups.min(65535);
    (x as u32, groups.div_ceil(x) as u32)
}

/// Bind group entries from (binding, resource) pairs.
pub(crate) fn entries<'a>(list: &[(u32, wgpu::BindingResource<'a>)]) -> Vec<wgpu::BindGroupEntry<'a>> {
    list.iter()
        .map(|(binding, resource)| wgpu::BindGroupEntry { binding: *binding, resource: resource.clone() })
        .collect()
}

/// The whole of a buffer bound with an explicit size (at least 4 bytes), as the guide binds
/// voxel tags.
pub(crate) fn sized_binding(buffer: &wgpu::Buffer, bytes: u64) -> wgpu::BindingResource<'_> {
    wgpu::BindingResource::Buffer(wgpu::BufferBinding {
        buffer,
        offset: 0,
        size: wgpu::BufferSize::new(bytes.max(4)),
    })
}
