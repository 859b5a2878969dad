//! Choosing where the evaluation runs (`--backend auto|gpu|cpu`).

use crate::gpu::GpuContext;
use crate::Result;

/// The backend the user asked for.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Backend {
    /// A GPU adapter when one is found (lavapipe counts), else the CPU, saying so on stderr.
    #[default]
    Auto,
    /// The GPU; fails with a clear message when there is no adapter.
    Gpu,
    /// The CPU f64 reference.
    Cpu,
}

/// The backend that will actually run.
pub enum Resolved {
    /// The CPU f64 reference ([`crate::direct`]).
    Cpu,
    /// The WGSL kernels on this device.
    Gpu(Box<GpuContext>),
}

/// The outcome of [`select`]: what runs, and a line for standard error saying which
/// adapter was used or why `auto` fell back to the CPU.
pub(crate) struct Selection {
    /// What runs.
    pub resolved: Resolved,
    /// A line for standard error, without the `skylight: ` prefix.
    pub note: Option<String>,
}

/// Resolves the requested backend. `gpu` without an adapter is an [`crate::Error::Gpu`]
/// (exit status 1: a runtime failure, not a bad argument).
pub(crate) fn select(requested: Backend) -> Result<Selection> {
    match requested {
        Backend::Cpu => Ok(Selection {
            resolved: Resolved::Cpu,
            note: None,
        }),
        Backend::Gpu => {
            let ctx = GpuContext::new()?;
            let note = format!("backend gpu: {}", ctx.describe());
            Ok(Selection {
                resolved: Resolved::Gpu(Box::new(ctx)),
                note: Some(note),
            })
        }
        Backend::Auto => match GpuContext::new() {
            Ok(ctx) => {
                let note = format!("backend auto: using GPU adapter {}", ctx.describe());
                Ok(Selection {
                    resolved: Resolved::Gpu(Box::new(ctx)),
                    note: Some(note),
                })
            }
            Err(e) => Ok(Selection {
                resolved: Resolved::Cpu,
                note: Some(format!("backend auto: {e}; using the CPU f64 reference")),
            }),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cpu_is_always_available_and_silent() {
        let s = select(Backend::Cpu).unwrap();
        assert!(matches!(s.resolved, Resolved::Cpu));
        assert!(s.note.is_none());
    }

    #[test]
    fn auto_always_resolves_and_says_what_it_chose() {
        let s = select(Backend::Auto).unwrap();
        let note = s.note.unwrap();
        match s.resolved {
            Resolved::Cpu => assert!(note.contains("CPU"), "{note}"),
            Resolved::Gpu(_) => assert!(note.contains("GPU adapter"), "{note}"),
        }
    }
}
