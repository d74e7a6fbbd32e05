//! Voxelization by rasterization (ARCHITECTURE.md § 3.1): a render pass
//! that tags every voxel a triangle overlaps OCCUPIED, plus EMITTER for
//! emissive triangles, into a `u32`-per-voxel storage buffer ([`GpuTags`],
//! the layout of [`voxel::VoxelTags`]), kept on the GPU for the later passes.
//!
//! How (details in `shaders/voxelize.wgsl`): vertex pulling from a triangle
//! storage buffer, 6 vertices (a quad) per triangle; each triangle is
//! projected along its dominant axis into a viewport of the grid's other two
//! dims times a supersampling factor `S` ([`VoxelizeSettings::supersample`]). Without
//! conservative rasterization (lavapipe has none) the vertex shader draws the
//! triangle's projected bounding box grown by 5/8 pixel, so every pixel whose
//! footprint touches the triangle runs the fragment shader, even for triangles
//! far smaller than a pixel and for degenerate ones. The fragment shader culls
//! footprints that miss the triangle, narrows the triangle's depth extent to
//! what its plane covers over the footprint, and runs the separating-axis
//! triangle/box test (`shaders/tri_box.wgsl`, the twin of
//! [`voxel::triangle_box_overlap`]) on the voxels in that depth range, with
//! voxel boxes made of the CPU grid's own planes ([`VoxelGrid::plane`]), in
//! f64 where the device has it ([`Precision`]). The culling only ever keeps
//! too much; the test decides, so the result is the exact oracle's
//! ([`voxel::voxelize`]) except where rounding in that test flips a triangle
//! that touches a voxel within rounding distance.
//!
//! ```ignore
//! let vox = GpuVoxelizer::new(&ctx, VoxelizeSettings::default())?;
//! let (tags, stats) = vox.run_scene(&ctx, &grid, &scene)?;
//! let cpu_side: voxel::VoxelTags = tags.read(&ctx)?;
//! println!("voxelize: {:?} ms", stats.pass_ms());
//! ```

use bytemuck::{Pod, Zeroable};
use glam::Vec3;
use scene::Scene;
use voxel::{VoxelGrid, VoxelTags};

use gpu::GpuContext;
use gpu::GpuError;
use gpu::shader::{self, ShaderError};
use gpu::timer::{GpuTimer, GpuTimings};
use gpu::{read_buffer, storage_buffer, storage_buffer_zeroed, uniform_buffer};

/// The shader (`shaders/voxelize.wgsl`) and its entry points.
pub const SHADER: &str = "voxelize";
pub const VERTEX_ENTRY: &str = "vs_main";
pub const FRAGMENT_ENTRY: &str = "fs_main";

/// [`VoxTriangle::flags`] bit: the triangle's material emits.
pub const VOX_TRI_EMISSIVE: u32 = 1;

/// Default pixels per voxel along each projected axis. Coverage does not
/// depend on it (the quads are conservative at any factor); it trades the
/// number of fragments against the voxels each one tests. On lavapipe 1 and 2
/// are fastest and 8 is 2-4x slower (`cargo bench -p guide --bench voxelize`);
/// 2 keeps some fragment-level parallelism for real GPUs.
pub const DEFAULT_SUPERSAMPLE: u32 = 2;
/// Largest accepted supersampling factor.
pub const MAX_SUPERSAMPLE: u32 = 16;

/// Vertices drawn per triangle: its grown bounding box as two triangles.
const VERTICES_PER_TRIANGLE: u32 = 6;

/// The pass's uniform; WGSL `VoxelizeParams`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct VoxelizeParams {
    pub grid_min: [f32; 3],
    pub supersample: u32,
    pub voxel_size: [f32; 3],
    pub triangle_count: u32,
    pub inv_voxel_size: [f32; 3],
    pub _pad0: u32,
    pub dims: [u32; 3],
    pub _pad1: u32,
    /// Index in the planes buffer of plane 0 of each axis.
    pub plane_base: [u32; 3],
    pub _pad2: u32,
    /// Render target size in pixels.
    pub target_size: [f32; 2],
    pub _pad3: [u32; 2],
}

