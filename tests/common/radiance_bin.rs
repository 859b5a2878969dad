//! Radiance's binaries for the tests that run it (`radiance::`, `radiance_picture::`): the
//! PyPI package `pyradiance` ships them. Without them a test fails when `CI=true` and
//! skips loudly otherwise.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The programs the tests run; all must be in pyradiance's `bin`.
pub const TOOLS: [&str; 5] = ["oconv", "rtrace", "getinfo", "pvalue", "evalglare"];

/// The Python that has pyradiance: `$SKYLIGHT_PYTHON`, else the virtual environment
/// `ci/test` creates (`.venv/`, so a system Python that refuses `pip install` (PEP 668)
/// is never touched), else `python3`.
pub fn python() -> PathBuf {
    if let Some(p) = std::env::var_os("SKYLIGHT_PYTHON") {
        return PathBuf::from(p);
    }
    let venv = Path::new(env!("CARGO_MANIFEST_DIR")).join(".venv/bin/python3");
    if venv.is_file() {
        venv
    } else {
        PathBuf::from("python3")
    }
}

/// Radiance's `bin` and `lib` directories from the pyradiance package, or why not.
pub fn radiance_dirs() -> Result<(PathBuf, PathBuf), String> {
    let py = python();
    let out = Command::new(&py)
        .args([
            "-c",
            "import pyradiance, os; print(os.path.dirname(pyradiance.__file__))",
        ])
        .output()
        .map_err(|e| format!("cannot run {}: {e}", py.display()))?;
    if !out.status.success() {
        return Err(format!(
            "{} cannot import pyradiance: {}",
            py.display(),
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    let root = PathBuf::from(String::from_utf8_lossy(&out.stdout).trim());
    let (bin, lib) = (root.join("bin"), root.join("lib"));
    for exe in TOOLS {
        if !bin.join(exe).is_file() {
            return Err(format!("{} is missing", bin.join(exe).display()));
        }
    }
    Ok((bin, lib))
}

/// Radiance's directories, or `None` after a loud skip; a failure when `CI=true`.
pub fn radiance_or_skip(test: &str) -> Option<(PathBuf, PathBuf)> {
    match radiance_dirs() {
        Ok(d) => Some(d),
        Err(e) => {
            if std::env::var("CI")
                .map(|v| v == "true" || v == "1")
                .unwrap_or(false)
            {
                panic!("{test}: CI=true but no Radiance: {e} — ci/test installs pyradiance");
            }
            eprintln!("\n!!!!!!!! {test}: SKIPPED — no Radiance ({e}; `pip install pyradiance`) !!!!!!!!\n");
            None
        }
    }
}
