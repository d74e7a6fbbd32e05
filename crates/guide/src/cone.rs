//! Cone tracing into the packed irradiance records (ARCHITECTURE.md § 3.8):
//! `shaders/cone.wgsl`.
//!
//! # Which voxels
//!
//! Every voxel with any tag (O, L, P or C: the path tracer looks up the record of the voxel
//! holding each hit point, and every such voxel holds geometry). Voxels without tags get the
//! all-zero record, which the tracer reads as "no guide" (alpha = 0).
//!
//! # Cones
//!
//! A bin of the record (16 azimuth x 8 polar, uniform in cos(theta), `4 pi / 128` sr each;
//! [`record::bins`]) should hold the mean incoming radiance over its solid angle. One cone
//! along each bin's centre direction does not see all of the bin: the polar rows are wedges
//! from the pole to 41 degrees whose centres sit at 29 degrees, so a cone of the bin's solid
//! angle (half-angle 10.1 degrees) from every centre leaves the 19 degrees around each pole
//! unseen, and a light straight above a floor voxel would be missed by all 128 cones. So the
//! cones come from a spherical Fibonacci set of `128 x K` directions ([`cone_table`], from
//! [`record::measure::fibonacci_point`], the record's quadrature set rounded to f32 and
//! normalized; `K` =
//! [`GuideSettings::cones_per_bin`], default 4): quasi-uniform over the sphere, poles
//! included, exactly `16 K` per polar row (the set is stratified in `y = cos(theta)`, and the
//! rows are too). Each direction belongs to the bin [`record::dir_to_bin`] puts it in (the
//! same function as the tracer's WGSL `record_dir_to_bin`), each of a bin's `k` cones gets the
//! aperture of the solid angle `(pi / 32) / k` (so a bin's cones tile its solid angle), and a
//! bin's value is the mean of its cones. A bin that no direction fell into (only possible for
//! small `K`) gets one cone along [`record::bin_center`] with the bin's full solid angle.
//!
//! # March
//!
//! From the voxel's centre; the first sample is just outside the voxel (half a voxel along the
//! direction's dominant axis, in voxel units: voxels may be non-cubic). Step: half the cone's
//! diameter, at least half a voxel along the dominant axis, so at level 0 no voxel layer the
//! cone crosses is stepped over (a solid wall one voxel thick stops it).
//!
//! - **Own surface.** A voxel's centre lies inside the layer of voxels its own surface
//!   occupies (a floor voxel's neighbours are floor voxels), and with occupancy as opacity
//!   every cone not steep enough to leave the layer in one step would be blocked at once. So
//!   until the cone first meets an empty voxel it skips the voxels of its own surface:
//!   occupied voxels in the origin's layer across an axis whose neighbour on the side the cone
//!   is heading to is empty (`cone_own_surface` in `cone.wgsl`). A voxel where another surface
//!   meets this one (its neighbour on that side is occupied) still blocks, so cones do not slip
//!   through wall junctions; measured on a box split by a wall one fifth of a voxel thick, the
//!   dark half's brightest bin is 0.14% of the lit half's.
//! - **Level.** `lod = log2(diameter / s_ref) - 1`, `s_ref` the geometric mean of the voxel's
//!   sides: one level finer than the diameter, because trilinear filtering at level `l`
//!   already spreads a sample over two cells of `2^l` voxels (with `log2(diameter)` the tent
//!   is twice the cone's footprint, and light from across a wall blurs into the dark side).
//!   Below level 1 the sample blends the nearest level-0 voxel (crisp occlusion by single
//!   voxels, where trilinear filtering lets 15-25% of the light through a one-voxel wall)
//!   towards level 1; above, two levels. Every level >= 1 is sampled trilinearly, with the
//!   opacity raised to that of the cell holding the sample (the cell a wall makes opaque stops
//!   the cone instead of letting half its light through).
//! - **Compositing.** A sample is what a viewer looking along the cone sees (per axis the
//!   radiance leaving towards the viewer and the opacity from its side, weighted
//!   `d_axis^2`), composited front to back with the opacity corrected for the step length;
//!   the march ends at opacity 0.999 or at the grid's boundary (black beyond), after at most
//!   [`MAX_STEPS`] steps (never reached: the step grows geometrically).
//!
//! # Quantisation
//!
//! The record crate's: [`record::quantize()`] against the voxel's brightest bin with
//! [`GuideSettings::curve`] (default [`record::Curve::Log`], one level per octave), through its
//! WGSL twin `record_quantize`, bit for bit the same as [`record::quantize_bins`]: negative,
//! NaN and infinite bins count as 0 and do not set the maximum. The radiance is the channel
//! mean (as the scene's emitter power).
//!
//! [`GuideSettings::cones_per_bin`]: super::build::GuideSettings::cones_per_bin
//! [`GuideSettings::curve`]: super::build::GuideSettings::curve

