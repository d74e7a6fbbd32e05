//! Argument parsing shared by the commands.

use anyhow::Result;
use clap::{Args, Parser, Subcommand};
use glam::Vec3;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "cargo xtask", about = "voxguide: path guiding from GPU-built voxel irradiance records")]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand)]
pub enum Command {
    /// Generate the shipped scenes into scenes/ (deterministic; --check compares instead).
    Scenes {
        /// Compare the committed files with a fresh generation instead of writing.
        #[arg(long)]
        check: bool,
        #[arg(long, default_value = "scenes")]
        dir: PathBuf,
    },
    /// Print a scene's triangles, emitters, bounds, voxel dims and CPU voxelizer tag counts.
    Info {
        #[command(flatten)]
        scene: SceneArgs,
        /// Override the scene's voxel dims, as X,Y,Z.
        #[arg(long, value_parser = parse_dims)]
        dims: Option<[u32; 3]>,
    },
    /// Render a scene with the path tracer into a linear EXR (and a PNG preview beside it).
    Render(RenderArgs),
    /// Render a high-spp reference (resumable) into results/reference/.
    Reference(ReferenceArgs),
    /// The experiment: guided vs unguided, frames 1..F, several seeds, against references;
    /// writes CSVs, summary.json, plots, images and report.md.
    Reproduce(ReproduceArgs),
    /// summary.json, the plots and report.md again from the CSVs of a reproduce run (no
    /// rendering): for changes to the report, or to check that its numbers are the CSVs'.
    Report {
        /// The reproduce run's output folder.
        #[arg(long, default_value = "results")]
        out: PathBuf,
    },
    /// One EXR against another: identical bits or not, and MSE, relMSE, sRGB MSE and FLIP.
    Compare {
        /// The image measured.
        a: PathBuf,
        /// The image it is measured against (a reference, or another revision's render).
        b: PathBuf,
        /// The scene both show, rendered from its own camera: also print A's voxel-block measures
        /// against B in the scene's guide grid (`reproduce`'s block contrast and face contrast).
        #[arg(long)]
        scene: Option<PathBuf>,
    },
    /// Build the guide of a scene and write its files and pictures.
    Guide(GuideArgs),
    /// Guided == unguided on the real pipeline (the VCT or the learning guide, the scene's max depth), equal
    /// time, with the detectable bias stated; run before every committed result.
    Validate(crate::validate::ValidateArgs),
    /// Interactive progressive viewer: a window with the accumulating image, guide switch,
    /// voxel overlays, orbit / fly camera (H prints the keys); --frames N for scripts.
    View(crate::view::ViewArgs),
    /// Paths per second unguided and guided, the guides' costs against an unguided frame, and
    /// with --mitsuba SPP the same scene in Mitsuba 3 on this machine.
    Speed(crate::speed::SpeedArgs),
    /// Run the test suite (what CI runs).
    Test {
        /// Extra arguments passed to `cargo test`.
        #[arg(trailing_var_arg = true)]
        rest: Vec<String>,
    },
}

