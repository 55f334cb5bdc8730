//! The Rerun stream, checked with the real Rerun tooling of the same version (0.36.3):
//! `rerun rrd verify`, the Python SDK's reader (`tests/rerun_check.py`), and the viewer itself
//! under Xvfb (`--screenshot-to`). All come from `pip install rerun-sdk==0.36.3` into the venv
//! `scripts/test-all.sh` makes (`$WLR_RERUN_VENV`, default `~/.cache/wlr-studio/rerun-venv`);
//! the screenshot also needs `xvfb-run` and a Vulkan driver (lavapipe), which it installs too.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

mod rerun_tools;
mod tempdir;
use rerun_tools::{fake_viewer, python_check, venv, verify};
use tempdir::TmpDir;

const BIN: &str = env!("CARGO_BIN_EXE_wlr-studio");

/// `paper_velocity` run into `dir` with its recording saved to `dir/pv.rrd`.
fn save_run(dir: &Path) -> PathBuf {
    let rrd = dir.join("pv.rrd");
    let o = Command::new(BIN)
        .args(["run", "assets/scenarios/paper_velocity.toml", "--out"])
        .arg(dir)
        .arg("--rerun")
        .arg(format!("save={}", rrd.display()))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    rrd
}

fn tmp(name: &str) -> TmpDir {
    TmpDir::new("rerun", name)
}

/// Held by the tests that stream for long (a busy core each) and by the real viewer's
/// screenshot, which they would otherwise starve: on 2 cores under that load the viewer took
/// its picture before it had drawn the recording (0 torso pixels, twice in a row).
static BUSY: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn busy() -> std::sync::MutexGuard<'static, ()> {
    BUSY.lock().unwrap_or_else(|e| e.into_inner())
}

#[test]
fn saved_recording_verifies_and_matches_the_trace() {
    let dir = tmp("save");
    let rrd = save_run(&dir);
    verify(&rrd);
    python_check("tests/rerun_check.py", [rrd, dir.join("trace.csv")]);
}

