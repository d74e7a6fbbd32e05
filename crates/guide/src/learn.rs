//! The learning guide (ARCHITECTURE.md § 3.10), `--guide learn`: the VCT records are its
//! prior; the path tracer adds every frame's training samples into fixed-point sums
//! (`shaders/training.wgsl`, [`tracer::training`]); after each frame [`Learner::update`] runs
//! the learn pass (`shaders/learn.wgsl`: fold, blend with the prior by sample counts,
//! requantize into the 4-bit records, pick each voxel's alpha) and the record-totals pass. The
//! guide frame k samples from depends only on frames before k, so every frame is an unbiased
//! estimate: the tracer divides by the exact density of the guide it binds.

use bytemuck::{Pod, Zeroable};
use gpu::{GpuContext, GpuError};
use tracer::training;

use crate::builder::{Built, GuideError};
use crate::record_totals::TotalsPass;
use crate::schedule::{Pass, Span, Timed};

pub const SHADER: &str = "learn";

/// f32 per voxel of the learner's running state: the bins' 128 sums of L / p and 128 sums of
/// 1 / p, the sample count, the candidates' second moments, the written mark, padding.
pub const STATE_STRIDE: u32 = 264;
pub const STATE_WEIGHTS: u32 = 128;
pub const STATE_COUNT: u32 = 256;
pub const STATE_MOMENTS: u32 = 257;
/// 1 once the learn pass has written the voxel's record. The pass skips a voxel that has
/// and got no sample in the frame (its record cannot change); the twin recomputes it, and the
/// bit-for-bit test shows that gives the same record.
pub const STATE_WRITTEN: u32 = 262;
/// The fixed point's exponents stay within +-MAX_EXPONENT, where ldexp of an f32 sum is finite.
pub const MAX_EXPONENT: i32 = 100;

/// WGSL `LearnParams` of shaders/learn.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct LearnParams {
    pub voxel_count: u32,
    pub curve: u32,
    pub alpha: f32,
    pub prior_samples: f32,
    pub min_alpha_samples: f32,
    pub bootstrap_min_samples: f32,
    pub pad1: u32,
    pub pad2: u32,
}

/// The learning guide's choices (ARCHITECTURE.md § 3.10 says why each default).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LearnSettings {
    /// The mixture weight until a voxel has `min_alpha_samples` samples (the VCT guide's).
    pub alpha: f32,
    /// What the VCT prior counts for in the blend, in samples: one per bin by default, so the
    /// prior shapes a record until the voxel has seen about as many paths as it has bins.
    pub prior_samples: f32,
    /// Samples a voxel needs before its own alpha replaces `alpha`: one per bin as well.
    pub min_alpha_samples: f32,
    /// Samples a voxel needs before its learned irradiance becomes the training target of the
    /// vertices before it on a path (the bootstrapped target, `pathtrace.wgsl`'s
    /// `bootstrap_training_target`): two per bin. Infinite: every vertex trains on its path's
    /// own L.
    pub bootstrap_min_samples: f32,
    /// Train on incident radiance times the cosine at the vertex (the diffuse integrand's
    /// shape) instead of incident radiance alone.
    pub cosine: bool,
    /// Sample each bin by its weight times the cosine of its centre with the vertex's axis
    /// normal (the cosine product, `tracer::render::FLAG_COSINE_PRODUCT`): a density closer to
    /// the diffuse integrand, radiance x cosine, from records that learn radiance.
    pub cosine_product: bool,
}

impl Default for LearnSettings {
    fn default() -> Self {
        let per_bin = record::bins::BIN_COUNT as f32;
        LearnSettings {
            alpha: 0.5,
            prior_samples: per_bin,
            min_alpha_samples: per_bin,
            bootstrap_min_samples: 2.0 * per_bin,
            cosine: false,
            cosine_product: true,
        }
    }
}

/// The learner of one guided renderer: its training sums, its running state, the VCT prior
/// and the two passes it runs after every frame. It writes the records and totals of the
/// [`Built`] guide it was made from, which the renderer binds.
pub struct Learner {
    pub settings: LearnSettings,
    training: wgpu::Buffer,
    state: wgpu::Buffer,
    prior: wgpu::Buffer,
    learn: LearnPass,
    totals: TotalsPass,
    voxel_count: u32,
}