#[derive(Args, Clone)]
pub struct RenderArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Samples (frames of one path per pixel).
    #[arg(long, default_value_t = 64)]
    pub spp: u32,
    /// Image size as WxH.
    #[arg(long, default_value = "512x512", value_parser = parse_size)]
    pub size: (u32, u32),
    #[arg(long, default_value_t = 0)]
    pub seed: u32,
    /// Path segments; the scene's setting by default.
    #[arg(long)]
    pub max_depth: Option<u32>,
    /// Output EXR; the PNG preview is written beside it.
    #[arg(long)]
    pub out: PathBuf,
    /// Preview exposure in stops.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub exposure: f32,
    /// Path guiding: off, records built by voxel cone tracing (vct), or records that learn
    /// from the path tracer's samples with the VCT records as prior (learn).
    #[arg(long, value_enum, default_value_t = GuideMode::Off)]
    pub guide: GuideMode,
    /// Probability of sampling the guide at a vertex with a non-empty record (learn: until a
    /// voxel has learned its own).
    #[arg(long, default_value_t = 0.5)]
    pub alpha: f32,
    /// Emitters' own radiance in the guide: auto (on when the scene has a dielectric), on, off.
    #[arg(long, value_enum, default_value_t = crate::guide::EmitterPolicy::Auto)]
    pub guide_emitters: crate::guide::EmitterPolicy,
    /// With --guide learn: learn incident radiance times cosine instead of radiance alone.
    #[arg(long)]
    pub train_cosine: bool,
    /// With --guide learn: sample each bin by its weight alone, not times the cosine of its
    /// centre with the vertex's axis normal.
    #[arg(long)]
    pub no_cosine_product: bool,
    /// With --guide learn: train every vertex on its path's own radiance, not on the next
    /// vertex's learned irradiance (the bootstrapped target).
    #[arg(long)]
    pub no_bootstrap: bool,
    /// With --guide learn: sample the guide in every frame (by default a frame runs the
    /// unguided kernel when the guide's measured variance x time is the worse).
    #[arg(long)]
    pub always_guide: bool,
    /// With --guide learn: also write the learned mixture weight of each pixel's first hit
    /// (its voxel and axis) as a PNG, and print the pixels' shares per weight.
    #[arg(long)]
    pub alpha_map: Option<std::path::PathBuf>,
    /// The sub-pixel positions of the frames' camera rays.
    #[arg(long, value_enum, default_value_t = Pixels::Stratified)]
    pub pixels: Pixels,
}

/// Where each frame's camera ray goes in its pixel (`tracer::PixelSampler`).
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Default)]
pub enum Pixels {
    /// Two independent Owen-scrambled Sobol streams per pixel: an edge's or an emitter's
    /// silhouette converges much faster; each frame is still unbiased.
    #[default]
    Stratified,
    /// An independent uniform point per pixel and frame (Mitsuba's `independent` sampler).
    Independent,
}

impl Pixels {
    pub fn sampler(self) -> tracer::PixelSampler {
        match self {
            Pixels::Stratified => tracer::PixelSampler::Stratified,
            Pixels::Independent => tracer::PixelSampler::Independent,
        }
    }
}

/// The estimator's direction sampling: BSDF only, the poster's VCT records (built once), or
/// records that learn from the path tracer's own samples after every frame, with the VCT
/// records as their prior.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq)]
pub enum GuideMode {
    Off,
    Vct,
    Learn,
}

impl RenderArgs {
    pub fn guide_options(&self) -> crate::guide::GuideOptions {
        crate::guide::GuideOptions {
            mode: self.guide,
            alpha: self.alpha,
            emitters: self.guide_emitters,
            cosine: self.train_cosine,
            cosine_product: !self.no_cosine_product,
            bootstrap: !self.no_bootstrap,
            always_guide: self.always_guide,
        }
    }
}

impl ReferenceArgs {
    pub fn guide_options(&self) -> crate::guide::GuideOptions {
        crate::guide::GuideOptions {
            mode: self.guide,
            alpha: self.alpha,
            emitters: self.guide_emitters,
            cosine: self.train_cosine,
            cosine_product: !self.no_cosine_product,
            bootstrap: !self.no_bootstrap,
            always_guide: self.always_guide,
        }
    }
}

impl ReproduceArgs {
    /// The guide options of the guided modes (each mode sets its own `mode`).
    pub fn guide_options(&self) -> crate::guide::GuideOptions {
        crate::guide::GuideOptions {
            mode: GuideMode::Off,
            alpha: self.alpha,
            emitters: self.guide_emitters,
            cosine: self.train_cosine,
            cosine_product: !self.no_cosine_product,
            bootstrap: !self.no_bootstrap,
            always_guide: self.always_guide,
        }
    }
}

