//! `cargo xtask render`: the path tracer, unguided or guided, on any scene in the README's encoding.

use crate::cli::RenderArgs;
use anyhow::{Context, Result};
use std::collections::BTreeMap;
use std::process::ExitCode;
use std::time::Instant;

pub fn run(args: &RenderArgs) -> Result<ExitCode> {
    let scene = args.scene.load()?;
    let ctx = gpu::GpuContext::new()?;
    eprintln!("adapter: {}", ctx.info);
    let (w, h) = args.size;
    let mut settings = tracer::RenderSettings::new(w, h, args.max_depth.unwrap_or(scene.settings.max_depth));
    settings.seed = args.seed;
    settings.pixels = args.pixels.sampler();
    let mut r = tracer::Renderer::new(&ctx, &scene, settings)?;
    let mut attached = crate::guide::attach(&ctx, &scene, &mut r, args.guide_options())?;

    let label = format!("render {} guide {:?} seed {}", args.scene.scene.display(), args.guide, args.seed);
    let bar = crate::progress(args.spp as u64, "spp").with_label(label.to_lowercase());
    let t0 = Instant::now();
    let (mut gpu_ms, mut rays, mut bad, mut learn_ms) = (0.0, 0u64, 0u64, 0.0);
    for _ in 0..args.spp {
        if let Some(a) = &attached {
            a.before_frame(&mut r);
        }
        let f = r.render_frame()?;
        if let Some(a) = &mut attached {
            learn_ms += a.after_frame(&ctx, &f)?;
        }
        gpu_ms += f.gpu_ms;
        rays += f.rays;
        bad += f.nonfinite as u64;
        bar.set_message(format!("{:.1} ms/spp", f.gpu_ms));
        bar.inc(1);
    }
    bar.finish_and_clear();
    let wall = t0.elapsed().as_secs_f64();
    let acc = r.accumulation()?;
    let paths = w as f64 * h as f64 * args.spp as f64;
    let ms_per_spp = gpu_ms / args.spp.max(1) as f64;
    println!(
        "{} spp at {w}x{h}: {ms_per_spp:.2} ms/spp GPU, {:.2} M paths/s GPU, {:.2} M paths/s wall, {:.1} M rays/s, {:.2} rays/path",
        args.spp,
        paths / gpu_ms * 1e-3,
        paths / wall * 1e-6,
        rays as f64 / gpu_ms * 1e-3,
        rays as f64 / paths
    );
    // The variance of one sample, averaged over pixels and channels: with no reference at
    // hand, what an unbiased estimator's error is made of (MSE of the mean = variance / spp
    // for independent pixel positions; the stratified sampler's mean has less where a pixel's
    // footprint varies, so there it is an upper bound).
    let var = acc.variance();
    let mean_var = var.iter().flatten().map(|&v| v as f64).sum::<f64>() / (3 * var.len()).max(1) as f64;
    if args.spp >= 2 {
        println!(
            "per-sample variance (linear RGB, mean over pixels): {mean_var:.4e}; efficiency 1/(variance x ms/spp) {:.4e}",
            1.0 / (mean_var * (gpu_ms + learn_ms) / args.spp as f64)
        );
    }
    if learn_ms > 0.0 {
        println!(
            "learning: {:.2} ms/spp ({:.1} % of the path tracer's time)",
            learn_ms / args.spp.max(1) as f64,
            100.0 * learn_ms / gpu_ms
        );
    }
    if let Some(c) = attached.as_ref().and_then(|a| a.choice.as_ref()) {
        let (guided, unguided) = c.counts();
        println!(
            "kernel choice: {guided} frames sampled the guide in every tile, {unguided} ran the unguided kernel in some tiles or all; the guided kernel's work: {:.2} frames",
            c.guided_share()
        );
    }
    if bad > 0 {
        eprintln!("warning: {bad} samples were NaN or infinite");
    }

    let img = eval::RgbImage::new(w, h, acc.mean());
    let meta = BTreeMap::from([
        ("scene".into(), args.scene.scene.display().to_string()),
        ("spp".into(), args.spp.to_string()),
        ("seed".into(), args.seed.to_string()),
        ("max_depth".into(), r.settings.max_depth.to_string()),
        ("guide".into(), format!("{:?}", args.guide).to_lowercase()),
        ("alpha".into(), args.alpha.to_string()),
        ("guide_ms".into(), attached.as_ref().map_or(0.0, |a| a.built.ms).to_string()),
        ("learn_ms".into(), format!("{learn_ms:.3}")),
        ("adapter".into(), ctx.info.name.clone()),
        ("backend".into(), format!("{:?}", ctx.info.backend)),
        ("driver".into(), format!("{} {}", ctx.info.driver, ctx.info.driver_info)),
        ("gpu_ms".into(), format!("{gpu_ms:.3}")),
        ("wall_s".into(), format!("{wall:.3}")),
        ("nonfinite_samples".into(), bad.to_string()),
    ]);
    eval::write_exr(&args.out, &img, &meta).with_context(|| "writing the EXR")?;
    let png = args.out.with_extension("png");
    eval::write_png_preview(&png, &img, args.exposure)?;
    println!("wrote {} and {}", args.out.display(), png.display());
    if let (Some(path), Some(a)) = (&args.alpha_map, &attached) {
        let totals: Vec<f32> = gpu::read_buffer(&ctx, &a.built.totals, ..)?;
        let shares =
            crate::alpha_map::write(path, &scene, &scene.camera, (w, h), &a.built.guide.grid, &totals)?;
        println!("learned alphas of the first hits: {shares}");
        println!("wrote {}", path.display());
    }
    Ok(ExitCode::SUCCESS)
}
