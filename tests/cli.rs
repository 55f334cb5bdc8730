//! The command line as a user meets it: bad input is refused with the field and the allowed
//! range, a non-zero exit, no panic and nothing written; a good run writes its files.

use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_wlr-studio");

const GOOD: &str = r#"
name = "cli-test"
duration_s = 0.3
[ground]
mu = 1.0
[reference]
height_m = 1.14
segments = [ { to_mps = 0.5, over_s = 0.3 } ]
"#;

mod tempdir;
use tempdir::TmpDir;

/// A folder for the test, removed when it drops (the test passed or failed).
fn tmp(name: &str) -> TmpDir {
    TmpDir::new("cli", name)
}

/// A run's output folder, inside the test's folder that it keeps until it drops.
struct Out {
    path: PathBuf,
    _dir: TmpDir,
}

impl std::ops::Deref for Out {
    type Target = PathBuf;
    fn deref(&self) -> &PathBuf {
        &self.path
    }
}

/// Runs `wlr-studio run` on `text` (with extra args) and returns (status, stderr, out dir).
fn run_text(name: &str, text: &str, extra: &[&str]) -> (i32, String, Out) {
    let dir = tmp(name);
    let file = dir.join("s.toml");
    std::fs::write(&file, text).unwrap();
    let out = dir.join("out");
    let o = Command::new(BIN)
        .arg("run")
        .arg(&file)
        .args(extra)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).into_owned(),
        Out {
            path: out,
            _dir: dir,
        },
    )
}

fn assert_refused(name: &str, text: &str, extra: &[&str], must_contain: &[&str]) {
    let (code, err, out) = run_text(name, text, extra);
    assert_eq!(code, 2, "{name}: exit {code}, stderr: {err}");
    assert!(!err.contains("panicked"), "{name}: panicked: {err}");
    for m in must_contain {
        assert!(err.contains(m), "{name}: stderr lacks `{m}`: {err}");
    }
    assert!(
        !out.exists(),
        "{name}: wrote {:?} although the input was bad",
        out.path
    );
}

#[test]
fn bad_scenarios_are_refused_with_field_and_range() {
    assert_refused(
        "unknown-key",
        GOOD,
        &["--set", "gains.lamda=3"],
        &["lamda", "unknown field"],
    );
    assert_refused(
        "wrong-type",
        GOOD,
        &["--set", "gains.lambda=\"fast\""],
        &["gains.lambda", "invalid type"],
    );
    assert_refused(
        "nan",
        GOOD,
        &["--set", "gains.kp_z=nan"],
        &["gains.kp_z", "allowed [0, 100000]"],
    );
    assert_refused(
        "negative-mass",
        GOOD,
        &["--set", "robot.torso_mass_kg=-40"],
        &["robot.torso_mass_kg", "allowed (0, 10000]"],
    );
    assert_refused(
        "mu-zero",
        GOOD,
        &["--set", "ground.mu=0"],
        &["ground.mu", "allowed (0, 10]"],
    );
    assert_refused(
        "eps-ge-mu",
        GOOD,
        &["--set", "slip.eps=1.0"],
        &["slip.eps", "[0, slip.mu) = [0, 1)"],
    );
    assert_refused(
        "t-para",
        GOOD,
        &["--set", "slip.t_para_s=0"],
        &["slip.t_para_s", "allowed (0, 60]"],
    );
    assert_refused(
        "boundary-layer",
        GOOD,
        &["--set", "gains.boundary_layer=-1"],
        &["gains.boundary_layer", "allowed (0, 1000]"],
    );
    assert_refused(
        "empty-segments",
        GOOD,
        &["--set", "reference.segments=[]"],
        &["reference.segments", "at least one"],
    );
    assert_refused(
        "bad-segment",
        GOOD,
        &["--set", "reference.segments=[{to_mps=1.0}]"],
        &["reference.segments", "over_s"],
    );
    assert_refused(
        "syntax",
        "name = \"x\"\nduration_s = [",
        &[],
        &["not valid TOML"],
    );
    assert_refused(
        "missing-table",
        "name = \"x\"\nduration_s = 1.0\n",
        &[],
        &["ground"],
    );
    assert_refused(
        "height",
        GOOD,
        &["--set", "reference.height_m=3.0"],
        &["reference.height_m", "allowed"],
    );
    assert_refused("set-syntax", GOOD, &["--set", "ground.mu"], &["KEY=VALUE"]);
    assert_refused(
        "set-value",
        GOOD,
        &["--set", "ground.mu=fast"],
        &["not a TOML value"],
    );
    assert_refused(
        "negative-duration",
        GOOD,
        &["--set", "duration_s=-1"],
        &["duration_s", "allowed (0, 3600]"],
    );
}

