//! Progressive rendering: one path per pixel per frame into an f32 accumulation buffer that
//! also keeps per-pixel sums of squares, so every test can compute its own standard errors.

use crate::bvh::Bvh;
use crate::error::TracerError;
use crate::gpu_scene::{GpuScene, SceneData};
use crate::kernels::{KernelMode, Kernels};
use bytemuck::{Pod, Zeroable};
use gpu::{GpuContext, GpuError, GpuTimer};
use scene::{Camera, Scene};
use std::time::Instant;

/// WGSL `FrameParams` (160 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct FrameParams {
    pub cam_pos: [f32; 3],
    pub tan_half_fov: f32,
    pub cam_forward: [f32; 3],
    pub aspect: f32,
    pub cam_right: [f32; 3],
    pub frame: u32,
    pub cam_up: [f32; 3],
    pub seed: u32,
    pub width: u32,
    pub height: u32,
    pub tile_x: u32,
    pub tile_y: u32,
    pub max_depth: u32,
    pub emitter_count: u32,
    pub rr_depth: u32,
    pub flags: u32,
    pub grid_min: [f32; 3],
    pub alpha: f32,
    pub grid_inv_size: [f32; 3],
    pub curve: u32,
    pub grid_dims: [u32; 3],
    pub pad0: u32,
    pub tile_w: u32,
    pub tile_h: u32,
    /// The dispatch's first element of the per-workgroup variance sums (tile after tile).
    pub variance_base: u32,
    pub pad2: u32,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderSettings {
    pub width: u32,
    pub height: u32,
    pub seed: u32,
    /// Path segments (Mitsuba's convention: 1 = emitters only, 2 = direct light).
    pub max_depth: u32,
    /// Russian roulette starts after this many segments.
    pub rr_depth: u32,
    /// Largest tile side per dispatch: big images go in several dispatches so that no single
    /// one runs long enough to trip a driver watchdog, and each tile can run its own kernel
    /// ([`Renderer::set_tiles_guided`]; the kernel choice probes the unguided kernel on a few
    /// tiles). Rounded up to the workgroup's 8. Default 256: 16 tiles at 1024 x 1024, whose
    /// frame took 2 % longer than one tile's on lavapipe (median of 3 interleaved runs of 4
    /// frames of cornell-wall, within the machine's noise). The tiling does not change the
    /// image's bits.
    pub tile: u32,
    /// Replaces the scene's camera.
    pub camera: Option<Camera>,
    /// Where in its pixel each frame's sample goes (a box filter, except `Centre`).
    pub pixels: PixelSampler,
    /// Next-event estimation (with MIS). Off, emitters count only when a path hits them, with
    /// full weight: BSDF (or guide) sampling alone, for tests whose expected value must not
    /// depend on MIS weights.
    pub next_event: bool,
    /// Paths each kernel invocation traces one after another (path regeneration, see `main`
    /// in pathtrace.wgsl); `None` picks by adapter ([`Renderer::paths_per_lane`]). The image
    /// is the same bits whatever the value.
    pub paths_per_lane: Option<u32>,
}

/// `FrameParams::flags` bit: sample pixel centres.
pub const FLAG_NO_JITTER: u32 = 1;
/// `FrameParams::flags` bit: independent uniform positions in the pixel instead of the
/// stratified sampler's ([`PixelSampler`]).
pub const FLAG_INDEPENDENT_PIXELS: u32 = 32;

/// Where a frame's camera ray goes in its pixel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum PixelSampler {
    /// A uniform point per pixel and frame, from two independent low-discrepancy streams per
    /// pixel, its even and its odd frames (`pixel_jitter` in rng.wgsl,
    /// [`gpu::sampling::pixel_jitter`]). Each frame is unbiased; together a stream's points
    /// cover the pixel evenly, so what a pixel's footprint adds to the error (an emitter's
    /// silhouette, an edge) falls much faster than `1 / frames`. Frames are then not
    /// independent: a statistic that needs independent frames (`xtask validate`'s spread of
    /// per-frame means) uses `Independent`, and a pixel's sample variance over frames
    /// ([`Accumulation::variance`]) overstates the variance of its mean, so the standard
    /// errors made from it are conservative.
    #[default]
    Stratified,
    /// An independent uniform point per pixel and frame: frames are independent samples (the
    /// sampler of Mitsuba's `independent`).
    Independent,
    /// The pixel's centre in every frame (tests that aim rays exactly at edges and vertices).
    Centre,
}

impl PixelSampler {
    fn flags(self) -> u32 {
        match self {
            PixelSampler::Stratified => 0,
            PixelSampler::Independent => FLAG_INDEPENDENT_PIXELS,
            PixelSampler::Centre => FLAG_NO_JITTER,
        }
    }
}

