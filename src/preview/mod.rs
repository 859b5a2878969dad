//! `skylight preview`: a window that shows the exact direct daylight of the scene as the
//! camera moves.
//!
//! Each frame: the GPU renderer ([`crate::render::GpuRenderer`], the same kernels as
//! `skylight render`) renders the camera into a [`crate::render::Frame`] (read back to
//! the CPU), which is tone-mapped with `render`'s rule, optionally tinted with the
//! daylight-factor bands ([`crate::render::df`]), scaled to the window, overlaid with the
//! on-screen text ([`crate::output::text`]) and drawn to the window's surface
//! ([`present`]). While the camera moves the frame is rendered at reduced resolution (the
//! divisor adapts to keep a moving frame near [`session::MOVING_TARGET`]); when it rests,
//! at full resolution, once. The scene file is polled ([`watch`]) and reloaded on change,
//! on a worker thread ([`loader`]): the window keeps drawing the previous scene and
//! answering input until the new one is ready, and a newer edit or closing the window
//! cancels a reload in progress.
//!
//! Automation (`--frames`, `--screenshot`, `--camera-path`, `--bench`) drives the same
//! [`session::Session`] through the same window and event loop.
//!
//! Modules: [`camera`] (moves, `[camera]` TOML), [`input`] (key map, mouse gestures),
//! [`overlay`] (composition), [`pick`] (the clicked point, exact f64), [`path`] (camera
//! paths), [`present`] (surface and blit), [`session`] (state and frame step), [`watch`]
//! (the file, read without blocking), [`loader`] (reloads off the event loop).

pub mod camera;
pub mod input;
pub(crate) mod loader;
pub mod overlay;
pub mod path;
pub mod pick;
pub use crate::gpu::present;
pub mod session;
pub mod watch;

use crate::gpu::GpuContext;
use crate::render::tonemap::{write_png, Exposure};
use crate::render::GpuRenderer;
use crate::{Error, Result};
use input::{Button, Gesture, Held, Mouse, MoveKey};
use path::Player;
use session::{FrameInfo, ScenePoll, Session, Settings};
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};
use winit::application::ApplicationHandler;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{Key, KeyCode, NamedKey, PhysicalKey};
use winit::window::{Window, WindowId};

/// Arguments of `skylight preview`.
#[derive(clap::Args, Debug, Clone)]
pub struct PreviewArgs {
    /// The scene file (TOML); watched, and reloaded when it changes.
    pub scene: PathBuf,
    /// Window width in pixels (default: the scene camera's, else 800; 512 with --bench).
    #[arg(long)]
    pub width: Option<u32>,
    /// Window height in pixels (default: the scene camera's, else 600; 512 with --bench).
    #[arg(long)]
    pub height: Option<u32>,
    /// Exit after this many frames.
    #[arg(long, value_name = "N")]
    pub frames: Option<u64>,
    /// Save the last frame shown as PNG (with the on-screen text unless --no-hud).
    #[arg(long, value_name = "OUT.png")]
    pub screenshot: Option<PathBuf>,
    /// Play a scripted sequence of cameras, keys and clicks (TOML; see `preview::path`).
    #[arg(long, value_name = "FILE")]
    pub camera_path: Option<PathBuf>,
    /// Measure frames per second moving and still, print them, and exit.
    #[arg(long)]
    pub bench: bool,
    /// Luminance (cd/m²) shown as white; default: automatic, as in `render`.
    #[arg(long, value_name = "CD_PER_M2")]
    pub exposure: Option<f64>,
    /// Start with the daylight-factor bands on.
    #[arg(long)]
    pub df: bool,
    /// Start without the on-screen text.
    #[arg(long)]
    pub no_hud: bool,
    /// Render every frame at full resolution, moving or not.
    #[arg(long)]
    pub no_progressive: bool,
    /// Print one line per frame on standard error: rendered or reused, moving, size, times.
    #[arg(long)]
    pub stats: bool,
}

