//! The preview's state and its frame step, independent of the window system: the scene
//! (watched), the camera, the display settings, the pick, the progressive resolution, and
//! the composed RGB8 picture of each frame. The window ([`super::App`]) feeds it input and
//! presents [`Session::image`]; camera paths drive the very same methods.

use super::camera;
use super::input::{Action, HELP};
use super::overlay;
use super::pick::{self, Pick};
use super::watch::{Loaded, SceneWatcher, WatchEvent};
use crate::render::tonemap::{tonemap, white_luminance, Exposure};
use crate::render::{df, Frame, GpuRenderer};
use crate::scene::Camera;
use crate::Result;
use std::time::{Duration, Instant};

/// How long the camera must rest (interactive use) before the full-resolution frame.
pub(crate) const SETTLE: Duration = Duration::from_millis(200);
/// Render time aimed at for a frame while moving.
pub(crate) const MOVING_TARGET: Duration = Duration::from_millis(25);
/// Resolution divisors used while moving (each side divided by this).
pub(crate) const MIN_DIVISOR: u32 = 2;
/// The coarsest.
pub(crate) const MAX_DIVISOR: u32 = 16;

/// Something that renders frames: the GPU renderer, or (in tests) the CPU reference.
pub(crate) trait FrameSource {
    /// Renders `cam` (its width and height are the frame's) of the loaded scene.
    fn render(&mut self, loaded: &Loaded, cam: Camera) -> Result<Frame>;
}

impl FrameSource for GpuRenderer<'_> {
    fn render(&mut self, loaded: &Loaded, cam: Camera) -> Result<Frame> {
        GpuRenderer::render(self, &loaded.scene, &loaded.classification, Some(cam))
    }
}

/// The f64 CPU reference as a frame source (slow; for tests without a GPU).
#[cfg(test)]
pub(crate) struct CpuSource;

#[cfg(test)]
impl FrameSource for CpuSource {
    fn render(&mut self, loaded: &Loaded, cam: Camera) -> Result<Frame> {
        let mut scene = loaded.scene.clone();
        scene.camera = Some(cam);
        crate::render::render_cpu(&scene, &loaded.classification, || {})
    }
}

/// How the session starts.
#[derive(Clone, Debug)]
pub(crate) struct Settings {
    /// Exposure (automatic, or a fixed white luminance).
    pub exposure: Exposure,
    /// DF bands shown.
    pub bands: bool,
    /// On-screen text shown.
    pub hud: bool,
    /// Reduced resolution while moving.
    pub progressive: bool,
    /// Interactive (a person at the window): the camera counts as moving until it has
    /// rested for [`SETTLE`]. Scripted runs count a frame as moving only when its camera
    /// differs from the previous frame's, so they are deterministic.
    pub interactive: bool,
    /// Window size.
    pub width: u32,
    /// Window size.
    pub height: u32,
    /// Adapter name for the on-screen line.
    pub adapter: String,
}

struct Cached {
    frame: Frame,
    camera: Camera,
    generation: u64,
    full: bool,
    /// Whether the frame includes the indirect light.
    indirect: bool,
}

/// What a poll of the scene file found, for the window.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum ScenePoll {
    /// Nothing new.
    Unchanged,
    /// A changed file is being loaded (the overlay says so; the scene stays).
    Loading,
    /// A reload was installed, or a change failed (and is reported).
    Changed,
}

/// What one frame step did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct FrameInfo {
    /// Whether the scene was rendered (false: the last frame was reused).
    pub rendered: bool,
    /// Whether the frame counted as moving.
    pub moving: bool,
    /// Size of the frame shown (rendered or reused) before scaling to the window.
    pub render_size: (u32, u32),
    /// Time spent rendering (zero when reused).
    pub render_time: Duration,
}

/// The preview's state.
pub(crate) struct Session {
    watcher: SceneWatcher,
    loaded: Loaded,
    camera: Camera,
    settings: Settings,
    exposure: Exposure,
    bands: bool,
    indirect: bool,
    hud: bool,
    pick: Option<Pick>,
    cache: Option<Cached>,
    base: Option<(u64, Vec<u8>)>,
    base_key: Option<(Exposure, bool)>,
    last_white: f64,
    prev_camera: Option<Camera>,
    last_move: Option<Instant>,
    divisor: u32,
    cache_id: u64,
    frame_time: Option<Duration>,
    render_time: Option<Duration>,
    render_error: Option<String>,
    gpu_error: Option<String>,
    image: Vec<u8>,
}

