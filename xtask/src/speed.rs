//! `cargo xtask speed`: paths per second of the path tracer, unguided and with each guide, and
//! what each guide costs beside an unguided frame (its build once, its learning every frame),
//! on one scene. `--mitsuba` renders the same scene with Mitsuba 3 on the same machine (its
//! `path` integrator, same depth and roulette start) and prints the ratio: the comparison the
//! README describes, rerunnable by anyone with `pip install mitsuba`.

use crate::cli::GuideMode;
use anyhow::{Context, Result, bail};
use clap::Args;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

#[derive(Args, Clone)]
pub struct SpeedArgs {
    /// The scene; the 24-triangle box with a partition by default.
    #[arg(long, default_value = "scenes/cornell-box.glb")]
    pub scene: PathBuf,
    /// Image side (square).
    #[arg(long, default_value_t = 256)]
    pub size: u32,
    /// Frames (one path per pixel each) timed per mode, after one untimed warm-up frame.
    #[arg(long, default_value_t = 16)]
    pub spp: u32,
    /// Path segments; the scene's setting (66 for the box) by default.
    #[arg(long)]
    pub max_depth: Option<u32>,
    /// The modes to time, comma-separated.
    #[arg(long, value_enum, value_delimiter = ',', default_value = "off,vct,learn")]
    pub modes: Vec<GuideMode>,
    /// Paths each kernel invocation traces one after another; by adapter when not given.
    #[arg(long)]
    pub paths_per_lane: Option<u32>,
    /// Cones traced per record bin by the VCT build (the guide's default when not given).
    #[arg(long)]
    pub cones_per_bin: Option<u32>,
    /// Also render the scene with Mitsuba 3 (`python3` with the `mitsuba` package, variant
    /// llvm_ad_rgb) at this many samples per pixel, and print our paths/s against its.
    #[arg(long)]
    pub mitsuba: Option<u32>,
    /// Keep Mitsuba's scene (scene.xml and its PLY meshes) and its image (mitsuba.exr) in this
    /// folder, to compare it with ours (`cargo xtask compare`); a temporary folder otherwise.
    #[arg(long)]
    pub mitsuba_dir: Option<PathBuf>,
    /// Time the modes this many times, interleaved (off, vct, learn, off, vct, ...), and print
    /// each ratio's median and range over the repeats: on a shared machine one run's ratios
    /// drift by 10-30 %, and interleaving exposes every mode to the same drift.
    #[arg(long, default_value_t = 1)]
    pub repeats: u32,
}