/// `FrameParams::flags` bit: guided direction sampling. The kernel does not read it: it picks
/// the pipeline ([`crate::kernels`]), whose constant `GUIDED` the kernel reads.
pub const FLAG_GUIDED: u32 = 2;
/// `FrameParams::flags` bit (with [`FLAG_GUIDED`]): the learning guide's jittered lookup,
/// per-voxel alpha and training samples ([`Learning`]); the pipeline's constant `LEARN`.
pub const FLAG_LEARN: u32 = 4;
/// `FrameParams::flags` bit (with [`FLAG_LEARN`]): train on incident radiance times cosine.
pub const FLAG_TRAIN_COSINE: u32 = 8;
/// `FrameParams::flags` bit (with [`FLAG_LEARN`]): sample the record times the cosine of each
/// bin's centre with the vertex's axis normal ([`axis_weights`]); the totals bound must be of
/// the same weights ([`record_totals_cpu`]'s `cosine_product`).
pub const FLAG_COSINE_PRODUCT: u32 = 16;

/// What guided rendering needs: the records (on the GPU, one per voxel of `grid`, x fastest),
/// their axis-masked totals ([`TOTALS_PER_VOXEL`] f32 per voxel: the masked weight total of
/// each of the six axis masks, then the learning guide's per-voxel alpha and one unused; after
/// them,
/// each voxel's group sums, [`GROUP_SUMS_PER_VOXEL`]; the guide's record-totals pass computes
/// them on the GPU, and [`Guiding::upload`] on the CPU), the grid they
/// belong to, the mixture weight and the records' quantisation curve.
pub struct Guiding<'g> {
    pub records: &'g wgpu::Buffer,
    pub totals: &'g wgpu::Buffer,
    pub grid: voxel::VoxelGrid,
    /// Probability of sampling the guide at a vertex whose record is not empty (without
    /// `learning`; with it, each voxel's alpha is in its totals, at [`TOTALS_ALPHA`]).
    pub alpha: f32,
    pub curve: record::Curve,
    /// The learning guide: where the frame's training samples go.
    pub learning: Option<Learning<'g>>,
}

/// The learning guide's side of a frame: the training sums the kernel adds its samples into
/// ([`crate::training`], [`crate::training::VOXEL_BYTES`] per voxel of the grid), whether
/// it trains on radiance times cosine, and whether it samples the cosine product (whose totals
/// the bound totals must hold). Set, it also jitters the record lookup along the surface
/// ([`record::lookup`]) and reads each voxel's alpha from its totals ([`TOTALS_ALPHA`]).
#[derive(Clone, Copy)]
pub struct Learning<'g> {
    pub training: &'g wgpu::Buffer,
    pub cosine: bool,
    pub cosine_product: bool,
}

/// f32 per voxel in the first part of the record-totals buffer (`shaders/totals.wgsl`): the six
/// axis-masked totals of [`record_totals_cpu`], the learning guide's alpha at
/// [`TOTALS_ALPHA`], one unused, its irradiance of each axis's hemisphere from
/// [`TOTALS_IRRADIANCE`], two unused.
pub const TOTALS_PER_VOXEL: usize = 16;
/// Where a voxel's alpha is among its [`TOTALS_PER_VOXEL`] (the learn pass writes it, the
/// totals pass leaves it).
pub const TOTALS_ALPHA: usize = 6;
/// Where a voxel's six learned irradiances start (the learn pass writes them; the `LEARN`
/// kernel's bootstrapped training target reads the one of its vertex's axis).
pub const TOTALS_IRRADIANCE: usize = 8;
/// An irradiance slot before the voxel has learned enough: no bootstrapped target from it.
pub const TOTALS_NO_IRRADIANCE: f32 = -1.0;
/// f32 per voxel in the second part, from element `TOTALS_PER_VOXEL * voxels`: for each axis
/// mask its [`record::GROUPS`] group sums ([`record_group_sums_cpu`]), from which the kernel
/// picks a bin in two levels (`pick_guided_bin` in pathtrace.wgsl).
pub const GROUP_SUMS_PER_VOXEL: usize = 6 * record::GROUPS;

/// The size of the record-totals buffer of a grid of `voxels`.
pub fn totals_bytes(voxels: usize) -> u64 {
    (voxels * (TOTALS_PER_VOXEL + GROUP_SUMS_PER_VOXEL) * 4) as u64
}

/// The axis-masked totals of one record (the CPU twin of `shaders/record_totals.wgsl`): for
/// each axis mask, the group sums summed in group order in f32, as the WGSL pass sums them
/// (and as [`record::Guide::total`] does); then zeros (the slots the pass leaves alone).
/// `cosine_product`: of the
/// learning guide's weights ([`axis_weights`]).
pub fn record_totals_cpu(
    record: &record::IrradianceRecord,
    curve: record::Curve,
    cosine_product: bool,
) -> [f32; TOTALS_PER_VOXEL] {
    let groups = record_group_sums_cpu(record, curve, cosine_product);
    let mut out = [0.0f32; TOTALS_PER_VOXEL];
    for (axis, total) in out.iter_mut().take(6).enumerate() {
        *total = groups[axis * record::GROUPS..][..record::GROUPS].iter().fold(0.0f32, |s, &g| s + g);
    }
    out
}

/// The group sums of one record under each axis mask, axis after axis (the CPU twin of the
/// second part of `shaders/record_totals.wgsl`'s output).
pub fn record_group_sums_cpu(
    record: &record::IrradianceRecord,
    curve: record::Curve,
    cosine_product: bool,
) -> [f32; GROUP_SUMS_PER_VOXEL] {
    let mut out = [0.0f32; GROUP_SUMS_PER_VOXEL];
    for axis in 0..6 {
        let masked = axis_weights(record, curve, axis as u32, cosine_product);
        out[axis * record::GROUPS..][..record::GROUPS].copy_from_slice(&record::group_sums(&masked));
    }
    out
}

