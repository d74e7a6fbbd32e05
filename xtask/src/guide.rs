//! `cargo xtask guide`: the guide's files and pictures (tag slices, per-voxel record heat maps,
//! a slice's record atlas), and `attach`, the commands' `--guide` switch over the guide crate's
//! `Builder::attach` (the one path from a scene to a guided renderer).

use anyhow::Result;
use gpu::GpuContext;

// The guide crate's path from a scene to a guided renderer, under the names the commands use.
pub use ::guide::{Builder, Built, EmitterPolicy, KernelChoice, LearnSettings, Learner, guiding};

/// How a command guides its renderer: `--guide`, `--alpha`, `--guide-emitters` and
/// `--train-cosine`, `--no-cosine-product` and `--always-guide` together.
#[derive(Clone, Copy, Debug)]
pub struct GuideOptions {
    pub mode: crate::cli::GuideMode,
    pub alpha: f32,
    pub emitters: EmitterPolicy,
    pub cosine: bool,
    /// With `learn`: sample the records' cosine product ([`LearnSettings::cosine_product`]).
    pub cosine_product: bool,
    /// With `learn`: the bootstrapped training target ([`LearnSettings::bootstrap_min_samples`];
    /// off: infinite).
    pub bootstrap: bool,
    /// With `learn`: sample the guide in every frame, instead of letting [`KernelChoice`]
    /// run the unguided kernel in frames where the guide does not pay.
    pub always_guide: bool,
}

/// A renderer's guide: the built records, and for `--guide learn` the learner that refines
/// them after every guided frame and the frame-level choice of kernel.
pub struct Attached {
    pub built: Built,
    pub learner: Option<Learner>,
    /// With `learn` (unless `--always-guide`): which kernel each frame runs.
    pub choice: Option<KernelChoice>,
}

impl Attached {
    /// Call before every frame: sets the kernel each tile of the renderer's next frame runs.
    pub fn before_frame(&self, renderer: &mut tracer::Renderer) {
        match &self.choice {
            Some(c) => renderer.set_tiles_guided(&c.next(renderer.tile_pixels().len())),
            None => renderer.set_frame_guided(true),
        }
    }

    /// What a frame costs the guide after the path tracer is done: the learner's update (learn
    /// and totals passes) after a guided frame, else 0. Call it after every frame with the
    /// frame's stats; the kernel choice learns from them.
    pub fn after_frame(&mut self, ctx: &GpuContext, frame: &tracer::FrameStats) -> Result<f64> {
        let ms = match &self.learner {
            Some(l) if frame.guided => l.update(ctx, self.built.guide.settings.pass_timing)?.total_ms,
            _ => 0.0,
        };
        if let Some(c) = &mut self.choice {
            c.record(frame, ms);
        }
        Ok(ms)
    }
}

/// Builds the guide for `renderer`'s scene and hands it to the renderer when `opts` asks for
/// one; the returned guide owns the records the renderer reads.
pub fn attach(
    ctx: &GpuContext,
    scene: &scene::Scene,
    renderer: &mut tracer::Renderer,
    opts: GuideOptions,
) -> Result<Option<Attached>> {
    let builder = Builder::new(ctx, opts.emitters)?;
    attach_with(ctx, &builder, scene, renderer, opts)
}

/// [`attach`] with pipelines compiled once for a whole run.
pub fn attach_with(
    ctx: &GpuContext,
    builder: &Builder,
    scene: &scene::Scene,
    renderer: &mut tracer::Renderer,
    opts: GuideOptions,
) -> Result<Option<Attached>> {
    use crate::cli::GuideMode;
    let attached = match opts.mode {
        GuideMode::Off => return Ok(None),
        GuideMode::Vct => {
            Attached { built: builder.attach(ctx, scene, renderer, opts.alpha)?, learner: None, choice: None }
        }
        GuideMode::Learn => {
            let settings = LearnSettings {
                alpha: opts.alpha,
                cosine: opts.cosine,
                cosine_product: opts.cosine_product,
                bootstrap_min_samples: match opts.bootstrap {
                    true => LearnSettings::default().bootstrap_min_samples,
                    false => f32::INFINITY,
                },
                ..Default::default()
            };
            if opts.cosine && opts.cosine_product {
                // Both apply the cosine: the density then follows radiance x cos^2 (unbiased,
                // but rarely what was meant).
                eprintln!(
                    "note: --train-cosine with the cosine product samples radiance x cos^2; add \
                     --no-cosine-product for radiance x cos"
                );
            }
            let (built, learner) = builder.attach_learning(ctx, scene, renderer, settings)?;
            eprintln!("learner: {:.1} KiB beside the records", learner.bytes() as f64 / 1024.0);
            let choice = (!opts.always_guide).then(KernelChoice::new);
            Attached { built, learner: Some(learner), choice }
        }
    };
    eprintln!("guide: {:.1} ms ({})", attached.built.ms, attached.built.passes());
    Ok(Some(attached))
}

