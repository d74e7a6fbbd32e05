//! The viewer's tracing state: one `tracer::Renderer` (the `render` command's), the guide
//! built by `crate::guide::Builder` the first time it is needed, and the guide mode.

use super::ViewArgs;
use crate::cli::GuideMode;
use crate::guide::{Builder, Built, EmitterPolicy};
use anyhow::{Context, Result};
use gpu::GpuContext;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A built guide and the CPU copies of its tags and records that the overlays draw.
pub struct GuideData {
    pub built: Built,
    pub tags: voxel::VoxelTags,
    pub records: Vec<record::IrradianceRecord>,
}

pub struct Session<'a> {
    ctx: &'a GpuContext,
    pub scene: &'a scene::Scene,
    pub renderer: tracer::Renderer<'a>,
    pub guide: Option<GuideData>,
    pub mode: GuideMode,
    pub alpha: f32,
    policy: EmitterPolicy,
    scene_file: PathBuf,
    /// Files saved so far (numbers the next pair).
    saved: u32,
}

impl<'a> Session<'a> {
    /// The renderer `render` would make for these arguments, guided through
    /// [`Builder::attach`] when `--guide vct`.
    pub fn new(ctx: &'a GpuContext, scene: &'a scene::Scene, args: &ViewArgs) -> Result<Self> {
        let (w, h) = args.size;
        let mut settings =
            tracer::RenderSettings::new(w, h, args.max_depth.unwrap_or(scene.settings.max_depth));
        settings.seed = args.seed;
        let renderer = tracer::Renderer::new(ctx, scene, settings)?;
        let mut s = Session {
            ctx,
            scene,
            renderer,
            guide: None,
            mode: GuideMode::Off,
            alpha: args.alpha,
            policy: args.guide_emitters,
            scene_file: args.scene.scene.clone(),
            saved: 0,
        };
        if args.guide == GuideMode::Vct {
            s.set_mode(GuideMode::Vct)?;
        }
        Ok(s)
    }

    /// Builds the guide if it is not built yet; `attach` hands it to the renderer as
    /// [`Builder::attach`] does (an overlay alone builds it without switching guiding on).
    fn ensure_guide(&mut self, attach: bool) -> Result<&GuideData> {
        match &self.guide {
            Some(g) if attach => {
                self.renderer.set_guiding(Some(&crate::guide::guiding(&g.built, self.alpha)))?;
            }
            Some(_) => {}
            None => {
                let builder = Builder::new(self.ctx, self.policy)?;
                let built = if attach {
                    builder.attach(self.ctx, self.scene, &mut self.renderer, self.alpha)?
                } else {
                    builder.build(self.ctx, self.scene, &self.renderer, self.scene.settings.voxel_dims)?
                };
                eprintln!("guide: {:.1} ms ({})", built.ms, built.passes());
                let tags = built.guide.read_tags(self.ctx)?;
                let records = built.guide.read_irradiance_records(self.ctx)?;
                self.guide = Some(GuideData { built, tags, records });
            }
        }
        Ok(self.guide.as_ref().expect("built above"))
    }

    /// The guide for the overlays, built on first use.
    pub fn guide_data(&mut self) -> Result<&GuideData> {
        self.ensure_guide(false)
    }

    /// Switches the estimator; the accumulation restarts (its samples came from the other).
    pub fn set_mode(&mut self, mode: GuideMode) -> Result<()> {
        match mode {
            GuideMode::Vct => {
                self.ensure_guide(true)?;
            }
            GuideMode::Off => {
                self.renderer.set_guiding(None)?;
            }
            GuideMode::Learn => {
                anyhow::bail!("the viewer has no learn mode yet (ViewArgs::check refuses it)")
            }
        }
        self.mode = mode;
        Ok(())
    }

    pub fn mode_name(&self) -> &'static str {
        match self.mode {
            GuideMode::Off => "off",
            GuideMode::Vct => "vct",
            GuideMode::Learn => "learn",
        }
    }

    /// The accumulation's mean, the image `render` writes after as many frames.
    pub fn mean(&self) -> Result<eval::RgbImage> {
        let acc = self.renderer.accumulation()?;
        Ok(eval::RgbImage::new(acc.width, acc.height, acc.mean()))
    }

    /// Writes the current mean as `<out>/<scene>-<n>.exr` (with `render`'s metadata keys that
    /// apply) and its PNG preview beside it; returns the EXR's path.
    pub fn save(&mut self, dir: &Path, img: &eval::RgbImage) -> Result<PathBuf> {
        let stem = self.scene_file.file_stem().map_or("view".into(), |s| s.to_string_lossy());
        self.saved += 1;
        let exr = dir.join(format!("{stem}-{:03}.exr", self.saved));
        let cam = self.camera();
        let target = cam.position + cam.forward;
        let s = &self.renderer.settings;
        let meta = BTreeMap::from([
            ("scene".into(), self.scene_file.display().to_string()),
            ("spp".into(), self.renderer.next_frame().to_string()),
            ("seed".into(), s.seed.to_string()),
            ("max_depth".into(), s.max_depth.to_string()),
            ("guide".into(), self.mode_name().into()),
            ("alpha".into(), self.alpha.to_string()),
            ("camera".into(), super::camera::as_argument(&cam, target)),
            ("adapter".into(), self.ctx.info.name.clone()),
        ]);
        eval::write_exr(&exr, img, &meta).context("writing the EXR")?;
        eval::write_png_preview(&exr.with_extension("png"), img, 0.0)?;
        Ok(exr)
    }

    /// The camera the renderer uses now.
    pub fn camera(&self) -> scene::Camera {
        self.renderer.settings.camera.unwrap_or(self.scene.camera)
    }
}