/// The weights the kernel picks a bin by at a vertex whose normal has dominant axis `axis`:
/// the record's weights under the axis mask, and with `cosine_product` (the learning guide's
/// `FLAG_COSINE_PRODUCT`) each times the cosine of its bin's centre with the axis
/// ([`record::axis_cos`]), so that the guide's density approaches the diffuse integrand's
/// radiance x cosine while staying piecewise constant, hence exact, per bin.
pub fn axis_weights(
    record: &record::IrradianceRecord,
    curve: record::Curve,
    axis: u32,
    cosine_product: bool,
) -> [f32; record::BIN_COUNT as usize] {
    let w = record::quantize::weights(record, curve);
    let mask = record::axis_mask(axis);
    std::array::from_fn(|b| match (mask.contains(b as u32), cosine_product) {
        (false, _) => 0.0,
        (true, false) => w[b],
        (true, true) => w[b] * record::axis_cos(axis, b as u32),
    })
}

/// Uploaded CPU records and their totals (tests and tools; the guide builds its records and
/// totals on the GPU). [`UploadedGuide::guiding`] is the tracer's view of them.
pub struct UploadedGuide {
    pub records: wgpu::Buffer,
    pub totals: wgpu::Buffer,
    pub grid: voxel::VoxelGrid,
    pub curve: record::Curve,
}

impl UploadedGuide {
    pub fn guiding(&self, alpha: f32) -> Guiding<'_> {
        Guiding {
            records: &self.records,
            totals: &self.totals,
            grid: self.grid,
            alpha,
            curve: self.curve,
            learning: None,
        }
    }
}

impl Guiding<'_> {
    /// Uploads CPU records with their totals ([`record_totals_cpu`]) for `curve`.
    pub fn upload(
        ctx: &GpuContext,
        grid: &voxel::VoxelGrid,
        records: &[record::IrradianceRecord],
        curve: record::Curve,
    ) -> Result<UploadedGuide, TracerError> {
        Self::upload_totals_of(ctx, grid, records, curve, false)
    }

    /// [`Guiding::upload`] with the totals of the learning guide's cosine product where
    /// `cosine_product` (for kernels that pick as the `LEARN` pipeline does).
    pub fn upload_totals_of(
        ctx: &GpuContext,
        grid: &voxel::VoxelGrid,
        records: &[record::IrradianceRecord],
        curve: record::Curve,
        cosine_product: bool,
    ) -> Result<UploadedGuide, TracerError> {
        if records.len() != grid.count() {
            return Err(TracerError::Settings(format!(
                "{} records for a grid of {} voxels",
                records.len(),
                grid.count()
            )));
        }
        // No learned irradiance: the LEARN kernel trains on its paths' own L.
        let mut totals: Vec<f32> = records
            .iter()
            .flat_map(|r| {
                let mut t = record_totals_cpu(r, curve, cosine_product);
                t[TOTALS_IRRADIANCE..TOTALS_IRRADIANCE + 6].fill(TOTALS_NO_IRRADIANCE);
                t
            })
            .collect();
        totals.extend(records.iter().flat_map(|r| record_group_sums_cpu(r, curve, cosine_product)));
        Ok(UploadedGuide {
            records: gpu::storage_buffer(ctx, "irradiance records", records)?,
            totals: gpu::storage_buffer(ctx, "record totals", &totals)?,
            grid: *grid,
            curve,
        })
    }
}

impl RenderSettings {
    pub fn new(width: u32, height: u32, max_depth: u32) -> Self {
        RenderSettings {
            width,
            height,
            seed: 0,
            max_depth,
            rr_depth: 3,
            tile: 256,
            camera: None,
            pixels: PixelSampler::Stratified,
            next_event: true,
            paths_per_lane: None,
        }
    }
}

/// One frame's cost.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameStats {
    /// GPU time (timestamp queries), or wall time where the adapter has none.
    pub gpu_ms: f64,
    pub gpu_timestamps: bool,
    /// Wall time from encoding to the frame's completion.
    pub wall_ms: f64,
    /// Camera, extension and shadow rays traced.
    pub rays: u64,
    /// Samples that came out NaN or infinite (0 in a correct renderer).
    pub nonfinite: u32,
    /// An unbiased estimate of this frame's per-sample variance, the mean over pixels and
    /// channels: the linear MSE a one-sample image of this frame's estimator would have.
    /// `pathtrace.wgsl` sums `|l|^2 - l . m` over the pixels (`m` the pixel's mean over the
    /// earlier frames `l` is independent of: the other stream's under the stratified
    /// [`PixelSampler`], all of them under the independent one), so it needs no reference and
    /// no second image; `None` while there are no such frames (the accumulation's first).
    pub variance: Option<f64>,
    /// Whether any tile of the frame sampled the guide (see [`Renderer::set_frame_guided`]).
    pub guided: bool,
    /// Per tile of the frame (in [`Renderer::tile_pixels`] order): which kernel it ran, its
    /// share of the variance sums and its time.
    pub tiles: Vec<TileStats>,
}

