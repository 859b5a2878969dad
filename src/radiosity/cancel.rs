//! Stopping a solve early. The preview solves each reloaded scene on a worker thread and
//! must be able to drop a solve that a newer edit (or closing the window) made useless:
//! with up to 20 000 patches and 1000 bounces a solve may take minutes.
//!
//! A [`Cancel`] is looked at between the rows of the form factors, the balancing
//! iterations, the bounces and the interpolation nodes. A stage that sees it requested
//! skips the rest of its work and leaves zeros, so a solve that was cancelled is wrong by
//! construction: [`Solution`](super::Solution)'s cancellable entry checks the request
//! after every stage and returns [`Cancel::check`]'s error instead of the solution, and
//! caches nothing. Every other caller passes [`Cancel::NEVER`] (one branch per check,
//! the same results as before cancellation existed).

use crate::{Error, Result};

/// A request to stop a solve, asked by calling a function (`true`: stop). The function
/// must be monotonic: once it returns `true` it keeps returning `true`, so that a check
/// after a stage sees every request a check inside it saw.
#[derive(Clone, Copy)]
pub(crate) struct Cancel<'a>(Option<&'a (dyn Fn() -> bool + Sync)>);

impl<'a> Cancel<'a> {
    /// Never cancelled: the commands other than the preview.
    pub(crate) const NEVER: Cancel<'static> = Cancel(None);

    /// Cancelled once `requested` returns true.
    pub(crate) fn when(requested: &'a (dyn Fn() -> bool + Sync)) -> Self {
        Cancel(Some(requested))
    }

    /// Whether the solve should stop now.
    pub(crate) fn requested(&self) -> bool {
        self.0.is_some_and(|f| f())
    }

    /// `Err` (a runtime error saying so) when the solve was cancelled.
    pub(crate) fn check(&self) -> Result<()> {
        if self.requested() {
            return Err(Error::Runtime(CANCELLED.into()));
        }
        Ok(())
    }
}

/// The message of a cancelled solve's error.
pub(crate) const CANCELLED: &str = "interreflection: the solve was cancelled";

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicBool, Ordering};

    #[test]
    fn never_is_never_requested_and_when_follows_its_function() {
        assert!(!Cancel::NEVER.requested());
        assert!(Cancel::NEVER.check().is_ok());
        let flag = AtomicBool::new(false);
        let f = || flag.load(Ordering::Relaxed);
        let c = Cancel::when(&f);
        assert!(!c.requested() && c.check().is_ok());
        flag.store(true, Ordering::Relaxed);
        assert!(c.requested());
        assert_eq!(c.check().unwrap_err().to_string(), CANCELLED);
    }
}
