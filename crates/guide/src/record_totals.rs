//! Record totals (ARCHITECTURE.md § 3.9), `shaders/record_totals.wgsl`: per voxel, the
//! masked weight total of each of the six axis masks, then the learning guide's alpha and one
//! unused slot (`tracer::render::TOTALS_PER_VOXEL` f32; the pass writes only the six totals), so the
//! tracer's guide set-up at a path vertex is one load instead of a pass over 128 bins; after
//! them, each voxel's group sums of the six masks (96 f32), from which the
//! tracer picks a bin in two levels. The
//! tracer binds the result as [`tracer::Guiding::totals`]; its CPU twin is
//! [`tracer::record_totals_cpu`].

use bytemuck::{Pod, Zeroable};
use gpu::{GpuContext, GpuError, PassTime};
use voxel::VoxelGrid;

use crate::schedule::{Pass, Span};

pub const SHADER: &str = "record_totals";

/// WGSL `TotalsParams` of shaders/record_totals.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct TotalsParams {
    pub voxel_count: u32,
    pub curve: u32,
    /// 1: the sums of the learning guide's cosine product ([`tracer::record_totals_cpu`]'s
    /// `cosine_product`).
    pub cosine: u32,
    pub pad1: u32,
}

/// The record-totals pass over one records buffer and its totals, compiled once: the guide
/// build runs it once, the learning guide after every frame.
pub struct TotalsPass {
    pipeline: wgpu::ComputePipeline,
    bind_group: wgpu::BindGroup,
    _params: wgpu::Buffer,
    voxel_count: u32,
}

impl TotalsPass {
    pub fn new(
        ctx: &GpuContext,
        records: &wgpu::Buffer,
        totals: &wgpu::Buffer,
        voxel_count: u32,
        curve: record::Curve,
        cosine_product: bool,
    ) -> Result<TotalsPass, GpuError> {
        let params = gpu::uniform_buffer(
            ctx,
            "totals params",
            &TotalsParams {
                voxel_count,
                curve: curve.id(),
                cosine: cosine_product.into(),
                ..Default::default()
            },
        );
        let pipeline = gpu::shader::compute_pipeline(ctx, SHADER, "main")?;
        let bind_group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("record totals"),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: params.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: records.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 2, resource: totals.as_entire_binding() },
            ],
        });
        Ok(TotalsPass { pipeline, bind_group, _params: params, voxel_count })
    }
}

impl Pass for TotalsPass {
    fn name(&self) -> &'static str {
        "totals"
    }

    fn encode(&self, encoder: &mut wgpu::CommandEncoder, span: Span<'_>) {
        let mut pass = span.begin_compute(encoder, "record totals");
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &self.bind_group, &[]);
        let (x, y) = crate::grid2d(self.voxel_count.div_ceil(64) as u64);
        pass.dispatch_workgroups(x, y, 1);
    }
}

/// Runs shaders/record_totals.wgsl over `records` (one per voxel of `grid`): the totals
/// buffer (`tracer::render::TOTALS_PER_VOXEL` f32 per voxel, alpha and the unused slot zero,
/// then the group sums; [`tracer::render::totals_bytes`]) and the pass's time (`"totals"`, part of the
/// guide's cost; wall clock of its submission). `cosine_product`: the sums of the learning
/// guide's cosine product (the VCT guide's are plain).
pub fn record_totals(
    ctx: &GpuContext,
    records: &wgpu::Buffer,
    grid: &VoxelGrid,
    curve: record::Curve,
    cosine_product: bool,
) -> Result<(wgpu::Buffer, PassTime), GpuError> {
    let count = grid.count() as u32;
    let totals =
        gpu::storage_buffer_zeroed(ctx, "record totals", tracer::render::totals_bytes(count as usize))?;
    let pass = TotalsPass::new(ctx, records, &totals, count, curve, cosine_product)?;
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    pass.encode(&mut enc, Span::none());
    let time = gpu::time_submission(ctx, "totals", enc)?;
    Ok((totals, time))
}
