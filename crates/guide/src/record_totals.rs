//! Record totals (ARCHITECTURE.md § 3.9), `shaders/record_totals.wgsl`: per voxel, the
//! masked weight total of each of the six axis masks, then two unused slots (8 f32), so the
//! tracer's guide set-up at a path vertex is one load instead of a pass over 128 bins. The
//! tracer binds the result as [`tracer::Guiding::totals`]; its CPU twin is
//! [`tracer::record_totals_cpu`].

use bytemuck::{Pod, Zeroable};
use gpu::{GpuContext, GpuError, PassTime};
use voxel::VoxelGrid;

pub const SHADER: &str = "record_totals";

/// WGSL `TotalsParams` of shaders/record_totals.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct TotalsParams {
    pub voxel_count: u32,
    pub curve: u32,
    pub pad0: u32,
    pub pad1: u32,
}

/// Runs shaders/record_totals.wgsl over `records` (one per voxel of `grid`): the totals
/// buffer (8 f32 per voxel) and the pass's time (`"totals"`, part of the guide's cost).
pub fn record_totals(
    ctx: &GpuContext,
    records: &wgpu::Buffer,
    grid: &VoxelGrid,
    curve: record::Curve,
) -> Result<(wgpu::Buffer, PassTime), GpuError> {
    let count = grid.count() as u32;
    let totals = gpu::storage_buffer_zeroed(ctx, "record totals", count as u64 * 32)?;
    let params = gpu::uniform_buffer(
        ctx,
        "totals params",
        &TotalsParams { voxel_count: count, curve: curve.id(), ..Default::default() },
    );
    let pipeline = gpu::shader::compute_pipeline(ctx, SHADER, "main")?;
    let bg = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("record totals"),
        layout: &pipeline.get_bind_group_layout(0),
        entries: &[
            wgpu::BindGroupEntry { binding: 0, resource: params.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 1, resource: records.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 2, resource: totals.as_entire_binding() },
        ],
    });
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    {
        let mut pass = enc.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &bg, &[]);
        let groups = count.div_ceil(64);
        pass.dispatch_workgroups(groups.min(65535), groups.div_ceil(65535), 1);
    }
    let time = gpu::time_submission(ctx, "totals", enc)?;
    Ok((totals, time))
}
