//! The guide after voxelization, end to end (ARCHITECTURE.md § 3.2-3.8), as a straight list
//! of passes: opacity ([`crate::opacity`], scenes with dielectrics), reflective shadow maps
//! ([`crate::rsm`]), flux injection ([`crate::inject`]), caustics ([`crate::caustics`]), the
//! radiance volume and its mip chain ([`crate::volume`]), cone tracing into the packed 4-bit
//! records ([`crate::cone`]). On a GPU the passes are recorded into one command encoder,
//! submitted once and timed with [`gpu::GpuTimer`] timestamps; on a CPU adapter (lavapipe),
//! whose timestamps do not bracket its compute work, each pass is submitted and waited for on
//! its own and timed by the wall clock ([`PassTiming`], [`crate::schedule`]).
//!
//! ```ignore
//! let builder = GuideBuilder::new(&ctx, GuideSettings::default())?;
//! let (tags, _) = voxelizer.run_scene(&ctx, &grid, &scene)?;
//! let guide = builder.build(&ctx, &scene, SceneBuffers::of(&gpu_scene), &grid, tags)?;
//! // guide.records: array<IrradianceRecord> (64 B per voxel), for the tracer's group 2.
//! for (pass, ms) in &guide.timings { println!("{pass}: {ms:.3} ms"); }
//! ```
//!
//! The scene buffers are the tracer's (`tracer::gpu_scene::GpuScene`, [`SceneBuffers::of`]);
//! the CPU [`Scene`] supplies the emitters' geometry (grouping, RSM eyes, emission samples). Triangle indices in the RSM are in the
//! buffers' (BVH) order; the emitter list is independent of that order.

use bytemuck::Zeroable;
use record::IrradianceRecord;
use scene::Scene;
use voxel::{VoxelGrid, VoxelTags};

use crate::caustics::{CausticsPass, CausticsPipeline};
use crate::cone::{self, ConeInputs, ConePass, ConePipelines, DEFAULT_CONES_PER_BIN, MAX_CONES_PER_BIN};
use crate::inject::{
    self, COUNTERS, DEFAULT_MAX_CAUSTIC_BOUNCES, EmitterTri, InjectInputs, InjectPass, InjectPipelines,
};
use crate::opacity::Opacity;
use crate::rsm::{
    self, DEFAULT_MAX_RSM, DEFAULT_RESOLUTION, EmitterGroup, RsmAtlas, RsmPass, RsmPipeline, RsmView,
};
use crate::schedule::{self, Pass};
use crate::volume::{self, LevelInfo, MAX_LEVELS, VolumeCell, VolumePass, VolumePipelines};
use crate::voxelize::{GpuTags, GpuVoxelizer};
use crate::{grid2d, sized_binding};
use gpu::GpuContext;
use gpu::GpuError;
use gpu::timer::{PassTime, TimingSource};
use gpu::{read_buffer, storage_buffer, storage_buffer_zeroed, uniform_buffer};

/// Bytes of one WGSL `GpuTriangle` (shaders/bvh.wgsl): the tracer's [`tracer::GpuTriangle`].
pub const GPU_TRIANGLE_BYTES: u64 = std::mem::size_of::<tracer::GpuTriangle>() as u64;

/// The tracer's scene buffers (group 0 of `shaders/scene.wgsl`, bindings 0..=3, as
/// [`tracer::gpu_scene::GpuScene`] uploads them). The emitter alias table (binding 4) is not
/// needed.
#[derive(Clone, Copy, Debug)]
pub struct SceneBuffers<'a> {
    pub nodes: &'a wgpu::Buffer,
    pub triangles: &'a wgpu::Buffer,
    pub normals: &'a wgpu::Buffer,
    pub materials: &'a wgpu::Buffer,
}