/// One mode's timings.
struct ModeTime {
    mode: GuideMode,
    /// Path tracer GPU time per frame.
    frame_ms: f64,
    /// Renderer set-up (BVH build, upload, pipeline), guide build and the warm-up frame, wall
    /// time.
    setup_ms: f64,
    guide_ms: f64,
    learn_ms: f64,
    wall_ms: f64,
    rays_per_path: f64,
    /// The learner's passes, mean ms per frame.
    learn_passes: Vec<(&'static str, f64)>,
    /// Per-sample variance of the accumulated image (warm-up frame included).
    variance: f64,
}

pub fn run(args: &SpeedArgs) -> Result<ExitCode> {
    if args.size == 0 || args.spp == 0 || args.repeats == 0 || args.modes.is_empty() {
        return Err(crate::cli::BadArgument(
            "--size, --spp, --repeats and --modes must not be empty or 0".into(),
        )
        .into());
    }
    if args.mitsuba.is_some() && !args.modes.contains(&GuideMode::Off) {
        return Err(crate::cli::BadArgument(
            "--mitsuba compares the unguided mode: add off to --modes".into(),
        )
        .into());
    }
    let t_process = Instant::now();
    let scene = crate::cli::SceneArgs { scene: args.scene.clone(), camera: None, lenient: false }.load()?;
    let ctx = gpu::GpuContext::new()?;
    let ctx_ms = t_process.elapsed().as_secs_f64() * 1e3;
    eprintln!("adapter: {}", ctx.info);
    let max_depth = args.max_depth.unwrap_or(scene.settings.max_depth);
    let paths = args.size as f64 * args.size as f64 * args.spp as f64;
    let mut builder = crate::guide::Builder::new(&ctx, crate::guide::EmitterPolicy::Auto)?;
    if let Some(n) = args.cones_per_bin {
        builder.cones_per_bin = n;
    }
    println!("{}: {} triangles", args.scene.display(), scene.triangles.len());
    let mut runs = Vec::new();
    for repeat in 0..args.repeats {
        let mut times = Vec::new();
        for &mode in &args.modes {
            times.push(time_mode(&ctx, &builder, &scene, args, max_depth, mode)?);
        }
        if args.repeats > 1 {
            println!("repeat {} of {}:", repeat + 1, args.repeats);
        }
        print!("{}", table(args, max_depth, &times));
        runs.push(times);
    }
    if args.repeats > 1 {
        print!("{}", spread_table(&runs));
    }
    // Mitsuba is compared with the first repeat, whose set-up includes the process's first
    // pipeline compilations, as Mitsuba's whole-process time includes its JIT.
    let times = &runs[0];

    let mut mitsuba_ratio = None;
    if let Some(spp) = args.mitsuba {
        let ours = times.iter().find(|t| t.mode == GuideMode::Off).context("the unguided mode's times")?;
        let m = mitsuba(&scene, args, max_depth, spp)?;
        let frame_paths = args.size as f64 * args.size as f64;
        let ours_steady = frame_paths / ours.frame_ms * 1e-3;
        // The whole process renders the warm-up frame too.
        let ours_process = (paths + frame_paths) / (ctx_ms + ours.setup_ms + ours.wall_ms) * 1e-3;
        println!(
            "Mitsuba 3 {} ({}), {spp} spp: {:.2} M paths/s rendering ({:.2} s), {:.2} M paths/s whole process ({:.2} s, with import, load and JIT)",
            m.version,
            m.variant,
            m.paths / m.render_s * 1e-6,
            m.render_s,
            m.paths / m.process_s * 1e-6,
            m.process_s
        );
        println!(
            "ours / Mitsuba: {:.2}x rendering, {:.2}x whole process (ours {:.2} M paths/s over {:.2} s with adapter, BVH and pipeline)",
            ours_steady / (m.paths / m.render_s * 1e-6),
            ours_process / (m.paths / m.process_s * 1e-6),
            ours_process,
            (ctx_ms + ours.setup_ms + ours.wall_ms) * 1e-3
        );
        mitsuba_ratio = Some(ours_steady / (m.paths / m.render_s * 1e-6));
    }
    print!("{}", goals(times, mitsuba_ratio));
    println!("revision {}", crate::revision());
    Ok(ExitCode::SUCCESS)
}

fn time_mode(
    ctx: &gpu::GpuContext,
    builder: &crate::guide::Builder,
    scene: &scene::Scene,
    args: &SpeedArgs,
    max_depth: u32,
    mode: GuideMode,
) -> Result<ModeTime> {
    let t0 = Instant::now();
    let settings = tracer::RenderSettings {
        paths_per_lane: args.paths_per_lane,
        ..tracer::RenderSettings::new(args.size, args.size, max_depth)
    };
    let mut r = tracer::Renderer::new(ctx, scene, settings)?;
    let opts = crate::guide::GuideOptions {
        mode,
        alpha: 0.5,
        emitters: crate::guide::EmitterPolicy::Auto,
        cosine: false,
        cosine_product: true,
        bootstrap: true,
        // This times each kernel: the learn mode's frames all run the learning kernel.
        always_guide: true,
    };
    let attached = crate::guide::attach_with(ctx, builder, scene, &mut r, opts)?;
    let setup_ms = t0.elapsed().as_secs_f64() * 1e3;
    if mode == GuideMode::Off {
        eprintln!("paths per lane: {}", r.paths_per_lane());
    }
    let mut passes: Vec<(&'static str, f64)> = Vec::new();
    let mut after = |r: &mut tracer::Renderer| -> Result<(tracer::FrameStats, f64)> {
        let f = r.render_frame()?;
        let Some((a, l)) = attached.as_ref().and_then(|a| a.learner.as_ref().map(|l| (a, l))) else {
            return Ok((f, 0.0));
        };
        let t = l.update(ctx, a.built.guide.settings.pass_timing)?;
        for p in &t.timings {
            match passes.iter_mut().find(|(n, _)| *n == p.name) {
                Some((_, ms)) => *ms += p.ms.unwrap_or(0.0),
                None => passes.push((p.name, p.ms.unwrap_or(0.0))),
            }
        }
        Ok((f, t.total_ms))
    };
    let t_warm = Instant::now();
    after(&mut r)?;
    let warmup_ms = t_warm.elapsed().as_secs_f64() * 1e3;
    let bar = crate::progress(args.spp as u64, "spp").with_label(format!("speed {mode:?}").to_lowercase());
    let t1 = Instant::now();
    let (mut gpu_ms, mut learn_ms, mut rays) = (0.0, 0.0, 0u64);
    for _ in 0..args.spp {
        let (f, l) = after(&mut r)?;
        gpu_ms += f.gpu_ms;
        learn_ms += l;
        rays += f.rays;
        bar.inc(1);
    }
    bar.finish_and_clear();
    let n = args.spp as f64;
    // The variance of one sample, mean over pixels and channels (render's figure): with the
    // frame time, what a mode's efficiency is made of, without a reference.
    let var = r.accumulation()?.variance();
    let variance = var.iter().flatten().map(|&v| v as f64).sum::<f64>() / (3 * var.len()).max(1) as f64;
    // The warm-up frame's update is in the sums too.
    let learn_passes = passes.into_iter().map(|(name, ms)| (name, ms / (n + 1.0))).collect();
    Ok(ModeTime {
        mode,
        frame_ms: gpu_ms / n,
        setup_ms: setup_ms + warmup_ms,
        guide_ms: attached.as_ref().map_or(0.0, |a| a.built.ms),
        learn_ms: learn_ms / n,
        wall_ms: t1.elapsed().as_secs_f64() * 1e3,
        rays_per_path: rays as f64 / (n * args.size as f64 * args.size as f64),
        learn_passes,
        variance,
    })
}

/// Median, smallest and largest of `xs` (not empty).
fn median_range(xs: &[f64]) -> (f64, f64, f64) {
    let mut v = xs.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let median = if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) };
    (median, v[0], v[n - 1])
}

