//! Regression: GPU times of compute passes stay plausible after a render pass
//! with timestamps has run on the same device. On lavapipe, once a render pass
//! has bound a framebuffer, llvmpipe bins timestamps into its rasterizer's
//! scene instead of taking them at once, and a compute dispatch neither flushes
//! that scene nor waits for it: the begin timestamp of a compute pass was taken
//! after its dispatch had finished (~0.1 ms read for a ~75 ms pass). See the
//! docs of `gpu::timer`.
//!
//! One test function on purpose: a render pass changes the driver's state for
//! the whole device, and the tests of a binary share one device and run in
//! parallel, so the order "compute, render pass, compute" is kept in one place.

use std::time::Instant;

use gpu::testing::ctx;
use gpu::wgpu;
use gpu::{GpuContext, GpuTimer, GpuTimings, TimingSource};

/// A compute shader that spins `iterations` times per invocation and writes
/// the result, so the work cannot be optimised away.
const SPIN_WGSL: &str = r#"
struct Params { iterations: u32, _pad0: u32, _pad1: u32, _pad2: u32 }
@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read_write> out: array<u32>;

@compute @workgroup_size(64)
fn spin(@builtin(global_invocation_id) id: vec3<u32>) {
    var x = id.x * 747796405u + 2891336453u;
    for (var i = 0u; i < params.iterations; i = i + 1u) {
        x = x ^ (x >> 13u);
        x = x * 1664525u + 1013904223u;
    }
    out[id.x] = x;
}
"#;

const INVOCATIONS: u32 = 64 * 64;

/// How a pass gets its timestamps.
#[derive(Clone, Copy, Debug)]
enum Api {
    /// `GpuTimer::compute_pass` / `render_pass`.
    Pass,
    /// The bare `*_pass_timestamp_writes` on the descriptor.
    Descriptor,
}

struct Spin {
    pipeline: wgpu::ComputePipeline,
    bind_group: wgpu::BindGroup,
    params: wgpu::Buffer,
}

impl Spin {
    fn new(c: &GpuContext) -> Self {
        let module = c.device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("spin"),
            source: wgpu::ShaderSource::Wgsl(SPIN_WGSL.into()),
        });
        let pipeline = c.device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("spin"),
            layout: None,
            module: &module,
            entry_point: Some("spin"),
            compilation_options: Default::default(),
            cache: None,
        });
        let params = gpu::uniform_buffer(c, "spin params", &[1u32, 0, 0, 0]);
        let out = gpu::storage_buffer_zeroed(c, "spin out", INVOCATIONS as u64 * 4).unwrap();
        let bind_group = c.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("spin"),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: params.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: out.as_entire_binding() },
            ],
        });
        Spin { pipeline, bind_group, params }
    }

    /// Runs `passes` timed compute passes of `iterations` each in one
    /// submission, like the renderer's tiles; returns the timings and the wall
    /// time from encoding to the end of `read`.
    fn run(
        &self,
        c: &GpuContext,
        timer: &GpuTimer,
        how: Api,
        iterations: u32,
        passes: u32,
    ) -> (GpuTimings, f64) {
        c.queue.write_buffer(&self.params, 0, bytemuck_bytes(&[iterations, 0, 0, 0]));
        c.wait().unwrap();
        let t0 = Instant::now();
        let mut enc = c.device.create_command_encoder(&Default::default());
        let fill = |pass: &mut wgpu::ComputePass<'_>| {
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &self.bind_group, &[]);
            pass.dispatch_workgroups(INVOCATIONS / 64, 1, 1);
        };
        for i in 0..passes {
            match how {
                Api::Pass => timer.compute_pass(&mut enc, Some("spin"), i, fill),
                Api::Descriptor => fill(&mut enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some("spin"),
                    timestamp_writes: timer.compute_pass_timestamp_writes(i),
                })),
            }
        }
        timer.resolve(&mut enc);
        c.queue.submit([enc.finish()]);
        let t = timer.read(c).unwrap();
        (t, t0.elapsed().as_secs_f64() * 1e3)
    }
}

fn bytemuck_bytes(v: &[u32; 4]) -> &[u8] {
    gpu::bytemuck::cast_slice(v)
}

/// Render passes drawing `instances` full-screen triangles each, timed with
/// timestamps as the guide's voxelization and RSM passes do.
struct Raster {
    view: wgpu::TextureView,
    pipeline: wgpu::RenderPipeline,
}