impl<'a> SceneBuffers<'a> {
    pub fn new(
        nodes: &'a wgpu::Buffer,
        triangles: &'a wgpu::Buffer,
        normals: &'a wgpu::Buffer,
        materials: &'a wgpu::Buffer,
    ) -> Self {
        SceneBuffers { nodes, triangles, normals, materials }
    }

    /// The buffers of an uploaded scene (a renderer's `scene_buffers()`).
    pub fn of(s: &'a tracer::gpu_scene::GpuScene) -> Self {
        SceneBuffers::new(&s.nodes, &s.triangles, &s.normals, &s.materials)
    }

    /// Triangles in the buffer (its size over 48 bytes; an empty scene's 4-byte placeholder
    /// buffer holds none).
    pub fn triangle_count(&self) -> u64 {
        self.triangles.size() / GPU_TRIANGLE_BYTES
    }
}

/// The choices of the guide passes (each documented in its module).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GuideSettings {
    /// RSM front-face resolution N (even, 8..=4096; a view is 3N x N texels).
    pub rsm_resolution: u32,
    /// Most RSM views (emitter sides), the most powerful first (0..=64).
    pub max_rsm: u32,
    /// Dielectric interfaces a caustic path may cross.
    pub max_caustic_bounces: u32,
    /// Cones per direction bin, `K` (1..=64; the cone set has 128 K directions).
    pub cones_per_bin: u32,
    /// Quantisation curve of the records.
    pub curve: record::Curve,
    /// Cap on the mip levels (1..=16; the chain stops earlier when every dim is 1).
    pub max_mip_levels: u32,
    /// Keep every voxel's 128 unquantised bin radiances ([`Guide::bin_radiance`]; 512 B per
    /// voxel) for tests and diagnostics.
    pub keep_radiance: bool,
    /// How the passes are timed.
    pub pass_timing: PassTiming,
    /// Put the emitters' own radiance into the volume (L voxels glow). Off, records hold only
    /// light reflected by lit surfaces (and caustics): the part next-event estimation cannot
    /// deliver where emitters are directly visible, so guided samples are not spent on
    /// directions that NEE already covers. Scenes whose emitters are seen only through
    /// dielectrics (the underwater sun) need it on.
    pub emitter_radiance: bool,
}

/// How [`Guide::timings`] are measured.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PassTiming {
    /// Timestamps on a GPU; [`PassTiming::WallClock`] on a CPU adapter (or without
    /// timestamp queries).
    #[default]
    Auto,
    /// One submission, timestamp queries at every pass boundary (falls back to the wall clock
    /// without them). On lavapipe these under-report compute passes: its timestamps are
    /// taken by the command thread while llvmpipe's compute threads may still be running
    /// (measured: the cone pass of cornell-wall reads 0.07 ms while it takes 750 ms).
    Timestamps,
    /// One submission per pass, each waited for, timed by the CPU clock (includes the
    /// submission's overhead, a fraction of a millisecond).
    WallClock,
}

impl Default for GuideSettings {
    fn default() -> Self {
        GuideSettings {
            rsm_resolution: DEFAULT_RESOLUTION,
            max_rsm: DEFAULT_MAX_RSM,
            max_caustic_bounces: DEFAULT_MAX_CAUSTIC_BOUNCES,
            cones_per_bin: DEFAULT_CONES_PER_BIN,
            curve: record::Curve::DEFAULT,
            max_mip_levels: MAX_LEVELS as u32,
            keep_radiance: false,
            pass_timing: PassTiming::Auto,
            emitter_radiance: true,
        }
    }
}

