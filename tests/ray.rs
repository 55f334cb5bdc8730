//! Sweeps and tunes on Ray, against a cluster started on this machine (`ray start --head` on
//! 127.0.0.1 with 2 CPUs, or the driver's own local one): the same files as the local backend,
//! a failed task as a failed row with its message, a worker and a run-batch process killed
//! mid-sweep without a row lost, Ctrl-C leaving a valid partial CSV, and no cluster at the
//! address refused before any run.
//!
//! Ray comes from the venv `scripts/test-all.sh` makes (`$WLR_RAY_PYTHON`'s folder, default
//! `~/.cache/wlr-studio/ray-venv`). The tests share the machine's one Ray (`ray stop` ends
//! every cluster here), so they take turns.

mod tempdir;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};
use tempdir::TmpDir;

const BIN: &str = env!("CARGO_BIN_EXE_wlr-studio");
const VELOCITY: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/assets/scenarios/paper_velocity.toml"
);
const DRIVER: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/python/wlr_ray.py");

/// One test at a time holds the machine's Ray.
static RAY: Mutex<()> = Mutex::new(());

fn python() -> PathBuf {
    let p = std::env::var_os("WLR_RAY_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(std::env::var("HOME").unwrap())
                .join(".cache/wlr-studio/ray-venv/bin/python")
        });
    assert!(
        p.exists(),
        "no Python with ray at {} (scripts/test-all.sh installs it: python3 -m venv \
         ~/.cache/wlr-studio/ray-venv && ~/.cache/wlr-studio/ray-venv/bin/pip install -r \
         python/requirements.txt)",
        p.display()
    );
    p
}

fn ray_cli() -> PathBuf {
    python().with_file_name("ray")
}

fn temp(name: &str) -> TmpDir {
    TmpDir::new("ray", name)
}

/// A head on 127.0.0.1 with 2 CPUs, stopped (with every Ray process here) when dropped.
struct Cluster {
    address: String,
}

impl Cluster {
    fn start(port: u16) -> Cluster {
        let _ = Command::new(ray_cli()).args(["stop", "--force"]).output();
        let started = Instant::now();
        let o = Command::new(ray_cli())
            .args([
                "start",
                "--head",
                "--node-ip-address=127.0.0.1",
                "--num-cpus=2",
            ])
            .arg(format!("--port={port}"))
            .args(["--include-dashboard=false", "--disable-usage-stats"])
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "ray start: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        eprintln!("ray start --head: {:.1} s", started.elapsed().as_secs_f64());
        Cluster {
            address: format!("127.0.0.1:{port}"),
        }
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = Command::new(ray_cli()).args(["stop", "--force"]).output();
    }
}

fn wlr(args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .env("WLR_RAY_PYTHON", python())
        .output()
        .unwrap()
}

