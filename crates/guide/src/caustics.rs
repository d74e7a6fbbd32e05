//! Caustics (ARCHITECTURE.md § 3.5): `shaders/caustics.wgsl` (imports `inject.wgsl`, whose
//! bindings and fixed point it shares, [`crate::inject`]). Runs only in scenes with a
//! dielectric: a texel on a dielectric refracts (Fresnel transmittance; total internal
//! reflection reflects) through at most [`GuideSettings::max_caustic_bounces`] interfaces to
//! the next diffuse surface, traced with the tracer's BVH, which is tagged CAUSTIC and gets the
//! transmitted flux times its albedo. CAUSTIC voxels are not tagged LIT (unless an RSM texel
//! also landed there directly).
//!
//! [`GuideSettings::max_caustic_bounces`]: crate::build::GuideSettings::max_caustic_bounces

use gpu::{GpuContext, GpuError, shader};

use crate::inject::{InjectGroup, InjectInputs, atlas_workgroups};

pub const SHADER: &str = "caustics";
pub const ENTRY: &str = "caustics";

/// Default limit on dielectric interfaces along a caustic path.
pub const DEFAULT_MAX_CAUSTIC_BOUNCES: u32 = 4;

/// The caustics pipeline (group 0 the scene, group 1 the injection layout).
pub struct CausticsPipeline {
    pub pipeline: wgpu::ComputePipeline,
}

impl CausticsPipeline {
    pub fn new(
        ctx: &GpuContext,
        scene_layout: &wgpu::BindGroupLayout,
        inject_layout: &wgpu::BindGroupLayout,
    ) -> Result<Self, GpuError> {
        let module = shader::module(ctx, SHADER)?;
        ctx.with_validation(|| {
            let [pipeline] = shader::compute_pipelines(
                ctx,
                "caustics",
                &[scene_layout, inject_layout],
                [(&module, ENTRY)],
            );
            CausticsPipeline { pipeline }
        })
    }
}

/// The caustics pass of one build, timed as `"caustics"` (an empty pass without RSM views or
/// dielectrics).
pub struct CausticsPass<'a> {
    pipeline: &'a CausticsPipeline,
    scene: &'a wgpu::BindGroup,
    group: InjectGroup,
    texels: Option<(u32, u32)>,
}

impl<'a> CausticsPass<'a> {
    pub fn new(
        ctx: &GpuContext,
        pipeline: &'a CausticsPipeline,
        inject_layout: &wgpu::BindGroupLayout,
        scene: &'a wgpu::BindGroup,
        inputs: &InjectInputs<'_>,
        has_dielectric: bool,
    ) -> Result<Self, GpuError> {
        Ok(CausticsPass {
            pipeline,
            scene,
            group: InjectGroup::new(ctx, inject_layout, inputs)?,
            texels: (!inputs.views.is_empty() && has_dielectric).then(|| atlas_workgroups(inputs.atlas)),
        })
    }
}

impl crate::schedule::Pass for CausticsPass<'_> {
    fn name(&self) -> &'static str {
        "caustics"
    }

    fn encode(&self, encoder: &mut wgpu::CommandEncoder, span: crate::schedule::Span<'_>) {
        let mut pass = span.begin_compute(encoder, self.name());
        if let Some((x, y)) = self.texels {
            pass.set_bind_group(0, self.scene, &[]);
            pass.set_bind_group(1, &self.group.group, &[]);
            pass.set_pipeline(&self.pipeline.pipeline);
            pass.dispatch_workgroups(x, y, 1);
        }
    }
}