/// Frames of the `--bench` sweep, and how many of the first are left out of the average
/// while the resolution adapts.
const BENCH_TURNING: u32 = 120;
const BENCH_WALKING: u32 = 40;
const BENCH_STILL: u32 = 3;
/// Moving frames of each phase left out while the resolution adapts.
const BENCH_WARMUP: usize = 10;

/// Runs the preview until the window closes or the automation is done.
pub(crate) fn run(args: PreviewArgs) -> Result<()> {
    let exposure = Exposure::from_arg(args.exposure)?;
    for (name, v) in [("--width", args.width), ("--height", args.height)] {
        if let Some(v) = v {
            if !(1..=16384).contains(&v) {
                return Err(Error::Usage(format!(
                    "{name} must be between 1 and 16384, found {v}"
                )));
            }
        }
    }
    if args.frames == Some(0) {
        return Err(Error::Usage("--frames must be at least 1".into()));
    }
    if let Some(s) = &args.screenshot {
        crate::output::check_output_path(s)?;
        crate::output::check_picture_name(s, crate::output::PictureFormat::Png)?;
    }
    let steps = match (&args.camera_path, args.bench) {
        (Some(_), true) => {
            return Err(Error::Usage(
                "--bench plays its own camera path; leave out --camera-path".into(),
            ))
        }
        (Some(p), false) => Some(path::read_path(p)?),
        (None, true) => Some(path::bench_path(BENCH_TURNING, BENCH_WALKING, BENCH_STILL)),
        (None, false) => None,
    };
    for s in steps.iter().flatten() {
        if let Some(p) = &s.screenshot {
            crate::output::check_output_path(p)?;
            crate::output::check_picture_name(p, crate::output::PictureFormat::Png)?;
        }
    }
    let (watcher, loaded) = watch::SceneWatcher::open(&args.scene)?;
    let (dw, dh) = match (loaded.scene.camera, args.bench) {
        (_, true) => (512, 512),
        (Some(c), false) => (c.width, c.height),
        (None, false) => (800, 600),
    };
    let (width, height) = (args.width.unwrap_or(dw), args.height.unwrap_or(dh));
    let scripted = steps.is_some() || args.frames.is_some();
    let settings = Settings {
        exposure,
        bands: args.df,
        hud: !args.no_hud,
        progressive: !args.no_progressive,
        interactive: !scripted,
        width,
        height,
        adapter: String::new(),
    };
    let session = Session::new(watcher, loaded, settings);

    let event_loop = EventLoop::new().map_err(|e| {
        Error::Runtime(format!(
            "preview needs a display and none could be opened ({}); set DISPLAY (X11) or WAYLAND_DISPLAY, \
             or run it under a virtual X server (xvfb-run skylight preview …)",
            display_error(&e.to_string())
        ))
    })?;
    let mut app = App {
        args,
        session,
        player: steps.map(Player::new),
        gfx: None,
        error: None,
        frames: 0,
        held: Held::default(),
        mouse: Mouse::default(),
        last_tick: Instant::now(),
        bench: Vec::new(),
        gpu_error_shown: false,
        presented: false,
    };
    event_loop
        .run_app(&mut app)
        .map_err(|e| Error::Runtime(format!("preview: the window's event loop failed: {e}")))?;
    app.finish()
}

/// winit's message without the source location it starts with ("os error at
/// path/to/file.rs:765: …").
fn display_error(message: &str) -> &str {
    match message.find(".rs:") {
        Some(i) => match message[i..].find(": ") {
            Some(j) => message[i + j + 2..].trim(),
            None => message,
        },
        None => message,
    }
}

/// The GPU side, made once the window exists.
struct Gfx {
    window: Arc<Window>,
    ctx: &'static GpuContext,
    renderer: GpuRenderer<'static>,
    presenter: present::Presenter,
}

struct App {
    args: PreviewArgs,
    session: Session,
    player: Option<Player>,
    gfx: Option<Gfx>,
    error: Option<Error>,
    frames: u64,
    held: Held,
    mouse: Mouse,
    last_tick: Instant,
    bench: Vec<(&'static str, FrameInfo, Duration)>,
    gpu_error_shown: bool,
    presented: bool,
}

impl App {
    fn fail(&mut self, event_loop: &ActiveEventLoop, e: Error) {
        if self.error.is_none() {
            self.error = Some(e);
        }
        event_loop.exit();
    }

