//! `wlr-studio soak`, short: a few simulated minutes of the window's loop under random actions
//! (every kind drawn), no panic, memory flat, every run between two resets saved as a scenario
//! and replayed to the window's trace bit for bit, and the same seed the same run. The hour is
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
        "pin A", "unpin",
    ] {
        assert!(
            actions.contains(&format!("{kind} ")),
            "no `{kind}` in {actions}"
        );
    }
    assert!(line(&out, "resident memory:").contains("goal: within 5 MB"));
    // every run between two resets (a fault's or the user's), saved and replayed: as many
    // matched as were saved, and many were (the falls alone reset it dozens of times)
    let replays = line(&out, "runs saved as scenarios and replayed:");
    let numbers: Vec<u64> = replays
        .split(|c: char| !c.is_ascii_digit())
        .filter_map(|n| n.parse().ok())
        .collect();
    assert!(
        numbers.len() >= 2 && numbers[0] == numbers[1] && numbers[0] >= 20,
        "{replays}"
    );
    // the same seed, the same actions and faults (the timings aside)
    let again = soak("3");
    for key in [
        "actions:",
        "faults shown and recovered:",
        "panics:",
        "runs saved as scenarios and replayed:",
    ] {
        assert_eq!(line(&out, key), line(&again, key), "{key}");
    }
}