#[derive(Args, Clone)]
pub struct ReferenceArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Samples per pixel; the scene's `reference_spp` by default.
    #[arg(long)]
    pub spp: Option<u32>,
    #[arg(long, default_value = "1024x1024", value_parser = parse_size)]
    pub size: (u32, u32),
    #[arg(long, default_value_t = 1_000_000)]
    pub seed: u32,
    /// Frames between checkpoints.
    #[arg(long, default_value_t = 32)]
    pub chunk: u32,
    #[arg(long, default_value = "results/reference")]
    pub dir: PathBuf,
    /// The estimator: unguided, guided by the VCT records, or by learning records (unbiased
    /// all, the guided ones less noisy where the light comes through a dielectric). A learn
    /// checkpoint resumes with a guide that learns again from its prior: still unbiased, but
    /// not the bits of an uninterrupted run.
    #[arg(long, value_enum, default_value_t = GuideMode::Off)]
    pub guide: GuideMode,
    /// Probability of sampling the guide (with --guide vct or learn).
    #[arg(long, default_value_t = 0.5)]
    pub alpha: f32,
    /// Emitters' own radiance in the guide (with --guide vct or learn).
    #[arg(long, value_enum, default_value_t = crate::guide::EmitterPolicy::Auto)]
    pub guide_emitters: crate::guide::EmitterPolicy,
    /// With --guide learn: learn incident radiance times cosine.
    #[arg(long)]
    pub train_cosine: bool,
    /// With --guide learn: sample each bin by its weight alone (no cosine product).
    #[arg(long)]
    pub no_cosine_product: bool,
    /// With --guide learn: train every vertex on its path's own radiance, not on the next
    /// vertex's learned irradiance (the bootstrapped target).
    #[arg(long)]
    pub no_bootstrap: bool,
    /// With --guide learn: sample the guide in every frame.
    #[arg(long)]
    pub always_guide: bool,
    /// Resume a checkpoint that another renderer revision started; the reference then lists
    /// every revision whose samples it holds.
    #[arg(long)]
    pub force_resume: bool,
}

#[derive(Args, Clone)]
pub struct ReproduceArgs {
    /// Image side (square images, as in the poster).
    #[arg(long, default_value_t = 1024)]
    pub size: u32,
    #[arg(long, default_value_t = 30)]
    pub frames: u32,
    #[arg(long, default_value_t = 3)]
    pub seeds: u32,
    /// Scene names (scenes/<name>.glb) or files, comma-separated.
    #[arg(long, default_value = "cornell-wall,underwater,door-ajar")]
    pub scenes: String,
    /// Make missing references first (otherwise they are an error naming the command); guided
    /// (`reference --guide vct`) for scenes with a dielectric, unguided otherwise.
    #[arg(long)]
    pub make_reference: bool,
    /// Samples per pixel of references made with --make-reference (default: the scene's).
    #[arg(long)]
    pub reference_spp: Option<u32>,
    /// Where references live (default: OUT/reference).
    #[arg(long)]
    pub reference_dir: Option<PathBuf>,
    /// Probability of sampling the guide at a vertex with a non-empty record.
    #[arg(long, default_value_t = 0.5)]
    pub alpha: f32,
    /// Emitters' own radiance in the guide: auto (on when the scene has a dielectric), on, off.
    #[arg(long, value_enum, default_value_t = crate::guide::EmitterPolicy::Auto)]
    pub guide_emitters: crate::guide::EmitterPolicy,
    /// The learn mode learns incident radiance times cosine.
    #[arg(long)]
    pub train_cosine: bool,
    /// The learn mode samples each bin by its weight alone (no cosine product).
    #[arg(long)]
    pub no_cosine_product: bool,
    /// With --guide learn: train every vertex on its path's own radiance, not on the next
    /// vertex's learned irradiance (the bootstrapped target).
    #[arg(long)]
    pub no_bootstrap: bool,
    /// The learn mode samples the guide in every frame (by default a frame runs the unguided
    /// kernel when the guide's measured variance x time is the worse).
    #[arg(long)]
    pub always_guide: bool,
    /// The sub-pixel positions of the frames' camera rays, in every mode.
    #[arg(long, value_enum, default_value_t = Pixels::Stratified)]
    pub pixels: Pixels,
    #[arg(long, default_value = "results")]
    pub out: PathBuf,
    /// A first look in about 2 minutes on lavapipe: 256 x 256, 8 frames, 1 seed, 128-spp
    /// references made on the fly; writes results-quick/ (not the committed results/) and
    /// overrides --size, --frames, --seeds, --make-reference and --reference-spp.
    #[arg(long)]
    pub quick: bool,
}

