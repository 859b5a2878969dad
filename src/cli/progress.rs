//! Progress on standard error: an indicatif bar drawn only when standard error is a
//! terminal, hidden otherwise (CI logs, pipes), so long work shows progress and scripts
//! see nothing.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;

/// A progress bar for one command.
pub(crate) struct Bar(ProgressBar);

impl Bar {
    /// A bar of `len` steps labelled `what` (`len` 0: the stages set it).
    pub(crate) fn new(len: u64, what: &str) -> Self {
        if !std::io::stderr().is_terminal() {
            return Bar(ProgressBar::hidden());
        }
        let bar = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
        if let Ok(style) = ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} ({eta})") {
            bar.set_style(style.progress_chars("=> "));
        }
        bar.set_message(what.to_string());
        Bar(bar)
    }

    /// One step done.
    pub(crate) fn inc(&self) {
        self.0.inc(1);
    }

    /// The pipeline's progress callback: (stage, done, total) relabels and moves the bar.
    pub(crate) fn report(&self, stage: &str, done: u64, total: u64) {
        self.0.set_message(stage.to_string());
        self.0.set_length(total);
        self.0.set_position(done);
    }

    /// Removes the bar from the terminal.
    pub(crate) fn finish(self) {
        self.0.finish_and_clear();
    }
}
