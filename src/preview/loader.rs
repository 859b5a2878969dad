//! The preview's scene reloads, off the event loop. Parsing and validating a scene,
//! classifying it and solving its interreflection can take seconds (minutes with
//! thousands of patches and bounces); done on the event loop they froze the window. The
//! watcher hands the changed file's bytes to one worker thread, which builds the
//! [`Loaded`] scene while the window keeps showing (and rendering, and answering input
//! for) the previous one; the event loop picks the result up between frames, so a frame
//! is always of one scene.
//!
//! Only the newest request matters. Each has an id; the worker skips requests already
//! replaced in its queue, and a running load is cancelled as soon as a newer request
//! exists or the [`Loader`] is dropped (the window closed): the interreflection solve
//! looks at that between its rows, iterations and bounces ([`Cancel`]). The
//! classification is not cancellable; a load replaced during it stops right after it.

use super::watch::{parse_scene, Loaded};
use crate::radiosity::Cancel;
use crate::{Error, Result};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{self, Receiver, Sender, TryRecvError};
use std::sync::Arc;

/// A finished load: the scene, or the message saying why it cannot be used.
pub(crate) type Outcome = std::result::Result<Loaded, String>;

struct Job {
    id: u64,
    bytes: Vec<u8>,
    path: PathBuf,
}

struct Done {
    id: u64,
    outcome: Outcome,
}

/// No request has this id: storing it cancels whatever runs (see [`Drop`]).
const CLOSED: u64 = u64::MAX;

/// The worker thread and the requests sent to it.
pub(crate) struct Loader {
    jobs: Sender<Job>,
    done: Receiver<Done>,
    /// The id of the newest request (or [`CLOSED`]): a load whose id differs is cancelled.
    latest: Arc<AtomicU64>,
    /// Whether a request has been sent and its outcome not yet taken.
    pending: bool,
    #[cfg(test)]
    worker: Option<std::thread::JoinHandle<()>>,
}

impl Loader {
    /// Starts the worker thread.
    pub(crate) fn new() -> Result<Self> {
        let (jobs, job_rx) = mpsc::channel();
        let (done_tx, done) = mpsc::channel();
        let latest = Arc::new(AtomicU64::new(0));
        let shared = latest.clone();
        let worker = std::thread::Builder::new()
            .name("scene loader".into())
            .spawn(move || work(job_rx, done_tx, shared))
            .map_err(|e| {
                Error::Runtime(format!(
                    "preview: could not start the thread that reloads the scene: {e}"
                ))
            })?;
        #[cfg(not(test))]
        drop(worker);
        Ok(Loader {
            jobs,
            done,
            latest,
            pending: false,
            #[cfg(test)]
            worker: Some(worker),
        })
    }

    /// Whether a load is in progress (its outcome not yet taken).
    pub(crate) fn loading(&self) -> bool {
        self.pending
    }

    /// Starts loading `bytes` (the file `path`), cancelling the load in progress.
    pub(crate) fn submit(
        &mut self,
        bytes: Vec<u8>,
        path: &Path,
    ) -> std::result::Result<(), String> {
        // Ids only grow, so a replaced load never becomes current again (Cancel's rule).
        let id = self.latest.load(Ordering::Acquire) + 1;
        self.latest.store(id, Ordering::Release);
        let job = Job {
            id,
            bytes,
            path: path.to_path_buf(),
        };
        if self.jobs.send(job).is_err() {
            self.pending = false;
            return Err(STOPPED.into());
        }
        self.pending = true;
        Ok(())
    }

    /// The outcome of the newest request, once it is there (never blocks).
    pub(crate) fn try_take(&mut self) -> Option<Outcome> {
        loop {
            match self.done.try_recv() {
                Ok(d) if d.id == self.latest.load(Ordering::Acquire) => {
                    self.pending = false;
                    return Some(d.outcome);
                }
                // An outcome a newer request replaced before it was cancelled.
                Ok(_) => {}
                Err(TryRecvError::Empty) => return None,
                Err(TryRecvError::Disconnected) => {
                    let was = std::mem::take(&mut self.pending);
                    return was.then(|| Err(STOPPED.into()));
                }
            }
        }
    }