    fn init(&mut self, event_loop: &ActiveEventLoop) -> Result<Gfx> {
        let (w, h) = self.session.size();
        let title = format!("skylight preview — {}", self.args.scene.display());
        let attrs = Window::default_attributes()
            .with_title(title)
            .with_inner_size(winit::dpi::PhysicalSize::new(w, h));
        let window = Arc::new(
            event_loop
                .create_window(attrs)
                .map_err(|e| Error::Runtime(format!("preview: could not open a window: {e}")))?,
        );
        let instance =
            crate::gpu::surface::instance_for_display(Box::new(event_loop.owned_display_handle()));
        let surface = instance
            .create_surface(window.clone())
            .map_err(|e| Error::Gpu(format!("could not draw to the window: {e}")))?;
        let (ctx, adapter) = GpuContext::for_surface(&instance, &surface)?;
        // The device lives as long as the process: the renderer borrows it for every frame.
        let ctx: &'static GpuContext = Box::leak(Box::new(ctx));
        let renderer = GpuRenderer::new(ctx);
        let size = window.inner_size();
        let (sw, sh) = if size.width > 0 && size.height > 0 {
            (size.width, size.height)
        } else {
            (w, h)
        };
        let presenter = present::Presenter::new(ctx, &adapter, surface, sw, sh)?;
        self.session.resize(sw, sh);
        self.session
            .set_adapter(format!("{} ({:?})", ctx.info.name, ctx.info.backend));
        eprintln!(
            "preview: {} on {}",
            self.args.scene.display(),
            ctx.describe()
        );
        Ok(Gfx {
            window,
            ctx,
            renderer,
            presenter,
        })
    }

    fn request_redraw(&self) {
        if let Some(g) = &self.gfx {
            g.window.request_redraw();
        }
    }

    fn scripted(&self) -> bool {
        self.player.is_some() || self.args.frames.is_some()
    }

    /// One frame: the camera path's step, render, compose, present, bookkeeping.
    fn frame(&mut self, event_loop: &ActiveEventLoop) -> Result<()> {
        let mut force = false;
        if let Some(player) = &mut self.player {
            match player.before_frame(&mut self.session, Instant::now())? {
                path::Before::Render { force: f } => force = f,
                path::Before::Wait => return Ok(()),
                path::Before::Finished => {
                    if self.args.frames.is_none() || player.quit() {
                        event_loop.exit();
                        return Ok(());
                    }
                }
            }
        }
        let Some(gfx) = self.gfx.as_mut() else {
            return Ok(());
        };
        let t0 = Instant::now();
        let info = self.session.frame(&mut gfx.renderer, force);
        let (w, h) = self.session.size();
        if gfx.presenter.present(gfx.ctx, self.session.image(), w, h)? {
            self.presented = true;
        }
        let frame_time = t0.elapsed();
        self.session.set_frame_time(frame_time);
        // Errors the device reported (GpuContext records them instead of panicking).
        if let Err(e) = gfx.ctx.check() {
            let msg = e.to_string();
            if !self.gpu_error_shown {
                eprintln!("skylight: preview: {msg}");
                self.gpu_error_shown = true;
            }
            self.session.set_gpu_error(Some(msg));
        }
        self.frames += 1;
        if self.args.stats {
            eprintln!(
                "preview: frame {}: {} {}x{}{}, render {:.1} ms, frame {:.1} ms",
                self.frames,
                if info.rendered { "rendered" } else { "reused" },
                info.render_size.0,
                info.render_size.1,
                if info.moving { " (moving)" } else { "" },
                info.render_time.as_secs_f64() * 1e3,
                frame_time.as_secs_f64() * 1e3
            );
        }
        if self.args.bench {
            let label = self.player.as_ref().and_then(|p| p.label()).unwrap_or("");
            self.bench.push((label, info, frame_time));
        }
        if let Some(player) = &mut self.player {
            player.after_frame(&self.session)?;
        }
        if self.args.frames.is_some_and(|n| self.frames >= n) {
            event_loop.exit();
        }
        Ok(())
    }

