//! The path tracer's pipelines, one per guide mode, each specialized by the pipeline constants
//! `GUIDED` and `LEARN` of `pathtrace.wgsl`.
//!
//! Why not one pipeline and a flag: measured on lavapipe, the guide's code behind a runtime
//! flag cost an unguided frame 30 % on the 24-triangle box (157 ms against 120 ms at 256 x 256,
//! depth 66) and the learning code cost a VCT frame 5 %. Not because the untaken branches run (a
//! branch no lane takes costs nothing there: ARCHITECTURE.md § 3.8) but because the kernel that
//! holds them costs more (code size, live state). A constant lets the driver drop the code,
//! and costs GPUs nothing either.

use gpu::{GpuContext, GpuError};
use std::sync::OnceLock;

/// Which estimator a frame runs; from `FrameParams::flags` ([`crate::render::FLAG_GUIDED`],
/// [`crate::render::FLAG_LEARN`]), which say what the bound guide is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KernelMode {
    Unguided,
    Guided,
    Learning,
}

impl KernelMode {
    pub fn of_flags(flags: u32) -> Self {
        match (flags & crate::render::FLAG_GUIDED != 0, flags & crate::render::FLAG_LEARN != 0) {
            (false, _) => KernelMode::Unguided,
            (true, false) => KernelMode::Guided,
            (true, true) => KernelMode::Learning,
        }
    }

    /// The values of `pathtrace.wgsl`'s pipeline constants.
    pub fn constants(self) -> [(&'static str, f64); 2] {
        let (guided, learn) = match self {
            KernelMode::Unguided => (0.0, 0.0),
            KernelMode::Guided => (1.0, 0.0),
            KernelMode::Learning => (1.0, 1.0),
        };
        [("GUIDED", guided), ("LEARN", learn)]
    }

    fn index(self) -> usize {
        self as usize
    }
}

/// The module, one explicit layout for every mode (wgpu's derived layouts belong to one
/// pipeline each, and the renderer's bind groups must fit all of them), and the pipelines,
/// each built on first use.
pub struct Kernels {
    module: wgpu::ShaderModule,
    groups: [wgpu::BindGroupLayout; 3],
    layout: wgpu::PipelineLayout,
    pipelines: [OnceLock<wgpu::ComputePipeline>; 3],
    /// `sum_lane_variance`: the per-workgroup variance sums from the per-invocation ones.
    sum_variance: wgpu::ComputePipeline,
}

impl Kernels {
    pub fn new(ctx: &GpuContext) -> Result<Self, GpuError> {
        let module = gpu::shader::module(ctx, crate::render::SHADER)?;
        let groups = bind_group_layouts(ctx);
        let layout = ctx.device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("pathtrace"),
            bind_group_layouts: &[Some(&groups[0]), Some(&groups[1]), Some(&groups[2])],
            immediate_size: 0,
        });
        // Its constants are the unguided kernel's: the entry point reads none of them.
        let sum_variance =
            ctx.with_validation(|| create(ctx, &module, &layout, "sum_lane_variance", KernelMode::Unguided))?;
        let k = Kernels { module, groups, layout, pipelines: Default::default(), sum_variance };
        k.get(ctx, KernelMode::Unguided)?;
        Ok(k)
    }

    /// Group `i`'s layout (0 scene, 1 frame, 2 guide), shared by every mode's pipeline.
    pub fn bind_group_layout(&self, i: usize) -> &wgpu::BindGroupLayout {
        &self.groups[i]
    }

    /// The pass that sums each workgroup's 64 per-invocation variance sums (`frame_variance`).
    pub fn sum_variance(&self) -> &wgpu::ComputePipeline {
        &self.sum_variance
    }

    /// The pipeline of `mode`, compiled now if this is its first use.
    pub fn get(&self, ctx: &GpuContext, mode: KernelMode) -> Result<&wgpu::ComputePipeline, GpuError> {
        let cell = &self.pipelines[mode.index()];
        if let Some(p) = cell.get() {
            return Ok(p);
        }
        let p = ctx.with_validation(|| create(ctx, &self.module, &self.layout, "main", mode))?;
        Ok(cell.get_or_init(|| p))
    }
}

/// `pathtrace.wgsl`'s three groups: the scene (bvh.wgsl, scene.wgsl: five read-only buffers),
/// the frame (parameters, accumulation, counters, per-invocation and per-workgroup variance
/// sums) and the guide (records, totals, training sums). Pipeline creation checks them against
/// the shader's bindings.
fn bind_group_layouts(ctx: &GpuContext) -> [wgpu::BindGroupLayout; 3] {
    use wgpu::BufferBindingType::{Storage, Uniform};
    let entry = |binding, ty| wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer { ty, has_dynamic_offset: false, min_binding_size: None },
        count: None,
    };
    let (read, write) = (Storage { read_only: true }, Storage { read_only: false });
    let make = |label, entries: &[wgpu::BindGroupLayoutEntry]| {
        ctx.device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some(label), entries })
    };
    [
        make(
            "pathtrace scene",
            &[entry(0, read), entry(1, read), entry(2, read), entry(3, read), entry(4, read)],
        ),
        make(
            "pathtrace frame",
            &[entry(0, Uniform), entry(1, write), entry(2, write), entry(3, write), entry(4, write)],
        ),
        make("pathtrace guide", &[entry(0, read), entry(1, read), entry(2, write)]),
    ]
}

fn create(
    ctx: &GpuContext,
    module: &wgpu::ShaderModule,
    layout: &wgpu::PipelineLayout,
    entry: &str,
    mode: KernelMode,
) -> wgpu::ComputePipeline {
    let constants = mode.constants();
    ctx.device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(&format!("pathtrace::{entry} ({mode:?})")),
        layout: Some(layout),
        module,
        entry_point: Some(entry),
        compilation_options: wgpu::PipelineCompilationOptions { constants: &constants, ..Default::default() },
        cache: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every constant a mode sets is a bool `override` of the kernel (naga's reflection), and
    /// every override of the kernel is set by every mode: a renamed constant fails here, not as
    /// a pipeline that silently runs with the default.
    #[test]
    fn modes_set_exactly_the_kernels_overrides() {
        let (_, v) = gpu::shader::validate_shader(crate::render::SHADER).unwrap();
        let mut overrides: Vec<(String, bool)> = v
            .module
            .overrides
            .iter()
            .map(|(_, o)| {
                let is_bool = matches!(
                    v.module.types[o.ty].inner,
                    naga::TypeInner::Scalar(naga::Scalar { kind: naga::ScalarKind::Bool, .. })
                );
                (o.name.clone().unwrap_or_default(), is_bool)
            })
            .collect();
        overrides.sort();
        for mode in [KernelMode::Unguided, KernelMode::Guided, KernelMode::Learning] {
            let mut set: Vec<(String, bool)> =
                mode.constants().iter().map(|(n, _)| (n.to_string(), true)).collect();
            set.sort();
            assert_eq!(set, overrides, "{mode:?}");
        }
    }

    #[test]
    fn flags_pick_the_mode() {
        use crate::render::{FLAG_GUIDED, FLAG_LEARN, FLAG_NO_JITTER};
        assert_eq!(KernelMode::of_flags(FLAG_NO_JITTER), KernelMode::Unguided);
        assert_eq!(KernelMode::of_flags(FLAG_GUIDED), KernelMode::Guided);
        assert_eq!(KernelMode::of_flags(FLAG_GUIDED | FLAG_LEARN), KernelMode::Learning);
    }
}