impl GuideSettings {
    pub fn validate(&self) -> Result<(), GpuError> {
        let bad = |m: String| Err(GpuError::InvalidSetting(m));
        if !(8..=4096).contains(&self.rsm_resolution) || !self.rsm_resolution.is_multiple_of(2) {
            return bad(format!("rsm_resolution {} must be even and in 8..=4096", self.rsm_resolution));
        }
        if self.max_rsm > 64 {
            return bad(format!("max_rsm {} is above 64", self.max_rsm));
        }
        if !(1..=MAX_CONES_PER_BIN).contains(&self.cones_per_bin) {
            return bad(format!("cones_per_bin {} is outside 1..={MAX_CONES_PER_BIN}", self.cones_per_bin));
        }
        if !(1..=MAX_LEVELS as u32).contains(&self.max_mip_levels) {
            return bad(format!("max_mip_levels {} is outside 1..={MAX_LEVELS}", self.max_mip_levels));
        }
        if self.max_caustic_bounces > 64 {
            return bad(format!("max_caustic_bounces {} is above 64", self.max_caustic_bounces));
        }
        Ok(())
    }
}

/// The guide on the GPU, with what built it.
pub struct Guide {
    /// `array<IrradianceRecord>`: 64 bytes per voxel of the grid, in linear voxel order.
    pub records: wgpu::Buffer,
    /// The voxel tags: the voxelizer's, plus LIT and CAUSTIC.
    pub tags: GpuTags,
    pub grid: VoxelGrid,
    /// The radiance volume, every level ([`VolumeCell`]s at [`Guide::levels`]' offsets).
    pub volume: wgpu::Buffer,
    pub levels: Vec<LevelInfo>,
    /// The flux volume: 6 fixed-point u32 per voxel (see [`super::inject`]).
    pub flux: wgpu::Buffer,
    /// [`COUNTERS`] u32s indexed by [`inject::Counter`].
    pub counters: wgpu::Buffer,
    /// With [`GuideSettings::keep_radiance`]: 128 f32 bin radiances per voxel.
    pub bin_radiance: Option<wgpu::Buffer>,
    pub groups: Vec<EmitterGroup>,
    pub views: Vec<RsmView>,
    /// Emitted power, channel mean, every side (W).
    pub total_power: f32,
    /// Fixed-point units per watt of the flux volume.
    pub flux_scale: f32,
    /// Directions in the cone set.
    pub cone_count: usize,
    /// Time per pass, in order: opacity (only in scenes with dielectrics: the voxelization of
    /// the other triangles), rsm, inject, caustics, volume, mip (all levels), cone; measured as
    /// [`GuideSettings::pass_timing`] says, each with the clock that measured it.
    pub timings: Vec<PassTime>,
    /// The clock of the main passes (rsm .. cone).
    pub timing_source: TimingSource,
    /// The whole build, always measured (never 0 when the passes ran): timestamps, first pass
    /// start to last pass end, or the wall clock of all the passes' submissions; plus the
    /// opacity voxelization where there is one.
    pub total_ms: f64,
    pub settings: GuideSettings,
}

impl Guide {
    /// The records as [`IrradianceRecord`]s (blocking).
    pub fn read_irradiance_records(&self, ctx: &GpuContext) -> Result<Vec<IrradianceRecord>, GpuError> {
        read_buffer(ctx, &self.records, 0..self.grid.count() as u64 * 64)
    }

    pub fn read_tags(&self, ctx: &GpuContext) -> Result<VoxelTags, GpuError> {
        self.tags.read(ctx)
    }

    /// Level `level` of the radiance volume.
    pub fn read_volume_level(&self, ctx: &GpuContext, level: usize) -> Result<Vec<VolumeCell>, GpuError> {
        let l = self.levels.get(level).ok_or_else(|| {
            GpuError::Readback(format!("mip level {level} of {} does not exist", self.levels.len()))
        })?;
        let start = l.offset as u64 * 64;
        read_buffer(ctx, &self.volume, start..start + l.count() as u64 * 64)
    }

