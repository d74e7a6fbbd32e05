//! From a scene to a guided renderer: the emitter policy, the pipelines compiled once per
//! run ([`Builder`]), and [`Builder::attach`], the one function that builds a guide for a
//! renderer and hands it what it binds (the records and their totals), with the guide's cost.

use gpu::{GpuContext, GpuError, PassTime};

use crate::build::{Guide, GuideBuilder, GuideSettings, SceneBuffers, build_guide_voxelized};
use crate::record_totals::record_totals;
use crate::voxelize::{GpuVoxelizer, VoxelizeSettings};

/// What can stop a guide build for a renderer.
#[derive(Debug, thiserror::Error)]
pub enum GuideError {
    #[error(transparent)]
    Gpu(#[from] GpuError),
    #[error(transparent)]
    Tracer(#[from] tracer::TracerError),
    #[error(transparent)]
    Grid(#[from] voxel::GridError),
    /// The learning guide cannot run as asked (e.g. its buffers exceed the adapter's limits).
    #[error("{0}")]
    Learn(String),
}

impl GuideError {
    /// The wrapped error (for callers that sort errors by type).
    pub fn inner(&self) -> &(dyn std::error::Error + 'static) {
        match self {
            GuideError::Gpu(e) => e,
            GuideError::Tracer(e) => e,
            GuideError::Grid(e) => e,
            GuideError::Learn(_) => self,
        }
    }
}

/// A built guide, the records' totals and its GPU cost (all passes, voxelization included).
pub struct Built {
    pub guide: Guide,
    /// The records' axis-masked totals ([`record_totals`]), bound by the tracer beside the
    /// records.
    pub totals: wgpu::Buffer,
    /// The record-totals pass's time; [`Builder::attach`] counts it in the guide's cost.
    pub totals_time: PassTime,
    pub ms: f64,
}

/// Whether the emitters' own radiance goes into the records (see
/// `GuideSettings::emitter_radiance`).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum EmitterPolicy {
    /// On exactly when the scene has a dielectric: without one, next-event estimation reaches
    /// every emitter a vertex can see, and guiding towards emitters only competes with it.
    Auto,
    On,
    Off,
}

impl EmitterPolicy {
    pub fn resolve(self, scene: &scene::Scene) -> bool {
        match self {
            EmitterPolicy::On => true,
            EmitterPolicy::Off => false,
            EmitterPolicy::Auto => scene.has_dielectric(),
        }
    }
}

/// Pipelines compiled once (per emitter setting), reused for every build of a run.
pub struct Builder {
    with_emitters: std::cell::OnceCell<GuideBuilder>,
    without_emitters: std::cell::OnceCell<GuideBuilder>,
    voxelizer: GpuVoxelizer,
    pub policy: EmitterPolicy,
    /// Cones traced per record bin (`GuideSettings::cones_per_bin`); set before the first build.
    pub cones_per_bin: u32,
}

impl Builder {
    pub fn new(ctx: &GpuContext, policy: EmitterPolicy) -> Result<Builder, GuideError> {
        Ok(Builder {
            with_emitters: Default::default(),
            without_emitters: Default::default(),
            voxelizer: GpuVoxelizer::new(ctx, VoxelizeSettings::default())?,
            policy,
            cones_per_bin: GuideSettings::default().cones_per_bin,
        })
    }

    /// Voxelizes `scene` on `dims`, builds the records from the renderer's own buffers and
    /// their totals. The cost counts the build's passes, not the totals pass
    /// ([`Built::totals_time`]).
    pub fn build(
        &self,
        ctx: &GpuContext,
        scene: &scene::Scene,
        renderer: &tracer::Renderer,
        dims: [u32; 3],
    ) -> Result<Built, GuideError> {
        let grid = voxel::VoxelGrid::padded(scene.bounds, dims)?;
        let buffers = SceneBuffers::of(renderer.scene_buffers());
        let emitters = self.policy.resolve(scene);
        let cell = if emitters { &self.with_emitters } else { &self.without_emitters };
        if cell.get().is_none() {
            let settings = GuideSettings {
                emitter_radiance: emitters,
                cones_per_bin: self.cones_per_bin,
                ..GuideSettings::default()
            };
            let _ = cell.set(GuideBuilder::new(ctx, settings)?);
        }
        let builder = cell.get().expect("just set");
        let guide = build_guide_voxelized(ctx, builder, &self.voxelizer, scene, buffers, &grid)?;
        let (totals, totals_time) =
            record_totals(ctx, &guide.records, &guide.grid, guide.settings.curve, false)?;
        Ok(Built { ms: guide.total_ms, guide, totals, totals_time })
    }

    /// Builds the guide on the scene's own voxel dims and hands it to `renderer`: the one path
    /// from a scene to a guided renderer. The record-totals pass is counted in the returned
    /// cost, beside the build's passes.
    pub fn attach(
        &self,
        ctx: &GpuContext,
        scene: &scene::Scene,
        renderer: &mut tracer::Renderer,
        alpha: f32,
    ) -> Result<Built, GuideError> {
        let mut b = self.build(ctx, scene, renderer, scene.settings.voxel_dims)?;
        renderer.set_guiding(Some(&guiding(&b, alpha)))?;
        b.guide.count_pass(b.totals_time, false);
        b.ms = b.guide.total_ms;
        Ok(b)
    }
}

impl Builder {
    /// Builds the VCT guide as [`Builder::attach`] does, makes it the prior of a
    /// [`Learner`](crate::learn::Learner) and hands the renderer the learning guide. The
    /// learner's first update (each voxel's starting alpha) counts in the returned cost.
    pub fn attach_learning(
        &self,
        ctx: &GpuContext,
        scene: &scene::Scene,
        renderer: &mut tracer::Renderer,
        settings: crate::learn::LearnSettings,
    ) -> Result<(Built, crate::learn::Learner), GuideError> {
        let mut b = self.build(ctx, scene, renderer, scene.settings.voxel_dims)?;
        b.guide.count_pass(b.totals_time, false);
        let learner = crate::learn::Learner::new(ctx, &b, settings)?;
        let first = learner.update(ctx, b.guide.settings.pass_timing)?;
        let counted: f64 = first.timings.iter().filter_map(|t| t.ms).sum();
        for t in first.timings {
            b.guide.count_pass(t, false);
        }
        // A pass whose own time fell back is still in the submission's total.
        b.guide.total_ms += first.total_ms - counted;
        renderer.set_guiding(Some(&learner.guiding(&b)))?;
        b.ms = b.guide.total_ms;
        Ok((b, learner))
    }
}

impl Built {
    /// Which clock timed each pass, without the times (they differ per scene): for a report's
    /// methods line, e.g. `wall clock (voxelize, rsm, cone, totals)`.
    pub fn clocks(&self) -> String {
        let mut by_clock: Vec<(&str, Vec<&str>)> = Vec::new();
        for p in &self.guide.timings {
            let clock = if p.ms.is_some() { p.source.label() } else { "the submission's wall clock" };
            match by_clock.iter_mut().find(|(c, _)| *c == clock) {
                Some((_, names)) => names.push(p.name),
                None => by_clock.push((clock, vec![p.name])),
            }
        }
        by_clock.iter().map(|(c, n)| format!("{c} ({})", n.join(", "))).collect::<Vec<_>>().join("; ")
    }

    /// Each pass's time and the clock that measured it, for logs and reports:
    /// `voxelize 12.3 ms (wall clock), ...`.
    pub fn passes(&self) -> String {
        let pass = |p: &PassTime| match p.ms {
            Some(ms) => format!("{} {ms:.1} ms ({})", p.name, p.source.label()),
            None => format!("{} in the total ({} fell back)", p.name, p.source.label()),
        };
        self.guide.timings.iter().map(pass).collect::<Vec<_>>().join(", ")
    }
}

/// The tracer's view of a built guide.
pub fn guiding(b: &Built, alpha: f32) -> tracer::Guiding<'_> {
    tracer::Guiding {
        records: &b.guide.records,
        totals: &b.totals,
        grid: b.guide.grid,
        alpha,
        curve: b.guide.settings.curve,
        learning: None,
    }
}
