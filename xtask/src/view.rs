//! `cargo xtask view`: an interactive progressive viewer. A window shows the accumulating
//! image of the same path tracer and guide that `render` uses (one `tracer::Renderer`, the
//! guide from `crate::guide`), tone-mapped exactly like `render`'s PNG preview; keys switch
//! the guide, draw the guide's voxels over the image and save what is on screen.
//!
//! With `--frames N` it renders N frames, presents each, optionally saves a screenshot read
//! back from the presented surface texture (the window's own pixels), and exits 0: the mode
//! the tests and scripts use.

mod app;
mod camera;
mod display;
pub(crate) mod overlay;
mod session;

use crate::cli::{BadArgument, GuideMode, SceneArgs};
use anyhow::Result;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args, Clone)]
pub struct ViewArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Image size as WxH (the window's inner size).
    #[arg(long, default_value = "256x256", value_parser = crate::cli::parse_size)]
    pub size: (u32, u32),
    #[arg(long, default_value_t = 0)]
    pub seed: u32,
    /// Path segments; the scene's setting by default.
    #[arg(long)]
    pub max_depth: Option<u32>,
    /// Path guiding at start (G switches it): off, or records built by voxel cone tracing.
    #[arg(long, value_enum, default_value_t = GuideMode::Off)]
    pub guide: GuideMode,
    /// Probability of sampling the guide at a vertex with a non-empty record.
    #[arg(long, default_value_t = 0.5)]
    pub alpha: f32,
    /// Emitters' own radiance in the guide: auto (on when the scene has a dielectric), on, off.
    #[arg(long, value_enum, default_value_t = crate::guide::EmitterPolicy::Auto)]
    pub guide_emitters: crate::guide::EmitterPolicy,
    /// Overlays shown at start, comma-separated (keys 1, 2, 3 toggle them).
    #[arg(long, value_enum, value_delimiter = ',')]
    pub overlay: Vec<overlay::Kind>,
    /// No text (spp, ms, FPS) drawn into the image; the window title still has it.
    #[arg(long)]
    pub no_text: bool,
    /// Render this many frames, then exit 0 (non-interactive: for tests and scripts).
    #[arg(long)]
    pub frames: Option<u32>,
    /// With --frames: save the window's pixels after the last frame as this PNG.
    #[arg(long, requires = "frames")]
    pub screenshot: Option<PathBuf>,
    /// Folder for the EXR + PNG pairs that the P key saves.
    #[arg(long, default_value = "view")]
    pub out: PathBuf,
}

impl ViewArgs {
    /// The checks `render` makes, before any window, scene or GPU work.
    pub fn check(&self) -> Result<(), BadArgument> {
        let bad = |m: String| Err(BadArgument(m));
        if let Some(d) = self.max_depth.filter(|d| !(1..=1024).contains(d)) {
            return bad(format!("--max-depth must be in 1..=1024, got {d}"));
        }
        if !(0.0..=1.0).contains(&self.alpha) {
            return bad(format!("--alpha must be a probability in [0, 1], got {}", self.alpha));
        }
        if self.frames == Some(0) {
            return bad("--frames must be at least 1, got 0".into());
        }
        if self.guide == crate::cli::GuideMode::Learn {
            return bad("the viewer shows --guide off and vct; learn is not in it yet (use render)".into());
        }
        match &self.screenshot {
            Some(p) if p.extension().is_none_or(|e| !e.eq_ignore_ascii_case("png")) => {
                bad(format!("--screenshot {}: name a .png file", p.display()))
            }
            _ => Ok(()),
        }
    }
}

/// Opens the window's event loop first (no display is exit 2 before any scene or GPU work),
/// then the scene, the GPU and the renderer, and runs the viewer until it closes.
pub fn run(args: &ViewArgs) -> Result<ExitCode> {
    let event_loop = open_event_loop()?;
    let scene = args.scene.load()?;
    let ctx = gpu::GpuContext::new()?;
    eprintln!("adapter: {}", ctx.info);
    let session = session::Session::new(&ctx, &scene, args)?;
    let mut app = app::App::new(session, &ctx, args);
    if args.frames.is_none() {
        eprintln!("{}", app::KEYS);
    }
    event_loop.run_app(&mut app).map_err(|e| anyhow::anyhow!("the window's event loop: {e}"))?;
    app.finish()
}

/// The event loop, or a one-line [`BadArgument`] (exit code 2) when there is no display.
fn open_event_loop() -> Result<winit::event_loop::EventLoop<()>, BadArgument> {
    let set = |v: &str| std::env::var_os(v).is_some_and(|s| !s.is_empty());
    if !set("DISPLAY") && !set("WAYLAND_DISPLAY") {
        return Err(BadArgument(
            "view needs a display: neither DISPLAY nor WAYLAND_DISPLAY is set (for a headless run use \
             `xvfb-run cargo xtask view ...`, or `cargo xtask render`)"
                .into(),
        ));
    }
    winit::event_loop::EventLoop::new().map_err(|e| {
        // winit's OS errors start with its own source location: keep the message only.
        let full = e.to_string().replace('\n', " ");
        let why = full.split_once(".rs:").and_then(|(_, r)| r.split_once(": ")).map_or(&*full, |(_, m)| m);
        let name = ["WAYLAND_DISPLAY", "DISPLAY"]
            .iter()
            .find_map(|v| std::env::var(v).ok().filter(|s| !s.is_empty()));
        BadArgument(format!("view cannot open the display {}: {why}", name.unwrap_or_default()))
    })
}
