//! `wlr-studio soak`, short: a few simulated minutes of the window's loop under random actions
//! (every kind drawn), no panic, memory flat, and the same seed the same run. The hour is
//! `wlr-studio soak --sim-hours 1` (docs/testing.md; its figures in the README).

use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_wlr-studio");

fn soak(seed: &str) -> String {
    let o = Command::new(BIN)
        .args(["soak", "--sim-hours", "0.05", "--seed", seed])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        o.status.success(),
        "a goal missed: {out}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    out
}

/// The line starting with `key`.
fn line<'a>(out: &'a str, key: &str) -> &'a str {
    out.lines()
        .find(|l| l.starts_with(key))
        .unwrap_or_else(|| panic!("no `{key}` line in {out}"))
}

#[test]
fn three_simulated_minutes_of_random_actions_and_no_panic() {
    let out = soak("3");
    assert_eq!(line(&out, "panics:"), "panics: 0 (goal 0)");
    // 180 s at an action every 0.5 s, each kind drawn at least once
    let actions = line(&out, "actions:");
    assert!(actions.starts_with("actions: 360 ("), "{actions}");
    for kind in [
        "drag", "mu ramp", "patches", "plan", "preset", "push", "reset", "scenario", "set",
    ] {
        assert!(
            actions.contains(&format!("{kind} ")),
            "no `{kind}` in {actions}"
        );
    }
    assert!(line(&out, "resident memory:").contains("goal: within 5 MB"));
    // the same seed, the same actions and faults (the timings aside)
    let again = soak("3");
    for key in ["actions:", "faults shown and recovered:", "panics:"] {
        assert_eq!(line(&out, key), line(&again, key), "{key}");
    }
}
