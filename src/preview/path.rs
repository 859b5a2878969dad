//! Camera paths (`--camera-path FILE`): a scripted sequence of steps, played through the
//! same code as interactive use — cameras replace the one the mouse moves, `keys` go
//! through the key map, `click` through the pick.
//!
//! ```toml
//! [[step]]                       # each step: optional parts, applied in this order
//! wait = "scene-change"          # 1. wait until the scene file changes (reload or error)
//! timeout_s = 30                 #    … at most this long (default 30 s; 0 < t ≤ 86400),
//!                                #    else exit 1
//! eye = [5.5, 3.5, 1.6]          # 2. camera: any of eye, look_at, up, fov_deg
//! look_at = [2, 0, 1.2]          #    (the others stay as they are)
//! orbit = [10, 0]                # 3. relative moves, degrees / metres, as the mouse
//! look = [-5, 0]                 #    and keys do them (orbit about look_at, turn
//! fly = [0.5, 0, 0]              #    about the eye, fly forward/right/up)
//! keys = ["b", "+"]              # 4. key presses (the preview's keys)
//! click = [256, 300]             # 5. a click at this window pixel (picks the point)
//! frames = 2                     # 6. frames shown with this state (default 1)
//! screenshot = "step.png"        # 7. the last of them saved as PNG
//! ```
//!
//! A frame whose camera differs from the previous frame's counts as moving and is
//! rendered at reduced resolution (unless `--no-progressive`); give a step `frames = 2`
//! to get a full-resolution frame after a move.
//!
//! A wait ends when the edited scene is installed (it is loaded off the event loop, which
//! may take a while for a big interreflection) or refused; its timeout fires even while
//! nothing is drawn, and also while a reload is still being solved. Every number is
//! bounded before the path plays (finite coordinates and angles, `frames` ≤ 1 000 000,
//! `timeout_s` ≤ a day), and the file is read up to [`PATH_BYTES_MAX`].

use super::session::Session;
use crate::{Error, Result};
use glam::DVec3;
use serde::Deserialize;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The longest `timeout_s` (a day): a longer wait is a mistake, and every duration must
/// stay far inside what `Duration` and `Instant` hold.
pub(crate) const MAX_TIMEOUT_S: f64 = 86_400.0;

/// The largest camera-path file read (1 MiB, thousands of steps); a path given as a
/// device that never ends (`/dev/zero`) stops there.
pub(crate) const PATH_BYTES_MAX: u64 = 1 << 20;

/// One step of a camera path.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct Step {
    /// Wait for the scene file to change first, at most this long.
    pub wait: Option<Duration>,
    /// New eye.
    pub eye: Option<DVec3>,
    /// New look-at point.
    pub look_at: Option<DVec3>,
    /// New up.
    pub up: Option<DVec3>,
    /// New field of view (degrees).
    pub fov_deg: Option<f64>,
    /// Orbit (yaw, pitch) in degrees.
    pub orbit: Option<(f64, f64)>,
    /// Turn the view (yaw, pitch) in degrees.
    pub look: Option<(f64, f64)>,
    /// Fly (forward, right, up) in metres.
    pub fly: Option<DVec3>,
    /// Keys pressed.
    pub keys: Vec<String>,
    /// A click at this window pixel.
    pub click: Option<(f64, f64)>,
    /// Frames shown (≥ 1).
    pub frames: u32,
    /// Save the step's last frame here.
    pub screenshot: Option<PathBuf>,
    /// Render every frame of the step afresh even when nothing changed (benchmarks).
    pub rerender: bool,
    /// A name for the step's frames (benchmark phases).
    pub label: Option<&'static str>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPath {
    #[serde(default)]
    step: Vec<RawStep>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawStep {
    wait: Option<String>,
    timeout_s: Option<f64>,
    eye: Option<Vec<f64>>,
    look_at: Option<Vec<f64>>,
    up: Option<Vec<f64>>,
    fov_deg: Option<f64>,
    orbit: Option<Vec<f64>>,
    look: Option<Vec<f64>>,
    fly: Option<Vec<f64>>,
    keys: Option<Vec<String>>,
    click: Option<Vec<f64>>,
    frames: Option<i64>,
    screenshot: Option<PathBuf>,
}

