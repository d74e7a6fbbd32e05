//! `cargo xtask reproduce`: the poster's experiment done properly. Per scene and seed, every
//! mode (guided: after building its guide) renders frames 1..F at 1 spp, interleaved frame by
//! frame, and after every frame its running mean is measured against the reference. Writes CSVs, summary.json, plots, final images,
//! error maps and report.md under the output folder; every number in the report comes from
//! the CSVs beside it.

use crate::cli::ReproduceArgs;
use anyhow::{Context, Result};
use eval::plots::PlotSize;
use eval::report::{Figure, ReportLinks, SceneFigures};
use eval::{FrameRow, Mode, RgbImage};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

impl ReproduceArgs {
    /// The arguments with `--quick`'s preset applied: small enough to finish in about two
    /// minutes on lavapipe, every output still written, into its own folder so a first look
    /// never overwrites the committed run.
    pub fn resolved(&self) -> ReproduceArgs {
        if !self.quick {
            return self.clone();
        }
        let out =
            if self.out == Path::new("results") { PathBuf::from("results-quick") } else { self.out.clone() };
        ReproduceArgs {
            size: 256,
            frames: 8,
            seeds: 1,
            make_reference: true,
            reference_spp: Some(QUICK_REFERENCE_SPP),
            out,
            ..self.clone()
        }
    }
}

/// Samples per pixel of the references `--quick` makes: 16 times the run's 8 frames, so their
/// noise floor (subtracted in the report) is a sixteenth of the unguided error.
const QUICK_REFERENCE_SPP: u32 = 128;

pub fn run(args: &ReproduceArgs) -> Result<ExitCode> {
    let ctx = gpu::GpuContext::new()?;
    eprintln!("adapter: {}", ctx.info);
    let scenes: Vec<PathBuf> = args.scenes.split(',').map(|s| crate::scenes::scene_path(s.trim())).collect();
    let refs = scenes.iter().map(|path| reference_for(args, path)).collect::<Result<Vec<_>>>()?;

    let total = (scenes.len() * Mode::ALL.len()) as u64 * args.seeds as u64 * args.frames as u64;
    let bar = crate::progress(total, "frames").with_label("reproduce".into());
    let builder = crate::guide::Builder::new(&ctx, args.guide_emitters)?;
    let mut clocks = Clocks::default();
    let mut rows = Vec::new();
    for (path, (reference, _)) in scenes.iter().zip(&refs) {
        rows.extend(run_scene(&ctx, args, &builder, path, reference, &bar, &mut clocks)?);
    }
    bar.finish_and_clear();

    let names: Vec<String> = scenes.iter().map(|p| crate::scenes::scene_name(p)).collect();
    let metas: Vec<&eval::ReferenceMeta> = refs.iter().map(|(_, m)| m).collect();
    write_outputs(&args.out, run_meta(&ctx, args, &names, &metas, &clocks), &rows, &names)?;
    Ok(ExitCode::SUCCESS)
}

/// A scene's reference at the run's size: loaded, or (with `--make-reference`) made first;
/// a missing one is an error naming the command that makes it.
fn reference_for(args: &ReproduceArgs, path: &Path) -> Result<(RgbImage, eval::ReferenceMeta)> {
    let ref_dir = reference_dir(args);
    let exr = eval::reference::reference_path(&ref_dir, path, args.size, args.size);
    if !exr.exists() && args.make_reference {
        // Guided where the light that matters comes through a dielectric (underwater: the
        // seabed sees the sun only through the water, where next-event estimation cannot
        // reach it); both estimators are unbiased, the guided one is several times less
        // noisy there.
        let guided = scene::load(path, &Default::default())?.has_dielectric();
        let r = crate::cli::ReferenceArgs {
            scene: crate::cli::SceneArgs { scene: path.to_path_buf(), camera: None, lenient: false },
            spp: args.reference_spp,
            size: (args.size, args.size),
            seed: 1_000_000,
            chunk: 32,
            dir: ref_dir,
            guide: if guided { crate::cli::GuideMode::Vct } else { crate::cli::GuideMode::Off },
            alpha: args.alpha,
            guide_emitters: args.guide_emitters,
            train_cosine: false,
            no_cosine_product: false,
            no_bootstrap: false,
            always_guide: false,
            force_resume: false,
        };
        crate::reference::run(&r)?;
    }
    eval::reference::load_reference(&exr, path, args.size, args.size)
        .map_err(|e| anyhow::anyhow!("{e} (or pass --make-reference to make missing references first)"))
}

