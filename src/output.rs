//! Output files: written through a temporary name and a rename, so a reader never sees half a
//! file and a failed write leaves the old one in place; output folders checked writable before
//! a run starts.

use std::io::Write;
use std::path::{Path, PathBuf};

/// Why a result could not be written.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    #[error("cannot write {path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
}

impl OutputError {
    fn at(path: &Path) -> impl FnOnce(std::io::Error) -> OutputError + '_ {
        move |source| OutputError::Io {
            path: path.display().to_string(),
            source,
        }
    }
}

/// The temporary name a file is written under before its rename: `NAME.partial` beside it.
/// One left behind means a process was killed while writing (the file itself is then the
/// last whole one, or absent).
pub fn partial_path(path: &Path) -> PathBuf {
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(".partial");
    path.with_file_name(name)
}

/// Writes `bytes` to `path` through a temporary file and a rename, so a reader never sees half
/// a file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    let tmp = partial_path(path);
    let write = || -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    };
    write().map_err(|e| {
        // nothing half-written stays behind
        let _ = std::fs::remove_file(&tmp);
        OutputError::at(path)(e)
    })
}

/// Creates the output directory and checks that it can be written (before the run, so a bad
/// path fails early rather than after a long run).
pub fn prepare_out_dir(dir: &Path) -> Result<PathBuf, OutputError> {
    std::fs::create_dir_all(dir).map_err(OutputError::at(dir))?;
    let probe = dir.join(".wlr-studio-write-test");
    std::fs::write(&probe, b"").map_err(OutputError::at(dir))?;
    let _ = std::fs::remove_file(&probe);
    Ok(dir.to_path_buf())
}