/// Per guided mode, the frame time over the unguided frame of the same repeat, and the
/// efficiency 1/(variance x ms) over unguided's: median and range over the repeats.
fn spread_table(runs: &[Vec<ModeTime>]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "over {} interleaved repeats, median (min..max):", runs.len());
    let _ = writeln!(s, "mode   frame/off                  efficiency/off");
    let modes: Vec<GuideMode> = runs[0].iter().map(|t| t.mode).filter(|&m| m != GuideMode::Off).collect();
    for mode in modes {
        let (mut frame, mut efficiency) = (Vec::new(), Vec::new());
        for times in runs {
            let (Some(off), Some(t)) =
                (times.iter().find(|t| t.mode == GuideMode::Off), times.iter().find(|t| t.mode == mode))
            else {
                continue;
            };
            frame.push(t.frame_ms / off.frame_ms);
            efficiency.push(
                (off.variance * (off.frame_ms + off.learn_ms)) / (t.variance * (t.frame_ms + t.learn_ms)),
            );
        }
        if frame.is_empty() {
            continue;
        }
        let (f, f_lo, f_hi) = median_range(&frame);
        let (e, e_lo, e_hi) = median_range(&efficiency);
        let _ = writeln!(
            s,
            "{:<6} {f:.3} ({f_lo:.3}..{f_hi:.3})      {e:.3} ({e_lo:.3}..{e_hi:.3})",
            format!("{mode:?}").to_lowercase()
        );
    }
    s
}

