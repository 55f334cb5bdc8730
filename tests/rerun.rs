//! The Rerun stream, checked with the real Rerun tooling of the same version (0.36.3):
//! `rerun rrd verify`, and the Python SDK's reader (`tests/rerun_check.py`). Both come from
//! `pip install rerun-sdk==0.36.3` into the venv `scripts/test-all.sh` makes
//! (`$WLR_RERUN_VENV`, default `~/.cache/wlr-studio/rerun-venv`).

use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_wlr-studio");

fn venv() -> PathBuf {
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

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("wlr-rerun-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn verify(rrd: &PathBuf) {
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

#[test]
fn saved_recording_verifies_and_matches_the_trace() {
    let dir = tmp("save");
    let rrd = dir.join("pv.rrd");
    let o = Command::new(BIN)
        .args(["run", "assets/scenarios/paper_velocity.toml", "--out"])
        .arg(&dir)
        .arg("--rerun")
        .arg(format!("save={}", rrd.display()))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    verify(&rrd);
    let o = Command::new(venv().join("bin/python"))
        .arg("tests/rerun_check.py")
        .arg(&rrd)
        .arg(dir.join("trace.csv"))
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "rerun_check.py failed:\n{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

/// No viewer listening: one warning, and the run finishes with its normal results.
#[test]
fn connect_without_a_viewer_warns_once_and_runs_normally() {
    let dir = tmp("connect");
    // a port nothing listens on
    let o = Command::new(BIN)
        .args([
            "run",
            "assets/scenarios/paper_velocity.toml",
            "--rerun",
            "connect=rerun+http://127.0.0.1:9/proxy",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert_eq!(err.matches("no Rerun viewer").count(), 1, "{err}");
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(m["fell"], false);
    assert!(m["speed_error_max_pct"].as_f64().unwrap() < 2.656);
}

/// Ctrl-C mid-run still leaves a recording that `rerun rrd verify` accepts.
#[test]
fn an_interrupted_run_leaves_a_valid_recording() {
    let dir = tmp("sigint");
    let rrd = dir.join("long.rrd");
    let mut child = Command::new(BIN)
        .args([
            "run",
            "assets/scenarios/paper_velocity.toml",
            "--set",
            "duration_s=600",
            "--out",
        ])
        .arg(&dir)
        .arg("--rerun")
        .arg(format!("save={}", rrd.display()))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // let it run a little, then interrupt it as Ctrl-C would
    let start = Instant::now();
    while !rrd.exists() && start.elapsed() < Duration::from_secs(30) {
        std::thread::sleep(Duration::from_millis(50));
    }
    std::thread::sleep(Duration::from_millis(1500));
    let pid = child.id().to_string();
    assert!(Command::new("kill")
        .args(["-INT", &pid])
        .status()
        .unwrap()
        .success());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130), "interrupted runs exit 130");
    verify(&rrd);
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(m["interrupted"], true);
}

#[test]
fn an_unwritable_recording_path_fails_early() {
    let dir = tmp("unwritable");
    let o = Command::new(BIN)
        .args([
            "run",
            "assets/scenarios/paper_velocity.toml",
            "--rerun",
            "save=/nonexistent-dir/x.rrd",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("cannot write the Rerun recording /nonexistent-dir/x.rrd"),
        "{err}"
    );
    assert!(
        !dir.join("trace.csv").exists(),
        "nothing written after the failure"
    );
}

/// A "viewer" that accepts the connection and then goes away mid-run: the run still finishes
/// with its normal results, and the exit does not hang.
#[test]
fn a_viewer_that_goes_away_mid_run_is_survived() {
    let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let port = listener.local_addr().unwrap().port();
    // accept for a while, hold the sockets 0.3 s, then close them and the listener
    let server = std::thread::spawn(move || {
        listener.set_nonblocking(true).unwrap();
        let start = Instant::now();
        let mut held = Vec::new();
        while start.elapsed() < Duration::from_millis(300) {
            if let Ok((s, _)) = listener.accept() {
                held.push(s);
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        drop(held);
    });
    let dir = tmp("gone");
    let start = Instant::now();
    let o = Command::new(BIN)
        .args(["run", "assets/scenarios/paper_velocity.toml", "--rerun"])
        .arg(format!("connect=rerun+http://127.0.0.1:{port}/proxy"))
        .arg("--out")
        .arg(&dir)
        .output()
        .unwrap();
    server.join().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    // the exit waits at most 10 s for the stream; the run itself takes well under a second
    assert!(
        start.elapsed() < Duration::from_secs(60),
        "took {:?}",
        start.elapsed()
    );
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(m["fell"], false);
    assert!(m["speed_error_max_pct"].as_f64().unwrap() < 2.656);
}
