//! Choosing where the evaluation runs (`--backend auto|gpu|cpu`).
//!
//! This build has only the CPU f64 reference; the GPU backend plugs in here: `select`
//! keeps its signature and gains a `Resolved::Gpu` arm.

use crate::{Error, Result};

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
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Resolved {
    /// The CPU f64 reference ([`crate::direct`]).
    Cpu,
}

/// The outcome of [`select`]: what runs, and a note for standard error when the choice was
/// not the one asked for literally (e.g. `auto` falling back to the CPU).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Selection {
    /// What runs.
    pub resolved: Resolved,
    /// A line for standard error, without the `skylight: ` prefix.
    pub note: Option<String>,
}

/// Resolves the requested backend. `gpu` without a GPU backend is an [`Error::Gpu`]
/// (exit status 1: a runtime failure, not a bad argument).
pub fn select(requested: Backend) -> Result<Selection> {
    match requested {
        Backend::Cpu => Ok(Selection {
            resolved: Resolved::Cpu,
            note: None,
        }),
        Backend::Auto => Ok(Selection {
            resolved: Resolved::Cpu,
            note: Some(
                "backend auto: no GPU backend in this build, using the CPU f64 reference".into(),
            ),
        }),
        Backend::Gpu => Err(Error::Gpu(
            "no GPU backend in this build; use --backend cpu (or auto) for the CPU f64 reference"
                .into(),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn selection() {
        assert_eq!(
            select(Backend::Cpu).unwrap(),
            Selection {
                resolved: Resolved::Cpu,
                note: None
            }
        );
        let auto = select(Backend::Auto).unwrap();
        assert_eq!(auto.resolved, Resolved::Cpu);
        assert!(auto.note.unwrap().contains("CPU"));
        let e = select(Backend::Gpu).unwrap_err();
        assert_eq!(e.exit_code(), 1);
    }
}