/// One triangle as the pass reads it; WGSL `VoxTriangle`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct VoxTriangle {
    pub p0: [f32; 3],
    /// [`VOX_TRI_EMISSIVE`] or 0.
    pub flags: u32,
    pub p1: [f32; 3],
    pub _pad0: u32,
    pub p2: [f32; 3],
    pub _pad1: u32,
}

impl VoxTriangle {
    pub fn new(p: &[Vec3; 3], emissive: bool) -> Self {
        VoxTriangle {
            p0: p[0].to_array(),
            flags: if emissive { VOX_TRI_EMISSIVE } else { 0 },
            p1: p[1].to_array(),
            _pad0: 0,
            p2: p[2].to_array(),
            _pad1: 0,
        }
    }
}

/// Packs triangles for [`GpuVoxelizer::run_packed`], dropping those with a
/// non-finite coordinate (the oracle skips them too); returns them and how
/// many were dropped.
pub fn pack_triangles(triangles: impl IntoIterator<Item = ([Vec3; 3], bool)>) -> (Vec<VoxTriangle>, usize) {
    let mut out = Vec::new();
    let mut skipped = 0;
    for (p, emissive) in triangles {
        if p.iter().all(|v| v.is_finite()) {
            out.push(VoxTriangle::new(&p, emissive));
        } else {
            skipped += 1;
        }
    }
    (out, skipped)
}

/// Arithmetic of the per-voxel triangle/box test (`shaders/tri_box.wgsl`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Precision {
    /// F64 where the device has `SHADER_F64`, else F32.
    #[default]
    Auto,
    /// Disagrees with the exact oracle only where a box corner is within
    /// ~1e-7 (relative) of a separating plane, or ~1e-7 / sin(angle) for
    /// slivers whose edges meet at a tiny angle.
    F32,
    /// Coordinate differences and their pairwise products are exact; the
    /// oracle's verdict is missed only within ~1e-15 relative (needs
    /// `SHADER_F64`; full rate on data-centre GPUs, slower elsewhere, and the
    /// test is a small part of the pass).
    F64,
}

/// The line of `shaders/tri_box.wgsl` that fixes its precision, as written
/// (f32) and as swapped in for f64.
pub const TRI_BOX_F32_LINE: &str = "alias tb_real = f32; const TRI_BOX_NORMAL_EPS: tb_real = 1e-6;";
pub const TRI_BOX_F64_LINE: &str = "alias tb_real = f64; const TRI_BOX_NORMAL_EPS: tb_real = 1e-9;";

impl Precision {
    /// `Auto` resolved for the device; an error for `F64` without `SHADER_F64`.
    pub fn resolve(self, ctx: &GpuContext) -> Result<Precision, GpuError> {
        let f64_ok = ctx.has(wgpu::Features::SHADER_F64);
        match self {
            Precision::Auto if f64_ok => Ok(Precision::F64),
            Precision::Auto => Ok(Precision::F32),
            Precision::F64 if !f64_ok => Err(GpuError::Unsupported {
                what: "the voxelizer's f64 triangle/box test".into(),
                why: "the device lacks SHADER_F64 (use Precision::F32 or Auto)".into(),
                adapter: ctx.info.name.clone(),
            }),
            p => Ok(p),
        }
    }
}