/// One tile's part of a frame: a kernel choice that compares kernels on part of the image
/// needs them per tile.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TileStats {
    pub guided: bool,
    /// The tile's sum of `|l|^2 - l . m` over its pixels' channels, and how many pixels had
    /// earlier frames: [`FrameStats::variance`] is the frame's total of one over three times
    /// the total of the other.
    pub variance_sum: f64,
    pub variance_pixels: f64,
    /// The tile's dispatch time by timestamps, where the adapter has them.
    pub ms: Option<f64>,
}

impl TileStats {
    /// The tile's per-sample variance estimate (mean over pixels and channels).
    pub fn variance(&self) -> Option<f64> {
        (self.variance_pixels > 0.0).then(|| self.variance_sum / (3.0 * self.variance_pixels))
    }
}

/// The accumulated image: per pixel sums of radiance and of its squares, over `frames` frames,
/// and the sums of the odd frames alone (`odd_sum`, over `odd_frames`): with the stratified
/// pixel sampler ([`PixelSampler`]) the odd and the even frames are two independent estimates
/// of the image.
///
/// This is the GPU accumulation buffer as read back: f32 sums, as the kernel adds them, and an
/// f32 mean (the bits `render`, `reproduce` and the viewer write). A reference adds many of
/// them into f64 sums with its checkpoint format (`eval::ReferenceSums`).
#[derive(Clone, Debug)]
pub struct Accumulation {
    pub width: u32,
    pub height: u32,
    pub frames: u32,
    pub sum: Vec<[f32; 3]>,
    pub sum_sq: Vec<[f32; 3]>,
    pub odd_sum: Vec<[f32; 3]>,
    pub odd_frames: u32,
}

impl Accumulation {
    pub fn mean(&self) -> Vec<[f32; 3]> {
        let k = 1.0 / self.frames.max(1) as f32;
        self.sum.iter().map(|s| s.map(|x| x * k)).collect()
    }

    /// Per-pixel sample variance of each channel (unbiased, n - 1).
    pub fn variance(&self) -> Vec<[f32; 3]> {
        let n = self.frames as f64;
        self.sum
            .iter()
            .zip(&self.sum_sq)
            .map(|(s, q)| {
                std::array::from_fn(|c| {
                    if n < 2.0 {
                        return f32::INFINITY;
                    }
                    let m = s[c] as f64 / n;
                    ((q[c] as f64 - n * m * m) / (n - 1.0)).max(0.0) as f32
                })
            })
            .collect()
    }
}

/// One dispatch of a frame: its parameters and frame bind group, where it sits in the image,
/// and its slots of the per-workgroup variance sums.
struct Tile {
    params: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    corner: [u32; 2],
    size: [u32; 2],
    first_slot: u32,
    /// Workgroups of its dispatch, one variance slot each.
    groups: u32,
}

/// The path tracer on one scene: BVH, uploaded buffers, pipelines and accumulation.
pub struct Renderer<'a> {
    ctx: &'a GpuContext,
    pub settings: RenderSettings,
    pub bvh_build_ms: f64,
    kernels: Kernels,
    scene_bg: wgpu::BindGroup,
    guide_bg: wgpu::BindGroup,
    tiles: Vec<Tile>,
    accum: wgpu::Buffer,
    counters: wgpu::Buffer,
    /// Per workgroup of a frame, over all tiles: `frame_variance` of pathtrace.wgsl.
    variance: wgpu::Buffer,
    timer: GpuTimer,
    /// Per tile, whether it samples the bound guide; off, it runs the unguided kernel.
    tile_guided: Vec<bool>,
    base: FrameParams,
    /// Index of the next frame (seeds its random numbers).
    frame: u32,
    /// Frames in the accumulation, and how many of them had an odd index (its second stream).
    accumulated: u32,
    odd_accumulated: u32,
    lane_paths: u32,
    scene: GpuScene,
}

pub const SHADER: &str = "pathtrace";
/// Bytes of accumulation per pixel: three `vec4f` (pathtrace.wgsl's `accum`).
const ACCUM_BYTES: u64 = 48;

impl<'a> Renderer<'a> {
    /// The unguided path tracer.
    pub fn new(ctx: &'a GpuContext, scene: &Scene, settings: RenderSettings) -> Result<Self, TracerError> {
        Self::build(ctx, scene, settings, None)
    }

    /// The guided path tracer: directions from `guiding`'s records mixed with the BSDF.
    pub fn guided(
        ctx: &'a GpuContext,
        scene: &Scene,
        settings: RenderSettings,
        guiding: &Guiding,
    ) -> Result<Self, TracerError> {
        Self::build(ctx, scene, settings, Some(guiding))
    }