impl Session {
    /// A session on a loaded scene; the camera is the scene's (the window's size), or a
    /// default one when the scene has none.
    pub(crate) fn new(watcher: SceneWatcher, loaded: Loaded, settings: Settings) -> Self {
        let camera = start_camera(&loaded, settings.width, settings.height);
        let indirect = loaded.solution.is_active();
        Session {
            watcher,
            loaded,
            camera,
            exposure: settings.exposure,
            bands: settings.bands,
            indirect,
            hud: settings.hud,
            settings,
            pick: None,
            cache: None,
            base: None,
            base_key: None,
            last_white: 1.0,
            prev_camera: None,
            last_move: None,
            divisor: 4,
            cache_id: 0,
            frame_time: None,
            render_time: None,
            render_error: None,
            gpu_error: None,
            image: Vec::new(),
        }
    }

    /// The scene in use.
    #[cfg(test)]
    pub(crate) fn loaded(&self) -> &Loaded {
        &self.loaded
    }

    /// The camera (width and height are the window's).
    pub(crate) fn camera(&self) -> Camera {
        self.camera
    }

    /// The last composed picture (RGB8, window size).
    pub(crate) fn image(&self) -> &[u8] {
        &self.image
    }

    /// The window size.
    pub(crate) fn size(&self) -> (u32, u32) {
        (self.camera.width, self.camera.height)
    }

    /// The current pick.
    #[cfg(test)]
    pub(crate) fn pick(&self) -> Option<&Pick> {
        self.pick.as_ref()
    }

    /// The watched file's watcher.
    pub(crate) fn watcher(&self) -> &SceneWatcher {
        &self.watcher
    }

    /// Sets the adapter name for the on-screen line.
    pub(crate) fn set_adapter(&mut self, name: String) {
        self.settings.adapter = name;
    }

    /// The adapter name.
    pub(crate) fn adapter(&self) -> &str {
        &self.settings.adapter
    }

    /// Records the time the last whole frame took (for the on-screen line).
    pub(crate) fn set_frame_time(&mut self, t: Duration) {
        self.frame_time = Some(t);
    }

    /// Records an error the GPU reported outside any call (shown on screen).
    pub(crate) fn set_gpu_error(&mut self, e: Option<String>) {
        self.gpu_error = e;
    }

    /// Whether the camera moved less than [`SETTLE`] ago (interactive use).
    pub(crate) fn settling(&self, now: Instant) -> Option<Instant> {
        let t = self.last_move? + SETTLE;
        (t > now && self.settings.interactive).then_some(t)
    }

    /// Whether the shown frame is a reduced one that a still frame should replace.
    pub(crate) fn needs_refine(&self) -> bool {
        self.settings.progressive && self.cache.as_ref().is_some_and(|c| !c.full)
    }

    fn moved(&mut self, changed: bool) -> bool {
        if changed {
            self.last_move = Some(Instant::now());
        }
        changed
    }

    /// Mouse drag with the orbit button (pixels).
    pub(crate) fn orbit(&mut self, dx: f64, dy: f64) -> bool {
        let k = std::f64::consts::PI / self.camera.height.max(1) as f64;
        let ok = camera::orbit(&mut self.camera, &self.loaded.scene, -dx * k, dy * k);
        self.moved(ok)
    }

    /// Mouse drag with the look button (pixels).
    pub(crate) fn look(&mut self, dx: f64, dy: f64) -> bool {
        let k = self.camera.fov_deg.to_radians() / self.camera.height.max(1) as f64;
        let ok = camera::look(&mut self.camera, -dx * k, -dy * k);
        self.moved(ok)
    }

    /// Wheel: `steps` notches (positive: closer).
    pub(crate) fn zoom(&mut self, steps: f64) -> bool {
        let ok = camera::dolly(&mut self.camera, &self.loaded.scene, 0.9f64.powf(steps));
        self.moved(ok)
    }

    /// Fly by (forward, right, up) metres.
    pub(crate) fn fly(&mut self, f: f64, r: f64, u: f64) -> bool {
        let ok = camera::fly(&mut self.camera, &self.loaded.scene, f, r, u);
        self.moved(ok)
    }

    /// Fly speed in metres per second at velocity 1: a fifth of the room's size.
    pub(crate) fn fly_speed(&self) -> f64 {
        0.2 * self.loaded.scene.scale()
    }