/// The embedded shader `name` (one that imports `tri_box`) composed with the
/// triangle/box test in `precision` (`Auto` counts as F32 here).
pub fn compose_with_precision(name: &str, precision: Precision) -> Result<shader::Composed, ShaderError> {
    let mut composed = shader::compose_from(shader::sources(), name)?;
    let count = composed.source.lines().filter(|l| l.trim() == TRI_BOX_F32_LINE).count();
    if count != 1 {
        return Err(ShaderError::Reflection {
            shader: composed.name.clone(),
            message: format!(
                "expected the line {TRI_BOX_F32_LINE:?} exactly once (from tri_box.wgsl), found it {count} times"
            ),
        });
    }
    if precision == Precision::F64 {
        composed.source = composed
            .source
            .lines()
            .map(|l| if l.trim() == TRI_BOX_F32_LINE { TRI_BOX_F64_LINE } else { l })
            .collect::<Vec<_>>()
            .join("\n")
            + "\n";
        composed.name.push_str("[f64]");
    }
    Ok(composed)
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct VoxelizeSettings {
    /// Pixels per voxel along each projected axis (1..=16). Larger means
    /// smaller fragment footprints, so each fragment tests fewer voxels, but
    /// more fragments; the result does not depend on it.
    pub supersample: u32,
    /// Arithmetic of the per-voxel test.
    pub precision: Precision,
}

impl Default for VoxelizeSettings {
    fn default() -> Self {
        VoxelizeSettings { supersample: DEFAULT_SUPERSAMPLE, precision: Precision::Auto }
    }
}

/// Voxel tags on the GPU: one `u32` of tag bits per voxel, voxel `[x, y, z]`
/// at `x + dims[0] * (y + dims[1] * z)` (as [`voxel::linear_index`]).
/// Storage + copy usages, for the later passes to bind.
pub struct GpuTags {
    pub buffer: wgpu::Buffer,
    pub dims: [u32; 3],
}

impl GpuTags {
    /// An error unless these tags are of `grid`'s dims (passes that read or write them index
    /// by the grid).
    pub fn check_dims(&self, grid: &VoxelGrid) -> Result<(), GpuError> {
        if self.dims != grid.dims {
            return Err(GpuError::InvalidSetting(format!(
                "voxel tags of dims {:?} for a grid of dims {:?}",
                self.dims, grid.dims
            )));
        }
        Ok(())
    }

    /// All voxels empty.
    pub fn new(ctx: &GpuContext, dims: [u32; 3]) -> Result<Self, GpuError> {
        let count: u64 = dims.iter().map(|&d| d as u64).product();
        let buffer = storage_buffer_zeroed(ctx, "voxel tags", count * 4)?;
        Ok(GpuTags { buffer, dims })
    }

    pub fn count(&self) -> usize {
        self.dims.iter().map(|&d| d as usize).product()
    }

    /// Size of the tag data in bytes (the buffer may be larger by padding).
    pub fn bytes(&self) -> u64 {
        self.count() as u64 * 4
    }

    /// Reads the tags back (blocking).
    pub fn read(&self, ctx: &GpuContext) -> Result<VoxelTags, GpuError> {
        let bits: Vec<u32> = read_buffer(ctx, &self.buffer, 0..self.bytes())?;
        VoxelTags::from_bits(self.dims, bits).map_err(|e| GpuError::Readback(e.to_string()))
    }
}

/// What one voxelization did.
#[derive(Clone, Debug, PartialEq)]
pub struct VoxelizeStats {
    /// Triangles drawn.
    pub triangles: usize,
    /// Triangles dropped for a non-finite coordinate.
    pub skipped: usize,
    pub supersample: u32,
    /// Of the triangle/box test (`F32` or `F64`).
    pub precision: Precision,
    /// Render target (viewport) size in pixels.
    pub target_size: [u32; 2],
    /// Pass 0: the voxelization render pass.
    pub timings: GpuTimings,
}

impl VoxelizeStats {
    /// GPU time of the render pass in ms (`None` without timestamp queries;
    /// then `timings.total_ms` is wall-clock time).
    pub fn pass_ms(&self) -> Option<f64> {
        self.timings.pass_ms(0)
    }
}

/// The voxelization pipeline, built once per device and reused.
pub struct GpuVoxelizer {
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    settings: VoxelizeSettings,
    precision: Precision,
}

impl GpuVoxelizer {
    pub fn new(ctx: &GpuContext, settings: VoxelizeSettings) -> Result<Self, GpuError> {
        if !(1..=MAX_SUPERSAMPLE).contains(&settings.supersample) {
            return Err(GpuError::InvalidSetting(format!(
                "voxelize supersample {} is outside 1..={MAX_SUPERSAMPLE}",
                settings.supersample
            )));
        }
        for (flag, what) in [
            (wgpu::DownlevelFlags::VERTEX_STORAGE, "storage buffers in vertex shaders"),
            (wgpu::DownlevelFlags::FRAGMENT_WRITABLE_STORAGE, "writable storage buffers in fragment shaders"),
        ] {
            if !ctx.downlevel.contains(flag) {
                return Err(GpuError::Unsupported {
                    what: "GPU voxelization".into(),
                    why: format!("it needs {what}"),
                    adapter: ctx.info.name.clone(),
                });
            }
        }
        let precision = settings.precision.resolve(ctx)?;
        let module = shader::module_from_composed(ctx, &compose_with_precision(SHADER, precision)?)?;
        let pipeline = ctx.with_validation(|| {
            ctx.device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("voxelize"),
                layout: None,
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some(VERTEX_ENTRY),
                    compilation_options: Default::default(),
                    buffers: &[],
                },
                primitive: wgpu::PrimitiveState {
                    topology: wgpu::PrimitiveTopology::TriangleList,
                    cull_mode: None,
                    ..Default::default()
                },
                depth_stencil: None,
                multisample: wgpu::MultisampleState::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some(FRAGMENT_ENTRY),
                    compilation_options: Default::default(),
                    // wgpu needs an attachment to size a render pass; this one is
                    // never written.
                    targets: &[Some(wgpu::ColorTargetState {
                        format: TARGET_FORMAT,
                        blend: None,
                        write_mask: wgpu::ColorWrites::empty(),
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        })?;
        let layout = pipeline.get_bind_group_layout(0);
        Ok(GpuVoxelizer { pipeline, layout, settings, precision })
    }

    pub fn settings(&self) -> VoxelizeSettings {
        self.settings
    }

    /// The precision in use (`F32` or `F64`, never `Auto`).
    pub fn precision(&self) -> Precision {
        self.precision
    }

    /// Render target side for `dims`: the largest dim times the supersampling.
    pub fn target_side(&self, dims: [u32; 3]) -> u64 {
        dims.iter().copied().max().unwrap_or(1) as u64 * self.settings.supersample as u64
    }

    /// Voxelizes the scene's triangles, EMITTER where the material emits.
    pub fn run_scene(
        &self,
        ctx: &GpuContext,
        grid: &VoxelGrid,
        scene: &Scene,
    ) -> Result<(GpuTags, VoxelizeStats), GpuError> {
        self.run(ctx, grid, scene.triangles.iter().map(|t| (t.p, scene.is_emissive(t))))
    }

    /// Voxelizes `(triangle, emissive)` pairs into fresh tags: the GPU twin
    /// of [`voxel::voxelize`] (same input, same result).
    pub fn run(
        &self,
        ctx: &GpuContext,
        grid: &VoxelGrid,
        triangles: impl IntoIterator<Item = ([Vec3; 3], bool)>,
    ) -> Result<(GpuTags, VoxelizeStats), GpuError> {
        let (tris, skipped) = pack_triangles(triangles);
        let tags = GpuTags::new(ctx, grid.dims)?;
        let mut stats = self.run_packed(ctx, grid, &tris, &tags)?;
        stats.skipped = skipped;
        Ok((tags, stats))
    }

    /// Clears `tags` and voxelizes `tris` (finite coordinates; see
    /// [`pack_triangles`]) into it; waits for the GPU.
    pub fn run_packed(
        &self,
        ctx: &GpuContext,
        grid: &VoxelGrid,
        tris: &[VoxTriangle],
        tags: &GpuTags,
    ) -> Result<VoxelizeStats, GpuError> {
        let side = self.check_packed(ctx, grid, tris, tags)?;
        let (params, planes) = self.params(grid, tris.len() as u32, side);
        // A binding needs at least one element.
        let placeholder = [VoxTriangle::zeroed()];
        let tri_data = if tris.is_empty() { &placeholder[..] } else { tris };
        let tri_buf = storage_buffer(ctx, "voxelize triangles", tri_data)?;
        let plane_buf = storage_buffer(ctx, "voxelize planes", &planes)?;
        let uniform = uniform_buffer(ctx, "voxelize params", &params);
        let timer = GpuTimer::new(ctx, 1);
        let encoder = ctx.with_validation(|| {
            let bind_group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("voxelize"),
                layout: &self.layout,
                entries: &[
                    wgpu::BindGroupEntry { binding: 0, resource: uniform.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 1, resource: tri_buf.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 2, resource: plane_buf.as_entire_binding() },
                    wgpu::BindGroupEntry {
                        binding: 3,
                        resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                            buffer: &tags.buffer,
                            offset: 0,
                            size: wgpu::BufferSize::new(tags.bytes()),
                        }),
                    },
                ],
            });
            self.encode(ctx, &bind_group, tags, tris.len() as u32, side, &timer)
        })?;
        ctx.submit_and_wait(encoder)?;
        let timings = timer.read(ctx)?;
        Ok(VoxelizeStats {
            triangles: tris.len(),
            skipped: 0,
            supersample: self.settings.supersample,
            precision: self.precision,
            target_size: [side, side],
            timings,
        })
    }

    /// The tags' dims, the target's side against the adapter's limit and the triangle count
    /// against one draw's; returns the target's side.
    fn check_packed(
        &self,
        ctx: &GpuContext,
        grid: &VoxelGrid,
        tris: &[VoxTriangle],
        tags: &GpuTags,
    ) -> Result<u32, GpuError> {
        tags.check_dims(grid)?;
        let s = self.settings.supersample;
        let side = self.target_side(grid.dims);
        let max_side = ctx.limits.max_texture_dimension_2d as u64;
        if side > max_side {
            return Err(GpuError::Unsupported {
                what: format!("voxelizing dims {:?} at supersample {s} ({side} x {side} pixels)", grid.dims),
                why: format!("max_texture_dimension_2d is {max_side}; lower the supersampling or the dims"),
                adapter: ctx.info.name.clone(),
            });
        }
        let max_tris = (u32::MAX / VERTICES_PER_TRIANGLE) as usize;
        if tris.len() > max_tris {
            return Err(GpuError::Unsupported {
                what: format!("voxelizing {} triangles", tris.len()),
                why: format!("one draw takes at most {max_tris}"),
                adapter: ctx.info.name.clone(),
            });
        }
        Ok(side as u32)
    }

    /// The pass's uniform and the grid's voxel planes (x, then y, then z).
    fn params(&self, grid: &VoxelGrid, triangle_count: u32, side: u32) -> (VoxelizeParams, Vec<f32>) {
        let mut planes = Vec::new();
        let mut plane_base = [0u32; 3];
        for (k, base) in plane_base.iter_mut().enumerate() {
            *base = planes.len() as u32;
            planes.extend((0..=grid.dims[k]).map(|i| grid.plane(k, i)));
        }
        let size = grid.voxel_size();
        let params = VoxelizeParams {
            grid_min: grid.bounds.min.to_array(),
            supersample: self.settings.supersample,
            voxel_size: size.to_array(),
            triangle_count,
            inv_voxel_size: size.recip().to_array(),
            _pad0: 0,
            dims: grid.dims,
            _pad1: 0,
            plane_base,
            _pad2: 0,
            target_size: [side as f32; 2],
            _pad3: [0; 2],
        };
        (params, planes)
    }

    /// Clears the tags and records the voxelizing render pass into a new encoder.
    fn encode(
        &self,
        ctx: &GpuContext,
        bind_group: &wgpu::BindGroup,
        tags: &GpuTags,
        triangle_count: u32,
        side: u32,
        timer: &GpuTimer,
    ) -> wgpu::CommandEncoder {
        let target = ctx.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("voxelize target (never written)"),
            size: wgpu::Extent3d { width: side, height: side, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: TARGET_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            view_formats: &[],
        });
        let view = target.create_view(&Default::default());
        let mut encoder =
            ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("voxelize") });
        encoder.clear_buffer(&tags.buffer, 0, None);
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("voxelize"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                        store: wgpu::StoreOp::Discard,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: timer.render_pass_timestamp_writes(0),
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, bind_group, &[]);
            pass.draw(0..triangle_count * VERTICES_PER_TRIANGLE, 0..1);
        }
        timer.resolve(&mut encoder);
        encoder
    }
}

/// Format of the render target that only sizes the pass.
const TARGET_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R8Unorm;