    fn build(
        ctx: &'a GpuContext,
        scene: &Scene,
        settings: RenderSettings,
        guiding: Option<&Guiding>,
    ) -> Result<Self, TracerError> {
        if settings.width == 0 || settings.height == 0 || settings.width > 16384 || settings.height > 16384 {
            return Err(TracerError::Settings(format!(
                "image size {}x{} must be 1..=16384 on each side",
                settings.width, settings.height
            )));
        }
        let t0 = Instant::now();
        let bvh = Bvh::build(&scene.triangles);
        let bvh_build_ms = t0.elapsed().as_secs_f64() * 1e3;
        let data = SceneData::new(scene, &bvh);
        let gscene = GpuScene::upload(ctx, &data)?;
        let kernels = Kernels::new(ctx)?;
        let scene_bg = gscene.bind_group_for(ctx, kernels.bind_group_layout(0), &[0, 1, 2, 3, 4]);

        let pixels = settings.width as u64 * settings.height as u64;
        let accum = gpu::storage_buffer_zeroed(ctx, "accumulation", pixels * ACCUM_BYTES)?;
        let counters = gpu::storage_buffer_zeroed(ctx, "counters", 16)?;

        let base = FrameParams {
            aspect: settings.width as f32 / settings.height as f32,
            seed: settings.seed,
            width: settings.width,
            height: settings.height,
            max_depth: settings.max_depth.max(1),
            emitter_count: if settings.next_event { gscene.emitter_count } else { 0 },
            rr_depth: settings.rr_depth,
            flags: settings.pixels.flags(),
            ..Default::default()
        };
        let base = with_camera(base, &settings.camera.unwrap_or(scene.camera));
        let (guide_bg, base) = guide_binding(ctx, &kernels, base, guiding)?;
        kernels.get(ctx, KernelMode::of_flags(base.flags))?;
        let tile = workgroup_tile(settings.tile);
        let lane_paths = paths_per_lane(ctx, &settings);
        let mut layout = Vec::new();
        let mut first_slot = 0;
        for ty in (0..settings.height).step_by(tile as usize) {
            for tx in (0..settings.width).step_by(tile as usize) {
                let size = [tile.min(settings.width - tx), tile.min(settings.height - ty)];
                let groups = tile_workgroups(size[0], size[1], lane_paths);
                layout.push(([tx, ty], size, first_slot, groups));
                first_slot += groups;
            }
        }
        // Per invocation (`lane_variance`); the bind groups keep it alive.
        let lane_variance = gpu::storage_buffer_zeroed(ctx, "lane variance", first_slot as u64 * 64 * 8)?;
        let variance = gpu::storage_buffer_zeroed(ctx, "frame variance", first_slot as u64 * 8)?;
        let mut tiles = Vec::new();
        for (corner, size, first_slot, groups) in layout {
            let params = gpu::uniform_buffer(ctx, "frame params", &base);
            let bind_group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("frame"),
                layout: kernels.bind_group_layout(1),
                entries: &[
                    wgpu::BindGroupEntry { binding: 0, resource: params.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 1, resource: accum.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 2, resource: counters.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 3, resource: lane_variance.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 4, resource: variance.as_entire_binding() },
                ],
            });
            tiles.push(Tile { params, bind_group, corner, size, first_slot, groups });
        }
        let timer = GpuTimer::new(ctx, tiles.len() as u32);
        ctx.check_errors()?;
        Ok(Renderer {
            ctx,
            settings,
            bvh_build_ms,
            kernels,
            scene_bg,
            guide_bg,
            tile_guided: vec![true; tiles.len()],
            tiles,
            accum,
            counters,
            variance,
            timer,
            base,
            frame: 0,
            accumulated: 0,
            odd_accumulated: 0,
            lane_paths,
            scene: gscene,
        })
    }

    /// The index of the next frame [`Renderer::render_frame`] renders (its random sequence).
    /// It equals the frames accumulated unless [`Renderer::restart_at`] moved it; the
    /// accumulated count is [`Accumulation::frames`].
    pub fn next_frame(&self) -> u32 {
        self.frame
    }

    /// Renders one sample per pixel and adds it to the accumulation; blocks until done.
    pub fn render_frame(&mut self) -> Result<FrameStats, GpuError> {
        let ctx = self.ctx;
        let t0 = Instant::now();
        for t in &self.tiles {
            let p = FrameParams {
                frame: self.frame,
                tile_x: t.corner[0],
                tile_y: t.corner[1],
                tile_w: t.size[0],
                tile_h: t.size[1],
                variance_base: t.first_slot,
                ..self.base
            };
            ctx.queue.write_buffer(&t.params, 0, bytemuck::bytes_of(&p));
        }
        ctx.queue.write_buffer(&self.counters, 0, &[0u8; 16]);
        let modes: Vec<KernelMode> = (0..self.tiles.len()).map(|i| self.tile_mode(i)).collect();
        for &mode in &modes {
            self.kernels.get(ctx, mode)?;
        }
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        for (i, t) in self.tiles.iter().enumerate() {
            let pipeline = self.kernels.get(ctx, modes[i])?;
            // `GpuTimer::compute_pass`, not the bare timestamp writes: on lavapipe those read
            // ~0.1 ms once any render pass (the guide's) has run on the device.
            self.timer.compute_pass(&mut enc, Some("path trace"), i as u32, |pass| {
                pass.set_pipeline(pipeline);
                pass.set_bind_group(0, &self.scene_bg, &[]);
                pass.set_bind_group(1, &t.bind_group, &[]);
                pass.set_bind_group(2, &self.guide_bg, &[]);
                pass.dispatch_workgroups(t.groups, 1, 1);
            });
        }
        self.encode_sum_variance(&mut enc);
        self.timer.resolve(&mut enc);
        ctx.queue.submit([enc.finish()]);
        let timings = self.timer.read(ctx)?;
        let counters: Vec<u32> = gpu::read_buffer(ctx, &self.counters, 0..12)?;
        let sums: Vec<[f32; 2]> = gpu::read_buffer(ctx, &self.variance, ..)?;
        let wall_ms = t0.elapsed().as_secs_f64() * 1e3;
        ctx.check_errors()?;
        let pixels = self.settings.width as u64 * self.settings.height as u64;
        if (counters[2] as u64) < pixels {
            return Err(GpuError::StoppedEarly(format!(
                "{} of {pixels} paths of frame {} finished, with {} paths per lane; lavapipe ends \
                 every loop of a SIMD group after 65,535 iterations of all its loops together: \
                 use fewer paths per lane (RenderSettings::paths_per_lane)",
                counters[2], self.frame, self.lane_paths
            )));
        }
        self.odd_accumulated += self.frame & 1;
        self.frame += 1;
        self.accumulated += 1;
        let stamps = timings.source == gpu::TimingSource::Timestamps;
        let gpu_ms = if stamps { timings.passes.iter().flatten().sum() } else { timings.total_ms };
        let tiles: Vec<TileStats> = self
            .tiles
            .iter()
            .enumerate()
            .map(|(i, t)| {
                let (v, n) = sum_variance(&sums[t.first_slot as usize..(t.first_slot + t.groups) as usize]);
                TileStats {
                    guided: modes[i] != KernelMode::Unguided,
                    variance_sum: v,
                    variance_pixels: n,
                    ms: if stamps { timings.passes.get(i).copied().flatten() } else { None },
                }
            })
            .collect();
        let (v, n) = sum_variance(&sums);
        Ok(FrameStats {
            gpu_ms,
            gpu_timestamps: stamps,
            wall_ms,
            rays: counters[0] as u64,
            nonfinite: counters[1],
            variance: (n > 0.0).then(|| v / (3.0 * n)),
            guided: tiles.iter().any(|t| t.guided),
            tiles,
        })
    }

    /// The per-workgroup variance sums from the per-invocation ones, after every tile. Untimed:
    /// it reads 512 bytes a workgroup (1 MiB at 1024², 8 paths per lane), against the frame's
    /// seconds on lavapipe.
    fn encode_sum_variance(&self, enc: &mut wgpu::CommandEncoder) {
        let slots = self.tiles.last().map_or(0, |t| t.first_slot + t.groups);
        let max = self.ctx.device.limits().max_compute_workgroups_per_dimension.max(1);
        let groups = slots.div_ceil(64);
        let (x, y) = (groups.min(max), groups.div_ceil(groups.min(max).max(1)));
        let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("sum lane variance"),
            timestamp_writes: None,
        });
        pass.set_pipeline(self.kernels.sum_variance());
        pass.set_bind_group(0, &self.scene_bg, &[]);
        pass.set_bind_group(1, &self.tiles[0].bind_group, &[]);
        pass.set_bind_group(2, &self.guide_bg, &[]);
        pass.dispatch_workgroups(x, y, 1);
    }

    /// The kernel tile `i` runs in the next frame: the bound guide's, unless
    /// [`Renderer::set_frame_guided`] or [`Renderer::set_tiles_guided`] turned it off.
    fn tile_mode(&self, i: usize) -> KernelMode {
        if self.tile_guided[i] { KernelMode::of_flags(self.base.flags) } else { KernelMode::Unguided }
    }

    /// The pixels of each tile, in dispatch order (the order of [`FrameStats::tiles`]).
    pub fn tile_pixels(&self) -> Vec<u32> {
        self.tiles.iter().map(|t| t.size[0] * t.size[1]).collect()
    }

    /// Per tile (in [`Renderer::tile_pixels`] order), whether it samples the bound guide in the
    /// coming frames; a choice per tile is as unbiased as one per frame (below).
    pub fn set_tiles_guided(&mut self, guided: &[bool]) {
        assert_eq!(guided.len(), self.tiles.len(), "one flag per tile");
        self.tile_guided.copy_from_slice(guided);
    }

    /// Whether the coming frames sample the bound guide. Off, they run the unguided kernel on
    /// the same accumulation, a frame-level choice between two unbiased estimators of the
    /// same image: the mean stays unbiased whenever the choice for a frame depends only on
    /// frames before it (`guide::KernelChoice` makes it from their measured variance and time).
    /// A renderer without a guide ignores it.
    pub fn set_frame_guided(&mut self, guided: bool) {
        self.tile_guided.fill(guided);
    }

    /// Reads the accumulation back.
    pub fn accumulation(&self) -> Result<Accumulation, GpuError> {
        let raw: Vec<[f32; 4]> = gpu::read_buffer(self.ctx, &self.accum, ..)?;
        let rgb = |v: [f32; 4]| [v[0], v[1], v[2]];
        let pixel = |i: usize| raw.chunks_exact(3).map(move |c| rgb(c[i]));
        Ok(Accumulation {
            width: self.settings.width,
            height: self.settings.height,
            frames: self.accumulated,
            sum: pixel(0).collect(),
            sum_sq: pixel(1).collect(),
            odd_sum: pixel(2).collect(),
            odd_frames: self.odd_accumulated,
        })
    }

    /// Switches guiding on (with these records) or off, keeping the uploaded scene; the
    /// accumulation is cleared since its samples came from another estimator.
    pub fn set_guiding(&mut self, guiding: Option<&Guiding>) -> Result<(), TracerError> {
        let (bg, base) = guide_binding(self.ctx, &self.kernels, self.base, guiding)?;
        self.kernels.get(self.ctx, KernelMode::of_flags(base.flags))?;
        self.guide_bg = bg;
        self.base = base;
        self.restart_at(0);
        Ok(())
    }

    /// Moves the camera, keeping the uploaded scene, the pipeline and the guide: an interactive
    /// viewer moves it many times a second, and rebuilding the BVH each time would be slow. The
    /// frame parameters are exactly those [`Renderer::new`] makes with this camera in
    /// `settings.camera`; the accumulation restarts at frame 0, since it saw another view.
    pub fn set_camera(&mut self, camera: Camera) {
        self.settings.camera = Some(camera);
        self.base = with_camera(self.base, &camera);
        self.restart_at(0);
    }

    /// Paths each invocation of the kernel traces in a frame ([`RenderSettings::paths_per_lane`]).
    pub fn paths_per_lane(&self) -> u32 {
        self.lane_paths
    }

    /// The GPU this renderer runs on.
    pub fn context(&self) -> &'a GpuContext {
        self.ctx
    }

    /// The uploaded scene, for passes that trace the same BVH (the guide builder).
    pub fn scene_buffers(&self) -> &GpuScene {
        &self.scene
    }

    /// Clears the accumulation and makes the next frame `frame`: a resumed run continues the
    /// random sequence of an uninterrupted one.
    pub fn restart_at(&mut self, frame: u32) {
        let mut enc = self.ctx.device.create_command_encoder(&Default::default());
        enc.clear_buffer(&self.accum, 0, None);
        self.ctx.queue.submit([enc.finish()]);
        self.frame = frame;
        self.accumulated = 0;
        self.odd_accumulated = 0;
    }
}

