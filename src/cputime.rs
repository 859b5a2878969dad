//! CPU time used by this process, for estimates that must not depend on how busy the
//! machine is while they are measured (`skylight check`): wall time on a loaded machine
//! mixes in other programs' work, CPU time counts only ours.

use std::time::{Duration, Instant};

/// A point to measure CPU time from: the process's CPU time where the system reports it
/// (Unix), else the wall clock.
#[derive(Clone, Copy, Debug)]
pub struct CpuClock {
    start_cpu: Option<Duration>,
    start_wall: Instant,
}

/// The CPU time of every thread of this process so far (`CLOCK_PROCESS_CPUTIME_ID`).
#[cfg(unix)]
fn process_cpu_time() -> Option<Duration> {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec for the duration of the call.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut ts) };
    (rc == 0).then(|| Duration::new(ts.tv_sec as u64, ts.tv_nsec as u32))
}

#[cfg(not(unix))]
fn process_cpu_time() -> Option<Duration> {
    None
}

impl CpuClock {
    /// Starts measuring.
    pub fn start() -> Self {
        CpuClock {
            start_cpu: process_cpu_time(),
            start_wall: Instant::now(),
        }
    }

    /// CPU time used by the process since [`CpuClock::start`] (wall time where CPU time is
    /// not available).
    pub fn elapsed(&self) -> Duration {
        match (self.start_cpu, process_cpu_time()) {
            (Some(a), Some(b)) => b.saturating_sub(a),
            _ => self.start_wall.elapsed(),
        }
    }
}