    /// The flux volume in watts: per voxel, the channels +x, -x, +y, -y, +z, -z.
    pub fn read_flux(&self, ctx: &GpuContext) -> Result<Vec<[f32; 6]>, GpuError> {
        let raw: Vec<[u32; 6]> = read_buffer(ctx, &self.flux, 0..self.grid.count() as u64 * 24)?;
        let inv = if self.flux_scale > 0.0 { 1.0 / self.flux_scale } else { 0.0 };
        Ok(raw.iter().map(|c| c.map(|u| (u as f64 * inv as f64) as f32)).collect())
    }

    pub fn read_counters(&self, ctx: &GpuContext) -> Result<[u32; COUNTERS], GpuError> {
        let v: Vec<u32> = read_buffer(ctx, &self.counters, 0..COUNTERS as u64 * 4)?;
        let mut out = [0; COUNTERS];
        out.copy_from_slice(&v);
        Ok(out)
    }

    /// The unquantised bin radiances (with [`GuideSettings::keep_radiance`]).
    pub fn read_bin_radiance(&self, ctx: &GpuContext) -> Result<Option<Vec<[f32; 128]>>, GpuError> {
        match &self.bin_radiance {
            None => Ok(None),
            Some(b) => read_buffer(ctx, b, 0..self.grid.count() as u64 * 512).map(Some),
        }
    }

    /// Adds a pass that ran outside [`GuideBuilder::build`] (the voxelization before it, the
    /// record totals after it) to the timings and the total, at the front or the back.
    pub fn count_pass(&mut self, pass: PassTime, first: bool) {
        self.total_ms += pass.ms.unwrap_or(0.0);
        if first { self.timings.insert(0, pass) } else { self.timings.push(pass) }
    }
}

/// Group-0 layout of the scene buffers as the guide passes bind them.
fn scene_layout(ctx: &GpuContext) -> wgpu::BindGroupLayout {
    let entry = |binding| wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::VERTEX_FRAGMENT | wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only: true },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    };
    ctx.device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("guide scene"),
        entries: &[entry(0), entry(1), entry(2), entry(3)],
    })
}

/// The CPU side of one build: emitter groups, the RSM views, the emitters' own samples and
/// the flux volume's fixed-point scale.
struct Lights {
    groups: Vec<EmitterGroup>,
    views: Vec<RsmView>,
    emitter_tris: Vec<EmitterTri>,
    total_power: f32,
    flux_scale: f32,
    /// The RSM eyes' offset from their emitters (1e-4 of the scene size).
    eps: f32,
}

impl Lights {
    fn new(scene: &Scene, grid: &VoxelGrid, s: &GuideSettings) -> Lights {
        let groups = rsm::emitter_groups(scene);
        let eps = rsm::EYE_OFFSET_REL * grid.bounds.extent().max_element();
        let views = rsm::select_views(&groups, s.max_rsm as usize, eps);
        let (emitter_tris, total_power) = inject::emitter_tris(scene, grid);
        let flux_scale = inject::flux_scale(total_power);
        if flux_scale == 0.0 && total_power != 0.0 {
            log::warn!("guide: emitted power {total_power} is not finite; nothing is injected");
        }
        Lights { groups, views, emitter_tris, total_power, flux_scale, eps }
    }

    fn inv_flux_scale(&self) -> f32 {
        if self.flux_scale > 0.0 { 1.0 / self.flux_scale } else { 0.0 }
    }
}

/// The buffers a build leaves behind in its [`Guide`].
struct Outputs {
    flux: wgpu::Buffer,
    counters: wgpu::Buffer,
    volume: wgpu::Buffer,
    records: wgpu::Buffer,
    /// The cone pass's bin radiances; the [`Guide`] keeps them with
    /// [`GuideSettings::keep_radiance`].
    bin_radiance: wgpu::Buffer,
}