#[derive(Args, Clone)]
pub struct GuideArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Voxel dims X,Y,Z (the scene's setting by default).
    #[arg(long, value_parser = parse_dims)]
    pub dims: Option<[u32; 3]>,
    /// Emitters' own radiance in the guide: auto (on when the scene has a dielectric), on, off.
    #[arg(long, value_enum, default_value_t = crate::guide::EmitterPolicy::Auto)]
    pub guide_emitters: crate::guide::EmitterPolicy,
    /// Also draw this voxel's record as a heat map, as I,J,K.
    #[arg(long, value_parser = parse_dims_zero)]
    pub voxel: Option<[u32; 3]>,
    #[arg(long)]
    pub out: PathBuf,
}

pub fn parse_dims_zero(s: &str) -> Result<[u32; 3], String> {
    let v = numbers(s, 3)?;
    if v.iter().any(|&x| x < 0.0 || x.fract() != 0.0) {
        return Err(format!("expected three non-negative integers, got '{s}'"));
    }
    Ok([v[0] as u32, v[1] as u32, v[2] as u32])
}

pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s.split_once(['x', 'X']).unwrap_or((s, s));
    match (w.trim().parse::<u32>(), h.trim().parse::<u32>()) {
        (Ok(w), Ok(h)) if (1..=16384).contains(&w) && (1..=16384).contains(&h) => Ok((w, h)),
        _ => Err(format!("size must be WxH (or N) with sides in 1..=16384, got '{s}'")),
    }
}

/// How a command gets its scene.
#[derive(Args, Clone)]
pub struct SceneArgs {
    /// A glTF 2.0 file (.gltf or .glb) in the README's material encoding.
    #[arg(long)]
    pub scene: PathBuf,
    /// Camera as EX,EY,EZ,TX,TY,TZ,FOV_DEGREES (eye, target, vertical field of view); needed
    /// when the file has none, and replaces the file's camera otherwise.
    #[arg(long, value_parser = parse_camera)]
    pub camera: Option<scene::Camera>,
    /// Ignore unsupported features that would change the image (textures, metals, ...).
    #[arg(long)]
    pub lenient: bool,
}

impl SceneArgs {
    pub fn load(&self) -> Result<scene::Scene> {
        let opts = scene::LoadOptions { camera: self.camera, lenient: self.lenient };
        let s = scene::load(&self.scene, &opts)?;
        for w in &s.warnings {
            eprintln!("warning: {}: {w}", self.scene.display());
        }
        Ok(s)
    }
}

/// An argument that is well-formed for clap but wrong for the program.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct BadArgument(pub String);

fn numbers(s: &str, n: usize) -> Result<Vec<f32>, String> {
    let v: Result<Vec<f32>, _> = s.split(',').map(|x| x.trim().parse::<f32>()).collect();
    match v {
        Ok(v) if v.len() == n && v.iter().all(|x| x.is_finite()) => Ok(v),
        _ => Err(format!("expected {n} comma-separated finite numbers, got '{s}'")),
    }
}

pub fn parse_dims(s: &str) -> Result<[u32; 3], String> {
    let v = numbers(s, 3)?;
    if v.iter().any(|&x| x < 1.0 || x > 256.0 || x.fract() != 0.0) {
        return Err(format!("voxel dims must be integers in 1..=256, got '{s}'"));
    }
    Ok([v[0] as u32, v[1] as u32, v[2] as u32])
}

