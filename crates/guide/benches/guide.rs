//! The whole guide build and each of its passes on the shipped scenes, min and median over
//! repeated builds (GPU timestamps on GPUs, wall clock per pass on software adapters; see
//! `PassTiming`). Nothing is asserted: timings live here (ARCHITECTURE.md § 7).
//!
//! `cargo bench -p guide --bench guide [-- REPEATS]`

use gpu::GpuContext;
use guide::build::{GuideBuilder, GuideSettings, SceneBuffers, build_guide_voxelized};
use guide::{GpuVoxelizer, VoxelizeSettings};
use std::collections::BTreeMap;
use std::path::PathBuf;
use tracer::bvh::Bvh;
use tracer::gpu_scene::{GpuScene, SceneData};
use voxel::VoxelGrid;

fn stats(mut v: Vec<f64>) -> (f64, f64) {
    v.sort_by(f64::total_cmp);
    (v[0], v[v.len() / 2])
}

fn main() {
    let repeats: usize = std::env::args().skip(1).find_map(|a| a.parse().ok()).unwrap_or(5);
    let ctx = GpuContext::new().unwrap_or_else(|e| {
        eprintln!("error: {e}");
        std::process::exit(1)
    });
    println!("adapter: {}", ctx.info);
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let voxelizer = GpuVoxelizer::new(&ctx, VoxelizeSettings::default()).expect("voxelizer");
    for file in ["scenes/cornell-wall.glb", "scenes/underwater.glb", "scenes/door-ajar.glb"] {
        let scene = scene::load(&root.join(file), &Default::default()).expect("scene");
        let grid = VoxelGrid::for_scene(&scene).expect("grid");
        let data = SceneData::new(&scene, &Bvh::build(&scene.triangles));
        let gs = GpuScene::upload(&ctx, &data).expect("upload");
        let buffers = SceneBuffers::of(&gs);
        let builder = GuideBuilder::new(&ctx, GuideSettings::default()).expect("pipelines");
        let mut passes: BTreeMap<&str, Vec<f64>> = BTreeMap::new();
        let mut total = Vec::new();
        for i in 0..=repeats {
            let g = build_guide_voxelized(&ctx, &builder, &voxelizer, &scene, buffers, &grid).expect("guide");
            if i == 0 {
                continue; // warm-up
            }
            total.push(g.total_ms);
            for p in &g.timings {
                passes.entry(p.name).or_default().extend(p.ms);
            }
        }
        let (lo, med) = stats(total);
        println!("{file} {:?}: guide build min {lo:.2} ms, median {med:.2} ms", grid.dims);
        for (name, v) in passes {
            let (lo, med) = stats(v);
            println!("    {name:<10} min {lo:8.2} ms  median {med:8.2} ms");
        }
    }
}
