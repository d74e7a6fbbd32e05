//! The radiance volume and its mip chain (ARCHITECTURE.md § 3.6-3.7): `shaders/volume.wgsl`.
//!
//! A storage buffer of [`VolumeCell`]s, all levels one after the other (level 0 = the voxel
//! grid, x fastest then y then z, as [`voxel::linear_index`]). A buffer rather than a 3D
//! texture: the six directional radiances and opacities are f32 (an `rgba32float` 3D texture
//! is not filterable without an optional feature, and f16 would overflow on bright emitters),
//! and the cone tracer interpolates by hand anyway.
//!
//! - Level 0 (`volume_init`): per axis and side, the radiance leaving the voxel towards that
//!   side is its directional flux (fixed point, see [`super::inject`]) over `pi x` the voxel's
//!   face area across the axis: the radiance of a Lambertian surface filling the voxel's
//!   cross-section that reflects (or emits) that flux. Opacity is 1 wherever the voxel holds
//!   opaque geometry, else 0, from every side: the voxelizer's tags, or in a scene with
//!   dielectrics a voxelization of its other triangles only (glass and water let the guide see
//!   through them: they pass ~96% of the light, and the bending of refraction is ignored), and
//!   any voxel that received flux.
//! - Level `l + 1` (`mip_down`): `ceil(dims_l / 2)` cells; for each axis and side, the two
//!   children along the axis are composited front to back as a viewer on that side sees them
//!   (`L = L_near + (1 - a_near) L_far`, `a = a_near + (1 - a_near) a_far`, premultiplied
//!   radiance) and the four pairs averaged (anisotropic voxels, Crassin et al. 2011), so a thin
//!   wall stays opaque across it at every level. Children outside the level are empty.
//! - Levels: until every dim is 1 ([`mip_levels`]: 6 for 13 x 18 x 13, 5 for 11^3), at most
//!   [`MAX_LEVELS`]. Each level is its own compute pass (a pass boundary orders the writes of
//!   one level before the reads of the next).

use bytemuck::{Pod, Zeroable};
use voxel::VoxelGrid;

use gpu::GpuContext;
use gpu::GpuError;
use gpu::shader;

pub const SHADER: &str = "volume";
pub const INIT_ENTRY: &str = "volume_init";
pub const MIP_ENTRY: &str = "mip_down";

/// Most mip levels (the cone tracer's uniform table has this many entries); WGSL
/// `VOLUME_MAX_LEVELS` in `volume_cell.wgsl`.
pub const MAX_LEVELS: usize = 16;

/// A [`VolumeCell`]'s size and its fields' offsets in vec4s: `volume_cell.wgsl`'s `CELL_*`,
/// through which `cone.wgsl` reads the volume as `array<vec4f>` (one component at a time).
pub const CELL_VEC4S: u32 = (std::mem::size_of::<VolumeCell>() / 16) as u32;
pub const CELL_LP: u32 = (std::mem::offset_of!(VolumeCell, lp) / 16) as u32;
pub const CELL_LN: u32 = (std::mem::offset_of!(VolumeCell, ln) / 16) as u32;
pub const CELL_AP: u32 = (std::mem::offset_of!(VolumeCell, ap) / 16) as u32;
pub const CELL_AN: u32 = (std::mem::offset_of!(VolumeCell, an) / 16) as u32;

/// One cell of the radiance volume; WGSL `Cell` (in `volume_cell.wgsl`, written by
/// `volume.wgsl`; `cone.wgsl` reads it through the `CELL_*` offsets).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct VolumeCell {
    /// Radiance leaving towards +x, +y, +z (premultiplied by opacity); w unused.
    pub lp: [f32; 4],
    /// Radiance leaving towards -x, -y, -z.
    pub ln: [f32; 4],
    /// Opacity seen from the +x, +y, +z sides.
    pub ap: [f32; 4],
    /// Opacity seen from the -x, -y, -z sides.
    pub an: [f32; 4],
}

/// One mip level; WGSL `LevelInfo` (cone.wgsl).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct LevelInfo {
    pub dims: [u32; 3],
    /// First cell of the level in the volume buffer.
    pub offset: u32,
}

impl LevelInfo {
    pub fn count(&self) -> u32 {
        self.dims.iter().product()
    }
}

/// The passes' uniform; WGSL `VolumeParams`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct VolumeParams {
    pub src_dims: [u32; 3],
    pub src_offset: u32,
    pub dst_dims: [u32; 3],
    pub dst_offset: u32,
    pub face_area: [f32; 3],
    pub inv_flux_scale: f32,
}

/// The mip chain of a grid of `dims`: halving (rounding up) until every dim is 1, at most
/// `max_levels` (>= 1) levels.
pub fn mip_levels(dims: [u32; 3], max_levels: usize) -> Vec<LevelInfo> {
    let mut out = vec![LevelInfo { dims, offset: 0 }];
    let mut d = dims;
    while d.iter().any(|&x| x > 1) && out.len() < max_levels.clamp(1, MAX_LEVELS) {
        let last = out[out.len() - 1];
        d = d.map(|x| x.div_ceil(2));
        out.push(LevelInfo { dims: d, offset: last.offset + last.count() });
    }
    out
}

/// Total cells of a chain.
pub fn total_cells(levels: &[LevelInfo]) -> u64 {
    levels.last().map_or(0, |l| l.offset as u64 + l.count() as u64)
}