impl Raster {
    fn new(c: &GpuContext) -> Self {
        let target = c.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("render target"),
            size: wgpu::Extent3d { width: 256, height: 256, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba8Unorm,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            view_formats: &[],
        });
        let module = c.device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("triangle"),
            source: wgpu::ShaderSource::Wgsl(
                r#"
@vertex fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let p = vec2<f32>(f32(i & 1u) * 4.0 - 1.0, f32(i >> 1u) * 4.0 - 1.0);
    return vec4<f32>(p, 0.0, 1.0);
}
@fragment fn fs(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    var x = p.x * 0.01 + p.y;
    for (var i = 0; i < 64; i = i + 1) { x = fract(sin(x) * 43758.5453); }
    return vec4<f32>(x, 0.5, 0.25, 0.01);
}
"#
                .into(),
            ),
        });
        let pipeline = c.device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("triangle"),
            layout: None,
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            primitive: Default::default(),
            depth_stencil: None,
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format: wgpu::TextureFormat::Rgba8Unorm,
                    blend: Some(wgpu::BlendState::ALPHA_BLENDING),
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        });
        Raster { view: target.create_view(&Default::default()), pipeline }
    }

    fn run(&self, c: &GpuContext, timer: &GpuTimer, how: Api, instances: u32) -> (GpuTimings, f64) {
        c.wait().unwrap();
        let t0 = Instant::now();
        let mut enc = c.device.create_command_encoder(&Default::default());
        let attachments = [Some(wgpu::RenderPassColorAttachment {
            view: &self.view,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations {
                load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                store: wgpu::StoreOp::Store,
            },
        })];
        let mut desc = wgpu::RenderPassDescriptor {
            label: Some("timed render pass"),
            color_attachments: &attachments,
            ..Default::default()
        };
        let fill = |pass: &mut wgpu::RenderPass<'_>| {
            pass.set_pipeline(&self.pipeline);
            pass.draw(0..3, 0..instances);
        };
        match how {
            Api::Pass => timer.render_pass(&mut enc, &desc, 0, fill),
            Api::Descriptor => {
                desc.timestamp_writes = timer.render_pass_timestamp_writes(0);
                fill(&mut enc.begin_render_pass(&desc))
            }
        }
        timer.resolve(&mut enc);
        c.queue.submit([enc.finish()]);
        let t = timer.read(c).unwrap();
        c.check_errors().unwrap();
        (t, t0.elapsed().as_secs_f64() * 1e3)
    }
}

/// The sanity relation (not a performance threshold): a deliberately long
/// dispatch's GPU time is a good part of the wall time around it, and not more
/// than it.
fn check_plausible(what: &str, t: &GpuTimings, wall_ms: f64) {
    eprintln!("{what}: wall {wall_ms:.2} ms, {t:?}");
    match t.source {
        TimingSource::Timestamps => {
            let sum: f64 = t.passes.iter().flatten().sum();
            assert!(
                sum >= 0.1 * wall_ms,
                "{what}: GPU time {sum:.3} ms of passes is implausibly small against \
                 {wall_ms:.2} ms wall time: {t:?}"
            );
            assert!(
                t.total_ms <= wall_ms * 1.05 + 1.0,
                "{what}: GPU span {:.3} ms exceeds the {wall_ms:.2} ms wall time: {t:?}",
                t.total_ms
            );
        }
        TimingSource::WallClock => {
            assert!(
                t.total_ms > 0.0 && t.total_ms <= wall_ms * 1.05 + 1.0,
                "{what}: wall-clock timing {:.3} ms against {wall_ms:.2} ms: {t:?}",
                t.total_ms
            );
        }
    }
}

/// Doubles `work` until `run(work)` takes `target_ms` of wall time.
fn calibrate(target_ms: f64, mut run: impl FnMut(u32) -> f64) -> u32 {
    let mut work = 1u32;
    loop {
        let wall = run(work);
        if wall >= target_ms || work >= 1 << 24 {
            return work;
        }
        let scale = (target_ms / wall.max(0.05)).clamp(2.0, 64.0);
        work = ((work as f64 * scale) as u64).min(1 << 24) as u32;
    }
}

#[test]
fn compute_pass_times_stay_plausible_after_a_timed_render_pass() {
    let c = ctx();
    eprintln!("adapter: {}", c.info);
    let spin = Spin::new(c);
    let raster = Raster::new(c);
    // Deliberately long passes (tens of ms), so submission overhead is small
    // against them.
    let target_ms = if c.info.is_software() { 60.0 } else { 20.0 };
    let timer = GpuTimer::new(c, 4);
    let iterations = calibrate(target_ms, |n| spin.run(c, &timer, Api::Pass, n, 1).1);
    eprintln!("spin iterations: {iterations}");

    // `GpuTimer::compute_pass` / `render_pass` keep real timestamps wherever
    // the device has them; the bare descriptor writes may fall back to the wall
    // clock (they do on llvmpipe), but must be plausible too.
    let check = |what: &str, how: Api, timer: &GpuTimer, (t, wall): (GpuTimings, f64)| {
        let what = format!("{what}, {how:?}");
        check_plausible(&what, &t, wall);
        if matches!(how, Api::Pass) {
            assert_eq!(t.source, timer.source(), "{what}: {t:?}");
        }
    };
    for how in [Api::Pass, Api::Descriptor] {
        let r = spin.run(c, &timer, how, iterations, 1);
        check("before any render pass", how, &timer, r);
    }

    // The kind of render pass that broke later compute timings on lavapipe:
    // timed through its descriptor, as the guide's voxelization and RSM passes
    // are, with a timer of its own.
    let (t, wall) = raster.run(c, &GpuTimer::new(c, 1), Api::Descriptor, 1);
    eprintln!("render pass: wall {wall:.2} ms, {t:?}");

    // A fresh timer, as the renderer has its own, and the one used before.
    for (name, timer) in [("new timer", GpuTimer::new(c, 4)), ("old timer", timer)] {
        for how in [Api::Pass, Api::Descriptor] {
            let r = spin.run(c, &timer, how, iterations, 1);
            check(&format!("after a render pass, one pass, {name}"), how, &timer, r);
            let r = spin.run(c, &timer, how, iterations / 2, 3);
            check(&format!("after a render pass, three passes, {name}"), how, &timer, r);
        }
    }

    // Long render passes themselves, one after another on the same target.
    let timer = GpuTimer::new(c, 1);
    let instances = calibrate(target_ms, |n| raster.run(c, &timer, Api::Pass, n).1);
    eprintln!("render instances: {instances}");
    for how in [Api::Pass, Api::Descriptor, Api::Pass, Api::Descriptor] {
        let r = raster.run(c, &timer, how, instances);
        check("long render pass", how, &timer, r);
    }
    c.check_errors().unwrap();
}
