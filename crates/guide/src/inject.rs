//! Flux injection (ARCHITECTURE.md § 3.4): `shaders/inject.wgsl`. The caustics pass
//! ([`crate::caustics`]) shares its bindings and its fixed point.
//!
//! - `inject_emitters`: every emissive triangle (all of them, not only those with an RSM) is
//!   sampled on a stratified `S x S` grid of equal-area pieces (`sample_triangle`), each
//!   carrying `pi L_e A / S^2` per emitting side into the voxel it lands in; `S` grows with the
//!   triangle's area ([`samples_side`]: about 16 samples per voxel face, 2..=64 per side). This
//!   is what makes emitter (L) voxels bright in the radiance volume.
//! - `inject_rsm`: every RSM texel that saw a surface tags its voxel LIT; a diffuse texel adds
//!   its reflected flux.
//!
//! # Fixed point
//!
//! The flux volume is `6 x u32` per voxel (see `inject.wgsl` for the directional channels),
//! added with atomics, in units of `1 / flux_scale` W of channel-mean flux, rounded to nearest
//! per deposit. With `Phi` the scene's total emitted power (channel mean, every side), the
//! emitters inject at most `Phi` and the RSM texels at most `Phi` (each view carries at most
//! its side's power, times an albedo or a transmittance <= 1), so any one counter holds at
//! most `2 Phi`; [`flux_scale`] = `2^30 / Phi` keeps that at `2^31`, half of `u32::MAX`. The
//! resolution is then `Phi / 2^30` (1e-9 of the total): a texel of a 256-RSM carries about
//! `5000 x` its form factor relative to the mean units, so rounding costs at most a few
//! percent on the dimmest grazing texels and nothing measurable in total.

use bytemuck::{Pod, Zeroable};
use scene::Scene;
use voxel::VoxelGrid;

use gpu::GpuContext;
use gpu::GpuError;
use gpu::shader;
use gpu::{storage_buffer, uniform_buffer};

use crate::rsm::{RsmAtlas, RsmView};
use crate::voxelize::GpuTags;

pub const SHADER: &str = "inject";
pub const EMITTERS_ENTRY: &str = "inject_emitters";
pub const RSM_ENTRY: &str = "inject_rsm";

/// Default limit on dielectric interfaces along a caustic path.
pub use crate::caustics::DEFAULT_MAX_CAUSTIC_BOUNCES;

/// Fixed-point headroom: the total power maps to `2^FLUX_SCALE_LOG2` units.
pub const FLUX_SCALE_LOG2: i32 = 30;

/// The injection passes' uniform; WGSL `InjectParams`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct InjectParams {
    pub grid_min: [f32; 3],
    pub flux_scale: f32,
    pub inv_voxel_size: [f32; 3],
    pub emitter_tri_count: u32,
    pub dims: [u32; 3],
    pub max_bounces: u32,
    pub atlas_size: [u32; 2],
    pub tile: u32,
    pub view_count: u32,
}

/// One emissive triangle; WGSL `EmitterTri`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct EmitterTri {
    pub p0: [f32; 3],
    pub samples_side: u32,
    pub p1: [f32; 3],
    pub two_sided: u32,
    pub p2: [f32; 3],
    /// Flux per sample and side, channel mean (W).
    pub sample_flux: f32,
}

/// Counters written by the injection passes (indices into [`super::build::Guide::counters`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Counter {
    /// RSM texels that saw a surface.
    LitTexels = 0,
    /// Of those, texels on a dielectric.
    DielectricTexels = 1,
    /// Caustic paths that reached a diffuse surface.
    CausticDeposits = 2,
    /// Caustic paths that left the scene, went the wrong way or ran out of bounces.
    CausticLost = 3,
}

pub const COUNTERS: usize = 4;

/// Fixed-point units per watt for a scene emitting `total_power` (channel mean, every side):
/// `2^30 / total_power`, or 0 when nothing (finite) is emitted.
pub fn flux_scale(total_power: f32) -> f32 {
    if total_power > 0.0 && total_power.is_finite() {
        let s = (FLUX_SCALE_LOG2 as f32).exp2() / total_power;
        if s.is_finite() { s } else { 0.0 }
    } else {
        0.0
    }
}