    fn key(&mut self, event_loop: &ActiveEventLoop, event: &winit::event::KeyEvent) {
        let pressed = event.state == ElementState::Pressed;
        if let PhysicalKey::Code(code) = event.physical_key {
            let mv = match code {
                KeyCode::KeyW | KeyCode::ArrowUp => Some(MoveKey::Forward),
                KeyCode::KeyS | KeyCode::ArrowDown => Some(MoveKey::Back),
                KeyCode::KeyA | KeyCode::ArrowLeft => Some(MoveKey::Left),
                KeyCode::KeyD | KeyCode::ArrowRight => Some(MoveKey::Right),
                KeyCode::KeyE | KeyCode::PageUp => Some(MoveKey::Up),
                KeyCode::KeyQ | KeyCode::PageDown => Some(MoveKey::Down),
                KeyCode::ShiftLeft | KeyCode::ShiftRight => Some(MoveKey::Fast),
                _ => None,
            };
            if let Some(m) = mv {
                if pressed && !self.held.moving() {
                    self.last_tick = Instant::now();
                }
                self.held.set(m, pressed);
                self.request_redraw();
                return;
            }
        }
        if !pressed || event.repeat {
            return;
        }
        let name = match &event.logical_key {
            Key::Character(s) => s.to_string(),
            Key::Named(NamedKey::Escape) => "escape".into(),
            Key::Named(NamedKey::F1) => "f1".into(),
            Key::Named(NamedKey::Home) => "home".into(),
            Key::Named(NamedKey::Backspace) => "backspace".into(),
            Key::Named(NamedKey::Delete) => "delete".into(),
            _ => return,
        };
        if let Some(action) = input::action_for_key(&name) {
            if self.session.apply(action) {
                event_loop.exit();
            }
            self.request_redraw();
        }
    }