/// The camera fields of the frame parameters (one place, so that [`Renderer::set_camera`]
/// gives the bits that a new renderer with that camera gives).
fn with_camera(base: FrameParams, cam: &Camera) -> FrameParams {
    FrameParams {
        cam_pos: cam.position.into(),
        tan_half_fov: (cam.yfov * 0.5).tan(),
        cam_forward: cam.forward.into(),
        cam_right: cam.forward.cross(cam.up).normalize().into(),
        cam_up: cam.up.into(),
        ..base
    }
}

/// The direction of the camera ray through image point (px, py) in pixels (x right, y down,
/// (0.5, 0.5) the first pixel's centre): the CPU twin of `camera_ray` in pathtrace.wgsl, for
/// tools that need what a pixel sees (the viewer's overlays, the voxel-block measure).
pub fn camera_dir(cam: &Camera, (w, h): (u32, u32), px: f32, py: f32) -> glam::Vec3 {
    let t = (cam.yfov * 0.5).tan();
    let right = cam.forward.cross(cam.up).normalize();
    let nx = (2.0 * px / w as f32 - 1.0) * t * (w as f32 / h as f32);
    let ny = (1.0 - 2.0 * py / h as f32) * t;
    (cam.forward + nx * right + ny * cam.up).normalize()
}