use bytemuck::{Pod, Zeroable};
use glam::Vec3;
use record::{BIN_COUNT, BIN_SOLID_ANGLE, bin_center, dir_to_bin};
use voxel::VoxelGrid;

use crate::volume::{LevelInfo, MAX_LEVELS};
use gpu::GpuContext;
use gpu::GpuError;
use gpu::shader;

pub const SHADER: &str = "cone";
pub const TRACE_ENTRY: &str = "cone_trace";
pub const PACK_ENTRY: &str = "pack_bins";

/// Default cones per bin (`K`), chosen by measurement (`cargo xtask speed --modes vct
/// --cones-per-bin K --spp 32`, 256 x 256, lavapipe): the per-sample variance of vct on
/// underwater is 48.0 / 30.9 / 14.2 / 14.3 with K = 1 / 2 / 4 / 8 (build 0.51 / 0.53 / 0.64 /
/// 0.98 s), and on cornell-wall 0.0750 / 0.0744 / 0.0743 / 0.0741 (build 0.44 / 0.64 / 1.18 /
/// 2.00 s; build times from before the pass's restructuring for llvmpipe, ARCHITECTURE.md
/// § 3.8): fewer cones cost the caustics through the water more than the build saves.
pub const DEFAULT_CONES_PER_BIN: u32 = 4;
/// Largest accepted `K`.
pub const MAX_CONES_PER_BIN: u32 = 64;
/// Step limit of one cone.
pub const MAX_STEPS: u32 = 512;

/// The cone pass's uniform; WGSL `ConeParams`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct ConeParams {
    pub grid_min: [f32; 3],
    pub voxel_count: u32,
    pub voxel_size: [f32; 3],
    pub s_ref: f32,
    pub inv_voxel_size: [f32; 3],
    pub max_lod: f32,
    pub dims: [u32; 3],
    pub curve: u32,
    pub level_count: u32,
    pub max_steps: u32,
    pub _pad0: u32,
    pub _pad1: u32,
}

/// The cone pass's level table (a uniform array of [`MAX_LEVELS`] entries).
pub type LevelTable = [LevelInfo; MAX_LEVELS];

/// [`ConeParams`] for a grid and its mip chain.
pub fn params(grid: &VoxelGrid, levels: &[LevelInfo], curve: record::Curve) -> ConeParams {
    let s = grid.voxel_size();
    ConeParams {
        grid_min: grid.bounds.min.to_array(),
        voxel_count: grid.count() as u32,
        voxel_size: s.to_array(),
        s_ref: (s.x * s.y * s.z).cbrt(),
        inv_voxel_size: s.recip().to_array(),
        max_lod: (levels.len().max(1) - 1) as f32,
        dims: grid.dims,
        curve: curve.id(),
        level_count: levels.len() as u32,
        max_steps: MAX_STEPS,
        _pad0: 0,
        _pad1: 0,
    }
}

/// The level table padded to [`MAX_LEVELS`].
pub fn level_table(levels: &[LevelInfo]) -> LevelTable {
    let mut t = [LevelInfo::default(); MAX_LEVELS];
    for (dst, src) in t.iter_mut().zip(levels) {
        *dst = *src;
    }
    t
}

/// Tangent of the half-angle of a cone of solid angle `omega` (`2 pi (1 - cos) = omega`).
pub fn tan_half_angle(omega: f64) -> f64 {
    let c = (1.0 - omega / (2.0 * std::f64::consts::PI)).clamp(-1.0, 1.0);
    (1.0 - c * c).max(0.0).sqrt() / c
}

/// The cones of every bin: `(directions, ranges)` where `directions[i] = [x, y, z, tan(half
/// angle)]` sorted by bin and `ranges[b] = [first, count]` (see the module docs).
pub fn cone_table(cones_per_bin: u32) -> (Vec<[f32; 4]>, Vec<[u32; 2]>) {
    let m = (BIN_COUNT * cones_per_bin.max(1)) as usize;
    let mut per_bin: Vec<Vec<Vec3>> = vec![Vec::new(); BIN_COUNT as usize];
    for j in 0..m {
        let d = record::measure::fibonacci_point(j, m).as_vec3().normalize();
        per_bin[dir_to_bin(d) as usize].push(d);
    }
    let mut dirs = Vec::with_capacity(m);
    let mut ranges = Vec::with_capacity(BIN_COUNT as usize);
    for (b, list) in per_bin.iter_mut().enumerate() {
        if list.is_empty() {
            list.push(bin_center(b as u32));
        }
        let tan = tan_half_angle(BIN_SOLID_ANGLE as f64 / list.len() as f64) as f32;
        ranges.push([dirs.len() as u32, list.len() as u32]);
        dirs.extend(list.iter().map(|d| [d.x, d.y, d.z, tan]));
    }
    (dirs, ranges)
}