/// Samples per side of the stratified grid on an emitter triangle of area `area`, for voxels
/// whose smallest face has area `face_area`: about 16 samples per face area, 2..=64.
pub fn samples_side(area: f32, face_area: f32) -> u32 {
    let r = (area / face_area.max(f32::MIN_POSITIVE)).max(0.0).sqrt();
    ((4.0 * r).ceil() as u32).clamp(2, 64)
}

/// The scene's emissive triangles for `inject_emitters`, and their total power (channel
/// mean, every side; the sum of what they inject).
pub fn emitter_tris(scene: &Scene, grid: &VoxelGrid) -> (Vec<EmitterTri>, f32) {
    let s = grid.voxel_size();
    let face_area = (s.y * s.z).min(s.x * s.z).min(s.x * s.y);
    let mut out = Vec::new();
    let mut total = 0.0f32;
    for e in &scene.emitters {
        let Some(t) = scene.triangles.get(e.triangle as usize) else {
            continue;
        };
        let m = &scene.materials[t.material as usize];
        let area = t.area();
        if area.is_nan() || area <= 0.0 || !t.p.iter().all(|p| p.is_finite()) {
            continue;
        }
        let side = samples_side(area, face_area);
        let per_side = std::f32::consts::PI * area * m.emission.element_sum() / 3.0;
        total += per_side * if m.two_sided_emission { 2.0 } else { 1.0 };
        out.push(EmitterTri {
            p0: t.p[0].to_array(),
            samples_side: side,
            p1: t.p[1].to_array(),
            two_sided: m.two_sided_emission as u32,
            p2: t.p[2].to_array(),
            sample_flux: per_side / (side * side) as f32,
        });
    }
    (out, total)
}

/// [`InjectParams`] for a grid.
pub fn params(
    grid: &VoxelGrid,
    flux_scale: f32,
    emitter_tri_count: u32,
    max_bounces: u32,
    atlas_size: [u32; 2],
    tile: u32,
    view_count: u32,
) -> InjectParams {
    let inv = grid.voxel_size().recip();
    InjectParams {
        grid_min: grid.bounds.min.to_array(),
        flux_scale,
        inv_voxel_size: inv.to_array(),
        emitter_tri_count,
        dims: grid.dims,
        max_bounces,
        atlas_size,
        tile,
        view_count,
    }
}

/// The two injection pipelines and their group-1 layout (group 0 is the scene), which the
/// caustics pass shares ([`crate::caustics`]).
pub struct InjectPipelines {
    pub emitters: wgpu::ComputePipeline,
    pub rsm: wgpu::ComputePipeline,
    pub layout: wgpu::BindGroupLayout,
}

fn storage(binding: u32, read_only: bool) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

fn texture(binding: u32, sample_type: wgpu::TextureSampleType) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Texture {
            sample_type,
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        count: None,
    }
}

impl InjectPipelines {
    pub fn new(ctx: &GpuContext, scene_layout: &wgpu::BindGroupLayout) -> Result<Self, GpuError> {
        let inject = shader::module(ctx, SHADER)?;
        ctx.with_validation(|| {
            let layout = ctx.device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("inject"),
                entries: &[
                    wgpu::BindGroupLayoutEntry {
                        binding: 0,
                        visibility: wgpu::ShaderStages::COMPUTE,
                        ty: wgpu::BindingType::Buffer {
                            ty: wgpu::BufferBindingType::Uniform,
                            has_dynamic_offset: false,
                            min_binding_size: None,
                        },
                        count: None,
                    },
                    texture(1, wgpu::TextureSampleType::Float { filterable: false }),
                    texture(2, wgpu::TextureSampleType::Uint),
                    storage(3, false),
                    storage(4, false),
                    storage(5, true),
                    storage(6, true),
                    storage(7, false),
                ],
            });
            let [emitters, rsm] = gpu::shader::compute_pipelines(
                ctx,
                "inject",
                &[scene_layout, &layout],
                [(&inject, EMITTERS_ENTRY), (&inject, RSM_ENTRY)],
            );
            InjectPipelines { emitters, rsm, layout }
        })
    }
}

/// What injection and caustics read and write: group 1 of `inject.wgsl` and `caustics.wgsl`.
pub struct InjectInputs<'a> {
    pub params: InjectParams,
    pub atlas: &'a RsmAtlas,
    pub flux: &'a wgpu::Buffer,
    pub tags: &'a GpuTags,
    /// Empty uploads one zeroed placeholder.
    pub emitters: &'a [EmitterTri],
    /// The RSM views' eyes (empty uploads one zero placeholder).
    pub views: &'a [RsmView],
    pub counters: &'a wgpu::Buffer,
}

