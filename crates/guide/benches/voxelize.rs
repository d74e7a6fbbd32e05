//! GPU time of the voxelization pass on the shipped scenes (timestamp
//! queries; wall clock where the adapter has none), at the scenes' own dims
//! and at 32^3 and 64^3, for several supersampling factors, with the f32 and
//! (where the device has it) the f64 triangle/box test. Prints min and median
//! over repeated runs; nothing is asserted (ARCHITECTURE.md § 7: timings live here).
//!
//! `cargo bench -p guide --bench voxelize [-- REPEATS]`

use std::path::PathBuf;

use gpu::GpuContext;
use guide::{GpuVoxelizer, Precision, VoxelizeSettings};
use voxel::VoxelGrid;

fn main() {
    let repeats: usize = std::env::args().skip(1).find_map(|a| a.parse().ok()).unwrap_or(10);
    let ctx = match GpuContext::new() {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    };
    println!("adapter: {}", ctx.info);
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    for file in ["scenes/cornell-wall.glb", "scenes/underwater.glb"] {
        let scene = scene::load(&root.join(file), &Default::default()).expect("scene");
        let grid = VoxelGrid::for_scene(&scene).expect("grid");
        for dims in [scene.settings.voxel_dims, [32, 32, 32], [64, 64, 64]] {
            let g = VoxelGrid::new(grid.bounds, dims).expect("grid");
            let mut variants: Vec<(u32, Precision)> = [1, 2, 4, 8].map(|s| (s, Precision::F32)).to_vec();
            if ctx.has(gpu::wgpu::Features::SHADER_F64) {
                variants.extend([1, 2, 4, 8].map(|s| (s, Precision::F64)));
            }
            for (supersample, precision) in variants {
                let settings = VoxelizeSettings { supersample, precision };
                let vox = GpuVoxelizer::new(&ctx, settings).expect("pipeline");
                let mut ms: Vec<f64> = (0..repeats + 1)
                    .map(|_| {
                        let (_, stats) = vox.run_scene(&ctx, &g, &scene).expect("voxelize");
                        stats.pass_ms().unwrap_or(stats.timings.total_ms)
                    })
                    .skip(1)
                    .collect();
                ms.sort_by(f64::total_cmp);
                println!(
                    "{file:24} {} triangles, dims {dims:?}, supersample {supersample}, \
                     {precision:?}: min {:.2} ms, median {:.2} ms",
                    scene.triangles.len(),
                    ms[0],
                    ms[ms.len() / 2],
                );
            }
        }
    }
}