pub fn parse_camera(s: &str) -> Result<scene::Camera, String> {
    let v = numbers(s, 7)?;
    let (eye, target) = (Vec3::new(v[0], v[1], v[2]), Vec3::new(v[3], v[4], v[5]));
    let dir = target - eye;
    if dir.length() == 0.0 || !(v[6] > 0.0 && v[6] < 180.0) {
        return Err("the camera needs eye != target and 0 < fov < 180".into());
    }
    // Looking straight up or down: pick another up vector.
    let up = if dir.normalize().y.abs() > 0.999 { Vec3::Z } else { Vec3::Y };
    Ok(scene::Camera::look_at(eye, target, up, v[6].to_radians()))
}

pub fn run(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        Command::Scenes { check, dir } => crate::scenes::run(&dir, check),
        Command::Info { scene, dims } => crate::info::run(&scene, dims),
        Command::Render(r) => r.check().map_err(Into::into).and_then(|()| crate::render::run(&r)),
        Command::Reference(r) => r.check().map_err(Into::into).and_then(|()| crate::reference::run(&r)),
        Command::Reproduce(r) => {
            let r = r.resolved();
            r.check().map_err(Into::into).and_then(|()| crate::reproduce::run(&r))
        }
        Command::Report { out } => crate::reproduce::report(&out),
        Command::Compare { a, b, scene } => crate::compare::run(&a, &b, scene.as_deref()),
        Command::Guide(g) => g.check().map_err(Into::into).and_then(|()| crate::guide::run(&g)),
        Command::Test { rest } => crate::test::run(&rest),
        Command::Speed(s) => crate::speed::run(&s),
        Command::View(v) => v.check().map_err(Into::into).and_then(|()| crate::view::run(&v)),
        Command::Validate(v) => crate::validate::run(&v),
    }
}

// Argument checks. Each command's arguments are checked before it loads a scene or touches
// the GPU: a value that clap accepts but the program cannot use (0 spp, alpha 1.5, an output
// that cannot be written) is one line and exit code 2 at once, not a black image, a NaN rate
// or a failure after the whole render.

impl RenderArgs {
    pub fn check(&self) -> Result<(), BadArgument> {
        at_least_1("--spp", self.spp)?;
        if let Some(d) = self.max_depth {
            within("--max-depth", d, MAX_DEPTH)?;
        }
        probability("--alpha", self.alpha)?;
        finite("--exposure", self.exposure)?;
        if let Some(p) = &self.alpha_map {
            if self.guide != GuideMode::Learn {
                return Err(BadArgument("--alpha-map needs --guide learn (only it learns alphas)".into()));
            }
            writable_file("--alpha-map", p)?;
        }
        let preview = self.out.with_extension("png");
        if preview == self.out {
            return Err(BadArgument(format!(
                "--out {}: the PNG preview would overwrite it; name an .exr",
                self.out.display()
            )));
        }
        writable_file("--out", &self.out)
    }
}

impl ReferenceArgs {
    pub fn check(&self) -> Result<(), BadArgument> {
        if let Some(spp) = self.spp {
            at_least_1("--spp", spp)?;
        }
        at_least_1("--chunk", self.chunk)?;
        probability("--alpha", self.alpha)?;
        writable_dir("--dir", &self.dir)
    }
}

impl ReproduceArgs {
    pub fn check(&self) -> Result<(), BadArgument> {
        within("--size", self.size, 1..=16384)?;
        at_least_1("--frames", self.frames)?;
        at_least_1("--seeds", self.seeds)?;
        if let Some(spp) = self.reference_spp {
            at_least_1("--reference-spp", spp)?;
        }
        probability("--alpha", self.alpha)?;
        for name in self.scenes.split(',').map(str::trim) {
            reproduce_scene_exists(name)?;
        }
        writable_dir("--out", &self.out)?;
        match (&self.reference_dir, self.make_reference) {
            (Some(dir), true) => writable_dir("--reference-dir", dir),
            _ => Ok(()),
        }
    }
}