fn reference_dir(args: &ReproduceArgs) -> PathBuf {
    args.reference_dir.clone().unwrap_or_else(|| args.out.join("reference"))
}

/// Every seed of one scene, all modes interleaved frame by frame; writes the scene's CSVs,
/// final images and reference preview, and returns its rows.
fn run_scene(
    ctx: &gpu::GpuContext,
    args: &ReproduceArgs,
    builder: &crate::guide::Builder,
    path: &Path,
    reference: &RgbImage,
    bar: &crate::progress::Progress,
    clocks: &mut Clocks,
) -> Result<Vec<FrameRow>> {
    let scene = scene::load(path, &Default::default())?;
    let name = crate::scenes::scene_name(path);
    let dir = args.out.join(&name);
    std::fs::create_dir_all(&dir)?;
    let mut rows: Vec<Vec<FrameRow>> = vec![Vec::new(); Mode::ALL.len()];
    let grid = voxel::VoxelGrid::padded(scene.bounds, scene.settings.voxel_dims)?;
    let hits =
        crate::blocks::pixel_hits(&scene, &tracer::Bvh::build(&scene.triangles), &grid, args.size, args.size);
    let pixels = args.pixels.sampler();
    let warm =
        SeedRun { ctx, scene: &scene, name: &name, seed: 0, frames: WARM_UP_FRAMES, reference, pixels };
    bar.set_message(format!("{name}: compiling every mode's shaders (untimed)"));
    warm.warm_up(builder, args.guide_options())?;
    for seed in 0..args.seeds as u64 {
        let run = SeedRun { ctx, scene: &scene, name: &name, seed, frames: args.frames, reference, pixels };
        let mut modes = Vec::new();
        for mode in Mode::ALL {
            modes.push(run.start(mode, builder, args.guide_options(), (args.size, args.size), clocks)?);
        }
        // Frame k of every mode before frame k + 1 of any: drift in the machine's speed lands
        // on all modes alike.
        for frame in 1..=args.frames {
            for (m, state) in modes.iter_mut().enumerate() {
                bar.set_message(format!("{name} {} seed {seed} frame {frame}/{}", state.mode, args.frames));
                rows[m].push(run.frame(state, frame, clocks)?);
                bar.inc(1);
                if frame == args.frames && seed == 0 {
                    let img = RgbImage::new(args.size, args.size, state.renderer.accumulation()?.mean());
                    final_images(&dir, state.mode, &img, reference)?;
                    if let Some(c) = crate::blocks::block_contrast(&img, reference, &hits) {
                        clocks.blocks.insert(format!("blocks.{name}.{}", state.mode), format!("{c:.3}"));
                    }
                    if let Some(c) = crate::blocks::face_contrast(&img, reference, &hits) {
                        clocks.blocks.insert(format!("faces.{name}.{}", state.mode), format!("{c:.3}"));
                    }
                }
            }
        }
        for state in &modes {
            if let Some(c) = state.guide.as_ref().and_then(|a| a.choice.as_ref()) {
                let key = format!("guided_frames.{name}.{}", state.mode);
                clocks.guided_frames.entry(key).or_default().push((c.counts().0, c.guided_share()));
            }
        }
    }
    for (mode, rows) in Mode::ALL.into_iter().zip(&rows) {
        eval::csv::write_rows(&dir.join(format!("{mode}.csv")), rows)?;
    }
    eval::write_png_preview(&dir.join("reference.png"), reference, 0.0)?;
    Ok(rows.into_iter().flatten().collect())
}