    /// Orbit / look by angles in degrees (camera paths).
    pub(crate) fn turn_deg(&mut self, orbit: Option<(f64, f64)>, look: Option<(f64, f64)>) {
        if let Some((y, p)) = orbit {
            let ok = camera::orbit(
                &mut self.camera,
                &self.loaded.scene,
                y.to_radians(),
                p.to_radians(),
            );
            self.moved(ok);
        }
        if let Some((y, p)) = look {
            let ok = camera::look(&mut self.camera, y.to_radians(), p.to_radians());
            self.moved(ok);
        }
    }

    /// Replaces parts of the camera (camera paths); the result must be a valid camera.
    pub(crate) fn set_camera(&mut self, cam: Camera) -> std::result::Result<(), String> {
        let dir = cam.look_at - cam.eye;
        // Written so that NaN (from infinite lengths: a huge look_at or up) fails too.
        let len = dir.length();
        let across = (dir / len).cross(cam.up.normalize()).length();
        if !(len > 1e-9 && len.is_finite() && across >= 1e-6) {
            return Err(
                "look_at must differ from eye and up must not be parallel to the view".into(),
            );
        }
        if !(cam.fov_deg > 0.0 && cam.fov_deg < 180.0) {
            return Err(format!("fov_deg {} is not between 0 and 180", cam.fov_deg));
        }
        if !camera::eye_allowed(&self.loaded.scene, cam.eye, 0.0) {
            return Err(format!(
                "eye ({}, {}, {}) is not strictly inside the room and outside its objects",
                cam.eye.x, cam.eye.y, cam.eye.z
            ));
        }
        let cam = Camera {
            width: self.camera.width,
            height: self.camera.height,
            ..cam
        };
        let changed = cam != self.camera;
        self.camera = cam;
        self.moved(changed);
        Ok(())
    }

    /// The window changed size.
    pub(crate) fn resize(&mut self, width: u32, height: u32) {
        let (w, h) = (width.max(1), height.max(1));
        if (w, h) != self.size() {
            self.camera.width = w;
            self.camera.height = h;
            self.cache = None;
            self.prev_camera = None;
        }
    }

    /// Performs a key's action; true when it asks to quit.
    pub(crate) fn apply(&mut self, action: Action) -> bool {
        match action {
            Action::ToggleBands => {
                self.bands = !self.bands;
                eprintln!(
                    "preview: daylight-factor bands {}",
                    if self.bands { "on" } else { "off" }
                );
            }
            Action::ToggleIndirect => {
                if self.loaded.solution.is_active() {
                    self.indirect = !self.indirect;
                    eprintln!(
                        "preview: {}",
                        if self.indirect {
                            "with indirect light (interreflection)"
                        } else {
                            "direct light only"
                        }
                    );
                } else {
                    eprintln!("preview: the scene has no interreflection: direct light only");
                }
            }
            Action::ExposureUp | Action::ExposureDown => {
                let k = if action == Action::ExposureUp {
                    std::f64::consts::FRAC_1_SQRT_2
                } else {
                    std::f64::consts::SQRT_2
                };
                let w = (self.last_white * k).clamp(1e-6, 1e9);
                self.exposure = Exposure::White(w);
                eprintln!("preview: exposure: {} cd/m² is white", sig(w));
            }
            Action::ExposureAuto => {
                self.exposure = Exposure::Auto;
                eprintln!("preview: exposure: automatic");
            }
            Action::PrintCamera => {
                println!("{}", camera::to_toml(&self.camera));
            }
            Action::ToggleHud => self.hud = !self.hud,
            Action::ResetCamera => {
                let cam = start_camera(&self.loaded, self.camera.width, self.camera.height);
                let changed = cam != self.camera;
                self.camera = cam;
                self.moved(changed);
            }
            Action::ClearPick => self.pick = None,
            Action::Quit => return true,
        }
        false
    }

    /// A click at window position (x, y): picks the point, prints it and shows it.
    pub(crate) fn click(&mut self, x: f64, y: f64) -> &Pick {
        let (w, h) = self.size();
        let px = (x.max(0.0) as u32).min(w - 1);
        let py = (y.max(0.0) as u32).min(h - 1);
        let p = pick::pick(&self.loaded, &self.camera, px, py, self.indirect);
        println!("{}", p.line());
        self.pick.insert(p)
    }

