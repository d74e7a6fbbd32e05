//! One 256 x 256 frame (1 path per pixel) of each shipped scene, unguided and guided: `cargo bench -p
//! tracer --bench frame`. Criterion measures wall time per frame (submission to readback of
//! the counters); the GPU timestamp time of the last frame is printed beside it.

mod common;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use gpu::guide::build::{GuideBuilder, GuideSettings, SceneBuffers, build_guide_voxelized};
use gpu::guide::{GpuVoxelizer, VoxelizeSettings};
use std::time::Duration;
use tracer::{RenderSettings, Renderer};

fn frame(c: &mut Criterion) {
    let ctx = gpu::GpuContext::new().unwrap_or_else(|e| panic!("{e}"));
    eprintln!("adapter: {}", ctx.info);
    let mut g = c.benchmark_group("frame_256");
    g.throughput(Throughput::Elements(256 * 256));
    for name in common::SCENES {
        let scene = common::load(name);
        let settings = RenderSettings::new(256, 256, scene.settings.max_depth);
        let mut r = Renderer::new(&ctx, &scene, settings).unwrap_or_else(|e| panic!("{e}"));
        g.bench_function(BenchmarkId::new("unguided", name), |b| b.iter(|| r.render_frame().expect("frame")));
        let f = r.render_frame().expect("frame");
        eprintln!(
            "{name} unguided: last frame {:.1} ms GPU, {:.2} rays/path",
            f.gpu_ms,
            f.rays as f64 / 65536.0
        );

        // Guided, with the records the guide passes build (emitters in the records only with
        // a dielectric, as `--guide-emitters auto`).
        let emitters = scene.materials.iter().any(|m| m.kind == scene::MaterialKind::Dielectric);
        let settings = GuideSettings { emitter_radiance: emitters, ..GuideSettings::default() };
        let builder = GuideBuilder::new(&ctx, settings).expect("guide pipelines");
        let voxelizer = GpuVoxelizer::new(&ctx, VoxelizeSettings::default()).expect("voxelizer");
        let grid = voxel::VoxelGrid::padded(scene.bounds, scene.settings.voxel_dims).expect("grid");
        let s = r.scene_buffers();
        let buffers = SceneBuffers::new(&s.nodes, &s.triangles, &s.normals, &s.materials);
        let guide = build_guide_voxelized(&ctx, &builder, &voxelizer, &scene, buffers, &grid).expect("guide");
        let guiding =
            tracer::Guiding { records: &guide.records, grid, alpha: 0.5, curve: guide.settings.curve };
        r.set_guiding(Some(&guiding)).expect("guiding");
        g.bench_function(BenchmarkId::new("guided", name), |b| b.iter(|| r.render_frame().expect("frame")));
        let f = r.render_frame().expect("frame");
        eprintln!("{name} guided: last frame {:.1} ms GPU", f.gpu_ms);
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).measurement_time(Duration::from_secs(4)).warm_up_time(Duration::from_secs(1));
    targets = frame
}
criterion_main!(benches);
