//! BVH build time (and, for information, CPU traversal speed) on the project's two scenes or
//! their generated stand-ins. `cargo bench -p tracer --bench bvh`.

mod common;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;
use std::time::Duration;
use tracer::bvh::{BuildOptions, Bvh};

fn build(c: &mut Criterion) {
    let mut g = c.benchmark_group("bvh_build");
    for name in common::SCENES {
        let (label, tris) = common::bench_mesh(name);
        g.throughput(Throughput::Elements(tris.len() as u64));
        let opts = |bins, parallel| BuildOptions { bins, parallel, ..Default::default() };
        let variants = [
            ("bins32 (default)", BuildOptions::default()),
            ("bins16", opts(16, true)),
            ("bins8", opts(8, true)),
            ("bins32-seq", opts(32, false)),
        ];
        for (vname, opts) in variants {
            let s = Bvh::build_with(&tris, &opts).stats();
            eprintln!(
                "{label} {vname}: {} triangles, {} nodes, {} leaves, depth {}, max leaf {}, SAH {:.2}",
                s.triangles, s.nodes, s.leaves, s.depth, s.max_leaf_size, s.sah
            );
            g.bench_with_input(BenchmarkId::new(vname, &label), &tris, |b, tris| {
                b.iter(|| Bvh::build_with(black_box(tris), &opts))
            });
        }
    }
    g.finish();
}

fn traverse(c: &mut Criterion) {
    let mut g = c.benchmark_group("bvh_intersect");
    for name in common::SCENES {
        let (label, tris) = common::bench_mesh(name);
        let bvh = Bvh::build(&tris);
        let rays = common::rays(&tris, 10_000);
        g.throughput(Throughput::Elements(rays.len() as u64));
        g.bench_with_input(BenchmarkId::new("closest_10k_rays", &label), &rays, |b, rays| {
            b.iter(|| rays.iter().filter(|(o, d)| bvh.intersect(*o, *d, f32::INFINITY).is_some()).count())
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).measurement_time(Duration::from_secs(3)).warm_up_time(Duration::from_secs(1));
    targets = build, traverse
}
criterion_main!(benches);