    /// Polls the scene file (when due) and installs a finished reload; what changed is
    /// for the caller to show.
    pub(crate) fn poll_scene(&mut self, now: Instant) -> ScenePoll {
        match self.watcher.poll(now) {
            WatchEvent::Unchanged => ScenePoll::Unchanged,
            WatchEvent::Loading => ScenePoll::Loading,
            WatchEvent::Reloaded(l) => {
                self.install(*l);
                ScenePoll::Changed
            }
            WatchEvent::Failed(msg) => {
                eprintln!("skylight: preview: {msg}; keeping the last good scene");
                ScenePoll::Changed
            }
        }
    }

    /// When the next scene poll is due.
    pub(crate) fn next_poll(&self) -> Instant {
        self.watcher.next_poll()
    }

    fn install(&mut self, l: Loaded) {
        let old_cam = self.loaded.scene.camera;
        let new_cam = l.scene.camera;
        self.loaded = l;
        eprintln!(
            "preview: reloaded {} (version {})",
            self.watcher.path().display(),
            self.loaded.generation
        );
        let eye_ok = camera::eye_allowed(&self.loaded.scene, self.camera.eye, 0.0);
        if new_cam != old_cam || !eye_ok {
            // The file's camera was edited (or the view is no longer valid): go there.
            self.camera = start_camera(&self.loaded, self.camera.width, self.camera.height);
        }
        self.pick = self
            .pick
            .take()
            .and_then(|p| pick::repick(&self.loaded, &p, self.indirect));
        self.render_error = None;
    }

    /// One frame: renders if needed (reduced resolution while moving, full when still,
    /// or afresh when `force`), then composes [`Session::image`].
    pub(crate) fn frame(&mut self, src: &mut dyn FrameSource, force: bool) -> FrameInfo {
        let now = Instant::now();
        let changed = self.prev_camera.is_some_and(|c| c != self.camera);
        let moving = self.settings.progressive
            && (changed
                || (self.settings.interactive
                    && self.prev_camera.is_some()
                    && self.settling(now).is_some()));
        self.prev_camera = Some(self.camera);
        let gen = self.loaded.generation;
        let valid = self.cache.as_ref().filter(|c| {
            c.camera == self.camera && c.generation == gen && c.indirect == self.indirect
        });
        let need = force || valid.is_none() || (!moving && !valid.is_some_and(|c| c.full));
        let mut render_time = Duration::ZERO;
        let mut rendered = false;
        if need {
            let (w, h) = self.size();
            let cam = if moving {
                let d = self.divisor;
                Camera {
                    width: w.div_ceil(d).max(1),
                    height: h.div_ceil(d).max(1),
                    ..self.camera
                }
            } else {
                self.camera
            };
            let t0 = Instant::now();
            match src.render(&self.loaded, cam) {
                Ok(mut frame) => {
                    if self.indirect {
                        crate::render::apply_indirect(
                            &self.loaded.scene,
                            &mut frame,
                            &self.loaded.solution,
                            crate::render::IndirectMode::Interpolated,
                        );
                    }
                    render_time = t0.elapsed();
                    rendered = true;
                    if moving {
                        self.adapt(render_time);
                    }
                    self.cache = Some(Cached {
                        frame,
                        camera: self.camera,
                        generation: gen,
                        full: !moving,
                        indirect: self.indirect,
                    });
                    self.cache_id += 1;
                    self.render_time = Some(render_time);
                    self.render_error = None;
                }
                Err(e) => {
                    let msg = e.to_string();
                    if self.render_error.as_deref() != Some(msg.as_str()) {
                        eprintln!("skylight: preview: rendering failed: {msg}");
                    }
                    self.render_error = Some(msg);
                }
            }
        }
        self.compose();
        let render_size = self
            .cache
            .as_ref()
            .map(|c| (c.frame.width, c.frame.height))
            .unwrap_or((0, 0));
        FrameInfo {
            rendered,
            moving,
            render_size,
            render_time,
        }
    }

    fn adapt(&mut self, t: Duration) {
        let target = MOVING_TARGET.as_secs_f64();
        let t = t.as_secs_f64();
        if t > 1.3 * target && self.divisor < MAX_DIVISOR {
            self.divisor += 1;
        } else if t < 0.6 * target && self.divisor > MIN_DIVISOR {
            self.divisor -= 1;
        }
    }

