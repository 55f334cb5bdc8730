//! Faults injected into runs, sweeps and tunes, each with its observed outcome (the README's
//! table): SIGINT and SIGTERM at seeded random moments, the disk filling up and the output
//! folder turning read-only mid-run (a small tmpfs, remounted), a sweep resumed after each.
//! Every outcome: no `.partial` file left, every file present whole (a JSON that parses, CSV
//! rows with the header's width ending in their newline), a message naming the file and the
//! cause, exit 130 for a signal and 1 for a write that failed, and a sweep that, run again,
//! finishes with the rows an uninterrupted one has, byte for byte.
//!
//! The disk tests mount a tmpfs, which needs root (CAP_SYS_ADMIN): CI runs as root on these
//! machines; elsewhere they fail saying so.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_wlr-studio");
const VELOCITY: &str = "assets/scenarios/paper_velocity.toml";

/// A test's folder, removed on drop (also when the test fails), unmounted first if a tmpfs
/// was mounted on it.
struct TempDir {
    path: PathBuf,
    mounted: bool,
}

impl TempDir {
    fn new(name: &str) -> TempDir {
        let path = std::env::temp_dir().join(format!("wlr-faults-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&path);
        std::fs::create_dir_all(&path).unwrap();
        TempDir {
            path,
            mounted: false,
        }
    }

    /// The folder as a tmpfs of `kb` KB.
    fn tmpfs(name: &str, kb: u32) -> TempDir {
        let mut d = TempDir::new(name);
        mount(
            &["-t", "tmpfs", "-o", &format!("size={kb}k"), "tmpfs"],
            &d.path,
        );
        d.mounted = true;
        d
    }

    fn remount(&self, options: &str) {
        mount(&["-o", &format!("remount,{options}")], &self.path);
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        if self.mounted {
            let _ = Command::new("umount").arg(&self.path).status();
        }
        let _ = std::fs::remove_dir_all(&self.path);
    }
}

fn mount(args: &[&str], at: &Path) {
    let o = Command::new("mount").args(args).arg(at).output().unwrap();
    assert!(
        o.status.success(),
        "mount {args:?} {}: {} (the disk tests need root, as CI has)",
        at.display(),
        String::from_utf8_lossy(&o.stderr)
    );
}

/// Seeded delays (ms) in [lo, hi): a fixed LCG, so the moments are the same every run.
fn moments(seed: u64, n: usize, lo: u64, hi: u64) -> Vec<u64> {
    let mut x = seed;
    (0..n)
        .map(|_| {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            lo + (x >> 33) % (hi - lo)
        })
        .collect()
}

fn signal(child: &Child, sig: &str) {
    let ok = Command::new("kill")
        .args([sig, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(ok.success());
}

/// Every file under `dir` (recursively).
fn files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let p = e.path();
        if p.is_dir() {
            out.extend(files(&p));
        } else {
            out.push(p);
        }
    }
    out
}

/// No `.partial` file, and every JSON and CSV whole.
fn assert_whole(dir: &Path, when: &str) {
    for f in files(dir) {
        let name = f.display().to_string();
        assert!(!name.ends_with(".partial"), "{when}: left behind: {name}");
        if name.ends_with(".json") {
            let text = std::fs::read_to_string(&f).unwrap();
            assert!(
                serde_json::from_str::<serde_json::Value>(&text).is_ok(),
                "{when}: {name} is not whole JSON"
            );
        }
        if name.ends_with(".csv") {
            let text = std::fs::read_to_string(&f).unwrap();
            assert_csv_whole(&text, &format!("{when}: {name}"));
        }
    }
}

fn assert_csv_whole(text: &str, what: &str) {
    assert!(
        text.is_empty() || text.ends_with('\n'),
        "{what}: its last row is cut"
    );
    let mut lines = text.lines();
    let width = lines.next().map_or(0, |h| h.split(',').count());
    for l in lines {
        let cells = wlr_studio::workbench::sweep::split_csv(l).len();
        assert_eq!(cells, width, "{what}: a row of {cells} cells: {l}");
    }
}

fn spawn(args: &[&str], out: &Path) -> Child {
    Command::new(BIN)
        .args(args)
        .arg("--out")
        .arg(out)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// SIGINT and SIGTERM, alternately, at six seeded moments of a run recording to an `.rrd`:
/// exit 130 (or 0 when the run had finished), the trace, the metrics and the recording whole
/// and present, the metrics saying it was interrupted.
#[test]
fn signals_at_random_moments_of_a_run_leave_its_files_whole() {
    let dir = TempDir::new("run-signals");
    let mut interrupted = 0;
    // 120 s simulated: 4 s or more here with the recording even on a fast day (30 s once
    // finished inside the 1.2 s the signals come in, and the run was over before them); a
    // signal still ends each run, so the test takes no longer
    for (k, ms) in moments(1, 6, 20, 1200).into_iter().enumerate() {
        let out = dir.path.join(format!("r{k}"));
        let rrd = out.join("pv.rrd");
        std::fs::create_dir_all(&out).unwrap();
        let save = format!("save={}", rrd.display());
        let child = spawn(
            &["run", VELOCITY, "--set", "duration_s=120", "--rerun", &save],
            &out,
        );
        std::thread::sleep(Duration::from_millis(ms));
        let sig = if k % 2 == 0 { "-INT" } else { "-TERM" };
        signal(&child, sig);
        let o = child.wait_with_output().unwrap();
        let when = format!("{sig} at {ms} ms");
        let code = o.status.code();
        assert!(
            matches!(code, Some(0 | 130)),
            "{when}: exit {code:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert_whole(&out, &when);
        let m: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap())
                .unwrap();
        assert_eq!(m["interrupted"], code == Some(130), "{when}");
        assert!(rrd.exists(), "{when}: no recording");
        interrupted += usize::from(code == Some(130));
    }
    assert!(
        interrupted >= 3,
        "{interrupted} of 6 signals came mid-run: the moments are too late"
    );
}

/// The sweep of these tests: 24 runs of 4 s (about a second on 2 threads here).
const SWEEP: [&str; 8] = [
    "sweep",
    VELOCITY,
    "--param",
    "gains.lambda=20..200:24",
    "--set",
    "duration_s=4",
    "--threads",
    "2",
];

/// `args --out out`, run to its end.
fn output(args: &[&str], out: &Path) -> Output {
    Command::new(BIN)
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

/// The command must fail with status 1, its message naming `file` and a full disk.
fn assert_disk_full(o: &Output, file: &str) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains(file) && err.contains("No space left on device"),
        "{err}"
    );
}

fn run_to_end(args: &[&str], out: &Path) -> Output {
    let o = output(args, out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    o
}

/// SIGTERM and SIGINT at seeded moments of a sweep, each followed by a rerun: the rows are
/// whole after every signal, and the sweep finished by its reruns is the uninterrupted one.
#[test]
fn signals_at_random_moments_of_a_sweep_then_it_resumes_to_the_same_file() {
    let dir = TempDir::new("sweep-signals");
    let reference = dir.path.join("reference");
    run_to_end(&SWEEP, &reference);
    let want = std::fs::read_to_string(reference.join("sweep.csv")).unwrap();
    let out = dir.path.join("interrupted");
    let mut interrupted = 0;
    for (k, ms) in moments(2, 4, 50, 700).into_iter().enumerate() {
        let child = spawn(&SWEEP, &out);
        std::thread::sleep(Duration::from_millis(ms));
        let sig = if k % 2 == 0 { "-TERM" } else { "-INT" };
        signal(&child, sig);
        let o = child.wait_with_output().unwrap();
        let code = o.status.code();
        assert!(
            matches!(code, Some(0 | 130)),
            "{sig} at {ms} ms: exit {code:?}"
        );
        interrupted += usize::from(code == Some(130));
        assert_whole(&out, &format!("{sig} at {ms} ms"));
    }
    assert!(
        interrupted > 0,
        "no signal came mid-sweep: the moments are too late"
    );
    run_to_end(&SWEEP, &out);
    assert_eq!(
        std::fs::read_to_string(out.join("sweep.csv")).unwrap(),
        want
    );
}

/// The tune of these tests: 60 evaluations of two gains, the default cost.
const TUNE: [&str; 12] = [
    "tune",
    VELOCITY,
    "--params",
    "gains.lambda,gains.boundary_layer",
    "--set",
    "duration_s=2",
    "--budget",
    "60",
    "--seed",
    "3",
    "--threads",
    "2",
];

/// SIGTERM mid-tune (after its first generation is written), then SIGINT and SIGTERM at four
/// seeded moments of the reruns: exit 130 (0 when a rerun had finished first), `history.csv`
/// and `best.toml` whole, no `.partial`; the last rerun takes the evaluations done from the
/// history and finishes with the files of an uninterrupted tune, byte for byte.
#[test]
fn signals_mid_tune_leave_whole_files_and_the_rerun_resumes() {
    let dir = TempDir::new("tune-signal");
    let reference = dir.path.join("reference");
    run_to_end(&TUNE, &reference);
    let out = dir.path.join("interrupted");
    let child = spawn(&TUNE, &out);
    let t0 = Instant::now();
    while !out.join("best.toml").exists() {
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "no generation after 120 s"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
    signal(&child, "-TERM");
    let o = child.wait_with_output().unwrap();
    assert_eq!(
        o.status.code(),
        Some(130),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_whole(&out, "SIGTERM mid-tune");
    let best = std::fs::read_to_string(out.join("best.toml")).unwrap();
    assert!(
        best.parse::<toml::Table>().is_ok(),
        "best.toml is not whole: {best}"
    );
    // each rerun starts from the evaluations done (read back, not run again), so a moment
    // lands in a later part of the tune each time
    let mut interrupted = 0;
    for (k, ms) in moments(3, 4, 30, 600).into_iter().enumerate() {
        let sig = if k % 2 == 0 { "-INT" } else { "-TERM" };
        let child = spawn(&TUNE, &out);
        std::thread::sleep(Duration::from_millis(ms));
        signal(&child, sig);
        let o = child.wait_with_output().unwrap();
        let when = format!("{sig} at {ms} ms of a rerun");
        interrupted += usize::from(o.status.code() == Some(130));
        assert!(
            matches!(o.status.code(), Some(0 | 130)),
            "{when}: exit {:?}: {}",
            o.status.code(),
            String::from_utf8_lossy(&o.stderr)
        );
        assert_whole(&out, &when);
    }
    // the whole tune takes about 2 s here, the moments 30 to 600 ms of each rerun
    assert!(
        interrupted >= 2,
        "{interrupted} of 4 signals came mid-tune: the moments are too late"
    );
    let o = run_to_end(&TUNE, &out);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("evaluations taken from"), "{err}");
    for f in ["history.csv", "best.toml", "tune.json"] {
        assert_eq!(
            std::fs::read_to_string(out.join(f)).unwrap(),
            std::fs::read_to_string(reference.join(f)).unwrap(),
            "{f} differs from the uninterrupted tune's"
        );
    }
}

/// The disk fills up: a run's trace (megabytes) cannot be written on a 64 KB tmpfs. Exit 1
/// with the file and the cause named, nothing half-written.
#[test]
fn a_full_disk_fails_a_run_naming_the_file_and_leaves_nothing_half_written() {
    let dir = TempDir::tmpfs("full-run", 64);
    let o = output(&["run", VELOCITY, "--set", "duration_s=2"], &dir.path);
    assert_disk_full(&o, "trace.csv");
    assert_whole(&dir.path, "full disk");
    assert!(
        !dir.path.join("trace.csv").exists(),
        "a trace on a full disk"
    );
}

/// The disk fills up while the `.rrd` is written (a 256 KB tmpfs holds the recording's first
/// chunks only): exit 1 naming the recording and the cause, the partial recording removed and
/// the earlier one at that path left as it was; the run's own files (elsewhere) are whole.
#[test]
fn a_full_disk_while_recording_keeps_the_earlier_recording() {
    let disk = TempDir::tmpfs("full-rrd", 256);
    let out = TempDir::new("full-rrd-out");
    let rrd = disk.path.join("pv.rrd");
    let earlier = b"an earlier recording";
    std::fs::write(&rrd, earlier).unwrap();
    let save = format!("save={}", rrd.display());
    let o = output(
        &["run", VELOCITY, "--set", "duration_s=10", "--rerun", &save],
        &out.path,
    );
    assert_disk_full(
        &o,
        &format!("cannot write the Rerun recording {}", rrd.display()),
    );
    assert_eq!(
        std::fs::read(&rrd).unwrap(),
        earlier,
        "the earlier recording"
    );
    assert_eq!(
        files(&disk.path),
        vec![rrd.clone()],
        "left on the full disk"
    );
    assert_whole(&out.path, "full disk while recording");
    assert!(out.path.join("trace.csv").exists(), "the trace");
}

/// The folder turns read-only mid-run (remounted): exit 1 naming the file and the cause,
/// nothing written.
#[test]
fn an_output_folder_turning_read_only_mid_run_is_reported() {
    let dir = TempDir::tmpfs("ro-run", 16 * 1024);
    // 60 s simulated: about 3 s here, the files written at the end
    let child = spawn(&["run", VELOCITY, "--set", "duration_s=60"], &dir.path);
    std::thread::sleep(Duration::from_millis(300));
    dir.remount("ro");
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("Read-only file system"), "{err}");
    assert!(
        files(&dir.path).is_empty(),
        "written on a read-only folder: {:?}",
        files(&dir.path)
    );
}

/// The disk fills up mid-sweep (a tmpfs of 8 KB holds a few rows): exit 1 naming
/// `sweep.csv`, the rows there whole; with room again, the rerun finishes the sweep to the
/// uninterrupted file.
#[test]
fn a_full_disk_mid_sweep_keeps_whole_rows_and_the_rerun_finishes() {
    let dir = TempDir::tmpfs("full-sweep", 8);
    let reference = TempDir::new("full-sweep-ref");
    run_to_end(&SWEEP, &reference.path);
    let want = std::fs::read_to_string(reference.path.join("sweep.csv")).unwrap();
    assert_disk_full(&output(&SWEEP, &dir.path), "sweep.csv");
    let partial = std::fs::read_to_string(dir.path.join("sweep.csv")).unwrap_or_default();
    // whole rows only, but the last: a write cut by the full disk is dropped by the rerun
    let kept = partial.rfind('\n').map_or("", |i| &partial[..=i]);
    assert_csv_whole(kept, "sweep.csv on a full disk");
    dir.remount("size=4m");
    run_to_end(&SWEEP, &dir.path);
    assert_eq!(
        std::fs::read_to_string(dir.path.join("sweep.csv")).unwrap(),
        want
    );
}