fn ok(o: &Output) -> String {
    assert!(
        o.status.success(),
        "exit {:?}: {}",
        o.status,
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// A 6 x 6 grid of short runs.
fn grid(duration_s: &str) -> Vec<String> {
    [
        "--param",
        "gains.lambda=30..120:6",
        "--param",
        "gains.boundary_layer=4..20:6",
        "--set",
    ]
    .iter()
    .map(|s| s.to_string())
    .chain([format!("duration_s={duration_s}")])
    .collect()
}

fn sweep(out: &Path, grid: &[String], extra: &[&str]) -> Output {
    let mut args = vec!["sweep", VELOCITY];
    args.extend(grid.iter().map(String::as_str));
    args.extend(extra);
    let out = out.display().to_string();
    args.extend(["--out", &out]);
    wlr(&args)
}

#[test]
fn a_sweep_and_a_tune_on_ray_write_what_they_write_locally() {
    let _turn = RAY.lock().unwrap_or_else(|e| e.into_inner());
    let cluster = Cluster::start(6381);
    let dir = temp("same");
    let g = grid("1");
    ok(&sweep(&dir.join("local"), &g, &["--threads", "2"]));
    let remote = format!("ray={}", cluster.address);
    let said = ok(&sweep(
        &dir.join("ray"),
        &g,
        &["--backend", &remote, "--ray-batch", "5"],
    ));
    assert!(said.contains("36 runs in"), "{said}");
    assert_eq!(
        read(&dir.join("local/sweep.csv")),
        read(&dir.join("ray/sweep.csv"))
    );
    for map in [
        "map_speed_error_max_abs_mps.png",
        "map_chatter_torque_tv_nm_per_s.png",
    ] {
        assert_eq!(
            read(&dir.join("local").join(map)),
            read(&dir.join("ray").join(map)),
            "{map}"
        );
    }
    // a tune with a fixed seed: each CMA-ES generation one round of tasks
    let tune = |out: &str, extra: &[&str]| {
        let out = dir.join(out).display().to_string();
        let mut args = vec![
            "tune",
            VELOCITY,
            "--params",
            "gains.lambda,gains.boundary_layer",
            "--set",
            "duration_s=1",
            "--budget",
            "16",
            "--seed",
            "5",
            "--out",
            &out,
        ];
        args.extend(extra);
        ok(&wlr(&args));
    };
    tune("tune-local", &[]);
    tune("tune-ray", &["--backend", &remote]);
    for f in ["best.toml", "history.csv"] {
        assert_eq!(
            read(&dir.join("tune-local").join(f)),
            read(&dir.join("tune-ray").join(f)),
            "{f}"
        );
    }
}

#[test]
fn a_failed_task_is_a_failed_row_with_its_message() {
    let _turn = RAY.lock().unwrap_or_else(|e| e.into_inner());
    let cluster = Cluster::start(6382);
    let dir = temp("faults");
    let g = grid("1");
    // the tasks, one made to fail by a bad override, run by the driver on the cluster
    let tasks = dir.join("tasks.jsonl");
    let said = ok(&sweep(
        &dir.join("emitted"),
        &g,
        &["--emit-tasks", &tasks.display().to_string()],
    ));
    assert!(said.contains("wrote 36 tasks"), "{said}");
    let text = std::fs::read_to_string(&tasks).unwrap();
    let bad: String = text
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i == 7 {
                l.replace("\"sets\":[", "\"sets\":[\"gains.kp_z=nan\",")
            } else {
                l.to_string()
            }
        })
        .map(|l| l + "\n")
        .collect();
    std::fs::write(&tasks, bad).unwrap();
    let o = Command::new(python())
        .arg(DRIVER)
        .args([
            "--binary",
            BIN,
            "--address",
            &cluster.address,
            "--batch",
            "6",
            "--tasks",
        ])
        .arg(&tasks)
        .output()
        .unwrap();
    let results = ok(&o);
    assert_eq!(results.lines().count(), 36, "a result per task: {results}");
    let results_file = dir.join("results.jsonl");
    std::fs::write(&results_file, &results).unwrap();
    let o = sweep(
        &dir.join("failed"),
        &g,
        &["--results", &results_file.display().to_string()],
    );
    // every row present, the failed one with its message, and the status says so
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let csv = String::from_utf8(read(&dir.join("failed/sweep.csv"))).unwrap();
    assert_eq!(csv.lines().count(), 37);
    let row7 = csv.lines().find(|l| l.starts_with("7,")).unwrap();
    assert!(
        row7.contains("task failed") && row7.contains("gains.kp_z = NaN is out of range"),
        "{row7}"
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("1 runs could not be run"));
}