    fn compose(&mut self) {
        let (w, h) = self.size();
        let key = (self.exposure, self.bands);
        let e_h = self.loaded.scene.sky.horizontal_illuminance();
        if let Some(c) = &self.cache {
            let fresh = self
                .base
                .as_ref()
                .is_some_and(|(id, _)| *id == self.cache_id)
                && self.base_key == Some(key);
            if !fresh {
                let white = white_luminance(&c.frame, self.exposure);
                self.last_white = white;
                let mut rgb = tonemap(&c.frame, self.exposure);
                if self.bands {
                    df::overlay_bands(&c.frame, &mut rgb, e_h, df::DEFAULT_BANDS);
                }
                let rgb = overlay::upscale(&rgb, c.frame.width, c.frame.height, w, h);
                self.base = Some((self.cache_id, rgb));
                self.base_key = Some(key);
            }
        }
        let n = (w as usize) * (h as usize) * 3;
        match &self.base {
            Some((_, b)) if b.len() == n => {
                self.image.clear();
                self.image.extend_from_slice(b);
            }
            _ => {
                self.image.clear();
                self.image.resize(n, 0);
            }
        }
        let picture_h = self.draw_legend(w, h);
        if let Some(p) = self.pick.as_ref().and_then(|p| p.point()) {
            if let Some((x, y)) = camera::project(&self.camera, p) {
                overlay::draw_marker(&mut self.image, w, h, x, y, overlay::PICK);
            }
        }
        if self.hud {
            let top = self.hud_lines();
            overlay::draw_lines(&mut self.image, w, h, &top, true);
            // The keys, when they fit without hiding the picture.
            if overlay::max_chars(w) >= HELP.iter().map(|l| l.len()).max().unwrap_or(0) && h >= 240
            {
                let help: Vec<(String, [u8; 3])> =
                    HELP.iter().map(|l| (l.to_string(), overlay::DIM)).collect();
                overlay::draw_lines(&mut self.image, w, picture_h, &help, false);
            }
        }
    }

    /// With the bands on, the legend of `render --df` over the bottom rows of the picture
    /// (when the window is tall enough to keep most of the picture); the height left
    /// above it, where the bottom text goes.
    fn draw_legend(&mut self, w: u32, h: u32) -> u32 {
        if !self.bands || h < 2 * df::LEGEND_HEIGHT {
            return h;
        }
        let top = h - df::LEGEND_HEIGHT;
        let legend = df::legend(w, df::DEFAULT_BANDS, df::DfStyle::Bands);
        self.image[(w * top * 3) as usize..].copy_from_slice(&legend);
        top
    }

    fn hud_lines(&self) -> Vec<(String, [u8; 3])> {
        let (w, h) = self.size();
        let max = overlay::max_chars(w);
        let mut lines = Vec::new();
        let ms = |d: Option<Duration>| {
            d.map(|d| format!("{:.1} ms", d.as_secs_f64() * 1e3))
                .unwrap_or("-".into())
        };
        let res = match &self.cache {
            Some(c) if !c.full => format!("{w}x{h} (moving: {}x{})", c.frame.width, c.frame.height),
            _ => format!("{w}x{h}"),
        };
        lines.push((
            format!("{}  {res}  {}", ms(self.frame_time), self.settings.adapter),
            overlay::TEXT,
        ));
        let s = &self.loaded.scene;
        let name = s
            .name
            .clone()
            .unwrap_or_else(|| self.watcher.path().display().to_string());
        lines.push((name, overlay::TEXT));
        if self.watcher.loading() {
            lines.push((
                "loading the edited scene... (showing the previous one)".into(),
                overlay::DIM,
            ));
        }
        let exposure = match self.exposure {
            Exposure::Auto => format!("white {} cd/m² (auto)", sig(self.last_white)),
            Exposure::White(w) => format!("white {} cd/m²", sig(w)),
        };
        let bands = if self.bands {
            let list: Vec<String> = df::DEFAULT_BANDS
                .iter()
                .map(|b| df::format_threshold(*b))
                .collect();
            format!("DF {} %", list.join("/"))
        } else {
            "DF off".into()
        };
        let light = if self.indirect {
            "with indirect"
        } else {
            "direct only"
        };
        lines.push((format!("{exposure}  {light}  {bands}"), overlay::TEXT));
        let mut wrapped = |text: String, color: [u8; 3], at_most: usize| {
            for l in overlay::wrap(&text, max).into_iter().take(at_most) {
                lines.push((l, color));
            }
        };
        if let Some(e) = &self.watcher.error {
            wrapped(
                format!("scene error (showing the last good scene): {e}"),
                overlay::ERROR,
                4,
            );
        }
        if let Some(e) = &self.render_error {
            wrapped(format!("render error: {e}"), overlay::ERROR, 3);
        }
        if let Some(e) = &self.gpu_error {
            wrapped(e.clone(), overlay::ERROR, 3);
        }
        if let Some(p) = &self.pick {
            for l in p.screen_lines() {
                wrapped(l, overlay::PICK, 2);
            }
        }
        lines
    }
}

