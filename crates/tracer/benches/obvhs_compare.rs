//! obvhs 0.4 (PLOC + reinsertion + SAH leaf collapse, parallel) against the hand-written
//! binned SAH builder on the same inputs: build time and SAH cost, rated with the same metric
//! (`tracer::bvh::sah_cost`, traversal 1, intersection 1, leaves of at most 4).
//! `cargo bench -p tracer --features obvhs-compare --bench obvhs_compare`.

mod common;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use glam::Vec3A;
use obvhs::{BvhBuildParams, bvh2::builder::build_bvh2_from_tris, triangle::Triangle as OTri};
use std::hint::black_box;
use std::time::Duration;
use tracer::bvh::{Bvh, sah_cost};

fn presets() -> [(&'static str, BvhBuildParams); 4] {
    // Same leaf limit and leaf cost model as ours.
    let fit = |mut p: BvhBuildParams| {
        p.max_prims_per_leaf = 4;
        p.collapse_traversal_cost = 1.0;
        p
    };
    [
        ("obvhs-fastest", fit(BvhBuildParams::fastest_build())),
        ("obvhs-very-fast", fit(BvhBuildParams::very_fast_build())),
        ("obvhs-fast", fit(BvhBuildParams::fast_build())),
        ("obvhs-medium", fit(BvhBuildParams::medium_build())),
    ]
}

fn obvhs_tris(tris: &[scene::Triangle]) -> Vec<OTri> {
    tris.iter()
        .map(|t| OTri { v0: Vec3A::from(t.p[0]), v1: Vec3A::from(t.p[1]), v2: Vec3A::from(t.p[2]) })
        .collect()
}

fn build_obvhs(tris: &[scene::Triangle], p: BvhBuildParams) -> obvhs::bvh2::Bvh2 {
    // The conversion is part of the cost a caller pays, as our build includes its reordering.
    build_bvh2_from_tris(&obvhs_tris(tris), p, &mut Duration::default())
}

/// `(min, max, prim_count)` of the nodes reachable from the root (collapsing leaves unused
/// nodes in the array), root first, and the largest leaf depth.
fn obvhs_reachable(bvh: &obvhs::bvh2::Bvh2) -> (Vec<(glam::Vec3, glam::Vec3, u32)>, u32) {
    let mut out = Vec::new();
    let mut max = 0;
    let mut stack = vec![(0usize, 0u32)];
    while let Some((i, d)) = stack.pop() {
        let n = &bvh.nodes[i];
        out.push((n.aabb.min.into(), n.aabb.max.into(), n.prim_count));
        if n.is_leaf() {
            max = max.max(d);
        } else {
            stack.push((n.first_index as usize + 1, d + 1));
            stack.push((n.first_index as usize, d + 1));
        }
    }
    (out, max)
}

fn compare(c: &mut Criterion) {
    let mut g = c.benchmark_group("obvhs_compare");
    for name in common::SCENES {
        let (label, tris) = common::bench_mesh(name);
        let ours = Bvh::build(&tris).stats();
        eprintln!("{label} binned-sah-32: SAH {:.3}, depth {}, nodes {}", ours.sah, ours.depth, ours.nodes);
        g.bench_with_input(BenchmarkId::new("binned-sah-32", &label), &tris, |b, t| {
            b.iter(|| Bvh::build(black_box(t)))
        });
        for (pname, p) in presets() {
            let bvh = build_obvhs(&tris, p);
            let (nodes, depth) = obvhs_reachable(&bvh);
            let sah = sah_cost(nodes.iter().copied(), 1.0, 1.0);
            let max_leaf = nodes.iter().map(|n| n.2).max().unwrap_or(0);
            eprintln!(
                "{label} {pname}: SAH {sah:.3}, depth {depth}, reachable nodes {} (of {}), max leaf {max_leaf}",
                nodes.len(),
                bvh.nodes.len()
            );
            g.bench_with_input(BenchmarkId::new(pname, &label), &tris, |b, t| {
                b.iter(|| build_obvhs(black_box(t), p))
            });
        }
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).measurement_time(Duration::from_secs(3)).warm_up_time(Duration::from_secs(1));
    targets = compare
}
criterion_main!(benches);