/// A Ray worker and a run-batch process killed (SIGKILL) mid-sweep: retried, every row as
/// the local backend's.
#[test]
fn a_killed_worker_and_a_killed_run_batch_lose_no_row() {
    let _turn = RAY.lock().unwrap_or_else(|e| e.into_inner());
    let cluster = Cluster::start(6383);
    let dir = temp("killed");
    let g = grid("12");
    ok(&sweep(&dir.join("local"), &g, &[]));
    let remote = format!("ray={}", cluster.address);
    let child = spawn_sweep(
        &g,
        &["--backend", &remote, "--ray-batch", "3"],
        &dir.join("killed"),
    );
    let killed_worker = kill_one("^ray::run_shard");
    let killed_batch = kill_one("wlr-studio run-batch");
    let o = child.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        killed_worker && killed_batch,
        "nothing was killed: the runs were too short"
    );
    assert_eq!(
        read(&dir.join("local/sweep.csv")),
        read(&dir.join("killed/sweep.csv"))
    );
}

/// A sweep started in the background (stderr kept for the assertions' messages).
fn spawn_sweep(grid: &[String], extra: &[&str], out: &Path) -> std::process::Child {
    Command::new(BIN)
        .arg("sweep")
        .arg(VELOCITY)
        .args(grid)
        .args(extra)
        .arg("--out")
        .arg(out)
        .env("WLR_RAY_PYTHON", python())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Kills (SIGKILL) the first process whose command line matches `pattern`, waiting up to 60 s
/// for one; whether it did.
fn kill_one(pattern: &str) -> bool {
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(60) {
        let o = Command::new("pgrep")
            .args(["-f", pattern])
            .output()
            .unwrap();
        if let Some(pid) = String::from_utf8_lossy(&o.stdout).lines().next() {
            eprintln!("killing {pattern}: {pid}");
            return Command::new("kill")
                .args(["-9", pid])
                .status()
                .unwrap()
                .success();
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    false
}

#[test]
fn ctrl_c_leaves_a_valid_partial_csv_and_no_cluster_is_refused_before_any_run() {
    let _turn = RAY.lock().unwrap_or_else(|e| e.into_inner());
    let dir = temp("stop");
    // nothing listens there: refused, exit 2, nothing written
    let o = sweep(
        &dir.join("none"),
        &grid("1"),
        &["--backend", "ray=127.0.0.1:6399"],
    );
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("no Ray cluster reachable at 127.0.0.1:6399"),
        "{err}"
    );
    assert!(!dir.join("none/sweep.csv").exists());
    let o = sweep(&dir.join("bad"), &grid("1"), &["--backend", "slurm"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("expected local, ray or ray=HOST:PORT"));

    // Ctrl-C on a sweep on the driver's own local cluster: whole rows, exit 130, Ray gone
    let out = dir.join("stopped");
    let child = spawn_sweep(&grid("12"), &["--backend", "ray", "--ray-batch", "2"], &out);
    // stopped once some rows are written
    let csv = out.join("sweep.csv");
    let start = Instant::now();
    while std::fs::read_to_string(&csv).map_or(0, |t| t.lines().count()) < 4 {
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no rows after 120 s"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    let pid = child.id().to_string();
    Command::new("kill").args(["-INT", &pid]).status().unwrap();
    let o = child.wait_with_output().unwrap();
    assert_eq!(
        o.status.code(),
        Some(130),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let width = lines[0].split(',').count();
    assert!(
        lines.len() > 3 && lines.len() < 37,
        "{} rows",
        lines.len() - 1
    );
    for l in &lines[1..] {
        assert_eq!(l.split(',').count(), width, "a cut row: {l}");
    }
    // the driver took its local cluster with it: its processes gone within 30 s (a worker
    // was seen to outlive the driver by more than 2 s on a loaded 2-core machine, then exit;
    // the bound is what a user waits before calling it a leak)
    let deadline = std::time::Instant::now() + Duration::from_secs(30);
    let left = loop {
        let o = Command::new("pgrep")
            .args(["-f", "raylet"])
            .output()
            .unwrap();
        if o.stdout.is_empty() || std::time::Instant::now() > deadline {
            break o.stdout;
        }
        std::thread::sleep(Duration::from_millis(250));
    };
    assert!(
        left.is_empty(),
        "Ray still runs 30 s after the driver: {}",
        String::from_utf8_lossy(&left)
    );
}