/// `run --ab --rerun`: both robots in one recording, A's paths under `ab/a/` and B's under
/// `ab/b/`, each one row per control tick and equal to its own `trace.csv` at the first and
/// last tick, on one clock; every plot of the blueprint shows each signal for both robots, the
/// 3D view both robots with A's shapes translucent (`rerun_check.py --ab`).
#[test]
fn an_ab_run_streams_both_robots_on_the_same_plots() {
    let dir = tmp("ab");
    let rrd = dir.join("ab.rrd");
    let o = Command::new(BIN)
        .args([
            "run",
            "assets/scenarios/paper_velocity.toml",
            "--ab",
            "assets/presets/ab-sharp.toml",
            "--out",
        ])
        .arg(&dir)
        .arg("--rerun")
        .arg(format!("save={}", rrd.display()))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    verify(&rrd);
    let (a, b) = (dir.join("a/trace.csv"), dir.join("b/trace.csv"));
    python_check(
        "tests/rerun_check.py",
        [
            "--ab".as_ref(),
            rrd.as_os_str(),
            a.as_os_str(),
            b.as_os_str(),
        ],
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

/// Ctrl-C mid-run still leaves a recording that `rerun rrd verify` accepts, under its own
/// name (it was written as `long.rrd.partial`).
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
    // let it run a little, then interrupt it as Ctrl-C would; the recording is written
    // under its partial name until it is finished
    let partial = dir.join("long.rrd.partial");
    let start = Instant::now();
    while !partial.exists() && start.elapsed() < Duration::from_secs(30) {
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
    assert!(!partial.exists(), "the finished recording took its name");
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

/// The dropped-batch warning of `telemetry`, printed once when the queue to the viewer is full.
const DROPPED_WARNING: &str =
    "warning: the Rerun stream is not keeping up (viewer gone?): dropping trace batches";

/// `paper_velocity` for `duration_s`, streamed to `connect` (if any); its output and wall time.
fn timed_run(dir: &Path, duration_s: u32, connect: Option<u16>) -> (Output, Duration) {
    let mut cmd = Command::new(BIN);
    cmd.args(["run", "assets/scenarios/paper_velocity.toml", "--set"])
        .arg(format!("duration_s={duration_s}"))
        .arg("--out")
        .arg(dir);
    if let Some(port) = connect {
        cmd.arg("--rerun")
            .arg(format!("connect=rerun+http://127.0.0.1:{port}/proxy"));
    }
    let start = Instant::now();
    let o = cmd.output().unwrap();
    (o, start.elapsed())
}

/// The exit waits at most 10 s for the stream (`main`); 5 s more for the stream's own work on a
/// shared 2-core machine (connecting, serialising what it still sends, the larger process).
/// The streaming run itself may take up to twice the quiet one: the stream's thread serialises
/// and compresses every signal on the core the simulation would otherwise have to itself, and
/// the tests of this file run side by side (measured: 25.5 s against 8.3 s alone while the
/// viewer screenshot test ran; a hang would be unbounded).
const FINISH_BOUND: Duration = Duration::from_secs(15);

/// Runs `duration_s` streaming to the viewer at `port`, then the same without streaming, and
/// checks the streamed run succeeded within [`FINISH_BOUND`] of twice the quiet one. Returns
/// the streamed run's stderr and metrics.
fn streamed_then_quiet(dir: &Path, duration_s: u32, port: u16) -> (String, serde_json::Value) {
    let (o, took) = timed_run(dir, duration_s, Some(port));
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    let (q, run) = timed_run(&dir.join("quiet"), duration_s, None);
    assert!(q.status.success());
    assert!(
        took < run * 2 + FINISH_BOUND,
        "took {took:?}; alone {run:?}\n{err}"
    );
    let m = std::fs::read_to_string(dir.join("metrics.json")).unwrap();
    (err, serde_json::from_str(&m).unwrap())
}

/// A "viewer" that accepts the connection and then goes away mid-run (closes it): Rerun's client
/// drops what it cannot send, the run finishes with its normal results, and the exit takes at
/// most twice the run without streaming plus [`FINISH_BOUND`].
#[test]
fn a_viewer_that_goes_away_mid_run_is_survived() {
    let _busy = busy();
    let dir = tmp("gone");
    let (port, server) = fake_viewer(0, Duration::from_millis(100));
    // 120 s simulated, the viewer gone 0.1 s into it: about 8 s here while streaming on a slow
    // day, 1.7 s on a fast one (70 s simulated a second). 30 s gone at 0.3 s left a fast
    // machine 0.1 s to spare before the run ended with the viewer still there.
    let (err, m) = streamed_then_quiet(&dir, 120, port);
    assert_eq!(server.join().unwrap(), 1, "one gRPC stream started: {err}");
    assert_eq!(err.matches(CLOSED).count(), 1, "{err}");
    assert!(!err.contains(RESUMED), "{err}");
    assert_eq!(m["fell"], false);
    assert!(m["speed_error_max_pct"].as_f64().unwrap() < 2.656);
}

/// What the stream says when its viewer closes it, and when it resumes (`telemetry::writer`).
const CLOSED: &str = "closed the stream at t =";
const RESUMED: &str = "the stream resumed at t =";

/// The viewer killed mid-run (the fake one closes its connection and its port) and restarted
/// on the same port half a second later: the run says the stream closed, looks for a viewer
/// every second, and resumes the stream into the new one (a gRPC stream started there), and
/// goes on simulating. The run is long (an hour simulated) and ended by SIGTERM once the
/// restarted viewer has its stream, so that a fast machine cannot finish it before the
/// restart (a fixed 120 s did: the 2026-12-25 CI's run had simulated 22 s when the first
/// viewer went, 0.3 s in, and ended before the restarted one was found).
#[test]
fn a_viewer_killed_and_restarted_mid_run_gets_the_stream_again() {
    let _busy = busy();
    let dir = tmp("restarted");
    let (port, first) = fake_viewer(0, Duration::from_millis(300));
    let child = Command::new(BIN)
        .args(["run", "assets/scenarios/paper_velocity.toml", "--set"])
        .arg("duration_s=3600")
        .arg("--rerun")
        .arg(format!("connect=rerun+http://127.0.0.1:{port}/proxy"))
        .arg("--out")
        .arg(&*dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    assert_eq!(first.join().unwrap(), 1, "the first viewer got the stream");
    std::thread::sleep(Duration::from_millis(500));
    // held 0.2 s after its stream came: the run resumes within its 1 s cadence
    let (_, second) = fake_viewer(port, Duration::from_millis(200));
    let streams = second.join().unwrap();
    // then the run is ended as Ctrl-C ends it (what was simulated is written)
    let killed = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "interrupted: {err}");
    assert!(
        streams >= 1,
        "no gRPC stream reached the restarted viewer: {err}"
    );
    assert!(err.contains(CLOSED), "{err}");
    assert_eq!(err.matches(RESUMED).count(), 1, "{err}");
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(m["fell"], false);
    assert_eq!(m["interrupted"], true);
    // the run went on past the restart: the resume's simulated time is in the message
    let resumed_at: f64 = err
        .split(RESUMED)
        .nth(1)
        .and_then(|t| t.split_whitespace().next())
        .and_then(|t| t.trim_end_matches(['s', ':', ',']).parse().ok())
        .unwrap_or_else(|| panic!("no time after {RESUMED:?}: {err}"));
    let steps = m["steps"].as_f64().unwrap();
    assert!(
        steps > resumed_at * 1000.0,
        "{steps} steps, resumed at {resumed_at} s"
    );
}

/// A viewer that stays connected but stops reading (hung, suspended, a dead link): once Rerun's
/// pipeline applies backpressure (100 MB in flight, about 2 minutes of simulated trace) the
/// queue to the stream's thread (16 batches of 2 s) fills, batches are dropped with exactly
/// one warning, the simulation does not wait, and the exit takes at most twice the run without
/// streaming plus [`FINISH_BOUND`]. 300 s simulated leaves margin over the ~160 s needed.
#[test]
fn a_viewer_that_stops_reading_drops_batches_with_one_warning() {
    let _busy = busy();
    let dir = tmp("stalled");
    let (port, _server) = fake_viewer(0, Duration::from_secs(600));
    let (err, m) = streamed_then_quiet(&dir, 300, port);
    assert_eq!(err.matches(DROPPED_WARNING).count(), 1, "{err}");
    assert_eq!(m["fell"], false);
    assert_eq!(m["steps"], 300_000, "every tick simulated");
}

/// The default blueprint in the real viewer: `rerun FILE.rrd` under Xvfb (lavapipe), its
/// screenshot checked by `rerun_check.py --screenshot`: the torso covers a readable area of
/// the 3D view (the old whole-ground framing showed a speck of 15 pixels).
#[test]
fn the_real_viewer_shows_the_robot_at_a_readable_size() {
    let _busy = busy();
    let dir = tmp("shot");
    let rrd = save_run(&dir);
    let shot = dir.join("shot.png");
    // Rerun's `--screenshot-to` takes its picture once the viewer has drawn a few frames,
    // which on a loaded 2-core machine can come before the recording is shown (the streaming
    // tests are kept off the cores meanwhile, `busy`): a second viewer is asked before the
    // check fails. A viewer that never shows the robot fails both.
    let mut said = String::new();
    for _ in 0..2 {
        let o = viewer_screenshot(&dir, &rrd, &shot);
        if o.status.success() {
            return;
        }
        said = format!(
            "{}{}",
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        );
    }
    panic!("rerun_check.py --screenshot failed twice:\n{said}");
}

/// The real viewer's screenshot of `rrd` (under Xvfb) into `shot`, and the checker's verdict.
fn viewer_screenshot(dir: &Path, rrd: &Path, shot: &Path) -> Output {
    let mut viewer = Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1600x1000x24"])
        .arg(venv().join("bin/rerun"))
        .arg(rrd)
        .args(["--window-size", "1500x950", "--screenshot-to"])
        .arg(shot)
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(dir.join("viewer.log")).unwrap())
        .spawn()
        .expect("xvfb-run (apt-get install xvfb xauth; scripts/test-all.sh does)");
    // the viewer takes 15-20 s here to start on lavapipe and draw; 120 s is a hang
    let start = Instant::now();
    let status = loop {
        if let Some(s) = viewer.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > Duration::from_secs(120) {
            let _ = viewer.kill();
            panic!("the viewer did not write its screenshot within 120 s");
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    // the viewer exits 102 after writing the screenshot
    let log = std::fs::read_to_string(dir.join("viewer.log")).unwrap_or_default();
    assert_eq!(status.code(), Some(102), "{log}");
    Command::new(venv().join("bin/python"))
        .arg("tests/rerun_check.py")
        .arg("--screenshot")
        .arg(shot)
        .output()
        .unwrap()
}

/// wren's STL meshes in the stream: each link's logged once as a static `Mesh3D` (40,596
/// triangles, as `scripts/make-wren.py` says), none of those links also as a shape.
#[test]
fn a_robots_meshes_are_logged_once_as_mesh3d() {
    let dir = tmp("meshes");
    let rrd = dir.join("wren.rrd");
    let o = Command::new(BIN)
        .args([
            "run",
            "assets/scenarios/wren.toml",
            "--set",
            "duration_s=0.5",
            "--out",
        ])
        .arg(&dir)
        .arg("--rerun")
        .arg(format!("save={}", rrd.display()))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    verify(&rrd);
    use std::ffi::OsStr;
    let args = [OsStr::new("--meshes"), rrd.as_os_str(), OsStr::new("40596")];
    python_check("tests/rerun_check.py", args);
}