impl Outputs {
    fn new(ctx: &GpuContext, grid: &VoxelGrid, levels: &[LevelInfo]) -> Result<Self, GpuError> {
        let voxel_count = grid.count() as u64;
        Ok(Outputs {
            flux: storage_buffer_zeroed(ctx, "flux volume", voxel_count * 24)?,
            counters: storage_buffer_zeroed(ctx, "guide counters", COUNTERS as u64 * 4)?,
            volume: storage_buffer_zeroed(ctx, "radiance volume", volume::total_cells(levels) * 64)?,
            records: storage_buffer_zeroed(ctx, "irradiance records", voxel_count * 64)?,
            bin_radiance: storage_buffer_zeroed(ctx, "bin radiance", voxel_count * 512)?,
        })
    }
}

/// The guide pipelines, compiled once per device and reused for every build.
pub struct GuideBuilder {
    scene_layout: wgpu::BindGroupLayout,
    rsm: RsmPipeline,
    inject: InjectPipelines,
    caustics: CausticsPipeline,
    volume: VolumePipelines,
    cone: ConePipelines,
    opacity: Opacity,
    settings: GuideSettings,
    cones: (Vec<[f32; 4]>, Vec<[u32; 2]>),
}

impl GuideBuilder {
    pub fn new(ctx: &GpuContext, settings: GuideSettings) -> Result<Self, GpuError> {
        settings.validate()?;
        let scene_layout = ctx.with_validation(|| scene_layout(ctx))?;
        let inject = InjectPipelines::new(ctx, &scene_layout)?;
        Ok(GuideBuilder {
            rsm: RsmPipeline::new(ctx, &scene_layout)?,
            caustics: CausticsPipeline::new(ctx, &scene_layout, &inject.layout)?,
            inject,
            volume: VolumePipelines::new(ctx)?,
            cone: ConePipelines::new(ctx)?,
            opacity: Opacity::new(ctx)?,
            scene_layout,
            settings,
            cones: cone::cone_table(settings.cones_per_bin),
        })
    }

    pub fn settings(&self) -> &GuideSettings {
        &self.settings
    }

    /// Builds the guide from voxel tags (the voxelizer's; they become [`Guide::tags`], with
    /// LIT and CAUSTIC added): opacity, then the timed passes rsm, inject, caustics, volume,
    /// one mip pass per level and cone. Waits for the GPU.
    pub fn build(
        &self,
        ctx: &GpuContext,
        scene: &Scene,
        buffers: SceneBuffers<'_>,
        grid: &VoxelGrid,
        tags: GpuTags,
    ) -> Result<Guide, GpuError> {
        let s = &self.settings;
        let triangle_count = check_inputs(ctx, &buffers, grid, &tags)?;
        let lights = Lights::new(scene, grid, s);
        let atlas = RsmAtlas::new(ctx, s.rsm_resolution, lights.views.len() as u32)?;
        let levels = volume::mip_levels(grid.dims, s.max_mip_levels as usize);
        let out = Outputs::new(ctx, grid, &levels)?;
        let opacity = self.opacity.run(ctx, scene, grid)?;
        let opaque = opacity.as_ref().map_or(&tags, |o| &o.tags);
        let scene_group = self.scene_group(ctx, buffers)?;
        let params = inject::params(
            grid,
            lights.flux_scale,
            lights.emitter_tris.len() as u32,
            s.max_caustic_bounces,
            atlas.size,
            s.rsm_resolution,
            lights.views.len() as u32,
        );
        let inputs = InjectInputs {
            params,
            atlas: &atlas,
            flux: &out.flux,
            tags: &tags,
            emitters: &lights.emitter_tris,
            views: &lights.views,
            counters: &out.counters,
        };
        let near = 0.1 * lights.eps;
        let rsm = RsmPass::new(ctx, &self.rsm, &atlas, &scene_group, &lights.views, near, triangle_count)?;
        let inject = InjectPass::new(ctx, &self.inject, &scene_group, &inputs, s.emitter_radiance)?;
        let dielectric = opacity.is_some();
        let caustics =
            CausticsPass::new(ctx, &self.caustics, &self.inject.layout, &scene_group, &inputs, dielectric)?;
        let volume_params = volume::params(grid, &levels, lights.inv_flux_scale());
        let opaque_binding = sized_binding(&opaque.buffer, opaque.bytes());
        let volume = VolumePass::levels(
            ctx,
            &self.volume,
            &volume_params,
            &levels,
            &out.flux,
            opaque_binding,
            &out.volume,
        )?;
        let cone = ConePass::new(ctx, &self.cone, self.cone_inputs(grid, &levels, &tags, &out))?;
        let mut passes: Vec<&dyn Pass> = vec![&rsm, &inject, &caustics];
        passes.extend(volume.iter().map(|p| p as &dyn Pass));
        passes.push(&cone);
        let timed = schedule::run(ctx, &passes, s.pass_timing)?;
        drop(passes);
        Ok(self.guide(grid, tags, levels, lights, out, opacity.map(|o| o.time(timed.source)), timed))
    }

