//! What the Rerun tests share: the Rerun CLI and Python SDK of the SDK's version, from the venv
//! `scripts/test-all.sh` makes, and `rerun rrd verify`.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The venv with `rerun-sdk==0.36.3` (`$WLR_RERUN_VENV`, default
/// `~/.cache/wlr-studio/rerun-venv`).
pub fn venv() -> PathBuf {
    let v = std::env::var_os("WLR_RERUN_VENV")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(std::env::var_os("HOME").unwrap_or_default())
                .join(".cache/wlr-studio/rerun-venv")
        });
    assert!(
        v.join("bin/rerun").exists(),
        "no Rerun CLI in {v:?}: run scripts/test-all.sh, or python3 -m venv {v:?} && {v:?}/bin/pip install rerun-sdk==0.36.3"
    );
    v
}

/// `rerun rrd verify FILE`, which must pass.
pub fn verify(rrd: &Path) {
    let o = Command::new(venv().join("bin/rerun"))
        .args(["rrd", "verify"])
        .arg(rrd)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "rerun rrd verify failed: {}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}
