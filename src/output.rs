//! Output files: written through a temporary name and a rename, so a reader never sees half a
//! file and a failed write leaves the old one in place; output folders checked writable before
//! a run starts.

use std::io::Write;
use std::path::{Component, Path, PathBuf};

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

/// `target` relative to the folder `from` (both resolved on disk first), with `/` separators:
/// how a file written in `from` names `target` (a scenario its robot).
pub fn relative_path(from: &Path, target: &Path) -> std::io::Result<String> {
    let (from, target) = (from.canonicalize()?, target.canonicalize()?);
    let (a, b): (Vec<Component>, Vec<Component>) =
        (from.components().collect(), target.components().collect());
    let common = a.iter().zip(&b).take_while(|(x, y)| x == y).count();
    let mut parts: Vec<String> = vec!["..".into(); a.len() - common];
    parts.extend(
        b[common..]
            .iter()
            .map(|c| c.as_os_str().to_string_lossy().into_owned()),
    );
    Ok(parts.join("/"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_paths_climb_and_descend() {
        let base = std::env::temp_dir().join(format!("wlr-init-rel-{}", std::process::id()));
        let (a, b) = (base.join("x/scenarios"), base.join("y/robots"));
        std::fs::create_dir_all(&a).unwrap();
        std::fs::create_dir_all(&b).unwrap();
        std::fs::write(b.join("r.urdf"), "").unwrap();
        assert_eq!(
            relative_path(&a, &b.join("r.urdf")).unwrap(),
            "../../y/robots/r.urdf"
        );
        assert_eq!(relative_path(&b, &b.join("r.urdf")).unwrap(), "r.urdf");
        std::fs::remove_dir_all(&base).unwrap();
    }
}