/// The table: per mode the frame time, paths/s and rays/path, then the frame time, the guide
/// build and the learning each as a fraction of the unguided frame (the three costs).
fn table(args: &SpeedArgs, max_depth: u32, times: &[ModeTime]) -> String {
    let paths = args.size as f64 * args.size as f64;
    let off = times.iter().find(|t| t.mode == GuideMode::Off).map(|t| t.frame_ms);
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{0}x{0}, max depth {max_depth}, {1} timed frames per mode (GPU time)",
        args.size, args.spp
    );
    let _ = writeln!(
        s,
        "mode   ms/frame  M paths/s  rays/path  frame/off  guide build (ms, /off frame)  learning/off frame  variance   1/(var x ms)"
    );
    for t in times {
        let rel = |x: f64| off.map_or("-".to_string(), |o| format!("{:.3}", x / o));
        let _ = writeln!(
            s,
            "{:<6} {:>8.2}  {:>9.3}  {:>9.2}  {:>9}  {:>10.1} ms {:>8}        {:>8}  {:>9.3e}  {:>9.3e}",
            format!("{:?}", t.mode).to_lowercase(),
            t.frame_ms,
            paths / t.frame_ms * 1e-3,
            t.rays_per_path,
            rel(t.frame_ms),
            t.guide_ms,
            rel(t.guide_ms),
            rel(t.learn_ms),
            t.variance,
            1.0 / (t.variance * (t.frame_ms + t.learn_ms)),
        );
    }
    for t in times.iter().filter(|t| !t.learn_passes.is_empty()) {
        let passes: Vec<String> = t.learn_passes.iter().map(|(n, ms)| format!("{n} {ms:.2} ms")).collect();
        let _ = writeln!(s, "{:?}: the learner's passes per frame: {}", t.mode, passes.join(", "));
    }
    s
}

/// Issue 13's goals for the three costs (guided frame and guide build as fractions of an
/// unguided frame; our paths/s over Mitsuba 3's, rendering).
const GOAL_GUIDED_FRAME: f64 = 1.05;
const GOAL_GUIDE_BUILD: f64 = 0.02;
const GOAL_MITSUBA: f64 = 0.5;

/// The three costs of the first repeat against their goals, one line each (a figure this run
/// did not measure is left out).
fn goals(times: &[ModeTime], mitsuba_ratio: Option<f64>) -> String {
    let mut s = String::new();
    let Some(off) = times.iter().find(|t| t.mode == GuideMode::Off) else {
        return s;
    };
    let verdict = |met: bool| if met { "met" } else { "not met" };
    let _ = writeln!(s, "goals (issue 13), against this run's unguided frame of {:.2} ms:", off.frame_ms);
    for t in times.iter().filter(|t| t.mode != GuideMode::Off) {
        let mode = format!("{:?}", t.mode).to_lowercase();
        let frame = (t.frame_ms + t.learn_ms) / off.frame_ms;
        let build = t.guide_ms / off.frame_ms;
        let _ = writeln!(
            s,
            "  {mode:<5} frame (with learning) / unguided frame {frame:.3}, goal <= {GOAL_GUIDED_FRAME}: {}",
            verdict(frame <= GOAL_GUIDED_FRAME)
        );
        let _ = writeln!(
            s,
            "  {mode:<5} guide build / unguided frame {build:.3}, goal <= {GOAL_GUIDE_BUILD}: {}",
            verdict(build <= GOAL_GUIDE_BUILD)
        );
    }
    if let Some(r) = mitsuba_ratio {
        let _ = writeln!(
            s,
            "  paths/s / Mitsuba 3's {r:.3}, goal >= {GOAL_MITSUBA}: {}",
            verdict(r >= GOAL_MITSUBA)
        );
    }
    s
}

struct MitsubaRun {
    version: String,
    variant: String,
    paths: f64,
    render_s: f64,
    process_s: f64,
}

