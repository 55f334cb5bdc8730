//! Divergence handled like MuJoCo's warnings: a NaN written into any stage of the tick (a
//! scripted `inject` event) stops that run with a fault naming the stage where it first
//! appeared and the tick, although it would flow on into every later stage; headless the run
//! exits 0 with `fault` and `diverged_in` set in `metrics.json`, and a sweep's rows carry the
//! same fault.

mod tempdir;
use std::path::Path;
use std::process::Command;
use tempdir::TmpDir;
use wlr_studio::headless;
use wlr_studio::scenario::Scenario;
use wlr_studio::workbench::sweep::split_csv;

const BIN: &str = env!("CARGO_BIN_EXE_wlr-studio");
const VELOCITY: &str = "assets/scenarios/paper_velocity.toml";

fn inject(stage: &str, at_s: f64) -> String {
    format!("events=[{{at_s={at_s},inject=\"{stage}\"}}]")
}

fn temp(name: &str) -> TmpDir {
    TmpDir::new("div", name)
}

/// Every injectable stage, at 1.0 s of `paper_velocity` (tick 1000 at dt = 1 ms): the fault
/// names that stage, not a later one it flowed into (a NaN read by the sensors reaches the
/// estimator, the controller, the motors and the physics within the tick); the run stops at
/// that tick, and a run without the event does not fault.
#[test]
fn a_nan_in_each_stage_is_named_there_at_its_tick() {
    for (stage, described) in [
        ("sensors", "the sensors' measurement"),
        ("estimator", "the state estimator"),
        ("torso", "the torso controller"),
        ("motors", "the motor model"),
        ("physics", "the physics"),
    ] {
        let sets = vec!["duration_s=1.5".to_string(), inject(stage, 1.0)];
        let s = Scenario::load(Path::new(VELOCITY), &sets).unwrap();
        let r = headless::simulate(s, |_, _| {});
        let m = &r.metrics;
        assert_eq!(m.diverged_in.as_deref(), Some(stage), "{:?}", m.fault);
        let fault = m.fault.as_deref().unwrap_or_default();
        assert!(fault.contains(described), "{stage}: {fault}");
        // the physics' NaN is caught after the step that made it: the same tick
        assert!(fault.contains("diverged at tick 1000 "), "{stage}: {fault}");
        assert!(m.fell && m.fall_time_s == Some(1.0), "{stage}: {m:?}");
        assert_eq!(
            r.trace.len(),
            1000,
            "{stage}: the ticks before the fault are kept"
        );
    }
    let sets = vec!["duration_s=1.5".to_string()];
    let quiet = headless::simulate(
        Scenario::load(Path::new(VELOCITY), &sets).unwrap(),
        |_, _| {},
    );
    assert_eq!(
        (quiet.metrics.fault, quiet.metrics.diverged_in),
        (None, None)
    );
}

/// Headless: exit status 0 (a divergence is a result, as a fall is), the fault and its stage
/// in `metrics.json`, the trace written up to the fault.
#[test]
fn run_reports_a_divergence_as_a_metric_and_exits_0() {
    let dir = temp("run");
    let out = Command::new(BIN)
        .args(["run", VELOCITY, "--set", "duration_s=1.5", "--set"])
        .arg(inject("torso", 0.25))
        .arg("--out")
        .arg(&*dir)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(m["diverged_in"], "torso");
    let fault = m["fault"].as_str().unwrap();
    assert!(
        fault.contains("(torso): desired wrench (N, N m) is NaN"),
        "{fault}"
    );
    let trace = std::fs::read_to_string(dir.join("trace.csv")).unwrap();
    assert_eq!(
        trace.lines().count(),
        1 + 250,
        "header and the 250 ticks before the fault"
    );
}

/// A sweep over lambda on a scenario whose NaN comes at 0.2 s: every row carries the fault
/// and its stage, and the sweep finishes with every row (a divergence is a row's result).
#[test]
fn a_sweeps_rows_carry_the_divergence() {
    let dir = temp("sweep");
    let out = Command::new(BIN)
        .args(["sweep", VELOCITY, "--set", "duration_s=0.5", "--set"])
        .arg(inject("motors", 0.2))
        .args([
            "--param",
            "gains.lambda=20..80:3",
            "--threads",
            "2",
            "--out",
        ])
        .arg(&*dir)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    let csv = std::fs::read_to_string(dir.join("sweep.csv")).unwrap();
    let mut lines = csv.lines().map(split_csv);
    let header = lines.next().unwrap();
    let col = |name: &str| header.iter().position(|c| c == name).unwrap();
    let rows: Vec<Vec<String>> = lines.collect();
    assert_eq!(rows.len(), 3);
    for row in rows {
        assert_eq!(row[col("diverged_in")], "motors", "{row:?}");
        assert!(row[col("fault")].contains("the motor model"), "{row:?}");
    }
}
