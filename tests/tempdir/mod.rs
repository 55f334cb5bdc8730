//! A test's temporary folder, removed when the guard drops: when the test passes and when it
//! fails (a failed Rerun test once left 0.7 GB in /tmp). Named by the test's file, the process
//! and the case, so that tests running side by side never share one.

use std::path::{Path, PathBuf};

pub struct TmpDir(PathBuf);

impl TmpDir {
    /// A fresh, empty folder `wlr-{file}-{pid}-{name}` under the system's temporary folder.
    pub fn new(file: &str, name: &str) -> TmpDir {
        let d = std::env::temp_dir().join(format!("wlr-{file}-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        TmpDir(d)
    }
}

impl std::ops::Deref for TmpDir {
    type Target = PathBuf;
    fn deref(&self) -> &PathBuf {
        &self.0
    }
}

impl AsRef<std::ffi::OsStr> for TmpDir {
    fn as_ref(&self) -> &std::ffi::OsStr {
        self.0.as_os_str()
    }
}

impl AsRef<Path> for TmpDir {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl Drop for TmpDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}