fn numbers<const N: usize>(
    key: &str,
    v: Option<Vec<f64>>,
) -> std::result::Result<Option<[f64; N]>, String> {
    match v {
        None => Ok(None),
        Some(v) if v.len() == N && v.iter().all(|x| x.is_finite()) => {
            let mut a = [0.0; N];
            a.copy_from_slice(&v);
            Ok(Some(a))
        }
        Some(v) => Err(format!("`{key}` must be {N} finite numbers, found {v:?}")),
    }
}

fn convert(raw: RawStep, base: &Path) -> std::result::Result<Step, String> {
    let wait = match (raw.wait.as_deref(), raw.timeout_s) {
        (None, None) => None,
        (None, Some(_)) => return Err("`timeout_s` needs `wait`".into()),
        (Some("scene-change"), t) => {
            let t = t.unwrap_or(30.0);
            // Also refuses NaN, and values `Duration::from_secs_f64` would panic on.
            if !(t > 0.0 && t <= MAX_TIMEOUT_S) {
                return Err(format!(
                    "`timeout_s` must be a number of seconds above 0 and at most {MAX_TIMEOUT_S} \
                     (a day), found {t}"
                ));
            }
            Some(Duration::from_secs_f64(t))
        }
        (Some(other), _) => {
            return Err(format!("`wait` must be \"scene-change\", found {other:?}"))
        }
    };
    let v3 = |k: &str, v| numbers::<3>(k, v).map(|o| o.map(DVec3::from_array));
    let v2 = |k: &str, v| numbers::<2>(k, v).map(|o| o.map(|a| (a[0], a[1])));
    let fov_deg = match raw.fov_deg {
        Some(f) if !(f > 0.0 && f < 180.0) => {
            return Err(format!(
                "`fov_deg` must be between 0 and 180 degrees (both excluded), found {f}"
            ))
        }
        f => f,
    };
    let frames = match raw.frames {
        None => 1,
        Some(n) if (1..=1_000_000).contains(&n) => n as u32,
        Some(n) => return Err(format!("`frames` must be between 1 and 1000000, found {n}")),
    };
    let click = v2("click", raw.click)?;
    if let Some((x, y)) = click {
        if x < 0.0 || y < 0.0 {
            return Err(format!(
                "`click` must be a window pixel (x, y ≥ 0), found [{x}, {y}]"
            ));
        }
    }
    for k in raw.keys.iter().flatten() {
        if super::input::action_for_key(k).is_none() {
            return Err(format!("`keys`: {k:?} is not one of the preview's keys"));
        }
    }
    Ok(Step {
        wait,
        eye: v3("eye", raw.eye)?,
        look_at: v3("look_at", raw.look_at)?,
        up: v3("up", raw.up)?,
        fov_deg,
        orbit: v2("orbit", raw.orbit)?,
        look: v2("look", raw.look)?,
        fly: v3("fly", raw.fly)?,
        keys: raw.keys.unwrap_or_default(),
        click,
        frames,
        screenshot: raw
            .screenshot
            .map(|p| if p.is_relative() { base.join(p) } else { p }),
        rerender: false,
        label: None,
    })
}

/// Reads a camera path (at most [`PATH_BYTES_MAX`]; a FIFO is fine, as for
/// `--camera-path <(generate)`). Relative screenshot paths are relative to the current
/// directory.
pub(crate) fn read_path(path: &Path) -> Result<Vec<Step>> {
    let io = |source: std::io::Error| match source.kind() {
        std::io::ErrorKind::NotFound => {
            Error::Usage(format!("{}: camera path file not found", path.display()))
        }
        _ => Error::Io {
            path: path.to_path_buf(),
            source,
        },
    };
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .map_err(io)?
        .take(PATH_BYTES_MAX + 1)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    let input = |message: String| Error::Input {
        file: path.display().to_string(),
        location: "file".into(),
        message,
    };
    if bytes.len() as u64 > PATH_BYTES_MAX {
        return Err(input(format!(
            "a camera path must be at most {} MiB",
            PATH_BYTES_MAX >> 20
        )));
    }
    let text = String::from_utf8(bytes).map_err(|e| {
        input(format!(
            "the file is not valid UTF-8 text (byte {})",
            e.utf8_error().valid_up_to()
        ))
    })?;
    parse_path(&text, path, Path::new(""))
}