#[test]
fn missing_and_unreadable_files_are_refused() {
    let dir = tmp("missing");
    for (name, path) in [
        ("missing", dir.join("nope.toml")),
        ("directory", dir.clone()),
    ] {
        let out = dir.join(format!("out-{name}"));
        let o = Command::new(BIN)
            .arg("run")
            .arg(&path)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{name}: {err}");
        assert!(
            err.contains("cannot read scenario") && !err.contains("panicked"),
            "{name}: {err}"
        );
        assert!(!out.exists());
    }
    // a URDF that is not there, named by the scenario
    let (code, err, out) = run_text("urdf", &format!("urdf = \"missing.urdf\"\n{GOOD}"), &[]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("missing.urdf") && !out.exists(), "{err}");
}

#[test]
fn usage_errors_exit_2() {
    for args in [
        vec!["frobnicate"],
        vec!["run"],
        vec!["run", "a.toml", "--bogus"],
        vec!["bench", "--runs", "0"],
        vec!["gui", "--hide", "nose"],
    ] {
        let o = Command::new(BIN).args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        // clap's usage errors end by pointing to the help
        assert!(
            err.contains("try '--help'") && !err.contains("panicked"),
            "{args:?}: {err}"
        );
    }
}

/// `wlr-studio ARGS`: (status, stdout, stderr).
fn studio(args: &[&str]) -> (i32, String, String) {
    let o = Command::new(BIN).args(args).output().unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn help_lists_the_commands_and_their_options() {
    for (args, must_contain) in [
        (
            vec!["--help"],
            vec![
                "run",
                "bench",
                "gui",
                "--quit-after-s",
                "--screenshot",
                "--size",
                "--report",
                "--rerun",
                "Exit status",
            ],
        ),
        (
            vec!["run", "--help"],
            vec![
                "SCENARIO.toml",
                "--set",
                "KEY=VALUE",
                "--out",
                "--screenshot-at",
                "--size",
                "--rerun",
                "save=FILE.rrd",
                "--rerun-every",
                "[1, 1000]",
                "Exit status",
            ],
        ),
        (
            vec!["bench", "--help"],
            vec!["--json", "--runs", "--render"],
        ),
        (
            vec!["gui", "--help"],
            vec!["SCENARIO.toml", "paper_velocity.toml", "--quit-after-s"],
        ),
        (vec!["help", "run"], vec!["--set", "--rerun-every"]),
    ] {
        let (code, out, err) = studio(&args);
        assert_eq!(code, 0, "{args:?}: {err}");
        for m in must_contain {
            assert!(out.contains(m), "{args:?}: help lacks `{m}`: {out}");
        }
    }
}

#[test]
fn out_of_range_options_exit_2_naming_the_range() {
    assert_refused(
        "rerun-every-0",
        GOOD,
        &["--rerun-every", "0"],
        &["--rerun-every", "1..=1000"],
    );
    assert_refused(
        "rerun-every-big",
        GOOD,
        &["--rerun-every", "1001"],
        &["--rerun-every", "1..=1000"],
    );
    assert_refused(
        "size-5",
        GOOD,
        &["--size", "5x5"],
        &["--size", "[16, 4096]"],
    );
    assert_refused(
        "rerun-sink",
        GOOD,
        &["--rerun", "udp"],
        &["--rerun", "spawn, connect, connect=URL, save=FILE.rrd"],
    );
    // the window's options are checked before any window opens
    for (args, must_contain) in [
        (vec!["bench", "--runs", "1001"], vec!["--runs", "1..=1000"]),
        (
            vec!["--quit-after-s", "0"],
            vec!["--quit-after-s", "(0, 3600]"],
        ),
        (
            vec!["gui", "--quit-after-s", "3601"],
            vec!["--quit-after-s", "(0, 3600]"],
        ),
        (vec!["--size", "5x5"], vec!["--size", "[16, 4096]"]),
        (
            vec!["--screenshot", "x.png"],
            vec!["--quit-after-s", "required"],
        ),
    ] {
        let (code, _, err) = studio(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        for m in must_contain {
            assert!(err.contains(m), "{args:?}: stderr lacks `{m}`: {err}");
        }
    }
}

#[test]
fn an_unknown_option_exits_2() {
    assert_refused("bogus", GOOD, &["--bogus"], &["--bogus"]);
    for args in [
        vec!["--bogus"],
        vec!["bench", "--bogus"],
        vec!["gui", "--bogus"],
    ] {
        let (code, _, err) = studio(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(
            err.contains("unexpected argument '--bogus'"),
            "{args:?}: {err}"
        );
    }
}

/// `wlr-studio` with only a window option opens the window, as `gui` does (under Xvfb).
#[test]
fn window_options_alone_open_the_window() {
    let dir = tmp("bare-window");
    let o = Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1400x900x24", BIN])
        .args(["--quit-after-s", "0.2", "--size", "640x360", "--report"])
        .env("WLR_STUDIO_STATE", dir.join("last.toml"))
        .output()
        .expect("xvfb-run (Debian's xvfb): scripts/test-all.sh installs it");
    let (out, err) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    assert!(o.status.success(), "exit {:?}: {err}", o.status.code());
    // --report's line is printed only by the window
    assert!(out.contains("window:"), "{out}");
}

#[test]
fn a_good_run_writes_trace_and_metrics() {
    let (code, err, out) = run_text("good", GOOD, &["--set", "ground.mu=0.8"]);
    assert_eq!(code, 0, "{err}");
    let csv = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    // header + one row per control tick: 0.3 s at 1 kHz
    assert_eq!(csv.lines().count(), 1 + 300);
    assert!(csv.starts_with("t_s,v_ref_mps,"));
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    for key in [
        "fell",
        "fall_time_s",
        "speed_error_max_abs_mps",
        "speed_error_max_pct",
        "height_error_min_m",
        "height_error_max_m",
        "pitch_error_min_rad",
        "pitch_error_max_rad",
        "heading_error_max_rad",
        "lateral_drift_max_m",
        "friction_ratio_max",
        "friction_ratio_est_max",
        "slip_speed_max_mps",
        "slip_longest_s",
        "back_in_cone_max_s",
        "contact_force_est_error_rms_n",
        "replan_times_s",
        "decel_start_times_s",
        "target_reached_s",
        "steps",
        "wall_s",
        "steps_per_s",
    ] {
        assert!(m.get(key).is_some(), "metrics.json lacks {key}");
    }
    assert_eq!(m["steps"], 300);
    assert!(!Path::new(&out.join("trace.partial")).exists());
}

#[test]
fn an_unwritable_output_fails_before_running() {
    let dir = tmp("unwritable");
    let file = dir.join("s.toml");
    std::fs::write(&file, GOOD).unwrap();
    // a regular file where the output directory should be
    let blocker = dir.join("blocker");
    std::fs::write(&blocker, b"x").unwrap();
    let o = Command::new(BIN)
        .arg("run")
        .arg(&file)
        .arg("--out")
        .arg(blocker.join("sub"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("cannot write") && !err.contains("panicked"),
        "{err}"
    );
}

#[test]
fn bench_prints_json_with_both_numbers() {
    let o = Command::new(BIN)
        .args(["bench", "--json", "--runs", "1"])
        .output()
        .unwrap();
    assert!(o.status.success());
    let v: serde_json::Value =
        serde_json::from_str(String::from_utf8_lossy(&o.stdout).trim()).unwrap();
    assert!(v["steps_per_s"].as_f64().unwrap() > 0.0);
    assert!(v["controller_tick_ns"].as_f64().unwrap() > 0.0);
    // the realistic profiles measured beside the ideal: a rate, its ratio, the noisy tick
    let (ideal, realistic) = (
        v["steps_per_s"].as_f64().unwrap(),
        v["steps_per_s_realistic"].as_f64().unwrap(),
    );
    assert!(realistic > 0.0);
    assert!((v["realistic_ratio"].as_f64().unwrap() - realistic / ideal).abs() < 1e-9);
    assert!(v["controller_tick_ns_noisy"].as_f64().unwrap() > 0.0);
    assert!(v["hardware_tick_ns"].as_f64().unwrap() > 0.0);
    // a whole run (the record and the metrics too) timed beside the bare loop, and every
    // timed run ran the whole scenario (6.5 s at 1 kHz)
    assert!(v["steps_per_s_whole_run"].as_f64().unwrap() > 0.0);
    assert_eq!(v["steps_per_run"].as_u64(), Some(6500));
}

/// A timed run that falls is not a benchmark of the upright robot: `bench` names the fault and
/// exits non-zero, printing no rate. The fall is made with the benchmark's own scenario on
/// ground of mu = 0.05 with the slippage predictor off: its 1.7 m/s^2 ramp asks three times
/// what that ground gives, the wheels spin out and the robot falls (as `paper_ice` does
/// without the predictor, docs/results.md).
#[test]
fn bench_fails_loudly_when_a_timed_run_falls() {
    let o = Command::new(BIN)
        .args([
            "bench",
            "--json",
            "--runs",
            "1",
            "--set",
            "ground.mu=0.05",
            "--set",
            "slip.enabled=false",
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("ended early") && err.contains("fell"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(o.stdout.is_empty(), "a rate was printed: {:?}", o.stdout);
    // and a bad --set is refused as bad input, naming the key, before anything is timed
    let o = Command::new(BIN)
        .args(["bench", "--runs", "1", "--set", "ground.mu=-1"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("ground.mu"), "{err}");
}

#[test]
fn a_closed_standard_output_ends_the_run_quietly() {
    // `wlr-studio bench | head -0`: the reader is gone before the first line (bench measures
    // for a second or so before it prints), so the write fails with a broken pipe; the
    // process ends with the status a shell gives a SIGPIPE, and no panic message
    let mut child = Command::new(BIN)
        .args(["bench", "--runs", "1"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(141), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn bench_sweep_prints_its_ratio_beside_the_machines_own() {
    // one pair of 16-run batches (a few seconds): the sweep's ratio, the control's, and the
    // share of the one in the other, each pair's four rates listed
    let o = Command::new(BIN)
        .args([
            "bench",
            "--sweep",
            "--json",
            "--runs",
            "1",
            "--threads",
            "2",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value =
        serde_json::from_str(String::from_utf8_lossy(&o.stdout).trim()).unwrap();
    assert_eq!(v["threads"], 2);
    assert_eq!(v["batch"], 16);
    let num = |k: &str| v[k].as_f64().unwrap_or_else(|| panic!("{k} missing: {v}"));
    for k in [
        "ratio",
        "ratio_pairs",
        "control_ratio",
        "control_ratio_pairs",
    ] {
        assert!(num(k) > 0.0, "{k}: {v}");
    }
    assert!((num("efficiency") - num("ratio_pairs") / num("control_ratio_pairs")).abs() < 1e-9);
    assert_eq!(v["each_pair"].as_array().map(Vec::len), Some(1), "{v}");
}

#[test]
fn screenshots_are_written_deterministically_with_the_adapter_named() {
    let mut pngs = Vec::new();
    for k in 0..2 {
        let (code, err, out) = run_text(
            &format!("shots{k}"),
            GOOD,
            &["--screenshot-at", "0,0.25", "--size", "320x180"],
        );
        assert_eq!(code, 0, "{err}");
        let a = std::fs::read(out.join("frame_0.000.png")).unwrap();
        let b = std::fs::read(out.join("frame_0.250.png")).unwrap();
        assert_ne!(a, b, "the robot moved between the frames");
        let img = image::load_from_memory(&a).unwrap();
        assert_eq!((img.width(), img.height()), (320, 180));
        let m: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap())
                .unwrap();
        for key in ["name", "backend", "device_type"] {
            assert!(
                m["adapter"][key].is_string(),
                "metrics.json adapter lacks {key}: {}",
                m["adapter"]
            );
        }
        pngs.push((a, b));
    }
    assert!(pngs[0] == pngs[1], "two runs wrote different PNGs");
}

#[test]
fn bad_screenshot_options_are_refused() {
    assert_refused(
        "shot-late",
        GOOD,
        &["--screenshot-at", "5"],
        &["--screenshot-at", "[0, 0.3]"],
    );
    assert_refused(
        "shot-nan",
        GOOD,
        &["--screenshot-at", "abc"],
        &["--screenshot-at", "not a time"],
    );
    assert_refused(
        "size",
        GOOD,
        &["--screenshot-at", "0", "--size", "10x10"],
        &["--size", "[16, 4096]"],
    );
}

/// With no adapter at all (a backend that does not exist here), a clear error, a non-zero
/// exit and nothing written.
#[test]
fn no_adapter_fails_cleanly() {
    let dir = tmp("noadapter");
    let file = dir.join("s.toml");
    std::fs::write(&file, GOOD).unwrap();
    let out = dir.join("out");
    let o = Command::new(BIN)
        .env("WGPU_BACKEND", "metal")
        .args([
            "run",
            file.to_str().unwrap(),
            "--screenshot-at",
            "0",
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("no graphics adapter") && err.contains("mesa-vulkan-drivers"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    assert!(!out.exists());
}

/// `--preset FILE` applies a preset's values over the scenario's (`--set` still wins); a
/// missing or bad preset is bad input.
#[test]
fn a_preset_applies_and_a_bad_one_is_refused() {
    let dir = tmp("preset");
    let preset = dir.join("p.toml");
    std::fs::write(&preset, "[gains]\nlambda = 60.0\nkp_z = 5000.0\n").unwrap();
    let p = preset.to_str().unwrap();
    let (code, err, out) = run_text(
        "preset-ok",
        GOOD,
        &["--preset", p, "--set", "gains.kp_z=4500"],
    );
    assert_eq!(code, 0, "{err}");
    assert!(out.join("metrics.json").exists());
    assert_refused(
        "preset-missing",
        GOOD,
        &["--preset", "no/such/preset.toml"],
        &["cannot read preset", "no/such/preset.toml"],
    );
    std::fs::write(&preset, "[slip]\nmu = 0.3\n").unwrap();
    assert_refused(
        "preset-bad",
        GOOD,
        &["--preset", p],
        &["slip.mu", "not a preset value"],
    );
}

/// The window's tune options are checked before any window opens: an unknown or untunable
/// parameter, a budget out of range, `--quit-after-tune` without a tune: exit 2, named.
#[test]
fn the_windows_tune_options_are_checked_first() {
    for (args, said) in [
        (
            vec!["gui", "--tune", "gains.nosuch"],
            "--tune: unknown parameter `gains.nosuch`",
        ),
        (vec!["gui", "--tune", "sim.dt_s"], "--tune: `sim.dt_s`"),
        (
            vec!["gui", "--tune", "gains.lambda", "--tune-budget", "0"],
            "--tune-budget",
        ),
        (
            vec!["gui", "--quit-after-s", "1", "--quit-after-tune"],
            "--tune",
        ),
    ] {
        let (code, _, err) = studio(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(said), "{args:?}: {err}");
    }
}

/// The shipped URDF with its joints renamed `j1`..`j6` (names that say nothing of their
/// role), written to `dir`; with `edit` applied to the text after.
fn renamed_urdf(dir: &Path, edit: impl Fn(String) -> String) -> PathBuf {
    let mut text = std::fs::read_to_string("assets/wlr.urdf").unwrap();
    for (i, j) in ["hip_l", "knee_l", "wheel_l", "hip_r", "knee_r", "wheel_r"]
        .iter()
        .enumerate()
    {
        text = text.replace(
            &format!("<joint name=\"{j}\""),
            &format!("<joint name=\"j{}\"", i + 1),
        );
    }
    let path = dir.join("renamed.urdf");
    std::fs::write(&path, edit(text)).unwrap();
    path
}

/// `robot` prints what it understood: the roles by name for the shipped file, from the tree
/// for names that say nothing, as given with `--joint`; the paper's numbers.
#[test]
fn robot_prints_the_roles_and_the_papers_numbers() {
    let (code, out, err) = studio(&["robot", "assets/wlr.urdf"]);
    assert_eq!(code, 0, "{err}");
    for want in [
        "joint roles (by name)",
        "right_wheel  wheel_r",
        "m_b 40.000 kg (torso: the root body); total 48.000 kg",
        "L2 (thigh) 0.5000 m, L1 (crus) 0.5000 m, r 0.1500 m",
        "continuous (no usable position limits)",
    ] {
        assert!(out.contains(want), "`{want}` not in\n{out}");
    }
    let dir = tmp("robot-renamed");
    let urdf = renamed_urdf(&dir, |t| t);
    let (code, out, err) = studio(&["robot", urdf.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("joint roles (from the tree"), "{out}");
    assert!(out.contains("left_knee    j2 "), "{out}");
    // given roles win: the legs swapped
    let swapped: Vec<String> = ["left_hip=j4", "left_knee=j5", "left_wheel=j6"]
        .into_iter()
        .chain(["right_hip=j1", "right_knee=j2", "right_wheel=j3"])
        .flat_map(|j| ["--joint".to_string(), j.to_string()])
        .collect();
    let mut args = vec!["robot", urdf.to_str().unwrap()];
    args.extend(swapped.iter().map(String::as_str));
    let (code, out, err) = studio(&args);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("joint roles (by name)") && out.contains("left_hip     j4 "),
        "{out}"
    );
}

/// A URDF the controller cannot use, or a bad `--joint` / `--lock`, is exit 2 naming the joint.
#[test]
fn robot_refuses_what_the_controller_cannot_use() {
    let dir = tmp("robot-bad");
    let prismatic = renamed_urdf(&dir, |t| {
        t.replacen(
            r#"<joint name="j2" type="revolute">"#,
            r#"<joint name="j2" type="prismatic">"#,
            1,
        )
    });
    let cases: [(Vec<&str>, &[&str]); 5] = [
        (vec!["robot", "assets/nope.urdf"], &["assets/nope.urdf"]),
        (
            vec!["robot", "assets/wlr.urdf", "--joint", "tail=x"],
            &["unknown joint role `tail`", "left_hip"],
        ),
        (
            vec!["robot", "assets/wlr.urdf", "--lock", "knee_l=nan"],
            &["knee_l", "finite"],
        ),
        (
            vec!["robot", "assets/wlr.urdf", "--lock", "knee_l=0.3"],
            &["no joint found for left_knee", "--joint ROLE=NAME"],
        ),
        (
            vec!["robot", prismatic.to_str().unwrap()],
            &["j2", "prismatic"],
        ),
    ];
    for (args, wants) in cases {
        let (code, out, err) = studio(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(
            out.is_empty() && !err.contains("panicked"),
            "{args:?}: {out} {err}"
        );
        for w in wants {
            assert!(err.contains(w), "{args:?}: `{w}` not in {err}");
        }
    }
}

/// A mesh that is not there is exit 2 naming the link and the places looked in; a
/// `package://` mesh is found through `--package-path`, and a mesh file with no triangle is
/// exit 2 naming the link.
#[test]
fn robot_finds_meshes_through_the_package_path() {
    let dir = tmp("robot-mesh");
    let urdf = renamed_urdf(&dir, |t| {
        t.replacen(
            "<visual><geometry><box size=\"0.3 0.2 0.2\"/></geometry></visual>",
            "<visual><geometry><mesh filename=\"package://wlr/meshes/torso.stl\"/></geometry></visual>",
            1,
        )
    });
    let urdf = urdf.to_str().unwrap();
    let (code, _, err) = studio(&["robot", urdf]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("link `torso`")
            && err.contains("package://wlr/meshes/torso.stl")
            && err.contains("--package-path"),
        "{err}"
    );
    let packages = dir.join("share");
    std::fs::create_dir_all(packages.join("wlr/meshes")).unwrap();
    // an STL with no triangle is refused naming the link and the file
    std::fs::write(
        packages.join("wlr/meshes/torso.stl"),
        b"solid t\nendsolid t\n",
    )
    .unwrap();
    let (code, _, err) = studio(&["robot", urdf, "--package-path", packages.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("link `torso`") && err.contains("torso.stl"),
        "{err}"
    );
    std::fs::write(
        packages.join("wlr/meshes/torso.stl"),
        b"solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 0.1 0 0\nvertex 0 0.1 0\nendloop\nendfacet\nendsolid t\n",
    )
    .unwrap();
    let (code, out, err) = studio(&["robot", urdf, "--package-path", packages.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    // beside the mesh, the paper robot's six cylinder visuals (thighs, crura, wheels) are
    // drawn as triangles too: 32 sides, each a quad and two cap triangles, 128 a cylinder
    assert!(
        out.contains(
            "meshes: 1 found, 7 visuals drawn (6 of them boxes, cylinders and spheres), 769 triangles"
        ),
        "{out}"
    );
}

/// A visual mesh in a format that is not drawn (COLLADA, as many published robots have) does
/// not refuse the robot: its link is drawn by its shapes, and `robot` names the file.
#[test]
fn a_mesh_not_drawn_is_named_not_refused() {
    let dir = tmp("robot-dae");
    let urdf = renamed_urdf(&dir, |t| {
        t.replacen(
            "<visual><geometry><box size=\"0.3 0.2 0.2\"/></geometry></visual>",
            "<visual><geometry><mesh filename=\"torso.dae\"/></geometry></visual>",
            1,
        )
    });
    std::fs::write(dir.join("torso.dae"), b"<COLLADA/>").unwrap();
    let (code, out, err) = studio(&["robot", urdf.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("meshes: 1 found, 0 visuals drawn, 0 triangles")
            && out.contains("not drawn (only STL meshes are")
            && out.contains("torso: ")
            && out.contains("torso.dae"),
        "{out}"
    );
}

/// A scenario names its URDF's roles in `[robot.joints]`: the renamed shipped robot with
/// them runs the paper robot's trace bit for bit; a bad role key is refused naming the field.
#[test]
fn a_scenarios_joint_roles_give_the_same_robot() {
    let dir = tmp("robot-scenario");
    let urdf = renamed_urdf(&dir, |t| t);
    let roles = "[robot.joints]\nleft_hip = \"j1\"\nleft_knee = \"j2\"\nleft_wheel = \"j3\"\n\
                 right_hip = \"j4\"\nright_knee = \"j5\"\nright_wheel = \"j6\"\n";
    let with = format!("urdf = {:?}\n{GOOD}{roles}", urdf.to_str().unwrap());
    let (code, err, out) = run_text("robot-joints", &with, &[]);
    assert_eq!(code, 0, "{err}");
    let (code, err, plain) = run_text("robot-plain", GOOD, &[]);
    assert_eq!(code, 0, "{err}");
    let read = |o: &Path| std::fs::read(o.join("trace.csv")).unwrap();
    assert!(read(&out) == read(&plain), "the traces differ");
    let bad = format!("{GOOD}[robot.joints]\ntail = \"j1\"\n");
    assert_refused(
        "robot-bad-role",
        &bad,
        &[],
        &["robot.joints.tail", "left_hip"],
    );
}