/// What the summary records about the run: adapter, revision, size, seeds, the references
/// (spp, estimator, noise floor), the clocks and the guide settings.
fn run_meta(
    ctx: &gpu::GpuContext,
    args: &ReproduceArgs,
    names: &[String],
    refs: &[&eval::ReferenceMeta],
    clocks: &Clocks,
) -> eval::RunMeta {
    let mut extra = std::collections::BTreeMap::new();
    let mut reference_floor = std::collections::BTreeMap::new();
    for (name, meta) in names.iter().zip(refs) {
        extra.insert(format!("reference_spp.{name}"), meta.spp_done.to_string());
        let mode = meta.guide.clone().unwrap_or_else(|| "unguided".into());
        extra.insert(format!("reference_mode.{name}"), mode);
        if let Some(f) = meta.noise_floor {
            reference_floor.insert(name.clone(), f);
        }
    }
    extra.insert("alpha".into(), args.alpha.to_string());
    extra.insert("pixels".into(), format!("{:?}", args.pixels).to_lowercase());
    if args.quick {
        extra.insert("preset".into(), "quick".into());
    }
    extra.insert("schedule".into(), "modes interleaved frame by frame within each seed".into());
    extra.insert("clock.frames".into(), clocks.frames());
    extra.insert("clock.guide".into(), clocks.guide.clone());
    extra.insert("guide_emitters".into(), format!("{:?}", args.guide_emitters).to_lowercase());
    extra.insert("train_cosine".into(), args.train_cosine.to_string());
    extra.insert("cosine_product".into(), (!args.no_cosine_product).to_string());
    extra.insert("bootstrap".into(), (!args.no_bootstrap).to_string());
    extra.extend(clocks.blocks.clone());
    for (key, per_seed) in &clocks.guided_frames {
        let whole: Vec<String> = per_seed.iter().map(|(n, _)| n.to_string()).collect();
        let share: Vec<String> = per_seed.iter().map(|(_, s)| format!("{s:.1}")).collect();
        extra.insert(
            key.clone(),
            format!(
                "{} of {} frames per seed (guided work {} frames)",
                whole.join(", "),
                args.frames,
                share.join(", ")
            ),
        );
    }
    eval::RunMeta {
        adapter: ctx.info.to_string(),
        date: eval::summary::utc_date(std::time::SystemTime::now()),
        revision: crate::revision(),
        frames: args.frames,
        width: args.size,
        height: args.size,
        seeds: (0..args.seeds as u64).collect(),
        spp_per_frame: 1,
        extra,
        reference_floor,
    }
}

/// One seed of one scene: every mode renders its frames against the same reference.
struct SeedRun<'a> {
    ctx: &'a gpu::GpuContext,
    scene: &'a scene::Scene,
    name: &'a str,
    seed: u64,
    frames: u32,
    reference: &'a RgbImage,
    pixels: tracer::PixelSampler,
}

/// A mode's renderer (with its own accumulation), its guide and its running totals.
struct ModeState<'a> {
    mode: Mode,
    renderer: tracer::Renderer<'a>,
    guide: Option<crate::guide::Attached>,
    /// The guide's build cost (all passes and record totals; learn: its first update),
    /// counted in frame 1.
    guide_ms: f64,
    cum_gpu: f64,
    cum_wall: f64,
}

/// The clocks behind the times, for the report: timestamps or wall clock, per frame and per
/// guide pass.
#[derive(Default)]
struct Clocks {
    frames_timestamps: u64,
    frames_wall: u64,
    guide: String,
    /// `blocks.<scene>.<mode>` and `faces.<scene>.<mode>`: the final images' block contrast and
    /// face contrast ([`crate::blocks`]).
    blocks: std::collections::BTreeMap<String, String>,
    /// `guided_frames.<scene>.learn`: per seed, how many of its frames sampled the guide in
    /// every tile (the rest ran the unguided kernel in probe tiles or in all, `guide::KernelChoice`),
    /// and the guided kernel's work in whole frames (its share of the tiles, summed over frames).
    guided_frames: std::collections::BTreeMap<String, Vec<(usize, f64)>>,
}

impl Clocks {
    fn frames(&self) -> String {
        match (self.frames_timestamps, self.frames_wall) {
            (_, 0) => "timestamp queries".into(),
            (0, _) => "wall clock".into(),
            (t, w) => format!("timestamp queries ({t} frames), wall clock ({w} frames)"),
        }
    }
}

/// Side of the untimed warm-up renders ([`SeedRun::warm_up`]): one tile, so that the kernel
/// choice's probes are whole frames and both of learn's kernels run.
const WARM_UP_SIZE: u32 = 32;
/// Frames of each warm-up render: the guided kernel in the first, the unguided probe in the
/// second, and the learner's passes after them.
const WARM_UP_FRAMES: u32 = 3;

