//! One 256 x 256 frame (1 path per pixel) of each shipped scene, unguided, guided by the VCT
//! records and by the learning guide (its frame includes the learner's update): `cargo bench
//! -p guide --bench frame`. Criterion measures wall time per frame (submission to readback of
//! the counters); the GPU timestamp time of the last frame is printed beside it.

mod common;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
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
        let builder = guide::Builder::new(&ctx, guide::EmitterPolicy::Auto).expect("guide pipelines");
        let _built = builder.attach(&ctx, &scene, &mut r, 0.5).expect("guide");
        g.bench_function(BenchmarkId::new("guided", name), |b| b.iter(|| r.render_frame().expect("frame")));
        let f = r.render_frame().expect("frame");
        eprintln!("{name} guided: last frame {:.1} ms GPU", f.gpu_ms);
        drop(_built);

        let settings = guide::LearnSettings::default();
        let (built, learner) = builder.attach_learning(&ctx, &scene, &mut r, settings).expect("guide");
        let timing = built.guide.settings.pass_timing;
        g.bench_function(BenchmarkId::new("learn", name), |b| {
            b.iter(|| {
                r.render_frame().expect("frame");
                learner.update(&ctx, timing).expect("learn")
            })
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).measurement_time(Duration::from_secs(4)).warm_up_time(Duration::from_secs(1));
    targets = frame
}
criterion_main!(benches);