/// Uniforms: level 0 from the flux volume, then one per mip level.
pub fn params(grid: &VoxelGrid, levels: &[LevelInfo], inv_flux_scale: f32) -> Vec<VolumeParams> {
    let s = grid.voxel_size();
    let face_area = [s.y * s.z, s.x * s.z, s.x * s.y];
    let mut out = vec![VolumeParams {
        src_dims: levels[0].dims,
        src_offset: 0,
        dst_dims: levels[0].dims,
        dst_offset: 0,
        face_area,
        inv_flux_scale,
    }];
    for w in levels.windows(2) {
        out.push(VolumeParams {
            src_dims: w[0].dims,
            src_offset: w[0].offset,
            dst_dims: w[1].dims,
            dst_offset: w[1].offset,
            face_area,
            inv_flux_scale,
        });
    }
    out
}

/// The CPU twin of one `mip_down` cell (for tests): children in the order of `volume.wgsl`
/// (bit 0 = x, 1 = y, 2 = z).
pub fn mip_cell(ch: &[VolumeCell; 8]) -> VolumeCell {
    let mut out = VolumeCell::default();
    for axis in 0..3 {
        let bit = 1 << axis;
        let (mut lp, mut ln, mut ap, mut an) = (0.0, 0.0, 0.0, 0.0);
        for k in 0..8 {
            if k & bit != 0 {
                continue;
            }
            let (lo, hi) = (&ch[k], &ch[k | bit]);
            lp += hi.lp[axis] + (1.0 - hi.ap[axis]) * lo.lp[axis];
            ap += hi.ap[axis] + (1.0 - hi.ap[axis]) * lo.ap[axis];
            ln += lo.ln[axis] + (1.0 - lo.an[axis]) * hi.ln[axis];
            an += lo.an[axis] + (1.0 - lo.an[axis]) * hi.an[axis];
        }
        out.lp[axis] = 0.25 * lp;
        out.ln[axis] = 0.25 * ln;
        out.ap[axis] = 0.25 * ap;
        out.an[axis] = 0.25 * an;
    }
    out
}

/// The two volume pipelines and their layout.
pub struct VolumePipelines {
    pub init: wgpu::ComputePipeline,
    pub mip: wgpu::ComputePipeline,
    pub layout: wgpu::BindGroupLayout,
}

impl VolumePipelines {
    pub fn new(ctx: &GpuContext) -> Result<Self, GpuError> {
        let module = shader::module(ctx, SHADER)?;
        let buf = crate::buffer_entry;
        let ro = wgpu::BufferBindingType::Storage { read_only: true };
        ctx.with_validation(|| {
            let layout = ctx.device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("volume"),
                entries: &[
                    buf(0, wgpu::BufferBindingType::Uniform),
                    buf(1, ro),
                    buf(2, ro),
                    buf(3, wgpu::BufferBindingType::Storage { read_only: false }),
                ],
            });
            let [init, mip] = gpu::shader::compute_pipelines(
                ctx,
                "volume",
                &[&layout],
                [(&module, INIT_ENTRY), (&module, MIP_ENTRY)],
            );
            VolumePipelines { init, mip, layout }
        })
    }
}

/// One level of the volume in one build: level 0 (`volume_init` from the flux and the opacity
/// tags, timed as `"volume"`) or a mip level (`mip_down` from the level below, `"mip"`).
pub struct VolumePass<'a> {
    pipeline: &'a wgpu::ComputePipeline,
    group: wgpu::BindGroup,
    _uniform: wgpu::Buffer,
    cells: u32,
    name: &'static str,
}

impl<'a> VolumePass<'a> {
    /// The passes of every level of `levels`, in order. `opacity` is the opacity tags'
    /// binding (the voxelizer's tags, or those of the non-dielectric triangles).
    pub fn levels(
        ctx: &GpuContext,
        pipes: &'a VolumePipelines,
        params: &[VolumeParams],
        levels: &[LevelInfo],
        flux: &wgpu::Buffer,
        opacity: wgpu::BindingResource<'_>,
        volume: &wgpu::Buffer,
    ) -> Result<Vec<Self>, GpuError> {
        let mut out = Vec::with_capacity(levels.len());
        for (l, (p, level)) in params.iter().zip(levels).enumerate() {
            let uniform = gpu::uniform_buffer(ctx, "volume params", p);
            let group = ctx.with_validation(|| {
                ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("volume"),
                    layout: &pipes.layout,
                    entries: &crate::entries(&[
                        (0, uniform.as_entire_binding()),
                        (1, flux.as_entire_binding()),
                        (2, opacity.clone()),
                        (3, volume.as_entire_binding()),
                    ]),
                })
            })?;
            let (pipeline, name) = if l == 0 { (&pipes.init, "volume") } else { (&pipes.mip, "mip") };
            out.push(VolumePass { pipeline, group, _uniform: uniform, cells: level.count(), name });
        }
        Ok(out)
    }
}

impl crate::schedule::Pass for VolumePass<'_> {
    fn name(&self) -> &'static str {
        self.name
    }

    fn encode(&self, encoder: &mut wgpu::CommandEncoder, span: crate::schedule::Span<'_>) {
        let mut pass = span.begin_compute(encoder, self.name);
        pass.set_pipeline(self.pipeline);
        pass.set_bind_group(0, &self.group, &[]);
        let (x, y) = crate::grid2d((self.cells as u64).div_ceil(64));
        pass.dispatch_workgroups(x, y, 1);
    }
}