/// Parses camera-path TOML (`file` names it in messages; relative screenshot paths are
/// joined to `base`).
pub(crate) fn parse_path(text: &str, file: &Path, base: &Path) -> Result<Vec<Step>> {
    let input = |location: String, message: String| Error::Input {
        file: file.display().to_string(),
        location,
        message,
    };
    let raw: RawPath =
        toml::from_str(text).map_err(|e| input("toml".into(), e.message().to_string()))?;
    if raw.step.is_empty() {
        return Err(input(
            "step".into(),
            "a camera path needs at least one [[step]]".into(),
        ));
    }
    raw.step
        .into_iter()
        .enumerate()
        .map(|(i, s)| convert(s, base).map_err(|m| input(format!("step[{}]", i + 1), m)))
        .collect()
}

/// The camera path of `--bench`, in three labelled phases: `turning` frames turning the
/// view back and forth about the eye (half a degree a frame, ±15°), `walking` frames
/// flying forward 5 mm a frame (every frame a new eye position), then `still` frames of
/// the same view rendered afresh at full resolution.
pub(crate) fn bench_path(turning: u32, walking: u32, still: u32) -> Vec<Step> {
    let mut steps = Vec::new();
    for i in 0..turning {
        let yaw = if (i / 30) % 2 == 0 { 0.5 } else { -0.5 };
        steps.push(Step {
            look: Some((yaw, 0.0)),
            label: Some("turning"),
            ..Default::default()
        });
    }
    for _ in 0..walking {
        steps.push(Step {
            fly: Some(DVec3::new(0.005, 0.0, 0.0)),
            label: Some("walking"),
            ..Default::default()
        });
    }
    steps.push(Step {
        frames: still,
        rerender: true,
        label: Some("still"),
        ..Default::default()
    });
    steps
}

/// What the player wants for the next frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Before {
    /// Render a frame (afresh when `force`).
    Render {
        /// Render even if nothing changed.
        force: bool,
    },
    /// Waiting for the scene file to change: no frame now.
    Wait,
    /// The path is done.
    Finished,
}

/// Plays a camera path on a [`Session`].
pub(crate) struct Player {
    steps: Vec<Step>,
    index: usize,
    started: bool,
    frames_left: u32,
    deadline: Option<Instant>,
    changed: bool,
    quit: bool,
}

impl Player {
    /// A player at the first step.
    pub(crate) fn new(steps: Vec<Step>) -> Self {
        Player {
            steps,
            index: 0,
            started: false,
            frames_left: 0,
            deadline: None,
            changed: false,
            quit: false,
        }
    }

    /// Whether the current step is waiting for the scene file.
    pub(crate) fn waiting(&self) -> bool {
        self.deadline.is_some()
    }

