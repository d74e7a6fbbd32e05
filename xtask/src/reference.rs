//! `cargo xtask reference`: a high-spp render that the experiments measure against. It
//! checkpoints every chunk of frames atomically, so a run that is killed resumes where its last
//! checkpoint left it and ends with the same bits as an uninterrupted run.

use crate::cli::ReferenceArgs;
use anyhow::{Context, Result};
use eval::reference::{self, Accumulation, ReferenceMeta};
use std::process::ExitCode;
use std::time::Instant;

pub fn run(args: &ReferenceArgs) -> Result<ExitCode> {
    let scene = args.scene.load()?;
    let scene_bytes = std::fs::read(&args.scene.scene)?;
    let (w, h) = args.size;
    let spp = args.spp.unwrap_or(scene.settings.reference_spp) as u64;
    let exr = reference::reference_path(&args.dir, &args.scene.scene, w, h);
    let ckpt = reference::checkpoint_path(&exr);
    let ctx = gpu::GpuContext::new()?;
    eprintln!("adapter: {}", ctx.info);
    let guided = args.guide == crate::cli::GuideMode::Vct;
    let guide = guided.then(|| {
        let emitters = args.guide_emitters.resolve(&scene);
        format!("vct alpha={} emitters={}", args.alpha, if emitters { "on" } else { "off" })
    });

    let (mut meta, mut acc) = match reference::resume(&ckpt, &scene_bytes, w, h, args.seed as u64)? {
        Some((m, a)) => {
            if m.guide != guide {
                anyhow::bail!(
                    "{} was rendered {}, not {}; resume it with the same --guide options or delete it",
                    ckpt.display(),
                    m.guide.as_deref().unwrap_or("unguided"),
                    guide.as_deref().unwrap_or("unguided")
                );
            }
            eprintln!("resuming {} at {} of {} spp", ckpt.display(), m.spp_done, spp);
            (ReferenceMeta { spp_target: spp, ..m }, a)
        }
        None => (
            ReferenceMeta {
                scene: args.scene.scene.display().to_string(),
                scene_hash: reference::scene_hash(&scene_bytes),
                width: w,
                height: h,
                spp_done: 0,
                spp_target: spp,
                seed: args.seed as u64,
                renderer_revision: crate::revision(),
                adapter: ctx.info.to_string(),
                mode: if guided { eval::Mode::Guided } else { eval::Mode::Unguided },
                seconds: 0.0,
                guide: guide.clone(),
                noise_floor: None,
            },
            Accumulation::new(w, h),
        ),
    };

    let mut settings = tracer::RenderSettings::new(w, h, scene.settings.max_depth);
    settings.seed = args.seed;
    let mut r = tracer::Renderer::new(&ctx, &scene, settings)?;
    let _guide = crate::guide::attach(&ctx, &scene, &mut r, args.guide, args.alpha, args.guide_emitters)?;
    let bar = crate::progress(spp, "spp");
    bar.set_position(meta.spp_done);
    while meta.spp_done < spp {
        let t0 = Instant::now();
        let n = (args.chunk as u64).min(spp - meta.spp_done) as u32;
        r.restart_at(meta.spp_done as u32);
        for _ in 0..n {
            r.render_frame()?;
            bar.inc(1);
        }
        let a = r.accumulation()?;
        acc.add_sums(&a.sum, &a.sum_sq, n as u64);
        meta.spp_done += n as u64;
        meta.seconds += t0.elapsed().as_secs_f64();
        reference::write_checkpoint(&ckpt, &meta, &acc).context("writing the checkpoint")?;
    }
    bar.finish_and_clear();
    meta.noise_floor = acc.noise_floor();
    reference::write_reference(&exr, &acc.mean(), &meta)?;
    eval::write_png_preview(&exr.with_extension("png"), &acc.mean(), 0.0)?;
    let _ = std::fs::remove_file(&ckpt);
    println!(
        "{}: {} spp at {w}x{h} ({}) in {:.1} s; noise floor: MSE {:.3e}, relMSE {:.3e}, sRGB MSE {:.3e}",
        exr.display(),
        meta.spp_done,
        meta.guide.as_deref().unwrap_or("unguided"),
        meta.seconds,
        meta.noise_floor.map_or(f64::NAN, |f| f.mse),
        meta.noise_floor.map_or(f64::NAN, |f| f.relmse),
        meta.noise_floor.map_or(f64::NAN, |f| f.mse_srgb),
    );
    Ok(ExitCode::SUCCESS)
}