    /// Waits (at most `limit`) for the newest request's outcome: tests only.
    #[cfg(test)]
    pub(crate) fn wait(&mut self, limit: std::time::Duration) -> Option<Outcome> {
        let end = std::time::Instant::now() + limit;
        while std::time::Instant::now() < end {
            if let Some(o) = self.try_take() {
                return Some(o);
            }
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        None
    }
}

impl Drop for Loader {
    fn drop(&mut self) {
        // Cancels the running load; dropping `jobs` (after this) ends the worker's loop.
        // The worker is not joined: a classification in progress cannot be interrupted,
        // and the window must close at once.
        self.latest.store(CLOSED, Ordering::Release);
    }
}

const STOPPED: &str = "preview: the thread that reloads the scene stopped; restart the preview";

/// The worker: loads the newest request, again and again, until the loader is dropped.
fn work(jobs: Receiver<Job>, done: Sender<Done>, latest: Arc<AtomicU64>) {
    while let Ok(mut job) = jobs.recv() {
        while let Ok(newer) = jobs.try_recv() {
            job = newer;
        }
        let id = job.id;
        let cancelled = || latest.load(Ordering::Acquire) != id;
        let outcome = load(&job.bytes, &job.path, Cancel::when(&cancelled));
        if cancelled() {
            eprintln!(
                "preview: loading {} cancelled (a newer edit or closing the window replaced it)",
                job.path.display()
            );
            continue;
        }
        if let Some(outcome) = outcome {
            if done.send(Done { id, outcome }).is_err() {
                break;
            }
        }
    }
}

/// Parses, validates, classifies and solves: None when cancelled on the way.
pub(crate) fn load(bytes: &[u8], path: &Path, cancel: Cancel) -> Option<Outcome> {
    match parse_scene(bytes, path) {
        Ok(scene) => Loaded::build(scene, 0, cancel).map(Ok),
        Err(e) => Some(Err(e.to_string())),
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use std::time::Duration;

    const GOOD: &str = "[room]\nbox = { min = [0, 0, 0], max = [6, 4, 3] }\n\
        reflectance = 0.5\n\
        [[window]]\npolygon = [[2, 0, 0.9], [4, 0, 0.9], [4, 0, 2.4], [2, 0, 2.4]]\n";

    /// A scene whose interreflection solve takes far longer than any test waits (minutes
    /// on two cores): 1000 bounces over a few thousand patches and a dozen occluders.
    pub(crate) fn slow_scene() -> String {
        let mut t = GOOD.replace("reflectance = 0.5", "reflectance = 0.7");
        for i in 0..4 {
            for j in 0..3 {
                let (x, y) = (1.0 + 1.2 * i as f64, 0.8 + 1.1 * j as f64);
                t += &format!(
                    "[[object]]\nbox = {{ min = [{x}, {y}, 1.2], max = [{}, {}, 1.5] }}\n\
                     reflectance = 0.5\n",
                    x + 0.3,
                    y + 0.3
                );
            }
        }
        t + "[interreflection]\nbounces = 1000\npatch_size = 0.15\n"
    }

    #[test]
    fn a_newer_request_cancels_the_running_solve_and_only_its_outcome_arrives() {
        let mut l = Loader::new().unwrap();
        let path = Path::new("scene.toml");
        l.submit(slow_scene().into_bytes(), path).unwrap();
        // Long enough for the worker to be inside the solve.
        std::thread::sleep(Duration::from_millis(300));
        assert!(l.try_take().is_none() && l.loading());
        l.submit(GOOD.replace("0.5", "0.6").into_bytes(), path)
            .unwrap();
        let o = l
            .wait(Duration::from_secs(120))
            .expect("the newer load never finished");
        let loaded = o.unwrap();
        assert_eq!(loaded.scene.room.face_reflectance[0], 0.6);
        assert!(!l.loading());
        assert!(
            l.try_take().is_none(),
            "the cancelled load delivered an outcome"
        );
    }

    #[test]
    fn dropping_the_loader_ends_the_worker_during_a_solve() {
        let mut l = Loader::new().unwrap();
        l.submit(slow_scene().into_bytes(), Path::new("scene.toml"))
            .unwrap();
        std::thread::sleep(Duration::from_millis(300));
        let worker = l.worker.take().unwrap();
        drop(l);
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            let _ = worker.join();
            let _ = tx.send(());
        });
        assert!(
            rx.recv_timeout(Duration::from_secs(120)).is_ok(),
            "the worker kept solving after the loader was dropped"
        );
    }

    #[test]
    fn a_bad_scene_is_a_message() {
        let mut l = Loader::new().unwrap();
        l.submit(b"[room\n".to_vec(), Path::new("bad.toml"))
            .unwrap();
        let o = l.wait(Duration::from_secs(60)).unwrap();
        assert!(o.err().unwrap().contains("bad.toml"));
    }
}
