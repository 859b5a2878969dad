//! Writing output files so that a reader never sees a half-written file, and checking the
//! output path before a long computation starts.

use crate::{Error, Result};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The directory an output file will be written into (`.` for a bare file name).
fn parent_dir(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Checks that `path` can be an output file: its directory exists and `path` is not a
/// directory. Call it before any computation, so that a long run never fails at the end
/// on a mistyped path. Failures are [`Error::Usage`] (exit status 2: a bad argument).
pub fn check_output_path(path: &Path) -> Result<()> {
    if path.as_os_str().is_empty() {
        return Err(Error::Usage("empty output path".into()));
    }
    if path.is_dir() {
        return Err(Error::Usage(format!(
            "cannot write {}: it is a directory",
            path.display()
        )));
    }
    let dir = parent_dir(path);
    if !dir.is_dir() {
        return Err(Error::Usage(format!(
            "cannot write {}: directory {} does not exist",
            path.display(),
            dir.display()
        )));
    }
    if path.file_name().is_none() {
        return Err(Error::Usage(format!(
            "cannot write {}: not a file name",
            path.display()
        )));
    }
    Ok(())
}

/// Writes `bytes` to `path` atomically: first to a temporary file `.NAME.tmp-PID` in the
/// same directory (so the rename stays on one file system), flushed to disk, then renamed
/// over `path`. On failure the temporary file is removed and `path` is left as it was.
/// Errors are [`Error::Io`] naming `path`.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let io_err = |source: std::io::Error| Error::Io {
        path: path.to_path_buf(),
        source,
    };
    let name = path.file_name().ok_or_else(|| {
        io_err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "not a file name",
        ))
    })?;
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(name);
    tmp_name.push(format!(".tmp-{}", std::process::id()));
    let tmp = parent_dir(path).join(tmp_name);
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        drop(f);
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(io_err(e));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d =
            std::env::temp_dir().join(format!("skylight-atomic-{}-{}", name, std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn writes_and_replaces_leaving_no_temporary() {
        let d = scratch("replace");
        let p = d.join("out.csv");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        let names: Vec<_> = std::fs::read_dir(&d)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1, "{names:?}");
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn missing_directory_is_a_usage_error() {
        let d = scratch("missing");
        let p = d.join("nope").join("out.csv");
        match check_output_path(&p) {
            Err(Error::Usage(m)) => assert!(m.contains("does not exist"), "{m}"),
            other => panic!("{other:?}"),
        }
        assert!(matches!(write_atomic(&p, b"x"), Err(Error::Io { .. })));
        assert!(matches!(check_output_path(&d), Err(Error::Usage(_))));
        assert!(check_output_path(&d.join("ok.csv")).is_ok());
        assert!(check_output_path(Path::new("bare-name.csv")).is_ok());
        std::fs::remove_dir_all(&d).unwrap();
    }
}