/// `cargo xtask guide`: builds the guide and writes guide.json, tags.bin, records.bin and the
/// pictures a person looks at to see where the light comes from.
pub fn run(args: &crate::cli::GuideArgs) -> Result<std::process::ExitCode> {
    use voxel::{CAUSTIC, EMITTER, LIT, OCCUPIED};
    let scene = args.scene.load()?;
    let dims = args.dims.unwrap_or(scene.settings.voxel_dims);
    let voxel = args.voxel.unwrap_or([dims[0] / 2, dims[1] / 2, dims[2] / 2]);
    crate::cli::voxel_inside(voxel, dims)?;
    let ctx = GpuContext::new()?;
    eprintln!("adapter: {}", ctx.info);
    let renderer =
        tracer::Renderer::new(&ctx, &scene, tracer::RenderSettings::new(8, 8, scene.settings.max_depth))?;
    let built = Builder::new(&ctx, args.guide_emitters)?.build(&ctx, &scene, &renderer, dims)?;
    let g = &built.guide;
    let tags = g.read_tags(&ctx)?;
    let records = g.read_irradiance_records(&ctx)?;
    let out = &args.out;
    std::fs::create_dir_all(out)?;

    let count = |f: u32| tags.count_with(f);
    let json = serde_json::json!({
        "scene": args.scene.scene.display().to_string(),
        "dims": dims,
        "bounds": { "min": g.grid.bounds.min.to_array(), "max": g.grid.bounds.max.to_array() },
        "voxel_size": g.grid.voxel_size().to_array(),
        "tags": { "O": count(OCCUPIED), "L": count(EMITTER), "P": count(LIT), "caustic": count(CAUSTIC), "empty": g.grid.count() - count(OCCUPIED) },
        "passes_ms": g.timings.iter().map(|p| (p.name.to_string(), serde_json::json!(p.ms))).collect::<serde_json::Map<_, _>>(),
        "passes_clock": g.timings.iter().map(|p| (p.name.to_string(), serde_json::json!(p.source.label()))).collect::<serde_json::Map<_, _>>(),
        "total_ms": built.ms,
        "adapter": ctx.info.to_string(),
        "files": {
            "tags.bin": "one little-endian u32 per voxel, x fastest then y then z; bits O=1, L=2, P=4, caustic=8",
            "records.bin": "16 little-endian u32 per voxel (same order); bin b = polar * 16 + azimuth is the 4-bit level at bits 4*(b%8) of word b/8",
        },
    });
    std::fs::write(out.join("guide.json"), serde_json::to_string_pretty(&json)?)?;
    std::fs::write(out.join("tags.bin"), bytemuck_bytes(&tags.bits))?;
    std::fs::write(
        out.join("records.bin"),
        bytemuck_bytes(&records.iter().flat_map(|r| r.words).collect::<Vec<_>>()),
    )?;

    pictures::tag_slices(&out.join("tags.png"), &tags)?;
    let rec = |c: [u32; 3]| records[g.grid.linear_index(c)];
    pictures::record_heat_map(
        &out.join(format!("record-{}-{}-{}.png", voxel[0], voxel[1], voxel[2])),
        &rec(voxel),
    )?;
    pictures::slice_atlas(&out.join(format!("atlas-y{}.png", voxel[1])), dims, voxel[1], rec)?;
    println!(
        "{}: O {} L {} P {} caustic {}; guide built in {:.1} ms ({})",
        out.display(),
        count(OCCUPIED),
        count(EMITTER),
        count(LIT),
        count(CAUSTIC),
        built.ms,
        built.passes()
    );
    Ok(std::process::ExitCode::SUCCESS)
}