/// Writes the scene for Mitsuba, runs `mitsuba_speed.py` on it and reads its one JSON line.
fn mitsuba(scene: &scene::Scene, args: &SpeedArgs, max_depth: u32, spp: u32) -> Result<MitsubaRun> {
    let temp = std::env::temp_dir().join(format!("voxguide-mitsuba-{}", std::process::id()));
    let dir = args.mitsuba_dir.clone().unwrap_or(temp);
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let xml = crate::mitsuba::write_scene(
        scene,
        &dir,
        args.size,
        max_depth,
        tracer::RenderSettings::new(1, 1, 1).rr_depth,
    )?;
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("mitsuba_speed.py");
    let out = std::process::Command::new("python3")
        .arg(&script)
        .arg(&xml)
        .arg(spp.to_string())
        .arg("llvm_ad_rgb")
        .arg(dir.join("mitsuba.exr"))
        .output()
        .context("running python3 (Mitsuba 3 needs python3 with `pip install mitsuba`)")?;
    if args.mitsuba_dir.is_none() {
        let _ = std::fs::remove_dir_all(&dir);
    }
    if !out.status.success() {
        bail!("Mitsuba 3 failed ({}):\n{}", out.status, String::from_utf8_lossy(&out.stderr).trim_end());
    }
    let line = String::from_utf8_lossy(&out.stdout);
    let v: serde_json::Value = serde_json::from_str(line.lines().last().unwrap_or(""))
        .with_context(|| format!("reading mitsuba_speed.py's output: {line}"))?;
    let num = |k: &str| v[k].as_f64().with_context(|| format!("mitsuba_speed.py printed no {k}"));
    Ok(MitsubaRun {
        version: v["version"].as_str().unwrap_or("?").into(),
        variant: v["variant"].as_str().unwrap_or("?").into(),
        paths: num("paths")?,
        render_s: num("render_s")?,
        process_s: num("process_s")?,
    })
}

#[cfg(test)]
mod tests {
    use super::{GuideMode, ModeTime, goals, median_range};

    fn mode_time(mode: GuideMode, frame_ms: f64, guide_ms: f64, learn_ms: f64) -> ModeTime {
        ModeTime {
            mode,
            frame_ms,
            setup_ms: 0.0,
            guide_ms,
            learn_ms,
            wall_ms: 0.0,
            rays_per_path: 0.0,
            learn_passes: Vec::new(),
            variance: 1.0,
        }
    }

    #[test]
    fn goals_compare_each_cost_with_the_unguided_frame() {
        let times = [
            mode_time(GuideMode::Off, 100.0, 0.0, 0.0),
            mode_time(GuideMode::Vct, 104.0, 2.0, 0.0),
            mode_time(GuideMode::Learn, 104.0, 3.0, 2.0),
        ];
        let s = goals(&times, Some(0.4));
        let lines: Vec<&str> = s.lines().collect();
        assert_eq!(lines.len(), 6, "{s}");
        assert!(lines[1].contains("vct") && lines[1].contains("1.040") && lines[1].ends_with(": met"), "{s}");
        assert!(lines[2].contains("0.020") && lines[2].ends_with(": met"), "{s}");
        // The learner's update counts in learn's frame: 1.06 misses the goal.
        assert!(
            lines[3].contains("learn") && lines[3].contains("1.060") && lines[3].ends_with("not met"),
            "{s}"
        );
        assert!(lines[4].contains("0.030") && lines[4].ends_with("not met"), "{s}");
        assert!(lines[5].contains("0.400") && lines[5].ends_with("not met"), "{s}");
        assert!(goals(&times[1..], None).is_empty(), "no unguided frame, no goals");
    }

    #[test]
    fn median_and_range_of_odd_and_even_counts() {
        assert_eq!(median_range(&[3.0, 1.0, 2.0]), (2.0, 1.0, 3.0));
        assert_eq!(median_range(&[4.0, 1.0, 3.0, 2.0]), (2.5, 1.0, 4.0));
        assert_eq!(median_range(&[5.0]), (5.0, 5.0, 5.0));
    }
}
