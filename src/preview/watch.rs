//! The scene file, watched: polled every [`POLL_INTERVAL`] for a new modification time,
//! size or inode (no file-notification crate: a poll of one file's metadata is cheap and works on
//! every file system); when either changed and the bytes differ, the file is read and
//! validated again. A good edit replaces the scene; a bad one is reported and the last good
//! scene stays.

use crate::classify::Classification;
use crate::direct::DirectScene;
use crate::scene::{self, Scene};
use crate::Result;
use std::collections::hash_map::DefaultHasher;
use std::hash::{Hash, Hasher};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant, SystemTime};

/// How often the scene file's metadata is looked at.
pub(crate) const POLL_INTERVAL: Duration = Duration::from_millis(500);

/// A scene with what every frame and every pick needs from it, built once per load.
pub(crate) struct Loaded {
    /// The validated scene.
    pub scene: Scene,
    /// Its packed f64 form (picking).
    pub direct: DirectScene,
    /// Its face/window classification (rendering).
    pub classification: Classification,
    /// 1 for the first load, +1 for every successful reload.
    pub generation: u64,
    /// The interreflection solution (computed once per scene content and reused by every
    /// frame; trivial when the scene has none).
    pub solution: std::sync::Arc<crate::radiosity::Solution>,
}

impl Loaded {
    /// Packs and classifies `scene` and solves its interreflection (cached per content).
    pub(crate) fn new(scene: Scene, generation: u64) -> Self {
        let direct = DirectScene::new(&scene);
        let classification = crate::pipeline::classify(&scene).classification;
        let solution = match crate::pipeline::solve(&scene, &|_, _, _| {}) {
            Ok(s) => s,
            Err(e) => {
                eprintln!(
                    "skylight: preview: interreflection failed ({e}); showing direct light only"
                );
                std::sync::Arc::new(crate::radiosity::Solution::trivial())
            }
        };
        Loaded {
            scene,
            direct,
            classification,
            generation,
            solution,
        }
    }
}

/// What one poll found.
pub(crate) enum WatchEvent {
    /// Nothing new (or the poll was not due yet).
    Unchanged,
    /// The file changed and is a valid scene.
    Reloaded(Box<Loaded>),
    /// The file changed and cannot be used: the message (the last good scene stays).
    Failed(String),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Stamp {
    modified: Option<SystemTime>,
    len: u64,
    /// The file's identity: editors that save by writing a new file and renaming it over
    /// the old one change it even within one tick of the modification-time clock.
    inode: u64,
}

fn stamp(path: &Path) -> std::io::Result<Stamp> {
    let m = std::fs::metadata(path)?;
    #[cfg(unix)]
    let inode = std::os::unix::fs::MetadataExt::ino(&m);
    #[cfg(not(unix))]
    let inode = 0;
    Ok(Stamp {
        modified: m.modified().ok(),
        len: m.len(),
        inode,
    })
}

fn hash(bytes: &[u8]) -> u64 {
    let mut h = DefaultHasher::new();
    bytes.hash(&mut h);
    h.finish()
}

/// Loads a scene for the preview: the pipeline's load stage, as for the other commands
/// (a missing file is a bad argument, exit status 2; coordinates f64 cannot resolve are
/// refused).
pub(crate) fn load_scene(path: &Path) -> Result<Scene> {
    crate::pipeline::load(path)
}

/// Watches one scene file.
pub(crate) struct SceneWatcher {
    path: PathBuf,
    stamp: Option<Stamp>,
    content: Option<u64>,
    next_poll: Instant,
    generation: u64,
    /// The message of the last failed reload while it is still the file's state.
    pub error: Option<String>,
}

impl SceneWatcher {
    /// Loads `path` (its errors are the caller's: a preview does not start on a bad file)
    /// and starts watching it.
    pub(crate) fn open(path: &Path) -> Result<(Self, Loaded)> {
        let st = stamp(path).ok();
        let bytes = std::fs::read(path).ok();
        let scene = load_scene(path)?;
        let w = SceneWatcher {
            path: path.to_path_buf(),
            stamp: st,
            content: bytes.as_deref().map(hash),
            next_poll: Instant::now() + POLL_INTERVAL,
            generation: 1,
            error: None,
        };
        Ok((w, Loaded::new(scene, 1)))
    }

    /// The watched file.
    pub(crate) fn path(&self) -> &Path {
        &self.path
    }