/// [`RenderSettings::paths_per_lane`], or by adapter: on a CPU adapter (llvmpipe), where each
/// SIMD group of 8 lanes runs until its longest path is done, [`CPU_PATHS_PER_LANE`] (fewer
/// where that would leave under 8 workgroups of 64 per core); on a GPU 1, which needs every
/// lane it can fill; in any case at least as many as fit the tile in one dispatch.
fn paths_per_lane(ctx: &GpuContext, settings: &RenderSettings) -> u32 {
    let tile = workgroup_tile(settings.tile);
    let pixels = tile.min(settings.width) * tile.min(settings.height);
    // A dispatch is one row of workgroups, at most the device's limit of them.
    let max_groups = ctx.device.limits().max_compute_workgroups_per_dimension.max(1);
    let fewest = pixels.div_ceil(64 * max_groups).max(1);
    let k = match settings.paths_per_lane {
        Some(k) => k,
        None if !ctx.info.is_software() => 1,
        None => {
            let cores = std::thread::available_parallelism().map_or(2, |n| n.get()) as u32;
            (pixels / (64 * 8 * cores)).clamp(1, CPU_PATHS_PER_LANE)
        }
    };
    k.max(fewest)
}

/// Paths per invocation on a CPU adapter. More help little and risk lavapipe's loop limit
/// (65,535 iterations of all loops of a SIMD group; a traversal is tens of iterations, a path
/// hundreds): on the 24-triangle box at 256 x 256, 127 ms a frame with 1, 118 ms with 8; on
/// cornell-wall at 1024 x 1024, 3.24 s and 3.11 s; 512 paths per lane on door-ajar already hit
/// the limit (an error since: `GpuError::StoppedEarly`).
pub const CPU_PATHS_PER_LANE: u32 = 8;