    /// The label of the step being played (between [`Player::before_frame`] and
    /// [`Player::after_frame`]).
    pub(crate) fn label(&self) -> Option<&'static str> {
        self.steps.get(self.index).and_then(|s| s.label)
    }

    /// Whether a scripted key asked to quit.
    pub(crate) fn quit(&self) -> bool {
        self.quit
    }

    /// While the step waits for the scene file: when its timeout fires (the window must
    /// wake then even if nothing is drawn), or the timeout's error once it has passed
    /// (exit status 1, as the other camera-path errors). None when not waiting.
    pub(crate) fn wait_deadline(&self, session: &Session, now: Instant) -> Result<Option<Instant>> {
        let Some(d) = self.deadline.filter(|_| !self.changed) else {
            return Ok(None);
        };
        if now < d {
            return Ok(Some(d));
        }
        let n = self.index + 1;
        let t = self
            .steps
            .get(self.index)
            .and_then(|s| s.wait)
            .map_or(0.0, |w| w.as_secs_f64());
        let what = if session.watcher().loading() {
            format!("the scene file changed, but loading it did not finish within {t} s")
        } else {
            format!("the scene file did not change within {t} s")
        };
        Err(Error::Runtime(format!(
            "preview: camera path step {n}: {what}"
        )))
    }

    /// The scene file changed (a reload or a failed one): ends a wait.
    pub(crate) fn scene_changed(&mut self) {
        if self.deadline.is_some() {
            self.changed = true;
        }
    }

    /// Before a frame: starts the step if it has not started (wait, camera, moves, keys,
    /// click).
    pub(crate) fn before_frame(&mut self, session: &mut Session, now: Instant) -> Result<Before> {
        if self.quit || self.index >= self.steps.len() {
            return Ok(Before::Finished);
        }
        let n = self.index + 1;
        let step = self.steps[self.index].clone();
        if !self.started {
            if let Some(timeout) = step.wait {
                match self.deadline {
                    None => {
                        self.deadline = Some(now + timeout);
                        self.changed = false;
                        eprintln!(
                            "preview: camera path step {n}: waiting for {} to change",
                            session.watcher().path().display()
                        );
                        return Ok(Before::Wait);
                    }
                    Some(_) if self.changed => {
                        self.deadline = None;
                    }
                    Some(_) => {
                        self.wait_deadline(session, now)?;
                        return Ok(Before::Wait);
                    }
                }
            }
            let step_err =
                |m: String| Error::Runtime(format!("preview: camera path step {n}: {m}"));
            if step.eye.is_some()
                || step.look_at.is_some()
                || step.up.is_some()
                || step.fov_deg.is_some()
            {
                let c = session.camera();
                let cam = crate::scene::Camera {
                    eye: step.eye.unwrap_or(c.eye),
                    look_at: step.look_at.unwrap_or(c.look_at),
                    up: step.up.unwrap_or(c.up),
                    fov_deg: step.fov_deg.unwrap_or(c.fov_deg),
                    ..c
                };
                session.set_camera(cam).map_err(step_err)?;
            }
            session.turn_deg(step.orbit, step.look);
            if let Some(f) = step.fly {
                session.fly(f.x, f.y, f.z);
            }
            for k in &step.keys {
                if let Some(a) = super::input::action_for_key(k) {
                    if session.apply(a) {
                        self.quit = true;
                        return Ok(Before::Finished);
                    }
                }
            }
            if let Some((x, y)) = step.click {
                session.click(x, y);
            }
            self.started = true;
            self.frames_left = step.frames.max(1);
        }
        Ok(Before::Render {
            force: step.rerender,
        })
    }

    /// After a frame: counts it, saves the step's screenshot after its last frame.
    pub(crate) fn after_frame(&mut self, session: &Session) -> Result<()> {
        if !self.started {
            return Ok(());
        }
        self.frames_left = self.frames_left.saturating_sub(1);
        if self.frames_left == 0 {
            if let Some(p) = &self.steps[self.index].screenshot {
                let (w, h) = session.size();
                crate::render::tonemap::write_png(p, w, h, session.image())?;
                eprintln!(
                    "preview: camera path step {}: saved {}",
                    self.index + 1,
                    p.display()
                );
            }
            self.index += 1;
            self.started = false;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_every_field() {
        let text = r#"
[[step]]
eye = [1, 2, 1.5]
look_at = [3, 0, 1]
frames = 2
keys = ["b", "+"]
click = [10, 20]
screenshot = "a.png"
[[step]]
wait = "scene-change"
timeout_s = 5
orbit = [10, -2]
look = [1, 0]
fly = [0.5, 0, 0]
"#;
        let steps = parse_path(text, Path::new("p.toml"), Path::new("/tmp")).unwrap();
        assert_eq!(steps.len(), 2);
        assert_eq!(steps[0].eye, Some(DVec3::new(1.0, 2.0, 1.5)));
        assert_eq!(steps[0].frames, 2);
        assert_eq!(steps[0].keys, vec!["b", "+"]);
        assert_eq!(steps[0].click, Some((10.0, 20.0)));
        assert_eq!(
            steps[0].screenshot.as_deref(),
            Some(Path::new("/tmp/a.png"))
        );
        assert_eq!(steps[1].wait, Some(Duration::from_secs(5)));
        assert_eq!(steps[1].orbit, Some((10.0, -2.0)));
        assert_eq!(steps[1].frames, 1);
    }

    #[test]
    fn errors_name_the_step() {
        let bad = [
            ("[[step]]\neye = [1, 2]\n", "step[1]"),
            ("[[step]]\n[[step]]\nframes = 0\n", "step[2]"),
            ("[[step]]\nkeys = [\"z\"]\n", "step[1]"),
            ("[[step]]\nwait = \"forever\"\n", "step[1]"),
            ("[[step]]\nzoom = 3\n", "toml"),
            ("", "step"),
        ];
        for (text, loc) in bad {
            let e = parse_path(text, Path::new("p.toml"), Path::new(""))
                .unwrap_err()
                .to_string();
            assert!(e.starts_with(&format!("p.toml: {loc}")), "{text:?}: {e}");
        }
    }

    #[test]
    fn timeout_s_is_bounded_before_it_becomes_a_duration() {
        // 1e300 made `Duration::from_secs_f64` panic; NaN and the others were refused
        // with a message that did not give the bound.
        for t in [
            "1e300",
            "1.7e308",
            "86400.001",
            "-1",
            "0",
            "nan",
            "inf",
            "-inf",
        ] {
            let text = format!("[[step]]\nwait = \"scene-change\"\ntimeout_s = {t}\n");
            let e = parse_path(&text, Path::new("p.toml"), Path::new(""))
                .unwrap_err()
                .to_string();
            assert!(e.starts_with("p.toml: step[1]: `timeout_s`"), "{t}: {e}");
            assert!(e.contains("at most 86400"), "{t}: {e}");
        }
        let text = "[[step]]\nwait = \"scene-change\"\ntimeout_s = 86400\n";
        let steps = parse_path(text, Path::new("p.toml"), Path::new("")).unwrap();
        assert_eq!(steps[0].wait, Some(Duration::from_secs(86_400)));
        let text = "[[step]]\nwait = \"scene-change\"\ntimeout_s = 1e-9\n";
        let steps = parse_path(text, Path::new("p.toml"), Path::new("")).unwrap();
        assert!(steps[0].wait.is_some_and(|w| w <= Duration::from_nanos(1)));
    }

    #[test]
    fn other_numbers_of_a_step_are_bounded() {
        let bad = [
            ("frames = 1000001", "`frames`"),
            ("frames = -1", "`frames`"),
            ("frames = 9223372036854775807", "`frames`"),
            ("fov_deg = nan", "`fov_deg`"),
            ("fov_deg = 1e300", "`fov_deg`"),
            ("eye = [1, inf, 1]", "`eye`"),
            ("orbit = [nan, 0]", "`orbit`"),
            ("fly = [1, 0, -inf]", "`fly`"),
            ("click = [-1, 0]", "`click`"),
            ("click = [nan, 0]", "`click`"),
        ];
        for (line, key) in bad {
            let text = format!("[[step]]\n{line}\n");
            let e = parse_path(&text, Path::new("p.toml"), Path::new(""))
                .unwrap_err()
                .to_string();
            assert!(
                e.starts_with(&format!("p.toml: step[1]: {key}")),
                "{line}: {e}"
            );
        }
    }

    #[test]
    fn a_path_file_over_the_cap_is_refused() {
        let dir = std::env::temp_dir().join(format!("skylight-path-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("big.toml");
        let f = std::fs::File::create(&p).unwrap();
        f.set_len(PATH_BYTES_MAX + 1).unwrap();
        drop(f);
        let e = read_path(&p).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert!(e.to_string().contains("at most 1 MiB"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn bench_path_turns_walks_then_holds() {
        let p = bench_path(10, 4, 3);
        assert_eq!(p.len(), 15);
        assert!(p[..10]
            .iter()
            .all(|s| s.look.is_some() && s.label == Some("turning")));
        assert!(p[10..14]
            .iter()
            .all(|s| s.fly.is_some() && s.label == Some("walking")));
        assert!(p[14].rerender && p[14].frames == 3 && p[14].label == Some("still"));
    }
}