impl<'a> SeedRun<'a> {
    /// Renders every mode a few untimed frames at a small size, so that no timed frame or guide
    /// build includes the driver's compilation of a shader. lavapipe compiles a pipeline at its
    /// first dispatch and keeps the result in Mesa's disk cache, so without this the first seed
    /// of a mode paid it, or did not, by what the cache held (door-ajar, 256², cache empty:
    /// the first frame 0.49 s unguided and 0.85 s learn against 0.11 s, the guide build 2.5 s
    /// against 0.19 s), and in the run at bbe8c48 learn's seed 0 paid 0.6-1.0 s that no other
    /// mode did.
    fn warm_up(&self, builder: &crate::guide::Builder, guide: crate::guide::GuideOptions) -> Result<()> {
        let mut scratch = Clocks::default();
        for mode in Mode::ALL {
            let mut s = self.start(mode, builder, guide, (WARM_UP_SIZE, WARM_UP_SIZE), &mut scratch)?;
            for _ in 0..self.frames {
                if let Some(a) = &s.guide {
                    a.before_frame(&mut s.renderer);
                }
                let f = s.renderer.render_frame()?;
                if let Some(a) = &mut s.guide {
                    a.after_frame(self.ctx, &f)?;
                }
            }
        }
        Ok(())
    }

    fn start(
        &self,
        mode: Mode,
        builder: &crate::guide::Builder,
        guide: crate::guide::GuideOptions,
        (w, h): (u32, u32),
        clocks: &mut Clocks,
    ) -> Result<ModeState<'a>> {
        let mut settings = tracer::RenderSettings::new(w, h, self.scene.settings.max_depth);
        settings.seed = self.seed as u32;
        settings.pixels = self.pixels;
        let mut renderer = tracer::Renderer::new(self.ctx, self.scene, settings)?;
        let guide_mode = match mode {
            Mode::Unguided => crate::cli::GuideMode::Off,
            Mode::Vct => crate::cli::GuideMode::Vct,
            Mode::Learn => crate::cli::GuideMode::Learn,
        };
        let opts = crate::guide::GuideOptions { mode: guide_mode, ..guide };
        let guide = crate::guide::attach_with(self.ctx, builder, self.scene, &mut renderer, opts)?;
        if let Some(a) = &guide {
            clocks.guide = a.built.clocks();
        }
        let guide_ms = guide.as_ref().map_or(0.0, |a| a.built.ms);
        Ok(ModeState { mode, renderer, guide, guide_ms, cum_gpu: 0.0, cum_wall: 0.0 })
    }

    /// Renders frame `frame` (1-based) of one mode and measures its running mean.
    fn frame(&self, s: &mut ModeState, frame: u32, clocks: &mut Clocks) -> Result<FrameRow> {
        if let Some(a) = &s.guide {
            a.before_frame(&mut s.renderer);
        }
        let f = s.renderer.render_frame()?;
        *(if f.gpu_timestamps { &mut clocks.frames_timestamps } else { &mut clocks.frames_wall }) += 1;
        // The guide's cost in this frame: its build in frame 1, the learner's update after every
        // guided frame (it readies the next frame's records, so it is paid for before that frame).
        let learn_ms = match &mut s.guide {
            Some(a) => a.after_frame(self.ctx, &f)?,
            None => 0.0,
        };
        let g = if frame == 1 { s.guide_ms } else { 0.0 } + learn_ms;
        s.cum_gpu += f.gpu_ms + g;
        s.cum_wall += f.wall_ms + g;
        let acc = s.renderer.accumulation()?;
        let img = RgbImage::new(acc.width, acc.height, acc.mean());
        let with_flip = eval::metrics::flip_frame(frame, self.frames);
        let m = eval::metrics::compare_images_with(&img, self.reference, with_flip)?;
        Ok(FrameRow {
            scene: self.name.to_string(),
            mode: s.mode,
            seed: self.seed,
            frame,
            spp: frame,
            gpu_ms: f.gpu_ms + g,
            wall_ms: f.wall_ms + g,
            cum_gpu_ms: s.cum_gpu,
            cum_wall_ms: s.cum_wall,
            mse: m.mse,
            relmse: m.relmse,
            mse_srgb: m.mse_srgb,
            guide_ms: g,
            nonfinite: m.non_finite,
            flip: m.flip,
        })
    }
}