    /// Group 0 of the guide passes: the tracer's scene buffers.
    fn scene_group(&self, ctx: &GpuContext, buffers: SceneBuffers<'_>) -> Result<wgpu::BindGroup, GpuError> {
        ctx.with_validation(|| {
            ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("guide scene"),
                layout: &self.scene_layout,
                entries: &crate::entries(&[
                    (0, buffers.nodes.as_entire_binding()),
                    (1, buffers.triangles.as_entire_binding()),
                    (2, buffers.normals.as_entire_binding()),
                    (3, buffers.materials.as_entire_binding()),
                ]),
            })
        })
    }

    fn cone_inputs<'a>(
        &'a self,
        grid: &VoxelGrid,
        levels: &'a [LevelInfo],
        tags: &'a GpuTags,
        out: &'a Outputs,
    ) -> ConeInputs<'a> {
        ConeInputs {
            params: cone::params(grid, levels, self.settings.curve),
            levels,
            volume: &out.volume,
            tags: sized_binding(&tags.buffer, tags.bytes()),
            cones: &self.cones,
            records: &out.records,
            bin_radiance: &out.bin_radiance,
        }
    }

    /// The built guide: the opacity pass (where there is one) leads the timings and counts in
    /// the total.
    #[allow(clippy::too_many_arguments)]
    fn guide(
        &self,
        grid: &VoxelGrid,
        tags: GpuTags,
        levels: Vec<LevelInfo>,
        lights: Lights,
        out: Outputs,
        opacity: Option<PassTime>,
        timed: schedule::Timed,
    ) -> Guide {
        let mut timings: Vec<PassTime> = opacity.into_iter().collect();
        let total_ms = timed.total_ms + timings.first().and_then(|t| t.ms).unwrap_or(0.0);
        timings.extend(timed.timings);
        Guide {
            records: out.records,
            tags,
            grid: *grid,
            volume: out.volume,
            levels,
            flux: out.flux,
            counters: out.counters,
            bin_radiance: self.settings.keep_radiance.then_some(out.bin_radiance),
            groups: lights.groups,
            views: lights.views,
            total_power: lights.total_power,
            flux_scale: lights.flux_scale,
            cone_count: self.cones.0.len(),
            timings,
            timing_source: timed.source,
            total_ms,
            settings: self.settings,
        }
    }

    /// Runs only the quantise-and-pack half of the cone pass (`pack_bins`) on given bin
    /// radiances, one record per entry (for tests: the GPU twin of
    /// [`record::quantize_bins`]).
    pub fn pack(
        &self,
        ctx: &GpuContext,
        radiance: &[[f32; 128]],
        curve: record::Curve,
    ) -> Result<Vec<IrradianceRecord>, GpuError> {
        let count = radiance.len() as u64;
        if count == 0 {
            return Ok(Vec::new());
        }
        let params = cone::ConeParams {
            voxel_count: count as u32,
            curve: curve.id(),
            level_count: 1,
            max_steps: cone::MAX_STEPS,
            ..cone::ConeParams::zeroed()
        };
        let uniform = uniform_buffer(ctx, "pack params", &params);
        let levels = uniform_buffer(ctx, "pack levels", &cone::level_table(&[]));
        let placeholder = storage_buffer_zeroed(ctx, "pack placeholder", 64)?;
        let bins = storage_buffer(ctx, "pack bins", radiance)?;
        let records = storage_buffer_zeroed(ctx, "pack records", count * 64)?;
        let encoder = ctx.with_validation(|| {
            let group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("pack"),
                layout: &self.cone.layout,
                entries: &crate::entries(&[
                    (0, uniform.as_entire_binding()),
                    (1, levels.as_entire_binding()),
                    (2, placeholder.as_entire_binding()),
                    (3, placeholder.as_entire_binding()),
                    (4, placeholder.as_entire_binding()),
                    (5, placeholder.as_entire_binding()),
                    (6, records.as_entire_binding()),
                    (7, bins.as_entire_binding()),
                ]),
            });
            let mut enc = ctx.device.create_command_encoder(&Default::default());
            {
                let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some("pack"),
                    timestamp_writes: None,
                });
                pass.set_pipeline(&self.cone.pack);
                pass.set_bind_group(0, &group, &[]);
                let (x, y) = grid2d(count);
                pass.dispatch_workgroups(x, y, 1);
            }
            enc
        })?;
        ctx.submit_and_wait(encoder)?;
        read_buffer(ctx, &records, ..)
    }
}

