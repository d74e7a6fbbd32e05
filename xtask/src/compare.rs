//! `cargo xtask compare A.exr B.exr`: how far one render is from another (a reference, or the
//! same render made by another revision): whether the pixels are the same bits, and the
//! report's metrics of A against B.

use anyhow::{Context, Result};
use std::path::Path;
use std::process::ExitCode;

pub fn run(a: &Path, b: &Path) -> Result<ExitCode> {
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
    Ok(ExitCode::SUCCESS)
}
