//! The window and its events (winit 0.30's `ApplicationHandler`): every redraw traces one
//! frame, reads the mean back, tone-maps it with the PNG preview's function, draws the
//! overlays and presents it; keys and the mouse change the view between frames.

use super::ViewArgs;
use super::camera::Controller;
use super::display::{Display, Presented, Shot};
use super::overlay::{self, Canvas, Kind, Picker, Primary};
use super::session::Session;
use crate::cli::GuideMode;
use anyhow::Result;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Instant;
use winit::application::ApplicationHandler;
use winit::event::{ElementState, KeyEvent, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::ActiveEventLoop;
use winit::keyboard::{KeyCode, PhysicalKey};
use winit::window::{Window, WindowId};

pub const KEYS: &str = "view keys: left drag orbit | W A S D fly, Q E down/up | wheel dolly | \
G guide off <-> vct | 1 voxel tags | 2 per-voxel alpha | 3 record under the cursor | R reset | \
Space pause | P save EXR + PNG | C print the camera (--camera) | H this help | Esc quit";

/// Frame rate and cost, smoothed over the last few frames.
#[derive(Default)]
struct Rate {
    last: Option<Instant>,
    fps: f64,
    ms: f64,
    frames: u32,
    total_ms: f64,
}

impl Rate {
    fn add(&mut self, gpu_ms: f64) {
        let now = Instant::now();
        if let Some(dt) = self.last.map(|t| now.duration_since(t).as_secs_f64()) {
            let fps = 1.0 / dt.max(1e-6);
            self.fps = if self.fps == 0.0 { fps } else { 0.7 * self.fps + 0.3 * fps };
        }
        self.last = Some(now);
        self.ms = gpu_ms;
        self.frames += 1;
        self.total_ms += gpu_ms;
    }
}

pub struct App<'a> {
    session: Session<'a>,
    ctx: &'a gpu::GpuContext,
    size: (u32, u32),
    display: Option<Display>,
    controller: Controller,
    /// The controller moved since the renderer last got its camera.
    moved: bool,
    overlays: Vec<Kind>,
    text: bool,
    frames: Option<u32>,
    screenshot: Option<PathBuf>,
    out: PathBuf,
    picker: Option<Picker>,
    /// Each pixel's first hit for the current camera, computed when an overlay needs it.
    primaries: Option<Vec<Primary>>,
    cursor: Option<(f64, f64)>,
    dragging: bool,
    /// Space stops tracing (and the busy redraws) until it is pressed again or the view changes.
    paused: bool,
    rate: Rate,
    error: Option<anyhow::Error>,
}