fn bytemuck_bytes(words: &[u32]) -> Vec<u8> {
    words.iter().flat_map(|w| w.to_le_bytes()).collect()
}

mod pictures {
    //! The guide as pictures: nearest-neighbour blow-ups, viridis for record levels.
    use anyhow::Result;
    use record::IrradianceRecord;
    use std::path::Path;
    use voxel::{CAUSTIC, EMITTER, LIT, OCCUPIED, VoxelTags};

    struct Canvas {
        w: u32,
        h: u32,
        px: Vec<u8>,
    }

    impl Canvas {
        fn new(w: u32, h: u32, bg: [u8; 3]) -> Canvas {
            Canvas { w, h, px: bg.repeat((w * h) as usize) }
        }
        fn rect(&mut self, x0: u32, y0: u32, w: u32, h: u32, c: [u8; 3]) {
            for y in y0..(y0 + h).min(self.h) {
                for x in x0..(x0 + w).min(self.w) {
                    let i = 3 * (y * self.w + x) as usize;
                    self.px[i..i + 3].copy_from_slice(&c);
                }
            }
        }
        fn save(&self, path: &Path) -> Result<()> {
            eval::image::write_png_rgb8(path, self.w, self.h, &self.px)?;
            Ok(())
        }
    }

    /// Emitter white, caustic-lit cyan, directly lit yellow, occupied grey, empty dark.
    fn tag_colour(bits: u32) -> [u8; 3] {
        if bits & EMITTER != 0 {
            [255, 255, 255]
        } else if bits & CAUSTIC != 0 {
            [40, 220, 230]
        } else if bits & LIT != 0 {
            [250, 200, 40]
        } else if bits & OCCUPIED != 0 {
            [120, 120, 120]
        } else {
            [28, 28, 32]
        }
    }

    /// One X x Z picture per Y layer (bottom layer first, left to right, top to bottom).
    pub fn tag_slices(path: &Path, tags: &VoxelTags) -> Result<()> {
        let [dx, dy, dz] = tags.dims;
        let cell = (192 / dx.max(dz)).max(4);
        let cols = (dy as f32).sqrt().ceil() as u32;
        let rows = dy.div_ceil(cols);
        let (tw, th) = (dx * cell + 6, dz * cell + 6);
        let mut c = Canvas::new(cols * tw, rows * th, [0, 0, 0]);
        for y in 0..dy {
            let (ox, oy) = ((y % cols) * tw + 3, (y / cols) * th + 3);
            for z in 0..dz {
                for x in 0..dx {
                    c.rect(ox + x * cell, oy + z * cell, cell - 1, cell - 1, tag_colour(tags.get([x, y, z])));
                }
            }
        }
        c.save(path)
    }

    fn draw_record(c: &mut Canvas, ox: u32, oy: u32, cell: u32, rec: &IrradianceRecord) {
        for b in 0..record::BIN_COUNT {
            let level = rec.get(b);
            let (az, polar) = (b % 16, b / 16);
            let col = if level == 0 { [0, 0, 0] } else { eval::errormap::viridis(level as f32 / 15.0) };
            c.rect(ox + az * cell, oy + polar * cell, cell, cell, col);
        }
    }

    /// 16 azimuth bins across (phi from world +Y towards +X), 8 polar bins down (from the
    /// record pole, world +Z, to -Z; see `record::bins`); black is level 0, viridis 1..15.
    pub fn record_heat_map(path: &Path, rec: &IrradianceRecord) -> Result<()> {
        let mut c = Canvas::new(16 * 32, 8 * 32, [0, 0, 0]);
        draw_record(&mut c, 0, 0, 32, rec);
        c.save(path)
    }

    /// Every voxel of the Y layer `y` as a small heat map, laid out X across and Z down.
    pub fn slice_atlas(
        path: &Path,
        dims: [u32; 3],
        y: u32,
        rec: impl Fn([u32; 3]) -> IrradianceRecord,
    ) -> Result<()> {
        let cell = 3;
        let (tw, th) = (16 * cell + 4, 8 * cell + 4);
        let mut c = Canvas::new(dims[0] * tw, dims[2] * th, [60, 60, 60]);
        for z in 0..dims[2] {
            for x in 0..dims[0] {
                draw_record(&mut c, x * tw + 2, z * th + 2, cell, &rec([x, y, z]));
            }
        }
        c.save(path)
    }
}