/// The learn pass over one learner's buffers.
struct LearnPass {
    pipeline: wgpu::ComputePipeline,
    bind_group: wgpu::BindGroup,
    _params: wgpu::Buffer,
    voxel_count: u32,
}

impl Pass for LearnPass {
    fn name(&self) -> &'static str {
        "learn"
    }

    fn encode(&self, encoder: &mut wgpu::CommandEncoder, span: Span<'_>) {
        let mut pass = span.begin_compute(encoder, "learn");
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &self.bind_group, &[]);
        let (x, y) = crate::grid2d(self.voxel_count.div_ceil(64) as u64);
        pass.dispatch_workgroups(x, y, 1);
    }
}

impl Learner {
    /// A learner whose prior is `built`'s records as they are now. Call [`Learner::update`]
    /// once before the first frame: it writes each voxel's starting alpha.
    pub fn new(ctx: &GpuContext, built: &Built, settings: LearnSettings) -> Result<Learner, GuideError> {
        let count = built.guide.grid.count();
        let bytes = Learner::bytes_for(count as u64);
        check_budget(count as u64, ctx.device.limits().max_storage_buffer_binding_size)?;
        log::debug!("learner: {count} voxels, {bytes} bytes beside the records");
        let init: Vec<u32> = (0..count).flat_map(|_| training::initial_voxel()).collect();
        let training = gpu::storage_buffer(ctx, "training sums", &init)?;
        let state = gpu::storage_buffer_zeroed(ctx, "learner state", count as u64 * STATE_STRIDE as u64 * 4)?;
        let records = &built.guide.records;
        let prior = gpu::storage_buffer_zeroed(ctx, "learner prior", records.size())?;
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        enc.copy_buffer_to_buffer(records, 0, &prior, 0, records.size());
        ctx.queue.submit([enc.finish()]);
        let curve = built.guide.settings.curve;
        let params = LearnParams {
            voxel_count: count as u32,
            curve: curve.id(),
            alpha: settings.alpha,
            prior_samples: settings.prior_samples,
            min_alpha_samples: settings.min_alpha_samples,
            bootstrap_min_samples: settings.bootstrap_min_samples,
            ..Default::default()
        };
        let learn = LearnPass::new(ctx, &params, [&training, &state, &prior, records, &built.totals])?;
        let totals =
            TotalsPass::new(ctx, records, &built.totals, count as u32, curve, settings.cosine_product)?;
        ctx.check_errors()?;
        Ok(Learner { settings, training, state, prior, learn, totals, voxel_count: count as u32 })
    }

    /// GPU memory the learner holds beside the 64-byte records, for `voxels` voxels: training
    /// sums, running state and the prior's copy.
    pub fn bytes_for(voxels: u64) -> u64 {
        voxels * (training::VOXEL_BYTES + STATE_STRIDE as u64 * 4 + 64)
    }

    pub fn bytes(&self) -> u64 {
        Learner::bytes_for(self.voxel_count as u64)
    }

    /// The tracer's view of `built` while this learner trains it.
    pub fn guiding<'a>(&'a self, built: &'a Built) -> tracer::Guiding<'a> {
        tracer::Guiding {
            learning: Some(tracer::Learning {
                training: &self.training,
                cosine: self.settings.cosine,
                cosine_product: self.settings.cosine_product,
            }),
            ..crate::builder::guiding(built, self.settings.alpha)
        }
    }

    /// Folds the last frame's samples into the records and their totals: the learn pass, then
    /// the totals pass, each timed (wall clock on lavapipe, timestamps on a GPU; `total_ms`
    /// counts both even where a pass's own time fell back).
    pub fn update(&self, ctx: &GpuContext, timing: crate::PassTiming) -> Result<Timed, GpuError> {
        crate::schedule::run(ctx, &[&self.learn, &self.totals], timing)
    }

    /// The training sums (tests).
    pub fn read_training(&self, ctx: &GpuContext) -> Result<Vec<u32>, GpuError> {
        gpu::read_buffer(ctx, &self.training, ..)
    }

    /// The running state (tests).
    pub fn read_state(&self, ctx: &GpuContext) -> Result<Vec<f32>, GpuError> {
        gpu::read_buffer(ctx, &self.state, ..)
    }