    /// When the next poll is due.
    pub(crate) fn next_poll(&self) -> Instant {
        self.next_poll
    }

    /// Polls if due at `now` (see [`SceneWatcher::check`]).
    pub(crate) fn poll(&mut self, now: Instant) -> WatchEvent {
        if now < self.next_poll {
            return WatchEvent::Unchanged;
        }
        self.next_poll = now + POLL_INTERVAL;
        self.check()
    }

    /// Looks at the file now: unchanged metadata → [`WatchEvent::Unchanged`]; changed
    /// bytes → reload.
    pub(crate) fn check(&mut self) -> WatchEvent {
        let st = match stamp(&self.path) {
            Ok(s) => s,
            Err(e) => return self.fail(format!("{}: {e}", self.path.display()), None),
        };
        if Some(st) == self.stamp {
            return WatchEvent::Unchanged;
        }
        let bytes = match std::fs::read(&self.path) {
            Ok(b) => b,
            Err(e) => return self.fail(format!("{}: {e}", self.path.display()), None),
        };
        self.stamp = Some(st);
        let h = hash(&bytes);
        if Some(h) == self.content {
            // Touched or rewritten with the same bytes.
            return WatchEvent::Unchanged;
        }
        self.content = Some(h);
        let parsed = match String::from_utf8(bytes) {
            Ok(text) => scene::parse_str(&text, &self.path),
            Err(_) => scene::load(&self.path),
        }
        .and_then(|s| s.check_precision().map(|()| s));
        match parsed {
            Ok(scene) => {
                self.generation += 1;
                self.error = None;
                WatchEvent::Reloaded(Box::new(Loaded::new(scene, self.generation)))
            }
            Err(e) => self.fail(e.to_string(), Some(h)),
        }
    }

    fn fail(&mut self, message: String, content: Option<u64>) -> WatchEvent {
        if content.is_none() {
            // Unreadable: look again next time whatever the metadata says.
            self.stamp = None;
            self.content = None;
            if self.error.as_deref() == Some(message.as_str()) {
                return WatchEvent::Unchanged;
            }
        }
        self.error = Some(message.clone());
        WatchEvent::Failed(message)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = "[room]\nbox = { min = [0, 0, 0], max = [6, 4, 3] }\nreflectance = 0.5\n\
        [[window]]\npolygon = [[2, 0, 0.9], [4, 0, 0.9], [4, 0, 2.4], [2, 0, 2.4]]\n";

    fn write(path: &Path, text: &str) {
        let tmp = path.with_extension("tmp");
        std::fs::write(&tmp, text).unwrap();
        std::fs::rename(&tmp, path).unwrap();
    }

    #[test]
    fn reloads_good_edits_and_keeps_state_on_bad_ones() {
        let dir = std::env::temp_dir().join(format!("skylight-watch-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("scene.toml");
        write(&path, GOOD);
        let (mut w, first) = SceneWatcher::open(&path).unwrap();
        assert_eq!(first.generation, 1);
        assert!(matches!(w.check(), WatchEvent::Unchanged));

        write(&path, &GOOD.replace("max = [6, 4, 3]", "max = [7, 4, 3]"));
        match w.check() {
            WatchEvent::Reloaded(l) => {
                assert_eq!(l.generation, 2);
                assert_eq!(l.scene.room.solid.bounds().1.x, 7.0);
            }
            _ => panic!("expected a reload"),
        }

        write(&path, "[room\nbroken");
        match w.check() {
            WatchEvent::Failed(m) => assert!(m.contains("scene.toml"), "{m}"),
            _ => panic!("expected a failure"),
        }
        assert!(w.error.is_some());
        // The same broken bytes again: nothing new to say.
        write(&path, "[room\nbroken");
        assert!(matches!(w.check(), WatchEvent::Unchanged));

        write(&path, GOOD);
        assert!(matches!(w.check(), WatchEvent::Reloaded(_)));
        assert!(w.error.is_none());

        std::fs::remove_file(&path).unwrap();
        assert!(matches!(w.check(), WatchEvent::Failed(_)));
        assert!(matches!(w.check(), WatchEvent::Unchanged));
        write(&path, GOOD);
        // The bytes are those of the scene in use, but after a failure the file is new.
        assert!(!matches!(w.check(), WatchEvent::Failed(_)));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