impl GuideArgs {
    pub fn check(&self) -> Result<(), BadArgument> {
        if let (Some(v), Some(d)) = (self.voxel, self.dims) {
            voxel_inside(v, d)?;
        }
        writable_dir("--out", &self.out)
    }
}

/// `--voxel` names a voxel of the grid.
pub fn voxel_inside(voxel: [u32; 3], dims: [u32; 3]) -> Result<(), BadArgument> {
    if voxel.iter().zip(&dims).any(|(v, d)| v >= d) {
        return Err(BadArgument(format!("--voxel {voxel:?} is outside the grid {dims:?}")));
    }
    Ok(())
}

/// The range of `max_depth` a scene's settings may give (`scene::settings`).
const MAX_DEPTH: std::ops::RangeInclusive<u32> = 1..=1024;

fn at_least_1(flag: &str, value: u32) -> Result<(), BadArgument> {
    within(flag, value, 1..=u32::MAX)
}

fn within(flag: &str, value: u32, range: std::ops::RangeInclusive<u32>) -> Result<(), BadArgument> {
    if range.contains(&value) {
        return Ok(());
    }
    let (lo, hi) = (range.start(), range.end());
    Err(BadArgument(match *hi {
        u32::MAX => format!("{flag} must be at least {lo}, got {value}"),
        _ => format!("{flag} must be in {lo}..={hi}, got {value}"),
    }))
}

/// A probability: finite and in [0, 1] (NaN fails the range test too).
fn probability(flag: &str, value: f32) -> Result<(), BadArgument> {
    if (0.0..=1.0).contains(&value) {
        Ok(())
    } else {
        Err(BadArgument(format!("{flag} must be a probability in [0, 1], got {value}")))
    }
}

fn finite(flag: &str, value: f32) -> Result<(), BadArgument> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(BadArgument(format!("{flag} must be a finite number, got {value}")))
    }
}

/// A scene of `reproduce --scenes`: a file as given, or `scenes/NAME.glb` (the two places
/// reproduce looks), so that a typo ends here and not after the GPU is set up.
fn reproduce_scene_exists(name: &str) -> Result<(), BadArgument> {
    if !name.is_empty() && crate::scenes::scene_path(name).is_file() {
        return Ok(());
    }
    Err(BadArgument(format!("--scenes: no scene '{name}' (neither a file nor scenes/{name}.glb)")))
}

/// An output file: not a folder, and its folder writable ([`writable_dir`]).
fn writable_file(flag: &str, file: &Path) -> Result<(), BadArgument> {
    if file.file_name().is_none() || file.is_dir() {
        return Err(BadArgument(format!("{flag} {} must name a file, not a folder", file.display())));
    }
    writable_in(flag, file, file.parent().unwrap_or(Path::new("")))
}

/// An output folder that exists or can be made, and can be written: tried by creating and
/// removing a file in its nearest existing ancestor (the folders below that are made when the
/// output is written, so a failed check leaves nothing behind).
fn writable_dir(flag: &str, dir: &Path) -> Result<(), BadArgument> {
    writable_in(flag, dir, dir)
}

/// [`writable_dir`] for `dir`, naming `arg` (the argument as given) in the message.
fn writable_in(flag: &str, arg: &Path, dir: &Path) -> Result<(), BadArgument> {
    let here = |p: &'_ Path| if p.as_os_str().is_empty() { PathBuf::from(".") } else { p.to_path_buf() };
    let existing = dir.ancestors().map(here).find(|p| p.exists()).unwrap_or_else(|| PathBuf::from("."));
    let fail = |why: String| BadArgument(format!("{flag} {}: cannot write there: {why}", arg.display()));
    if !existing.is_dir() {
        return Err(fail(format!("{} is not a folder", existing.display())));
    }
    let probe = existing.join(format!(".voxguide-write-test-{}", std::process::id()));
    std::fs::File::create(&probe).map_err(|e| fail(format!("{}: {e}", existing.display())))?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}