    /// The prior records (tests).
    pub fn read_prior(&self, ctx: &GpuContext) -> Result<Vec<record::IrradianceRecord>, GpuError> {
        gpu::read_buffer(ctx, &self.prior, ..)
    }

    /// Replaces the training sums (tests that run the learn pass on chosen sums).
    pub fn write_training(&self, ctx: &GpuContext, words: &[u32]) {
        ctx.queue.write_buffer(&self.training, 0, bytemuck::cast_slice(words));
    }
}

impl LearnPass {
    fn new(
        ctx: &GpuContext,
        params: &LearnParams,
        buffers: [&wgpu::Buffer; 5],
    ) -> Result<LearnPass, GpuError> {
        let params_buf = gpu::uniform_buffer(ctx, "learn params", params);
        let pipeline = gpu::shader::compute_pipeline(ctx, SHADER, "main")?;
        let mut entries = vec![wgpu::BindGroupEntry { binding: 0, resource: params_buf.as_entire_binding() }];
        for (i, b) in buffers.iter().enumerate() {
            entries.push(wgpu::BindGroupEntry { binding: i as u32 + 1, resource: b.as_entire_binding() });
        }
        let bind_group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("learn"),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &entries,
        });
        Ok(LearnPass { pipeline, bind_group, _params: params_buf, voxel_count: params.voxel_count })
    }
}

/// Whether `voxels` voxels of training sums fit one storage binding of `limit` bytes: an error
/// that names the sizes otherwise.
pub fn check_budget(voxels: u64, limit: u64) -> Result<(), GuideError> {
    let need = voxels * training::VOXEL_BYTES;
    if need > limit {
        return Err(GuideError::Learn(format!(
            "a grid of {voxels} voxels needs {:.1} MiB of training sums; this adapter binds at most {:.1} MiB \
             (use fewer voxels)",
            need as f64 / 1048576.0,
            limit as f64 / 1048576.0
        )));
    }
    Ok(())
}

/// What the learn pass leaves for one voxel ([`learn_cpu`]): its record, its alpha and its
/// learned irradiance per axis (`tracer::render::TOTALS_NO_IRRADIANCE` before
/// `bootstrap_min_samples`).
#[derive(Clone, Debug, PartialEq)]
pub struct LearnedVoxel {
    pub record: record::IrradianceRecord,
    pub alpha: f32,
    pub irradiance: [f32; 6],
}

/// The CPU twin of `shaders/learn.wgsl` for one voxel, in its order of f32 operations: folds
/// `training` (one voxel's [`training::STRIDE`] words, cleared and given the next exponents)
/// into `state` (its [`STATE_STRIDE`] f32) and returns the record and alpha it writes.
pub fn learn_cpu(
    training: &mut [u32],
    state: &mut [f32],
    prior: &record::IrradianceRecord,
    p: &LearnParams,
) -> LearnedVoxel {
    let (t, s) = (training, state);
    let curve = record::Curve::from_id(p.curve).unwrap_or(record::Curve::DEFAULT);
    let e_bins = t[training::EXPONENTS as usize] as i32;
    let e_moments = t[training::EXPONENTS as usize + 1] as i32;
    let e_weights = t[training::EXPONENTS as usize + 2] as i32;
    let mut take = |i: u32, e: i32| {
        let i = i as usize;
        let x = training::value(t[i], t[i + 1], e);
        t[i] = 0;
        t[i + 1] = 0;
        x
    };
    let frame_n = take(training::COUNT, 0);
    let (mut frame_total, mut frame_weight, mut total) = (0.0f32, 0.0f32, 0.0f32);
    for b in 0..record::bins::BIN_COUNT as usize {
        let x = take(training::BINS + 2 * b as u32, e_bins);
        frame_total += x;
        s[b] += x;
        let y = take(training::WEIGHTS + 2 * b as u32, e_weights);
        frame_weight += y;
        s[STATE_WEIGHTS as usize + b] += y;
        total += mean_radiance(s[b], s[STATE_WEIGHTS as usize + b]);
    }
    let n = s[STATE_COUNT as usize] + frame_n;
    s[STATE_COUNT as usize] = n;
    let (mut frame_moment, mut best, mut best_moment) = (0.0f32, 0u32, 0.0f32);
    for k in 0..training::ALPHAS {
        let x = take(training::MOMENTS + 2 * k, e_moments);
        frame_moment = frame_moment.max(x);
        let m = &mut s[(STATE_MOMENTS + k) as usize];
        *m += x;
        if k == 0 || *m < best_moment {
            (best, best_moment) = (k, *m);
        }
    }
    if frame_n > 0.0 {
        t[training::EXPONENTS as usize] = next_exponent(frame_total / frame_n, e_bins) as u32;
        t[training::EXPONENTS as usize + 1] = next_exponent(frame_moment / frame_n, e_moments) as u32;
        t[training::EXPONENTS as usize + 2] = next_exponent(frame_weight / frame_n, e_weights) as u32;
    }
    let w = record::quantize::weights(prior, curve);
    let prior_sum: f32 = w.iter().sum();
    let n0 = if prior_sum > 0.0 { p.prior_samples } else { 0.0 };
    let nl = if total > 0.0 { n } else { 0.0 };
    let weights = &s[STATE_WEIGHTS as usize..][..w.len()];
    let r: Vec<f32> = (0..w.len()).map(|b| mean_radiance(s[b], weights[b])).collect();
    let x: Vec<f32> = (0..w.len()).map(|b| blend(w[b], prior_sum, n0, r[b], total, nl)).collect();
    let irradiance = std::array::from_fn(|a| match irradiance(&r, weights, a as u32) {
        Some(e) if n >= p.bootstrap_min_samples => e,
        _ => tracer::render::TOTALS_NO_IRRADIANCE,
    });
    let max_x = x.iter().fold(0.0f32, |m, &v| m.max(v));
    let mut rec = record::IrradianceRecord::default();
    for (b, &xb) in x.iter().enumerate() {
        rec.set(b as u32, record::quantize::quantize(xb, max_x, curve));
    }
    let alpha = if n >= p.min_alpha_samples { training::alpha(best) } else { p.alpha };
    s[STATE_WRITTEN as usize] = 1.0;
    LearnedVoxel { record: rec, alpha, irradiance }
}