/// The inputs' consistency: tags of the grid's dims, and few enough triangles for the RSM's
/// f32 triangle indices. Returns the triangle count.
fn check_inputs(
    ctx: &GpuContext,
    buffers: &SceneBuffers<'_>,
    grid: &VoxelGrid,
    tags: &GpuTags,
) -> Result<u32, GpuError> {
    tags.check_dims(grid)?;
    let triangle_count = buffers.triangle_count();
    if triangle_count > rsm::MAX_TRIANGLES {
        return Err(GpuError::Unsupported {
            what: format!("reflective shadow maps of {triangle_count} triangles"),
            why: format!("triangle indices are stored as f32, exact up to {}", rsm::MAX_TRIANGLES),
            adapter: ctx.info.name.clone(),
        });
    }
    Ok(triangle_count as u32)
}

/// Voxelizes the scene on the GPU ([`GpuVoxelizer`], default settings) and builds the guide
/// from its tags; the voxelization's time leads [`Guide::timings`] as `"voxelize"` and counts in
/// [`Guide::total_ms`] (its render pass's timestamps, or with wall-clock timing the whole call,
/// triangle upload included).
pub fn build_guide_voxelized(
    ctx: &GpuContext,
    builder: &GuideBuilder,
    voxelizer: &GpuVoxelizer,
    scene: &Scene,
    buffers: SceneBuffers<'_>,
    grid: &VoxelGrid,
) -> Result<Guide, GpuError> {
    // The build's clocks start on an idle queue. Work still pending from before would otherwise
    // be charged to the first pass, the voxelizer's: measured in `reproduce`, this flush took
    // 331 ms after a 30-frame seed (door-ajar, 1024²), and 0.4-1 ms elsewhere.
    ctx.queue.submit([]);
    ctx.wait()?;
    let t = std::time::Instant::now();
    let (tags, stats) = voxelizer.run_scene(ctx, grid, scene)?;
    let wall = t.elapsed().as_secs_f64() * 1e3;
    let mut guide = builder.build(ctx, scene, buffers, grid, tags)?;
    let (ms, source) = match (guide.timing_source, stats.pass_ms()) {
        (TimingSource::Timestamps, Some(ms)) => (ms, TimingSource::Timestamps),
        _ => (wall, TimingSource::WallClock),
    };
    guide.count_pass(PassTime { name: "voxelize", ms: Some(ms), source }, true);
    Ok(guide)
}
