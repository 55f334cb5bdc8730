//! `wlr-studio sweep` as a user meets it: results that do not depend on the number of
//! threads, a rerun that skips the finished rows, Ctrl-C that leaves whole rows, falls marked,
//! maps drawn, and bad input refused before any run.

use std::path::Path;
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_wlr-studio");
const VELOCITY: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/assets/scenarios/paper_velocity.toml"
);

mod tempdir;
use tempdir::TmpDir;

/// A folder for the test, removed when it drops (the test passed or failed).
fn tmp(name: &str) -> TmpDir {
    TmpDir::new("sweep", name)
}

fn sweep(out: &Path, args: &[&str]) -> Output {
    Command::new(BIN)
        .arg("sweep")
        .arg(VELOCITY)
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

fn ok(o: &Output) -> String {
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "sweep failed: {err}");
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// A 3 x 2 grid of short runs: lambda against a log-spaced Delta.
const GRID: [&str; 8] = [
    "--param",
    "gains.lambda=25..100:3",
    "--param",
    "gains.boundary_layer=3..12:2",
    "--log",
    "gains.boundary_layer",
    "--set",
    "duration_s=1.0",
];

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn a_sweep_does_not_depend_on_the_thread_count() {
    let (a, b) = (tmp("threads1"), tmp("threads2"));
    ok(&sweep(&a, &[&GRID[..], &["--threads", "1"]].concat()));
    ok(&sweep(&b, &[&GRID[..], &["--threads", "2"]].concat()));
    let csv = read(&a.join("sweep.csv"));
    assert_eq!(csv, read(&b.join("sweep.csv")));
    let text = String::from_utf8(csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 1 + 6, "a header and six rows");
    assert!(lines[0].starts_with("run,gains.lambda,gains.boundary_layer,"));
    assert!(lines[0].contains(",fell,") && lines[0].contains("chatter_torque_tv_nm_per_s"));
    // the grid: lambda slowest, Delta geometric from 3 to 12 (2 values: the ends)
    assert!(lines[1].starts_with("0,25,3,") && lines[2].starts_with("1,25,12,"));
    assert!(lines[6].starts_with("5,100,12,"));
    // the window's sweep view reads it back: both parameters, their levels, every run, the
    // metrics as numbers (the flag `fell` as 0)
    let table = wlr_studio::workbench::sweep::SweepTable::parse(&text).unwrap();
    assert_eq!(table.rows.len(), 6);
    assert_eq!(table.levels(0), [25.0, 62.5, 100.0]);
    assert_eq!(table.levels(1), [3.0, 12.0]);
    let fell = table.metrics.iter().position(|m| m == "fell").unwrap();
    let err = table
        .metrics
        .iter()
        .position(|m| m == "speed_error_max_abs_mps")
        .unwrap();
    assert!(table
        .rows
        .iter()
        .all(|r| r.1[fell] == Some(0.0) && r.1[err].is_some()));
    for name in [
        "map_speed_error_max_abs_mps.png",
        "map_chatter_torque_tv_nm_per_s.png",
        "map_s_outside_boundary_frac.png",
    ] {
        let png = read(&a.join(name));
        assert_eq!(png, read(&b.join(name)), "{name}");
        let img = image::load_from_memory(&png).unwrap();
        assert_eq!((img.width(), img.height()), (900, 700), "{name}");
    }
}

#[test]
fn a_rerun_skips_the_rows_already_there_and_gives_the_same_file() {
    let dir = tmp("resume");
    ok(&sweep(&dir, &GRID));
    let full = String::from_utf8(read(&dir.join("sweep.csv"))).unwrap();
    let lines: Vec<&str> = full.lines().collect();
    // keep rows 0 and 3 and a row cut short, as a killed process might leave it
    let cut = &lines[3][..lines[3].len() / 2];
    let partial = format!("{}\n{}\n{}\n{cut}", lines[0], lines[1], lines[4]);
    std::fs::write(dir.join("sweep.csv"), partial).unwrap();
    let out = ok(&sweep(&dir, &GRID));
    assert!(
        out.contains("4 runs in") && out.contains("2 skipped"),
        "{out}"
    );
    assert_eq!(
        String::from_utf8(read(&dir.join("sweep.csv"))).unwrap(),
        full
    );
    // another sweep into the same folder is refused, not mixed in
    let o = sweep(&dir, &["--param", "gains.lambda=25..100:3"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("is from another sweep"));
}

#[test]
fn ctrl_c_leaves_whole_rows_and_a_rerun_finishes_the_sweep() {
    let dir = tmp("ctrl-c");
    let args = [
        "--param",
        "gains.lambda=20..200:40",
        "--set",
        "duration_s=0.5",
        "--threads",
        "1",
    ];
    let mut child = Command::new(BIN)
        .arg("sweep")
        .arg(VELOCITY)
        .args(args)
        .arg("--out")
        .arg(&dir)
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // interrupt once a few rows are written (40 runs take about a second: poll finely)
    let csv = dir.join("sweep.csv");
    let t0 = std::time::Instant::now();
    while std::fs::read_to_string(&csv).map_or(0, |t| t.lines().count()) < 4 {
        assert!(t0.elapsed().as_secs() < 60, "no rows after 60 s");
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    let killed = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let status = child.wait().unwrap();
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let width = lines[0].split(',').count();
    if status.code() == Some(130) {
        assert!(lines.len() < 41, "interrupted, yet every row is there");
    } else {
        // the signal came after the last run: a finished sweep is fine too
        assert_eq!(status.code(), Some(0));
    }
    for l in &lines[1..] {
        assert_eq!(l.split(',').count(), width, "a row is cut: {l}");
    }
    let before = lines.len() - 1;
    let out = ok(&std::process::Command::new(BIN)
        .arg("sweep")
        .arg(VELOCITY)
        .args(args)
        .arg("--out")
        .arg(&dir)
        .output()
        .unwrap());
    assert!(out.contains(&format!("{before} skipped")), "{out}");
    let done = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(done.lines().count(), 41);
    let runs: Vec<usize> = done
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(
        runs,
        (0..40).collect::<Vec<_>>(),
        "sorted by run, each once"
    );
}

#[test]
fn falls_are_marked_and_one_parameter_gets_a_plot() {
    let dir = tmp("falls");
    // no pitch feedback at all (kp = kd = 0) tips the robot over within a second; the
    // default kd with kp = 0 holds it
    let out = ok(&sweep(
        &dir,
        &[
            "--param",
            "gains.kd_pitch=0..40:2",
            "--set",
            "gains.kp_pitch=0",
            "--set",
            "duration_s=2.0",
            "--maps",
            "speed_error_max_abs_mps",
        ],
    ));
    assert!(out.contains("1 fell"), "{out}");
    let text = std::fs::read_to_string(dir.join("sweep.csv")).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let fell = header.iter().position(|h| *h == "fell").unwrap();
    let rows: Vec<Vec<&str>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows[0][fell], "true");
    assert_eq!(rows[1][fell], "false");
    assert!(dir.join("plot_speed_error_max_abs_mps.png").exists());
    // one metric: no trade-off plot
    assert!(!dir.join("plot_trade_off.png").exists());
}

/// One parameter and two metrics: the two share a trade-off plot, one line on each axis.
#[test]
fn one_parameter_and_two_metrics_get_a_trade_off_plot() {
    let dir = tmp("trade_off");
    ok(&sweep(
        &dir,
        &[
            "--param",
            "gains.boundary_layer=4..40:3",
            "--log",
            "gains.boundary_layer",
            "--set",
            "duration_s=2.0",
            "--maps",
            "speed_error_max_abs_mps,chatter_torque_tv_nm_per_s",
        ],
    ));
    let img = image::load_from_memory(&read(&dir.join("plot_trade_off.png")))
        .unwrap()
        .to_rgb8();
    assert_eq!(img.dimensions(), (900, 600));
    // the left line's blue and the right line's red are both drawn
    let count = |c: [u8; 3]| img.pixels().filter(|p| p.0 == c).count();
    assert!(count([0, 0, 255]) > 200, "left line");
    assert!(count([200, 60, 30]) > 200, "right line");
}

/// Three parameters, two of them the plan's (its first segment's target and ramp): each
/// run's plan is the swept one, and each value of the first parameter gets a map of the
/// other two.
#[test]
fn three_parameters_get_a_map_per_value_of_the_first_and_the_plan_is_swept() {
    let dir = tmp("three");
    ok(&sweep(
        &dir,
        &[
            "--param",
            "ground.mu=0.5..1:2",
            "--param",
            "reference.target_mps=1..2:2",
            "--param",
            "reference.ramp_s=1..2:2",
            "--set",
            "duration_s=2.5",
            "--traces",
            "--maps",
            "speed_error_max_abs_mps",
        ],
    ));
    for mu in ["0.5", "1"] {
        let png = dir.join(format!("map_speed_error_max_abs_mps_ground.mu_{mu}.png"));
        let img = image::load_from_memory(&read(&png)).unwrap();
        assert_eq!((img.width(), img.height()), (900, 700), "{}", png.display());
    }
    // run 5 (the last range varies fastest) is mu 1, target 1 m/s, ramp 2 s: the first
    // segment's quintic is half way at 1 s (0.5 m/s) and at its target at 2 s; the rest of
    // paper_velocity's plan (to rest over 3 s) is kept after it
    let trace = std::fs::read_to_string(dir.join("runs/5/trace.csv")).unwrap();
    let rows: Vec<Vec<&str>> = trace.lines().map(|l| l.split(',').collect()).collect();
    let col = |name: &str| rows[0].iter().position(|h| *h == name).unwrap();
    let (t, v) = (col("t_s"), col("v_ref_mps"));
    let at = |t_s: f64| -> f64 {
        let row = rows[1..]
            .iter()
            .find(|c| (c[t].parse::<f64>().unwrap() - t_s).abs() < 1e-9)
            .unwrap();
        row[v].parse().unwrap()
    };
    assert!((at(1.0) - 0.5).abs() < 1e-6, "half way up: {}", at(1.0));
    assert!((at(2.0) - 1.0).abs() < 1e-6, "at the target: {}", at(2.0));
    // 0.4 s into the kept segment to rest: 1 - (3 u^2 - 2 u^3) at u = 0.4 / 3
    assert!(
        (at(2.4) - 0.951407).abs() < 1e-5,
        "the rest kept: {}",
        at(2.4)
    );
}

/// Exit status 2, the message, and no sweep.csv.
fn assert_refused(name: &str, args: &[&str], must_contain: &str) {
    let folder = tmp(name);
    let dir = folder.join("out");
    let o = sweep(&dir, args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{name}: {err}");
    assert!(!err.contains("panicked"), "{name}: {err}");
    assert!(
        err.contains(must_contain),
        "{name}: stderr lacks `{must_contain}`: {err}"
    );
    assert!(!dir.join("sweep.csv").exists(), "{name}: wrote a sweep.csv");
}

#[test]
fn bad_input_is_refused_before_any_run() {
    let p = "--param";
    assert_refused(
        "unknown-id",
        &[p, "gains.lamda=1..2:2"],
        "unknown parameter `gains.lamda`",
    );
    assert_refused(
        "outside",
        &[p, "ground.mu=0.1..50:3"],
        "outside ground.mu's range",
    );
    assert_refused(
        "n-zero",
        &[p, "gains.lambda=20..200:0"],
        "not a whole number >= 1",
    );
    assert_refused(
        "no-n",
        &[p, "gains.lambda=20..200"],
        "give the number of values",
    );
    assert_refused(
        "log-not-swept",
        &[p, "gains.lambda=20..200:2", "--log", "gains.kp_z"],
        "--log gains.kp_z: not one of the --param ids",
    );
    assert_refused(
        "log-zero",
        &[p, "gains.c0=0..10:2", "--log", "gains.c0"],
        "--log needs LO > 0",
    );
    assert_refused(
        "metric",
        &[p, "gains.lambda=20..200:2", "--maps", "speed_eror"],
        "unknown metric `speed_eror`",
    );
    assert_refused(
        "four",
        &[
            p,
            "gains.lambda=20..200:2",
            p,
            "gains.kp_z=1..2:2",
            p,
            "gains.kd_z=1..2:2",
            p,
            "gains.kp_pitch=1..2:2",
        ],
        "one to three --param, got 4",
    );
    // c0 is bounded by c_max (default 120 N): the grid's second value breaks the bound
    assert_refused(
        "bound",
        &[p, "gains.c0=0..5000:2"],
        "run 1 (gains.c0 = 5000 N): gains.c0 = 5000 is out of range",
    );
    assert_refused(
        "random-with-n",
        &[p, "gains.lambda=20..200:3", "--random", "4"],
        "leave `:N` out",
    );
    // an output folder that cannot be made: its parent is a file
    let folder = tmp("unwritable");
    let file = folder.join("a-file");
    std::fs::write(&file, "").unwrap();
    let o = sweep(&file.join("out"), &[p, "gains.lambda=20..200:2"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("cannot write"));
}

#[test]
fn latin_hypercube_samples_run_and_repeat_with_their_seed() {
    let (a, b) = (tmp("lhs-a"), tmp("lhs-b"));
    let args = [
        "--param",
        "gains.lambda=20..200",
        "--param",
        "gains.boundary_layer=1..20",
        "--random",
        "4",
        "--seed",
        "11",
        "--set",
        "duration_s=0.5",
    ];
    ok(&sweep(&a, &args));
    ok(&sweep(&b, &args));
    let csv = read(&a.join("sweep.csv"));
    assert_eq!(csv, read(&b.join("sweep.csv")));
    assert_eq!(String::from_utf8(csv).unwrap().lines().count(), 5);
    assert!(
        !a.join("map_speed_error_max_abs_mps.png").exists(),
        "no map for samples"
    );
}

/// The tasks a sweep emits, run by `run-batch` in two ways (the whole file on two threads,
/// and one task per `--index` as an array job would), come back as the same rows.
#[test]
fn emitted_tasks_run_by_run_batch_give_the_sweeps_own_rows() {
    let dir = tmp("batch");
    ok(&sweep(&dir.join("direct"), &GRID));
    let tasks = dir.join("tasks.jsonl");
    let said = ok(&sweep(
        &dir.join("emitted"),
        &[&GRID[..], &["--emit-tasks", tasks.to_str().unwrap()]].concat(),
    ));
    assert!(said.contains("wrote 6 tasks (of 6 runs)"), "{said}");
    assert!(
        !dir.join("emitted/sweep.csv").exists(),
        "--emit-tasks runs nothing"
    );
    let batch = |args: &[&str]| {
        let o = Command::new(BIN)
            .arg("run-batch")
            .args(args)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8(o.stdout).unwrap()
    };
    let out = dir.join("results");
    batch(&[
        tasks.to_str().unwrap(),
        "--threads",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    let results = std::fs::read_to_string(out.join("results.jsonl")).unwrap();
    // sorted by run, one line each
    let runs: Vec<String> = results
        .lines()
        .map(|l| {
            l.rsplit("\"run\":")
                .next()
                .unwrap()
                .trim_end_matches('}')
                .to_string()
        })
        .collect();
    assert_eq!(runs, ["0", "1", "2", "3", "4", "5"]);
    let o = sweep(
        &dir.join("imported"),
        &[
            &GRID[..],
            &["--results", out.join("results.jsonl").to_str().unwrap()],
        ]
        .concat(),
    );
    ok(&o);
    assert_eq!(
        read(&dir.join("direct/sweep.csv")),
        read(&dir.join("imported/sweep.csv"))
    );
    // one task per invocation, to stdout, results merged from several files
    let mut files = Vec::new();
    for i in 0..6 {
        let line = batch(&[tasks.to_str().unwrap(), "--index", &i.to_string()]);
        assert_eq!(line.lines().count(), 1);
        let f = dir.join(format!("r{i}.jsonl"));
        std::fs::write(&f, line).unwrap();
        files.push(f);
    }
    let mut args: Vec<&str> = GRID.to_vec();
    for f in &files {
        args.extend(["--results", f.to_str().unwrap()]);
    }
    ok(&sweep(&dir.join("array"), &args));
    assert_eq!(
        read(&dir.join("direct/sweep.csv")),
        read(&dir.join("array/sweep.csv"))
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn run_batch_refuses_a_bad_tasks_file_and_reports_a_bad_task() {
    let dir = tmp("batch-bad");
    let run_batch = |args: &[&str], stdin: &str| {
        use std::io::Write as _;
        let mut c = Command::new(BIN)
            .arg("run-batch")
            .args(args)
            .stdin(std::process::Stdio::piped())
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        c.stdin.take().unwrap().write_all(stdin.as_bytes()).unwrap();
        c.wait_with_output().unwrap()
    };
    let good = format!(r#"{{"run": 0, "scenario": "{VELOCITY}", "sets": ["duration_s=0.2"]}}"#);
    for (args, input, said) in [
        (
            vec!["-"],
            "{\"run\": 0}\n".to_string(),
            "- line 1: `scenario`: missing",
        ),
        (
            vec!["-"],
            format!("{good}\nnot json\n"),
            "- line 2: not JSON",
        ),
        (
            vec!["-", "--index", "1"],
            format!("{good}\n"),
            "--index 1: - holds 1 tasks",
        ),
        (
            vec!["/no/such/tasks.jsonl"],
            String::new(),
            "cannot read /no/such/tasks.jsonl",
        ),
    ] {
        let o = run_batch(&args, &input);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(said), "{args:?}: {err}");
        assert!(o.stdout.is_empty());
    }
    // a task that cannot be run is its result line, and the batch goes on
    let bad = good.replace("duration_s=0.2", "slip.eps=2");
    let o = run_batch(
        &["-", "--threads", "1"],
        &format!("{bad}\n{}\n", good.replace("\"run\": 0", "\"run\": 1")),
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8(o.stdout).unwrap();
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 2, "{out}");
    let failed = lines.iter().find(|l| l.contains("\"run\":0")).unwrap();
    assert!(
        failed.contains("\"error\"") && failed.contains("slip.eps"),
        "{failed}"
    );
    assert!(lines
        .iter()
        .any(|l| l.contains("\"run\":1") && l.contains("\"metrics\"")));
    let _ = std::fs::remove_dir_all(&dir);
}
