//! The Rust twin of the guided sampler on the CPU: preparing a record for a normal, drawing a
//! direction, and evaluating the pdf. `cargo bench -p record --bench sample`.

use criterion::{Criterion, criterion_group, criterion_main};
use glam::{Vec2, Vec3};
use record::{Curve, Guide, IrradianceRecord};
use std::hint::black_box;
use std::time::Duration;

fn peaked() -> IrradianceRecord {
    let light = Vec3::new(0.3, 1.0, -0.2).normalize();
    let bins: [f32; 128] =
        std::array::from_fn(|b| record::bin_center(b as u32).dot(light).max(0.0).powi(8) + 1e-3);
    record::quantize_bins(&bins, Curve::DEFAULT)
}

fn sampler(c: &mut Criterion) {
    let rec = peaked();
    let n = Vec3::new(0.1, 0.9, 0.2).normalize();
    let guide = Guide::new(&rec, n, Curve::DEFAULT);
    let us: Vec<Vec3> = (0..1024)
        .map(|i| {
            let f = |a: f32| ((0.5 + a * i as f32) % 1.0).abs();
            Vec3::new(f(0.618_034), f(0.754_878), f(0.569_840))
        })
        .collect();
    c.bench_function("record_prepare", |b| {
        b.iter(|| Guide::new(black_box(&rec), black_box(n), Curve::DEFAULT))
    });
    c.bench_function("record_sample_1024", |b| b.iter(|| us.iter().filter_map(|u| guide.sample(*u)).count()));
    let dirs: Vec<Vec3> =
        us.iter().map(|u| record::sample_in_bin((u.x * 127.0) as u32, Vec2::new(u.y, u.z))).collect();
    c.bench_function("record_pdf_1024", |b| b.iter(|| dirs.iter().map(|d| guide.pdf(*d)).sum::<f32>()));
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(Duration::from_secs(2)).warm_up_time(Duration::from_millis(500));
    targets = sampler
}
criterion_main!(benches);
