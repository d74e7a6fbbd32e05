//! `cargo xtask reference`: a high-spp render that the experiments measure against. It
//! checkpoints every chunk of frames atomically, so a run that is killed resumes where its last
//! checkpoint left it and ends with the same bits as an uninterrupted run.

use crate::cli::{BadArgument, ReferenceArgs};
use anyhow::{Context, Result};
use eval::reference::{self, ReferenceError, ReferenceMeta, ReferenceSums};
use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

pub fn run(args: &ReferenceArgs) -> Result<ExitCode> {
    let scene = args.scene.load()?;
    let scene_bytes = std::fs::read(&args.scene.scene)?;
    let (w, h) = args.size;
    let spp = args.spp.unwrap_or(scene.settings.reference_spp) as u64;
    let exr = reference::reference_path(&args.dir, &args.scene.scene, w, h);
    let ckpt = reference::checkpoint_path(&exr);
    let guide = guide_description(args, &scene);
    let revision = crate::revision();
    // Everything that can refuse the checkpoint is decided before any GPU work.
    let resumed = resume(args, &ckpt, &scene_bytes, guide.as_deref(), &revision)?;
    let ctx = gpu::GpuContext::new()?;
    eprintln!("adapter: {}", ctx.info);

    let (mut meta, mut acc) = match resumed {
        Some((m, a)) => (ReferenceMeta { spp_target: spp, ..m }, a),
        None => (new_meta(args, &scene_bytes, spp, &revision, &ctx, guide), ReferenceSums::new(w, h)),
    };

    let mut settings = tracer::RenderSettings::new(w, h, scene.settings.max_depth);
    settings.seed = args.seed;
    // Independent frames: the noise floor the reference stores is the variance of its mean
    // from the per-pixel sample variance, which overstates it for the stratified sampler's
    // correlated frames (and resuming the committed references keeps their bits).
    settings.pixels = tracer::PixelSampler::Independent;
    let mut r = tracer::Renderer::new(&ctx, &scene, settings)?;
    let mut attached = crate::guide::attach(&ctx, &scene, &mut r, args.guide_options())?;
    if attached.as_ref().is_some_and(|a| a.learner.is_some()) && meta.spp_done > 0 {
        eprintln!("resuming a learn reference: the guide learns again from its prior (unbiased, other bits)");
    }
    let label = format!("reference {} guide {:?} seed {}", args.scene.scene.display(), args.guide, args.seed);
    let bar = crate::progress(spp, "spp").with_label(label.to_lowercase());
    bar.set_position(meta.spp_done);
    while meta.spp_done < spp {
        let t0 = Instant::now();
        let n = (args.chunk as u64).min(spp - meta.spp_done) as u32;
        r.restart_at(meta.spp_done as u32);
        for _ in 0..n {
            if let Some(a) = &attached {
                a.before_frame(&mut r);
            }
            let f = r.render_frame()?;
            if let Some(a) = &mut attached {
                a.after_frame(&ctx, &f)?;
            }
            bar.inc(1);
        }
        let a = r.accumulation()?;
        acc.add_sums(&a.sum, &a.sum_sq, n as u64);
        meta.spp_done += n as u64;
        meta.record_revision(&revision);
        meta.seconds += t0.elapsed().as_secs_f64();
        reference::write_checkpoint(&ckpt, &meta, &acc).context("writing the checkpoint")?;
    }
    bar.finish_and_clear();
    meta.noise_floor = acc.noise_floor();
    reference::write_reference(&exr, &acc.mean(), &meta)?;
    eval::write_png_preview(&exr.with_extension("png"), &acc.mean(), 0.0)?;
    let _ = std::fs::remove_file(&ckpt);
    // One sample has no variance estimate, so no floor (rather than NaN).
    let floor = meta.noise_floor.map_or("none (fewer than 2 spp)".to_string(), |f| {
        format!("MSE {:.3e}, relMSE {:.3e}, sRGB MSE {:.3e}", f.mse, f.relmse, f.mse_srgb)
    });
    println!(
        "{}: {} spp at {w}x{h} ({}) in {:.1} s; noise floor: {floor}",
        exr.display(),
        meta.spp_done,
        meta.guide.as_deref().unwrap_or("unguided"),
        meta.seconds,
    );
    Ok(ExitCode::SUCCESS)
}

/// The estimator a reference was made with, as its metadata and checkpoint name it (`None`
/// unguided); a checkpoint of another estimator is refused.
fn guide_description(args: &ReferenceArgs, scene: &scene::Scene) -> Option<String> {
    let learn = args.guide == crate::cli::GuideMode::Learn;
    (args.guide != crate::cli::GuideMode::Off).then(|| {
        let emitters = args.guide_emitters.resolve(scene);
        let mode = format!("{:?}", args.guide).to_lowercase();
        let cosine = if learn && args.train_cosine { " cosine" } else { "" };
        let product = if learn && args.no_cosine_product { " no-product" } else { "" };
        let bootstrap = if learn && args.no_bootstrap { " no-bootstrap" } else { "" };
        format!(
            "{mode} alpha={} emitters={}{cosine}{product}{bootstrap}",
            args.alpha,
            if emitters { "on" } else { "off" }
        )
    })
}

/// The metadata of a reference started now, with no samples yet.
fn new_meta(
    args: &ReferenceArgs,
    scene_bytes: &[u8],
    spp: u64,
    revision: &str,
    ctx: &gpu::GpuContext,
    guide: Option<String>,
) -> ReferenceMeta {
    ReferenceMeta {
        scene: args.scene.scene.display().to_string(),
        scene_hash: reference::scene_hash(scene_bytes),
        width: args.size.0,
        height: args.size.1,
        spp_done: 0,
        spp_target: spp,
        seed: args.seed as u64,
        renderer_revision: revision.to_string(),
        revisions: vec![revision.to_string()],
        adapter: ctx.info.to_string(),
        mode: match args.guide {
            crate::cli::GuideMode::Off => eval::Mode::Unguided,
            crate::cli::GuideMode::Vct => eval::Mode::Vct,
            crate::cli::GuideMode::Learn => eval::Mode::Learn,
        },
        seconds: 0.0,
        guide,
        noise_floor: None,
    }
}

/// The checkpoint to go on from, if any, refused when it belongs to another scene, size, seed,
/// estimator or (without `--force-resume`) another renderer revision: its samples and this
/// run's would not be one reproducible estimate.
fn resume(
    args: &ReferenceArgs,
    ckpt: &Path,
    scene_bytes: &[u8],
    guide: Option<&str>,
    revision: &str,
) -> Result<Option<(ReferenceMeta, ReferenceSums)>> {
    let found =
        reference::resume(ckpt, scene_bytes, args.size, args.seed as u64, revision, args.force_resume)
            .map_err(|e| match e {
                // Only the user can say that two revisions' samples may be mixed: a missing argument.
                e @ ReferenceError::OtherRevision { .. } => anyhow::Error::new(BadArgument(e.to_string())),
                e => e.into(),
            })?;
    let Some((m, a)) = found else { return Ok(None) };
    if m.guide.as_deref() != guide {
        anyhow::bail!(
            "{} was rendered {}, not {}; resume it with the same --guide options or delete it",
            ckpt.display(),
            m.guide.as_deref().unwrap_or("unguided"),
            guide.unwrap_or("unguided")
        );
    }
    let by = m.contributing_revisions().join(", ");
    eprintln!("resuming {} at {} spp (revision {by}; this is {revision})", ckpt.display(), m.spp_done);
    Ok(Some((m, a)))
}