impl<'a> App<'a> {
    pub fn new(session: Session<'a>, ctx: &'a gpu::GpuContext, args: &ViewArgs) -> App<'a> {
        let controller = Controller::new(&session.camera(), &session.scene.bounds);
        App {
            session,
            ctx,
            size: args.size,
            display: None,
            controller,
            moved: false,
            overlays: args.overlay.clone(),
            text: !args.no_text,
            frames: args.frames,
            screenshot: args.screenshot.clone(),
            out: args.out.clone(),
            picker: None,
            primaries: None,
            cursor: None,
            dragging: false,
            paused: false,
            rate: Rate::default(),
            error: None,
        }
    }

    /// The run's result once the event loop has returned.
    pub fn finish(self) -> Result<ExitCode> {
        if let Some(e) = self.error {
            return Err(e);
        }
        let spp = self.session.renderer.next_frame();
        if let Some(n) = self.frames.filter(|&n| spp < n) {
            anyhow::bail!("the window closed after {spp} of {n} frames");
        }
        let (r, (w, h)) = (&self.rate, self.size);
        let ms = r.total_ms / r.frames.max(1) as f64;
        println!(
            "{spp} spp at {w}x{h} on screen; {} frames traced, {ms:.2} ms/frame GPU, {:.1} FPS",
            r.frames, r.fps
        );
        Ok(ExitCode::SUCCESS)
    }

    fn fail(&mut self, event_loop: &ActiveEventLoop, e: anyhow::Error) {
        self.error.get_or_insert(e);
        event_loop.exit();
    }

    fn open(&mut self, event_loop: &ActiveEventLoop) -> Result<()> {
        let (w, h) = self.size;
        let attrs = Window::default_attributes()
            .with_title("voxguide view")
            .with_inner_size(winit::dpi::PhysicalSize::new(w, h));
        let window = event_loop
            .create_window(attrs)
            .map_err(|e| crate::cli::BadArgument(format!("view cannot open a window: {e}")))?;
        self.display = Some(Display::new(self.ctx, Arc::new(window), self.size)?);
        Ok(())
    }

    /// One redraw: a new frame unless `--frames` are done, then the picture on screen.
    fn step(&mut self, event_loop: &ActiveEventLoop) -> Result<()> {
        if std::mem::take(&mut self.moved) {
            self.session.renderer.set_camera(self.controller.camera());
            self.primaries = None;
            self.paused = false;
        }
        if !self.paused && self.frames.is_none_or(|n| self.session.renderer.next_frame() < n) {
            let f = self.session.renderer.render_frame()?;
            self.rate.add(f.gpu_ms);
        }
        let done = self.frames.is_some_and(|n| self.session.renderer.next_frame() >= n);
        let img = self.session.mean()?;
        let canvas = self.decorate(eval::image::to_srgb8(&img, 0.0))?;
        let shot = done && self.screenshot.is_some();
        match self.display.as_mut().expect("open").present(self.ctx, &canvas.px, shot)? {
            Presented::Skipped => {}
            Presented::Shown if done => event_loop.exit(),
            Presented::Shown => {}
            Presented::Shot(s) => {
                self.save_shot(&s)?;
                event_loop.exit();
            }
        }
        let title = format!("voxguide view: {}", self.status());
        let window = &self.display.as_ref().expect("open").window;
        window.set_title(&title);
        if !self.paused {
            window.request_redraw();
        }
        Ok(())
    }

    fn save_shot(&self, s: &Shot) -> Result<()> {
        let path = self.screenshot.as_ref().expect("asked for");
        eval::image::write_png_rgb8(path, s.w, s.h, &s.rgb)?;
        println!("screenshot of the window ({}x{}): {}", s.w, s.h, path.display());
        Ok(())
    }

    fn status(&self) -> String {
        let r = &self.rate;
        let spp = self.session.renderer.next_frame();
        let paused = if self.paused { " paused" } else { "" };
        format!("{spp} spp {:.1} ms {:.1} fps {}{paused}", r.ms, r.fps, self.session.mode_name())
    }

    /// The overlays that are on and the status line, over the tone-mapped image.
    fn decorate(&mut self, rgb: Vec<u8>) -> Result<Canvas> {
        let (w, h) = self.size;
        let mut c = Canvas { w, h, px: rgb };
        if !self.overlays.is_empty() {
            self.draw_guide(&mut c)?;
        }
        if self.text {
            c.text(1, 1, overlay::text_scale(w), &self.status());
        }
        Ok(c)
    }

    fn draw_guide(&mut self, c: &mut Canvas) -> Result<()> {
        let g = self.session.guide_data()?;
        let grid = g.built.guide.grid;
        if self.primaries.is_none() {
            let picker = self.picker.get_or_insert_with(|| Picker::new(self.session.scene));
            self.primaries = Some(picker.primaries(&self.session.camera(), self.size, &grid));
        }
        let (alpha, cursor) = (self.session.alpha, self.cursor_pixel());
        let (g, p) = (self.session.guide_data()?, self.primaries.as_deref().expect("just made"));
        if self.overlays.contains(&Kind::Tags) {
            overlay::tags(c, p, &g.tags);
        }
        if self.overlays.contains(&Kind::Alpha) {
            overlay::alpha(c, p, &g.records, alpha);
        }
        if self.overlays.contains(&Kind::Record) {
            match p.get(cursor).copied() {
                Some(Primary::Voxel(v)) => {
                    overlay::highlight(c, p, v);
                    let [i, j, k] = grid.coords(v);
                    let label = format!("{i},{j},{k} {}", voxel::describe(g.tags.bits[v]));
                    overlay::record(c, &g.records[v], &label);
                }
                _ => overlay::record(c, &record::IrradianceRecord::EMPTY, "no voxel"),
            }
        }
        Ok(())
    }

    /// The image pixel under the cursor (the image's centre before the cursor is seen).
    fn cursor_pixel(&self) -> usize {
        let (w, h) = self.size;
        let win = self.display.as_ref().map(|d| d.window.inner_size());
        let (x, y) = match (self.cursor, win) {
            (Some((x, y)), Some(s)) => (
                (x * w as f64 / s.width.max(1) as f64) as u32,
                (y * h as f64 / s.height.max(1) as f64) as u32,
            ),
            _ => (w / 2, h / 2),
        };
        (y.min(h - 1) * w + x.min(w - 1)) as usize
    }

    fn toggle(&mut self, kind: Kind) {
        match self.overlays.iter().position(|&k| k == kind) {
            Some(i) => {
                self.overlays.remove(i);
            }
            None => self.overlays.push(kind),
        }
    }

    fn key(&mut self, event_loop: &ActiveEventLoop, e: &KeyEvent) -> Result<()> {
        let PhysicalKey::Code(code) = e.physical_key else { return Ok(()) };
        let step = match code {
            KeyCode::KeyW => Some((0.0, 0.0, 1.0)),
            KeyCode::KeyS => Some((0.0, 0.0, -1.0)),
            KeyCode::KeyA => Some((-1.0, 0.0, 0.0)),
            KeyCode::KeyD => Some((1.0, 0.0, 0.0)),
            KeyCode::KeyQ => Some((0.0, -1.0, 0.0)),
            KeyCode::KeyE => Some((0.0, 1.0, 0.0)),
            _ => None,
        };
        if let Some((x, y, z)) = step {
            self.controller.fly(x, y, z);
            self.moved = true;
        } else if !e.repeat {
            self.command(event_loop, code)?;
        }
        Ok(())
    }

    /// The keys that are not moves (each acts once per press, not on auto-repeat).
    fn command(&mut self, event_loop: &ActiveEventLoop, code: KeyCode) -> Result<()> {
        match code {
            KeyCode::Escape => event_loop.exit(),
            KeyCode::KeyG => {
                let next = if self.session.mode == GuideMode::Off { GuideMode::Vct } else { GuideMode::Off };
                self.session.set_mode(next)?;
                self.paused = false;
                eprintln!("guide {}: accumulation restarted", self.session.mode_name());
            }
            KeyCode::Digit1 => self.toggle(Kind::Tags),
            KeyCode::Digit2 => self.toggle(Kind::Alpha),
            KeyCode::Digit3 => self.toggle(Kind::Record),
            KeyCode::KeyR => {
                self.session.renderer.restart_at(0);
                self.paused = false;
            }
            KeyCode::Space => self.paused = !self.paused,
            KeyCode::KeyP => {
                let img = self.session.mean()?;
                match self.session.save(&self.out, &img) {
                    Ok(p) => eprintln!(
                        "saved {} and its .png ({} spp)",
                        p.display(),
                        self.session.renderer.next_frame()
                    ),
                    Err(e) => eprintln!("error: saving: {e:#}"),
                }
            }
            KeyCode::KeyC => {
                let cam = self.session.camera();
                eprintln!("--camera {}", super::camera::as_argument(&cam, cam.position + cam.forward));
            }
            KeyCode::KeyH => eprintln!("{KEYS}"),
            _ => {}
        }
        Ok(())
    }

    fn mouse(&mut self, event: &WindowEvent) {
        match *event {
            WindowEvent::CursorMoved { position, .. } => {
                let (x, y) = (position.x, position.y);
                if let (true, Some((x0, y0))) = (self.dragging, self.cursor) {
                    self.controller.orbit((x - x0) as f32, (y - y0) as f32);
                    self.moved = true;
                }
                self.cursor = Some((x, y));
            }
            WindowEvent::MouseInput { state, button: MouseButton::Left, .. } => {
                self.dragging = state == ElementState::Pressed;
            }
            WindowEvent::MouseWheel { delta, .. } => {
                let lines = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y,
                    MouseScrollDelta::PixelDelta(p) => p.y as f32 / 40.0,
                };
                self.controller.dolly(lines);
                self.moved = true;
            }
            _ => {}
        }
    }
}

impl ApplicationHandler for App<'_> {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.display.is_none() {
            match self.open(event_loop) {
                Ok(()) => self.display.as_ref().expect("open").window.request_redraw(),
                Err(e) => self.fail(event_loop, e),
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _: WindowId, event: WindowEvent) {
        let interactive = self.frames.is_none();
        let result = match &event {
            WindowEvent::CloseRequested => {
                event_loop.exit();
                Ok(())
            }
            WindowEvent::Resized(size) => {
                if let Some(d) = self.display.as_mut() {
                    d.resize(self.ctx, *size);
                }
                Ok(())
            }
            WindowEvent::RedrawRequested => self.step(event_loop),
            WindowEvent::KeyboardInput { event: e, .. }
                if interactive && e.state == ElementState::Pressed =>
            {
                self.key(event_loop, e)
            }
            _ if interactive => {
                self.mouse(&event);
                Ok(())
            }
            _ => Ok(()),
        };
        if let Err(e) = result {
            self.fail(event_loop, e);
        }
        // Input may change what is drawn (an overlay, the voxel under the cursor) while paused.
        if interactive && !matches!(event, WindowEvent::RedrawRequested) {
            if let Some(d) = &self.display {
                d.window.request_redraw();
            }
        }
    }
}
