//! `cargo xtask info`: what a scene holds, and what the CPU voxelizer makes of it.

use crate::cli::SceneArgs;
use anyhow::Result;
use std::process::ExitCode;
use voxel::VoxelGrid;

pub fn run(args: &SceneArgs, dims: Option<[u32; 3]>) -> Result<ExitCode> {
    let s = args.load()?;
    let dims = dims.unwrap_or(s.settings.voxel_dims);
    let grid = VoxelGrid::padded(s.bounds, dims)?;
    let t0 = std::time::Instant::now();
    let vt = voxel::voxelize_scene(&grid, &s);
    let ms = t0.elapsed().as_secs_f64() * 1e3;
    let (lo, hi) = (s.bounds.min, s.bounds.max);
    let size = grid.voxel_size();
    println!("scene       {}", args.scene.display());
    println!("triangles   {}", s.triangles.len());
    println!("materials   {}", s.materials.iter().map(|m| m.name.as_str()).collect::<Vec<_>>().join(", "));
    println!("emitters    {} triangles, power {:.3} W", s.emitters.len(), s.total_power());
    println!(
        "bounds      [{:.3}, {:.3}, {:.3}] .. [{:.3}, {:.3}, {:.3}]",
        lo.x, lo.y, lo.z, hi.x, hi.y, hi.z
    );
    println!(
        "voxel dims  {} x {} x {} ({} voxels of {:.3} x {:.3} x {:.3})",
        dims[0],
        dims[1],
        dims[2],
        grid.count(),
        size.x,
        size.y,
        size.z
    );
    println!("max depth   {}", s.settings.max_depth);
    println!("ref spp     {}", s.settings.reference_spp);
    println!(
        "tags (CPU)  O {}  L {}  empty {}  ({ms:.1} ms)",
        vt.count_with(voxel::OCCUPIED),
        vt.count_with(voxel::EMITTER),
        grid.count() - vt.count_with(voxel::OCCUPIED)
    );
    Ok(ExitCode::SUCCESS)
}