/// Everything computed from the rows: summary.json, the plots and report.md (the final images
/// and error maps are already in each scene's folder). `reproduce` calls it after rendering,
/// `report` on the CSVs of an earlier run.
pub fn write_outputs(out: &Path, meta: eval::RunMeta, rows: &[FrameRow], scenes: &[String]) -> Result<()> {
    let summary = eval::Summary::from_rows(meta, rows)?;
    summary.write_json(&out.join("summary.json"))?;
    let mut figures = Vec::new();
    for name in scenes {
        let dir = out.join(name);
        let floor = summary.meta.reference_floor.get(name).map(|f| f.mse);
        let plots = eval::plots::plot_scene(&dir, rows, name, floor, PlotSize::default())?;
        let mut shown = vec![
            Figure::new("MSE vs frame", out, &plots.mse_vs_frame),
            Figure::new("FPS vs frame", out, &plots.fps_vs_frame),
            Figure::new("MSE vs GPU time (equal-time view)", out, &plots.mse_vs_time),
        ];
        if let Some(flip) = &plots.flip_vs_time {
            shown.push(Figure::new("FLIP vs GPU time (equal-time view)", out, flip));
        }
        figures.push(SceneFigures {
            scene: name.clone(),
            plots: shown,
            images: scene_images(&dir).iter().map(|(c, p)| Figure::new(c.clone(), out, p)).collect(),
        });
    }
    let links = ReportLinks {
        scenes: figures,
        data: vec![Figure::new("summary.json", out, &out.join("summary.json"))],
    };
    let report_path = out.join("report.md");
    eval::report::write_report(&report_path, &summary, &links)?;
    for (s, c) in summary.scenes.iter().flat_map(|s| s.comparisons.iter().map(move |c| (s, c))) {
        let r3 = |r: Option<f64>| r.map_or("-".into(), |r| format!("{r:.3}"));
        let ci = |c: &Option<eval::interval::Interval>| {
            c.as_ref().map_or(String::new(), |c| format!(" [{:.3}, {:.3}]", c.lo, c.hi))
        };
        let by_metric: Vec<String> = c
            .by_metric
            .iter()
            .map(|m| {
                format!(
                    "{} {}{}",
                    m.metric.label(),
                    r3(m.efficiency_ratio_gpu),
                    ci(&m.efficiency_ratio_gpu_ci)
                )
            })
            .collect();
        println!("{}: efficiency ratio {} (GPU time) by {}", s.scene, c.pair, by_metric.join(", "));
    }
    println!("wrote {}", report_path.display());
    Ok(())
}

/// `cargo xtask report`: summary.json, the plots and report.md again from the CSVs of a
/// reproduce run in `out` (and its summary.json's run metadata), without rendering.
pub fn report(out: &Path) -> Result<ExitCode> {
    let previous = eval::Summary::read_json(&out.join("summary.json"))
        .with_context(|| format!("{} is not the output of `cargo xtask reproduce`", out.display()))?;
    let mut rows = Vec::new();
    let mut scenes = Vec::new();
    for s in &previous.scenes {
        for mode in Mode::ALL {
            if let Some(csv) = mode.find_csv(&out.join(&s.scene)) {
                rows.extend(eval::csv::read_rows(&csv)?);
            }
        }
        scenes.push(s.scene.clone());
    }
    write_outputs(out, previous.meta, &rows, &scenes)?;
    Ok(ExitCode::SUCCESS)
}

/// The images of a scene's folder the report shows, in order, with their captions (those
/// that exist).
fn scene_images(dir: &Path) -> Vec<(String, PathBuf)> {
    let mut v = vec![("reference".to_string(), dir.join("reference.png"))];
    for mode in Mode::ALL {
        // A run made before the learn mode named vct's files "guided".
        let stem = match mode.legacy_label() {
            Some(old) if !dir.join(format!("{mode}.png")).exists() => old.to_string(),
            _ => mode.to_string(),
        };
        v.push((format!("{mode}, final frame"), dir.join(format!("{stem}.png"))));
        v.push((
            format!("{mode}, relative squared error (log10 -4..1)"),
            dir.join(format!("{stem}-error.png")),
        ));
    }
    v.retain(|(_, p)| p.exists());
    v
}

/// The final image of a mode (EXR + PNG) and its error map against the reference.
fn final_images(dir: &Path, mode: Mode, img: &RgbImage, reference: &RgbImage) -> Result<()> {
    let exr = dir.join(format!("{mode}.exr"));
    eval::write_exr(&exr, img, &Default::default())?;
    eval::write_png_preview(&exr.with_extension("png"), img, 0.0)?;
    eval::errormap::write_error_map(
        &dir.join(format!("{mode}-error.png")),
        img,
        reference,
        eval::errormap::ErrorRange::Log10 { min: -4.0, max: 1.0 },
    )
    .context("error map")?;
    Ok(())
}