/// The cone pipelines and their layout.
pub struct ConePipelines {
    pub trace: wgpu::ComputePipeline,
    pub pack: wgpu::ComputePipeline,
    pub layout: wgpu::BindGroupLayout,
}

impl ConePipelines {
    pub fn new(ctx: &GpuContext) -> Result<Self, GpuError> {
        let module = shader::module(ctx, SHADER)?;
        let buf = crate::buffer_entry;
        let ro = wgpu::BufferBindingType::Storage { read_only: true };
        let rw = wgpu::BufferBindingType::Storage { read_only: false };
        ctx.with_validation(|| {
            let layout = ctx.device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("cone"),
                entries: &[
                    buf(0, wgpu::BufferBindingType::Uniform),
                    buf(1, wgpu::BufferBindingType::Uniform),
                    buf(2, ro),
                    buf(3, ro),
                    buf(4, ro),
                    buf(5, ro),
                    buf(6, rw),
                    buf(7, rw),
                ],
            });
            let [trace, pack] = gpu::shader::compute_pipelines(
                ctx,
                "cone",
                &[&layout],
                [(&module, TRACE_ENTRY), (&module, PACK_ENTRY)],
            );
            ConePipelines { trace, pack, layout }
        })
    }
}

/// What the cone pass reads and writes in one build.
pub struct ConeInputs<'a> {
    pub params: ConeParams,
    pub levels: &'a [LevelInfo],
    pub volume: &'a wgpu::Buffer,
    pub tags: wgpu::BindingResource<'a>,
    /// The cone table ([`cone_table`]): directions and each bin's range.
    pub cones: &'a (Vec<[f32; 4]>, Vec<[u32; 2]>),
    pub records: &'a wgpu::Buffer,
    /// The unquantised bin radiances (512 B a voxel), between the pass's two dispatches.
    pub bin_radiance: &'a wgpu::Buffer,
}

/// The cone pass of one build, timed as `"cone"`: the cones into bin radiances, one workgroup
/// per voxel, then those quantised into the records (`pack_bins`), two dispatches in one span.
pub struct ConePass<'a> {
    pipes: &'a ConePipelines,
    group: wgpu::BindGroup,
    _buffers: [wgpu::Buffer; 4],
    voxel_count: u64,
}

impl<'a> ConePass<'a> {
    pub fn new(ctx: &GpuContext, pipes: &'a ConePipelines, i: ConeInputs<'_>) -> Result<Self, GpuError> {
        let uniform = gpu::uniform_buffer(ctx, "cone params", &i.params);
        let level_uniform = gpu::uniform_buffer(ctx, "mip levels", &level_table(i.levels));
        let cone_buf = gpu::storage_buffer(ctx, "cone directions", &i.cones.0)?;
        let range_buf = gpu::storage_buffer(ctx, "bin cones", &i.cones.1)?;
        let group = ctx.with_validation(|| {
            ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("cone"),
                layout: &pipes.layout,
                entries: &crate::entries(&[
                    (0, uniform.as_entire_binding()),
                    (1, level_uniform.as_entire_binding()),
                    (2, i.volume.as_entire_binding()),
                    (3, i.tags.clone()),
                    (4, cone_buf.as_entire_binding()),
                    (5, range_buf.as_entire_binding()),
                    (6, i.records.as_entire_binding()),
                    (7, i.bin_radiance.as_entire_binding()),
                ]),
            })
        })?;
        Ok(ConePass {
            pipes,
            group,
            _buffers: [uniform, level_uniform, cone_buf, range_buf],
            voxel_count: i.params.voxel_count as u64,
        })
    }
}

impl crate::schedule::Pass for ConePass<'_> {
    fn name(&self) -> &'static str {
        "cone"
    }

    fn encode(&self, encoder: &mut wgpu::CommandEncoder, span: crate::schedule::Span<'_>) {
        let mut pass = span.begin_compute(encoder, self.name());
        pass.set_bind_group(0, &self.group, &[]);
        let (x, y) = crate::grid2d(self.voxel_count);
        pass.set_pipeline(&self.pipes.trace);
        pass.dispatch_workgroups(x, y, 1);
        pass.set_pipeline(&self.pipes.pack);
        pass.dispatch_workgroups(x, y, 1);
    }
}