/// The scene's camera at the window's size, or a default one.
fn start_camera(loaded: &Loaded, width: u32, height: u32) -> Camera {
    match loaded.scene.camera {
        Some(c) => Camera { width, height, ..c },
        None => camera::default_camera(&loaded.scene, width, height),
    }
}

/// Three significant digits.
fn sig(x: f64) -> String {
    if x >= 100.0 {
        format!("{x:.0}")
    } else if x >= 10.0 {
        format!("{x:.1}")
    } else {
        format!("{x:.3}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn session(name: &str, text: &str, hud: bool) -> (Session, std::path::PathBuf) {
        let dir =
            std::env::temp_dir().join(format!("skylight-session-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("scene.toml");
        std::fs::write(&path, text).unwrap();
        let (w, l) = SceneWatcher::open(&path).unwrap();
        let settings = Settings {
            exposure: Exposure::Auto,
            bands: false,
            hud,
            progressive: true,
            interactive: false,
            width: 24,
            height: 16,
            adapter: "cpu".into(),
        };
        (Session::new(w, l, settings), path)
    }

    const SCENE: &str = "[room]\nbox = { min = [0, 0, 0], max = [6, 4, 3] }\nreflectance = 0.5\n\
        [[window]]\npolygon = [[2, 0, 0.9], [4, 0, 0.9], [4, 0, 2.4], [2, 0, 2.4]]\n\
        [camera]\neye = [5.5, 3.5, 1.6]\nlook_at = [3, 0, 1.2]\nwidth = 512\nheight = 512\n";

    #[test]
    fn still_frames_are_full_and_reused_moving_frames_reduced() {
        let (mut s, _) = session("frames", SCENE, false);
        let mut src = CpuSource;
        let f1 = s.frame(&mut src, false);
        assert!(f1.rendered && !f1.moving && f1.render_size == (24, 16));
        let f2 = s.frame(&mut src, false);
        assert!(!f2.rendered && !f2.moving);
        assert!(s.orbit(2.0, 0.0));
        let f3 = s.frame(&mut src, false);
        assert!(
            f3.rendered && f3.moving && f3.render_size == (6, 4),
            "{f3:?}"
        );
        assert_eq!(s.image().len(), 24 * 16 * 3);
        let f4 = s.frame(&mut src, false);
        assert!(f4.rendered && !f4.moving && f4.render_size == (24, 16));
        let f5 = s.frame(&mut src, true);
        assert!(f5.rendered);
    }

    #[test]
    fn unmoved_camera_is_the_scenes_and_bands_change_the_picture() {
        let (mut s, _) = session("bands", SCENE, false);
        let cam = s.camera();
        assert_eq!(cam.eye, glam::DVec3::new(5.5, 3.5, 1.6));
        assert_eq!((cam.width, cam.height), (24, 16));
        s.frame(&mut CpuSource, false);
        let plain = s.image().to_vec();
        s.apply(Action::ToggleBands);
        s.frame(&mut CpuSource, false);
        assert_ne!(plain, s.image());
        s.apply(Action::ToggleBands);
        s.frame(&mut CpuSource, false);
        assert_eq!(plain, s.image());
        // The same as render's tone mapping of the same camera.
        let mut scene = s.loaded().scene.clone();
        scene.camera = Some(cam);
        let f = crate::render::render_cpu(&scene, &s.loaded().classification, || {}).unwrap();
        assert_eq!(tonemap(&f, Exposure::Auto), plain);
    }

    /// With the bands on, the bottom rows show `render --df`'s legend at the window's
    /// width, and the rows above the banded picture of `render --df`.
    #[test]
    fn bands_on_show_the_legend_of_render_df() {
        let (mut s, _) = session("legend", SCENE, false);
        s.resize(160, 120);
        s.apply(Action::ToggleBands);
        s.frame(&mut CpuSource, false);
        let (w, h) = s.size();
        assert_eq!((w, h), (160, 120));
        let top = (w * (h - df::LEGEND_HEIGHT) * 3) as usize;
        let legend = df::legend(w, df::DEFAULT_BANDS, df::DfStyle::Bands);
        assert_eq!(&s.image()[top..], &legend[..]);
        let mut scene = s.loaded().scene.clone();
        scene.camera = Some(s.camera());
        let f = crate::render::render_cpu(&scene, &s.loaded().classification, || {}).unwrap();
        let mut rgb = tonemap(&f, Exposure::Auto);
        let e_h = scene.sky.horizontal_illuminance();
        df::overlay_bands(&f, &mut rgb, e_h, df::DEFAULT_BANDS);
        assert_eq!(&s.image()[..top], &rgb[..top]);
    }

    #[test]
    fn a_reload_in_progress_keeps_the_previous_scene_until_a_newer_one_is_ready() {
        let (mut s, path) = session("loading", SCENE, true);
        s.frame(&mut CpuSource, false);
        std::fs::write(&path, super::super::loader::tests::slow_scene()).unwrap();
        let mut later = Instant::now() + 2 * super::super::watch::POLL_INTERVAL;
        assert_eq!(s.poll_scene(later), ScenePoll::Loading);
        assert!(s.watcher().loading());
        assert!(s
            .hud_lines()
            .iter()
            .any(|(l, _)| l.starts_with("loading the edited scene")));
        // Frames go on, of the scene in use.
        assert!(s.frame(&mut CpuSource, true).rendered);
        assert_eq!(s.loaded().generation, 1);
        assert!(s.loaded().scene.objects.is_empty());
        // A newer edit cancels the slow solve; only it is installed.
        std::fs::write(&path, format!("[sky]\nluminance = 2000\n{SCENE}")).unwrap();
        later += 2 * super::super::watch::POLL_INTERVAL;
        assert_eq!(s.poll_scene(later), ScenePoll::Loading);
        let end = Instant::now() + Duration::from_secs(120);
        while s.poll_scene(later) != ScenePoll::Changed {
            assert!(Instant::now() < end, "the newer edit was not loaded");
            std::thread::sleep(Duration::from_millis(5));
        }
        assert_eq!(s.loaded().generation, 2);
        assert_eq!(s.loaded().scene.sky.luminance, 2000.0);
        assert!(!s.watcher().loading());
        assert!(!s.hud_lines().iter().any(|(l, _)| l.starts_with("loading")));
    }

    #[test]
    fn set_camera_refuses_vectors_that_overflow_or_are_nan() {
        let (mut s, _) = session("huge", SCENE, false);
        let c = s.camera();
        for cam in [
            Camera {
                look_at: glam::DVec3::splat(1.5e308),
                ..c
            },
            Camera {
                up: glam::DVec3::new(1.5e308, 1.5e308, 0.0),
                ..c
            },
            Camera {
                look_at: glam::DVec3::NAN,
                ..c
            },
        ] {
            assert!(s.set_camera(cam).is_err(), "{cam:?}");
        }
        assert_eq!(s.camera(), c);
    }

    #[test]
    fn picks_and_reloads() {
        let (mut s, path) = session("picks", SCENE, true);
        s.frame(&mut CpuSource, false);
        let p = s.click(12.0, 15.0).clone();
        match &p.picked {
            pick::Picked::Surface { what, e, df, .. } => {
                assert_eq!(what, "floor");
                assert!(e.total() > 0.0 && *df > 0.0);
            }
            other => panic!("expected the floor, got {other:?}"),
        }
        // A brighter sky: the same point's E doubles after the reload.
        std::fs::write(&path, format!("[sky]\nluminance = 2000\n{SCENE}")).unwrap();
        let e = s.watcher.check();
        let mut w = s.watcher.settle(e);
        if let WatchEvent::Reloaded(l) = std::mem::replace(&mut w, WatchEvent::Unchanged) {
            s.install(*l);
        } else {
            panic!("no reload");
        }
        let e = |p: &Pick| match &p.picked {
            pick::Picked::Surface { e, .. } => e.total(),
            _ => 0.0,
        };
        assert!((e(s.pick().unwrap()) / e(&p) - 2.0).abs() < 1e-9);
        assert!(s.frame(&mut CpuSource, false).rendered);
    }
}
