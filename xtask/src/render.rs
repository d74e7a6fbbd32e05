//! `cargo xtask render`: the path tracer, unguided or guided, on any scene in the README's encoding.

use crate::cli::RenderArgs;
use anyhow::{Context, Result};
use std::collections::BTreeMap;
use std::process::ExitCode;
use std::time::Instant;

/// What the frames of one render cost and counted.
#[derive(Default)]
struct Tally {
    gpu_ms: f64,
    wall_s: f64,
    rays: u64,
    nonfinite: u64,
    learn_ms: f64,
}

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
    let tally = render_frames(args, &ctx, &mut r, &mut attached)?;
    let acc = r.accumulation()?;
    print_stats(args, &acc, &tally, attached.as_ref());
    write_image(args, &ctx, &r, &acc, &tally, attached.as_ref())?;
    if let (Some(path), Some(a)) = (&args.alpha_map, &attached) {
        let totals: Vec<f32> = gpu::read_buffer(&ctx, &a.built.totals, ..)?;
        let shares =
            crate::alpha_map::write(path, &scene, &scene.camera, (w, h), &a.built.guide.grid, &totals)?;
        println!("learned alphas of the first hits: {shares}");
        println!("wrote {}", path.display());
    }
    Ok(ExitCode::SUCCESS)
}

/// The `--spp` frames, each with the guide's work before and after it, under a progress bar.
fn render_frames(
    args: &RenderArgs,
    ctx: &gpu::GpuContext,
    r: &mut tracer::Renderer,
    attached: &mut Option<crate::guide::Attached>,
) -> Result<Tally> {
    let label = format!("render {} guide {:?} seed {}", args.scene.scene.display(), args.guide, args.seed);
    let bar = crate::progress(args.spp as u64, "spp").with_label(label.to_lowercase());
    let t0 = Instant::now();
    let mut t = Tally::default();
    for _ in 0..args.spp {
        if let Some(a) = attached.as_ref() {
            a.before_frame(r);
        }
        let f = r.render_frame()?;
        if let Some(a) = attached.as_mut() {
            t.learn_ms += a.after_frame(ctx, &f)?;
        }
        t.gpu_ms += f.gpu_ms;
        t.rays += f.rays;
        t.nonfinite += f.nonfinite as u64;
        bar.set_message(format!("{:.1} ms/spp", f.gpu_ms));
        bar.inc(1);
    }
    bar.finish_and_clear();
    t.wall_s = t0.elapsed().as_secs_f64();
    Ok(t)
}

/// Speed, the per-sample variance, the learner's cost and the kernel choice's counts.
fn print_stats(
    args: &RenderArgs,
    acc: &tracer::Accumulation,
    t: &Tally,
    attached: Option<&crate::guide::Attached>,
) {
    let (w, h) = args.size;
    let paths = w as f64 * h as f64 * args.spp as f64;
    let ms_per_spp = t.gpu_ms / args.spp.max(1) as f64;
    println!(
        "{} spp at {w}x{h}: {ms_per_spp:.2} ms/spp GPU, {:.2} M paths/s GPU, {:.2} M paths/s wall, {:.1} M rays/s, {:.2} rays/path",
        args.spp,
        paths / t.gpu_ms * 1e-3,
        paths / t.wall_s * 1e-6,
        t.rays as f64 / t.gpu_ms * 1e-3,
        t.rays as f64 / paths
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
            1.0 / (mean_var * (t.gpu_ms + t.learn_ms) / args.spp as f64)
        );
    }
    if t.learn_ms > 0.0 {
        println!(
            "learning: {:.2} ms/spp ({:.1} % of the path tracer's time)",
            t.learn_ms / args.spp.max(1) as f64,
            100.0 * t.learn_ms / t.gpu_ms
        );
    }
    if let Some(c) = attached.and_then(|a| a.choice.as_ref()) {
        let (guided, unguided) = c.counts();
        println!(
            "kernel choice: {guided} frames sampled the guide in every tile, {unguided} ran the unguided kernel in some tiles or all; the guided kernel's work: {:.2} frames",
            c.guided_share()
        );
    }
    if t.nonfinite > 0 {
        eprintln!("warning: {} samples were NaN or infinite", t.nonfinite);
    }
}

/// The mean as an EXR with the render's settings and costs as metadata, and its PNG preview.
fn write_image(
    args: &RenderArgs,
    ctx: &gpu::GpuContext,
    r: &tracer::Renderer,
    acc: &tracer::Accumulation,
    t: &Tally,
    attached: Option<&crate::guide::Attached>,
) -> Result<()> {
    let img = eval::RgbImage::new(acc.width, acc.height, acc.mean());
    let meta = BTreeMap::from([
        ("scene".into(), args.scene.scene.display().to_string()),
        ("spp".into(), args.spp.to_string()),
        ("seed".into(), args.seed.to_string()),
        ("max_depth".into(), r.settings.max_depth.to_string()),
        ("pixels".into(), format!("{:?}", args.pixels).to_lowercase()),
        ("guide".into(), format!("{:?}", args.guide).to_lowercase()),
        ("alpha".into(), args.alpha.to_string()),
        ("guide_ms".into(), attached.map_or(0.0, |a| a.built.ms).to_string()),
        ("learn_ms".into(), format!("{:.3}", t.learn_ms)),
        ("adapter".into(), ctx.info.name.clone()),
        ("backend".into(), format!("{:?}", ctx.info.backend)),
        ("driver".into(), format!("{} {}", ctx.info.driver, ctx.info.driver_info)),
        ("gpu_ms".into(), format!("{:.3}", t.gpu_ms)),
        ("wall_s".into(), format!("{:.3}", t.wall_s)),
        ("nonfinite_samples".into(), t.nonfinite.to_string()),
    ]);
    eval::write_exr(&args.out, &img, &meta).with_context(|| "writing the EXR")?;
    let png = args.out.with_extension("png");
    eval::write_png_preview(&png, &img, args.exposure)?;
    println!("wrote {} and {}", args.out.display(), png.display());
    Ok(())
}