/// The learn pass's irradiance of axis `axis`'s hemisphere: pi times the mean of the bins'
/// mean radiances `r`, weighted by the cosine of each bin's centre with the axis normal, over
/// the bins with a sample (`weights` > 0), summed in bin order as WGSL sums; `None` where no
/// bin of the hemisphere has one.
pub fn irradiance(r: &[f32], weights: &[f32], axis: u32) -> Option<f32> {
    let (mut lit, mut seen) = (0.0f32, 0.0f32);
    for (b, (&rb, &w)) in r.iter().zip(weights).enumerate() {
        if w > 0.0 {
            let c = record::axis_cos(axis, b as u32);
            lit += rb * c;
            seen += c;
        }
    }
    (seen > 0.0).then(|| std::f32::consts::PI * lit / seen)
}

/// WGSL `learn_exponent`: the exponent that puts `mean` at 2^TARGET_BITS, within
/// +-[`MAX_EXPONENT`].
// Negated comparisons on purpose: NaN takes the rejecting branch, as in WGSL.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
pub fn next_exponent(mean: f32, current: i32) -> i32 {
    if !(mean > 0.0) || !(mean < 3.4e38) {
        return current;
    }
    // frexp's exponent: mean = m 2^e with m in [0.5, 1).
    let e = if mean.is_normal() {
        ((mean.to_bits() >> 23) & 0xff) as i32 - 126
    } else {
        mean.log2().floor() as i32 + 1
    };
    (training::TARGET_BITS - e).clamp(-MAX_EXPONENT, MAX_EXPONENT)
}

/// WGSL `mean_radiance`: a bin's sum of L / p over its sum of 1 / p, 0 where no sample fell.
fn mean_radiance(s: f32, w: f32) -> f32 {
    if w > 0.0 { s / w } else { 0.0 }
}

/// WGSL `blend`: the prior's and the learned distribution (each normalised over the sphere)
/// mixed by their sample counts.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
fn blend(prior_w: f32, prior_sum: f32, n0: f32, s: f32, total: f32, n: f32) -> f32 {
    let mut x = 0.0;
    if n0 > 0.0 {
        x += n0 * (prior_w / prior_sum);
    }
    if n > 0.0 {
        x += n * (s / total);
    }
    if !(n0 + n > 0.0) {
        return 0.0;
    }
    x / (n0 + n)
}
