//! `cargo xtask compare A.exr B.exr [--scene S]`: how far one render is from another (a
//! reference, or the same render made by another revision): whether the pixels are the same
//! bits, the report's metrics of A against B, and with the scene A's voxel-block measures and
//! the share of A's squared error in the pixels that see an emitter.

use anyhow::{Context, Result};
use std::path::Path;
use std::process::ExitCode;

pub fn run(a: &Path, b: &Path, scene: Option<&Path>) -> Result<ExitCode> {
    let read = |p: &Path| eval::image::read_exr(p).with_context(|| format!("reading {}", p.display()));
    let (x, _) = read(a)?;
    let (r, _) = read(b)?;
    if (x.width, x.height) != (r.width, r.height) {
        anyhow::bail!(
            "{} is {}x{}, {} is {}x{}",
            a.display(),
            x.width,
            x.height,
            b.display(),
            r.width,
            r.height
        );
    }
    let same = x.data.iter().flatten().map(|v| v.to_bits()).eq(r.data.iter().flatten().map(|v| v.to_bits()));
    let m = eval::metrics::compare_images_with(&x, &r, true)?;
    println!(
        "{}: {} ({}x{}); MSE {:.6e}, relMSE {:.6e}, sRGB MSE {:.6e}, FLIP {}",
        a.display(),
        if same { "identical bits" } else { "differs" },
        x.width,
        x.height,
        m.mse,
        m.relmse,
        m.mse_srgb,
        m.flip.map_or("-".into(), |f| format!("{f:.5}"))
    );
    if let Some(path) = scene {
        let scene = scene::load(path, &Default::default())?;
        let grid = voxel::VoxelGrid::padded(scene.bounds, scene.settings.voxel_dims)?;
        // One BVH for both: the voxel of each pixel's hit and whether it sees an emitter.
        let bvh = tracer::Bvh::build(&scene.triangles);
        let hits = crate::blocks::pixel_hits(&scene, &bvh, &grid, x.width, x.height);
        let show = |c: Option<f64>| c.map_or("-".into(), |c| format!("{c:.3}"));
        println!(
            "voxel blocks of {} in {}'s grid (near 1 without blocks; an unguided render's are the scene's baseline): block contrast {}, face contrast {}",
            a.display(),
            path.display(),
            show(crate::blocks::block_contrast(&x, &r, &hits)),
            show(crate::blocks::face_contrast(&x, &r, &hits))
        );
        let split = crate::emitter_pixels::split_error(
            &x,
            &r,
            &crate::emitter_pixels::emitter_pixels(&scene, &bvh, x.width, x.height),
        );
        let mse = |m: Option<f64>| m.map_or("-".into(), |m| format!("{m:.6e}"));
        println!(
            "pixels that see an emitter (centre or a corner): {} of {}, holding {:.1} % of the squared error (MSE there {}, elsewhere {})",
            split.masked,
            split.pixels,
            100.0 * split.share,
            mse(split.mse_masked),
            mse(split.mse_other)
        );
    }
    Ok(ExitCode::SUCCESS)
}