    fn finish(self) -> Result<()> {
        if let Some(e) = self.error {
            return Err(e);
        }
        if let Some(p) = &self.args.screenshot {
            if !self.presented && self.frames == 0 {
                return Err(Error::Runtime(
                    "preview: no frame was shown, so there is no screenshot".into(),
                ));
            }
            let (w, h) = self.session.size();
            write_png(p, w, h, self.session.image())?;
        }
        if self.args.bench {
            println!("{}", bench_report(&self.args, &self.session, &self.bench));
        }
        Ok(())
    }
}

fn bench_report(
    args: &PreviewArgs,
    session: &Session,
    frames: &[(&str, FrameInfo, Duration)],
) -> String {
    // Per phase: mean frame time and mean rendered size; moving phases skip the frames in
    // which the resolution adapts, the still phase counts only full renders.
    let phase = |label: &str| -> String {
        let v: Vec<&(&str, FrameInfo, Duration)> = frames
            .iter()
            .filter(|(l, i, _)| *l == label && (i.moving || (label == "still" && i.rendered)))
            .skip(if label == "still" { 0 } else { BENCH_WARMUP })
            .collect();
        if v.is_empty() {
            return format!("{label}: no frames");
        }
        let n = v.len() as f64;
        let t = v.iter().map(|(_, _, d)| d.as_secs_f64()).sum::<f64>() / n;
        let px = v
            .iter()
            .map(|(_, i, _)| (i.render_size.0 * i.render_size.1) as f64)
            .sum::<f64>()
            / n;
        let side = px.sqrt().round() as u32;
        if label == "still" {
            format!(
                "still {:.2} fps ({:.3} s/frame at full resolution)",
                1.0 / t,
                t
            )
        } else {
            format!(
                "{label} {:.1} fps ({:.1} ms/frame, rendering about {side}x{side})",
                1.0 / t,
                t * 1e3
            )
        }
    };
    let (w, h) = session.size();
    format!(
        "bench: {} at {w}x{h} on {}: {}, {}, {}",
        args.scene.display(),
        session.adapter(),
        phase("turning"),
        phase("walking"),
        phase("still")
    )
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.gfx.is_some() {
            return;
        }
        match self.init(event_loop) {
            Ok(g) => {
                self.gfx = Some(g);
                self.request_redraw();
            }
            Err(e) => self.fail(event_loop, e),
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) => {
                if let Some(g) = self.gfx.as_mut() {
                    g.presenter.resize(g.ctx, size.width, size.height);
                    if size.width > 0 && size.height > 0 {
                        self.session.resize(size.width, size.height);
                    }
                }
                self.request_redraw();
            }
            WindowEvent::Focused(false) => self.held.clear(),
            WindowEvent::KeyboardInput { event, .. } => self.key(event_loop, &event),
            WindowEvent::CursorMoved { position, .. } => {
                if let Gesture::Drag(b, dx, dy) = self.mouse.moved((position.x, position.y)) {
                    let moved = match b {
                        Button::Left => self.session.orbit(dx, dy),
                        Button::Right => self.session.look(dx, dy),
                    };
                    if moved {
                        self.request_redraw();
                    }
                }
            }
            WindowEvent::MouseInput { state, button, .. } => {
                let b = match button {
                    MouseButton::Left => Button::Left,
                    MouseButton::Right | MouseButton::Middle => Button::Right,
                    _ => return,
                };
                match state {
                    ElementState::Pressed => self.mouse.pressed(b),
                    ElementState::Released => {
                        if let Gesture::Click(x, y) = self.mouse.released(b) {
                            self.session.click(x, y);
                            self.request_redraw();
                        }
                    }
                }
            }
            WindowEvent::MouseWheel { delta, .. } => {
                let steps = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y as f64,
                    MouseScrollDelta::PixelDelta(p) => p.y / 40.0,
                };
                if self.session.zoom(steps) {
                    self.request_redraw();
                }
            }
            WindowEvent::RedrawRequested => {
                if let Err(e) = self.frame(event_loop) {
                    self.fail(event_loop, e);
                }
            }
            _ => {}
        }
    }

    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        if self.gfx.is_none() {
            return;
        }
        let now = Instant::now();
        match self.session.poll_scene(now) {
            ScenePoll::Unchanged => {}
            // Shows "loading" on screen; a camera path's wait goes on until it is done.
            ScenePoll::Loading => self.request_redraw(),
            ScenePoll::Changed => {
                if let Some(p) = &mut self.player {
                    p.scene_changed();
                }
                self.request_redraw();
            }
        }
        // Held movement keys: fly by speed × elapsed time (capped, so one slow frame does
        // not throw the camera across the room).
        let dt = now.duration_since(self.last_tick).as_secs_f64().min(0.1);
        self.last_tick = now;
        if self.held.moving() {
            let (f, r, u) = self.held.velocity();
            let k = self.session.fly_speed() * dt;
            if self.session.fly(f * k, r * k, u * k) {
                self.request_redraw();
            }
        }
        let waiting = self.player.as_ref().is_some_and(|p| p.waiting());
        let mut wake = self.session.next_poll();
        // A wait draws nothing, so nothing else would wake the loop at its timeout.
        if let Some(p) = &self.player {
            match p.wait_deadline(&self.session, now) {
                Ok(Some(d)) => wake = wake.min(d),
                Ok(None) => {}
                Err(e) => return self.fail(event_loop, e),
            }
        }
        if self.scripted() && !waiting {
            self.request_redraw();
            event_loop.set_control_flow(ControlFlow::Poll);
            return;
        }
        if self.held.moving() || self.mouse.dragging() {
            wake = wake.min(now + Duration::from_millis(16));
        }
        match self.session.settling(now) {
            Some(t) => wake = wake.min(t),
            None => {
                if self.session.needs_refine() && !self.held.moving() && !self.mouse.dragging() {
                    self.request_redraw();
                }
            }
        }
        event_loop.set_control_flow(ControlFlow::WaitUntil(wake));
    }

    fn exiting(&mut self, _event_loop: &ActiveEventLoop) {
        // The surface goes before the window it draws to.
        self.gfx = None;
    }
}