/// The tile side actually dispatched: `tile` rounded up to a multiple of 8. The kernel
/// enumerates each tile's own pixels (`FrameParams::tile_w`, `tile_h`), so any side would do
/// now; the rounding keeps `RenderSettings::tile` meaning what it did.
/// The workgroups of a `w x h` tile's dispatch (64 invocations, `lane_paths` paths each).
fn tile_workgroups(w: u32, h: u32, lane_paths: u32) -> u32 {
    (w * h).div_ceil(lane_paths).div_ceil(64)
}

/// The per-workgroup sums of `frame_variance` added up in f64: (sum of `|l|^2 - l . m`,
/// pixels with earlier frames).
fn sum_variance(sums: &[[f32; 2]]) -> (f64, f64) {
    sums.iter().fold((0.0, 0.0), |(v, n), s| (v + s[0] as f64, n + s[1] as f64))
}

fn workgroup_tile(requested: u32) -> u32 {
    requested.max(1).next_multiple_of(8)
}

/// Group 2 and the guide fields of the frame parameters; an unguided renderer binds one empty
/// record and clears the guided flags, and a renderer that does not learn binds one voxel of
/// training sums that its kernel never touches. With guiding, each voxel's six axis-masked totals come
/// with the records ([`Guiding::totals`]), so a path vertex needs one load for them.
fn guide_binding(
    ctx: &GpuContext,
    kernels: &Kernels,
    mut base: FrameParams,
    guiding: Option<&Guiding>,
) -> Result<(wgpu::BindGroup, FrameParams), TracerError> {
    let dummy;
    let no_training;
    base.flags &= !(FLAG_GUIDED | FLAG_LEARN | FLAG_TRAIN_COSINE | FLAG_COSINE_PRODUCT);
    let (records, totals) = match guiding {
        Some(g) => {
            if !(0.0..=1.0).contains(&g.alpha) {
                return Err(TracerError::Settings(format!("alpha must be in [0, 1], got {}", g.alpha)));
            }
            base.flags |= FLAG_GUIDED;
            base.grid_min = g.grid.bounds.min.into();
            base.grid_inv_size = g.grid.voxel_size().recip().into();
            base.grid_dims = g.grid.dims;
            base.alpha = g.alpha;
            base.curve = g.curve.id();
            if g.records.size() < g.grid.count() as u64 * 64 || g.totals.size() < totals_bytes(g.grid.count())
            {
                return Err(TracerError::Settings(format!(
                    "records ({} B) or totals ({} B) too small for a grid of {} voxels",
                    g.records.size(),
                    g.totals.size(),
                    g.grid.count()
                )));
            }
            (g.records, g.totals)
        }
        None => {
            dummy = [
                gpu::storage_buffer_zeroed(ctx, "no records", 64)?,
                gpu::storage_buffer_zeroed(ctx, "no record totals", totals_bytes(1))?,
            ];
            (&dummy[0], &dummy[1])
        }
    };
    let training = match guiding.and_then(|g| g.learning.map(|l| (g, l))) {
        Some((g, l)) => {
            let need = g.grid.count() as u64 * crate::training::VOXEL_BYTES;
            if l.training.size() < need {
                return Err(TracerError::Settings(format!(
                    "training buffer ({} B) too small for a grid of {} voxels ({need} B)",
                    l.training.size(),
                    g.grid.count()
                )));
            }
            base.flags |= FLAG_LEARN
                | if l.cosine { FLAG_TRAIN_COSINE } else { 0 }
                | if l.cosine_product { FLAG_COSINE_PRODUCT } else { 0 };
            l.training
        }
        None => {
            no_training = gpu::storage_buffer_zeroed(ctx, "no training", crate::training::VOXEL_BYTES)?;
            &no_training
        }
    };
    let bg = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("guide"),
        layout: kernels.bind_group_layout(2),
        entries: &[
            wgpu::BindGroupEntry { binding: 0, resource: records.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 1, resource: totals.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 2, resource: training.as_entire_binding() },
        ],
    });
    Ok((bg, base))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A moved camera must give the image a renderer made with that camera gives: the same
    /// frame parameters, bit for bit, and a restarted accumulation.
    #[test]
    fn set_camera_gives_a_new_renderers_parameters() {
        let ctx = GpuContext::new().unwrap_or_else(|e| panic!("needs a GPU adapter (lavapipe in CI): {e}"));
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/cornell-wall.glb");
        let scene = scene::load(std::path::Path::new(path), &Default::default()).unwrap();
        let (eye, target) = (glam::Vec3::new(0.3, 1.2, 3.0), glam::Vec3::new(-0.2, 0.8, 0.0));
        let cam = Camera::look_at(eye, target, glam::Vec3::Y, 0.7);
        let settings = RenderSettings::new(16, 8, 4);
        let mut moved = Renderer::new(&ctx, &scene, settings).unwrap();
        moved.render_frame().unwrap();
        moved.set_camera(cam);
        let fresh = Renderer::new(&ctx, &scene, RenderSettings { camera: Some(cam), ..settings }).unwrap();
        assert_eq!(bytemuck::bytes_of(&moved.base), bytemuck::bytes_of(&fresh.base));
        assert_eq!((moved.next_frame(), moved.accumulation().unwrap().frames), (0, 0));
        assert_eq!(moved.settings, fresh.settings);
    }
}
