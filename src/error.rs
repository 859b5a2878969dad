//! The crate's error type and its mapping to exit codes (0 ok, 1 runtime failure, 2 bad input).

use std::path::PathBuf;

/// Everything that can go wrong, each variant with what a user needs to fix it.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A scene file broke a rule: the file, the entry (`window[2]`, `object "desk"`) and the problem.
    #[error("{file}: {entry}: {message}")]
    Scene {
        /// The scene file.
        file: String,
        /// The entry at fault, e.g. `window[2]` or `object "desk"`.
        entry: String,
        /// What is wrong.
        message: String,
    },
    /// Any other bad input file (points CSV, camera path): the file, where, and what.
    #[error("{file}: {location}: {message}")]
    Input {
        /// The input file.
        file: String,
        /// Where in it, e.g. `row 3`.
        location: String,
        /// What is wrong.
        message: String,
    },
    /// Bad command-line arguments.
    #[error("{0}")]
    Usage(String),
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// No usable GPU adapter, or the GPU failed.
    #[error("GPU: {0}")]
    Gpu(String),
    /// Coordinates beyond what the f64 evaluation resolves to its accuracy contract
    /// (see [`crate::scene::Scene::check_precision`]).
    #[error("{0}")]
    Precision(String),
    /// Some other runtime failure.
    #[error("{0}")]
    Runtime(String),
}

impl Error {
    /// The process exit code for this error: 2 for bad input, 1 otherwise.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Scene { .. } | Error::Input { .. } | Error::Usage(_) => 2,
            Error::Io { .. } | Error::Gpu(_) | Error::Precision(_) | Error::Runtime(_) => 1,
        }
    }

    /// A scene error.
    pub(crate) fn scene(
        file: impl std::fmt::Display,
        entry: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        Error::Scene {
            file: file.to_string(),
            entry: entry.into(),
            message: message.into(),
        }
    }
}

/// Result with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
