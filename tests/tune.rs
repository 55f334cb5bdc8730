//! `wlr-studio tune` as a user meets it: bad input refused before any run (exit 2, the
//! reason named, nothing written); a short tune gives the same files on 1 and 2 threads, a
//! best cost no worse than the start's, and a best.toml that `run --preset` applies.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_wlr-studio");
const VELOCITY: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/assets/scenarios/paper_velocity.toml"
);
const ICE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/assets/scenarios/paper_ice.toml"
);

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("wlr-tune-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn tune(args: &[&str], out: &Path) -> Output {
    Command::new(BIN)
        .arg("tune")
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

#[test]
fn bad_input_is_refused_before_any_run() {
    let dir = tmp("bad");
    let blocker = dir.join("a-file");
    std::fs::write(&blocker, "").unwrap();
    let cases: &[(&str, Vec<&str>, PathBuf, &[&str])] = &[
        (
            "unknown id",
            vec![VELOCITY, "--params", "gains.lamda"],
            dir.join("o1"),
            &["unknown parameter `gains.lamda`", "gains.kp_pitch"],
        ),
        (
            "not a preset parameter",
            vec![VELOCITY, "--params", "gains.lambda,ground.mu"],
            dir.join("o2"),
            &["`ground.mu` is not a preset parameter"],
        ),
        (
            "a switch",
            vec![VELOCITY, "--params", "gains.moment_feedforward"],
            dir.join("o3"),
            &["`gains.moment_feedforward` is a switch"],
        ),
        (
            "budget 0",
            vec![VELOCITY, "--params", "gains.lambda", "--budget", "0"],
            dir.join("o4"),
            &["--budget", "0 is not in 1..=1000000"],
        ),
        (
            "unknown metric",
            vec![
                VELOCITY,
                "--params",
                "gains.lambda",
                "--cost",
                "speed_eror * 2",
            ],
            dir.join("o5"),
            &["unknown metric `speed_eror`", "speed_error_max_abs_mps"],
        ),
        (
            "cost does not parse",
            vec![
                VELOCITY,
                "--params",
                "gains.lambda",
                "--cost",
                "fell * (1 +",
            ],
            dir.join("o6"),
            &["--cost", "unexpected end"],
        ),
        (
            "scenario does not load",
            vec![VELOCITY, "/nonexistent/s.toml", "--params", "gains.lambda"],
            dir.join("o7"),
            &["cannot read scenario"],
        ),
        (
            "bad --set",
            vec![
                VELOCITY,
                "--params",
                "gains.lambda",
                "--set",
                "gains.lambda=-3",
            ],
            dir.join("o8"),
            &["gains.lambda", "(0, 1000]"],
        ),
        (
            "unwritable DIR",
            vec![VELOCITY, "--params", "gains.lambda"],
            blocker.join("out"),
            &["--out", "cannot write"],
        ),
    ];
    for (name, args, out, needles) in cases {
        let o = tune(args, out);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{name}: {err}");
        assert!(!err.contains("panicked"), "{name}: {err}");
        for n in *needles {
            assert!(err.contains(n), "{name}: stderr lacks `{n}`: {err}");
        }
        assert!(!out.exists(), "{name}: {out:?} was written");
        // refused before any run: no progress line
        assert!(!err.contains("runs,"), "{name}: {err}");
    }
}

/// A tune of two parameters on both paper scenarios cut to 0.8 s, starting from a lambda and
/// a Delta 3 times off: 14 evaluations (the start, one generation of 6, one of 6, one cut
/// to 1), 28 runs of 0.8 s each.
fn short_tune(out: &Path, threads: &str) -> Output {
    tune(
        &[
            VELOCITY,
            ICE,
            "--params",
            "gains.lambda,gains.boundary_layer",
            "--set",
            "duration_s=0.8",
            "--set",
            "gains.lambda=225",
            "--set",
            "gains.boundary_layer=4",
            "--budget",
            "14",
            "--seed",
            "5",
            "--threads",
            threads,
        ],
        out,
    )
}

#[test]
fn a_short_tune_is_the_same_on_one_and_two_threads_and_its_preset_runs() {
    let dir = tmp("short");
    let (one, two) = (dir.join("t1"), dir.join("t2"));
    for (out, threads) in [(&one, "1"), (&two, "2")] {
        let o = short_tune(out, threads);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let stdout = String::from_utf8_lossy(&o.stdout);
        assert!(
            stdout.contains("start cost") && stdout.contains("best cost"),
            "{stdout}"
        );
    }
    for f in ["best.toml", "history.csv", "convergence.png"] {
        let (a, b) = (
            std::fs::read(one.join(f)).unwrap(),
            std::fs::read(two.join(f)).unwrap(),
        );
        assert!(a == b, "{f} differs between 1 and 2 threads");
    }
    // every evaluation in the history, the start first; the best no worse than it
    let history = std::fs::read_to_string(one.join("history.csv")).unwrap();
    let mut lines = history.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (cost, lambda) = (col("cost"), col("gains.lambda"));
    assert!(
        header.contains(&"paper-ice.slip_speed_max_mps"),
        "{header:?}"
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 14);
    assert_eq!(rows[0][lambda], "225", "the start runs at the --set values");
    let costs: Vec<f64> = rows.iter().map(|r| r[cost].parse().unwrap()).collect();
    let best = costs.iter().copied().fold(f64::INFINITY, f64::min);
    // The search itself must find better: the best of the 13 evaluations after the start
    // beats the start (lambda and Delta 3 times off) by at least 10 %. A search that only
    // returned the start, or wandered without improving, fails; 10 % is far inside what two
    // generations find from a start that far off (printed below), so the seed does not
    // decide it.
    let best_after_start = costs[1..].iter().copied().fold(f64::INFINITY, f64::min);
    println!(
        "start cost {}, best after the start {best_after_start} ({:.1} % lower)",
        costs[0],
        100.0 * (1.0 - best_after_start / costs[0])
    );
    assert!(
        best_after_start <= 0.9 * costs[0],
        "the best after the start, {best_after_start}, is not 10 % under the start's {}",
        costs[0]
    );
    // distinct candidates: the optimiser moved
    assert!(rows.iter().skip(1).any(|r| r[lambda] != "225"));
    // best.toml names the best cost and is a preset `run` applies
    let best_toml = std::fs::read_to_string(one.join("best.toml")).unwrap();
    assert!(best_toml.contains(&format!("cost {best}")), "{best_toml}");
    let out = dir.join("run");
    let o = Command::new(BIN)
        .args(["run", VELOCITY, "--set", "duration_s=0.3", "--preset"])
        .arg(one.join("best.toml"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.join("metrics.json").exists());
}