/// Group 1 of the injection and caustics pipelines, with the buffers it uploaded.
pub struct InjectGroup {
    pub group: wgpu::BindGroup,
    _buffers: [wgpu::Buffer; 3],
}

impl InjectGroup {
    pub fn new(
        ctx: &GpuContext,
        layout: &wgpu::BindGroupLayout,
        i: &InjectInputs<'_>,
    ) -> Result<Self, GpuError> {
        let eyes: Vec<[f32; 4]> = if i.views.is_empty() {
            vec![[0.0; 4]]
        } else {
            i.views.iter().map(|v| v.eye.extend(0.0).to_array()).collect()
        };
        let eye_buf = storage_buffer(ctx, "rsm eyes", &eyes)?;
        let placeholder = [EmitterTri::zeroed()];
        let emitters = if i.emitters.is_empty() { &placeholder[..] } else { i.emitters };
        let emitter_buf = storage_buffer(ctx, "emitter triangles", emitters)?;
        let uniform = uniform_buffer(ctx, "inject params", &i.params);
        let pos_view = i.atlas.pos.create_view(&Default::default());
        let data_view = i.atlas.data.create_view(&Default::default());
        let group = ctx.with_validation(|| {
            ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("inject"),
                layout,
                entries: &crate::entries(&[
                    (0, uniform.as_entire_binding()),
                    (1, wgpu::BindingResource::TextureView(&pos_view)),
                    (2, wgpu::BindingResource::TextureView(&data_view)),
                    (3, i.flux.as_entire_binding()),
                    (4, crate::sized_binding(&i.tags.buffer, i.tags.bytes())),
                    (5, emitter_buf.as_entire_binding()),
                    (6, eye_buf.as_entire_binding()),
                    (7, i.counters.as_entire_binding()),
                ]),
            })
        })?;
        Ok(InjectGroup { group, _buffers: [uniform, emitter_buf, eye_buf] })
    }
}

/// Workgroups over the RSM atlas (8 x 8 texels each).
pub fn atlas_workgroups(atlas: &RsmAtlas) -> (u32, u32) {
    (atlas.size[0].div_ceil(8), atlas.size[1].div_ceil(8))
}

/// The injection pass of one build, timed as `"inject"`: the emitters' own radiance (when
/// `emitter_triangles` > 0) and the RSM texels (when there are views), in one compute pass.
pub struct InjectPass<'a> {
    pipes: &'a InjectPipelines,
    scene: &'a wgpu::BindGroup,
    group: InjectGroup,
    emitter_triangles: u64,
    texels: Option<(u32, u32)>,
}

impl<'a> InjectPass<'a> {
    /// `emitter_radiance`: inject the emitters' own radiance (also needs a positive flux scale).
    pub fn new(
        ctx: &GpuContext,
        pipes: &'a InjectPipelines,
        scene: &'a wgpu::BindGroup,
        inputs: &InjectInputs<'_>,
        emitter_radiance: bool,
    ) -> Result<Self, GpuError> {
        let emit = emitter_radiance && !inputs.emitters.is_empty() && inputs.params.flux_scale > 0.0;
        Ok(InjectPass {
            pipes,
            scene,
            group: InjectGroup::new(ctx, &pipes.layout, inputs)?,
            emitter_triangles: if emit { inputs.emitters.len() as u64 } else { 0 },
            texels: (!inputs.views.is_empty()).then(|| atlas_workgroups(inputs.atlas)),
        })
    }
}

impl crate::schedule::Pass for InjectPass<'_> {
    fn name(&self) -> &'static str {
        "inject"
    }

    fn encode(&self, encoder: &mut wgpu::CommandEncoder, span: crate::schedule::Span<'_>) {
        let mut pass = span.begin_compute(encoder, self.name());
        pass.set_bind_group(0, self.scene, &[]);
        pass.set_bind_group(1, &self.group.group, &[]);
        if self.emitter_triangles > 0 {
            pass.set_pipeline(&self.pipes.emitters);
            let (x, y) = crate::grid2d(self.emitter_triangles);
            pass.dispatch_workgroups(x, y, 1);
        }
        if let Some((x, y)) = self.texels {
            pass.set_pipeline(&self.pipes.rsm);
            pass.dispatch_workgroups(x, y, 1);
        }
    }
}
