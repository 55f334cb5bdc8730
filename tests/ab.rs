//! A/B in the window's runner (hand-stepped, the window's own): settings pinned as A run beside
//! B from the same start, in lockstep, under the same disturbances, on the same ground; and
//! `run --ab PRESET` headless, writing both runs.

mod tempdir;
use glam::DVec3;
use std::path::Path;
use std::process::Command as Process;
use tempdir::TmpDir;
use wlr_studio::ab::Side;
use wlr_studio::headless;
use wlr_studio::live::{Command, RunState, Stepped};
use wlr_studio::metrics::Metric;
use wlr_studio::registry;
use wlr_studio::scenario::Scenario;
use wlr_studio::session::Session;

fn window(sets: &[&str]) -> Stepped {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let scenario =
        Scenario::load(Path::new("assets/scenarios/paper_velocity.toml"), &sets).unwrap();
    Stepped::new(scenario)
}

/// Every traced column of the latest tick of a session's record, as `trace.csv` prints it
/// (Rust's shortest round-trip form: equal text is equal bits).
fn row(rec: &wlr_studio::session::TickRecord) -> String {
    headless::trace_csv(std::slice::from_ref(rec))
}

fn a_of(w: &Stepped) -> &Session {
    &w.pinned().expect("pinned").session
}

/// A and B with the same settings are the same run: bit for bit at every tick through a
/// scripted ramp of the ground's mu and a push from the window (sent to both), so lockstep and
/// the shared disturbances are exact.
#[test]
fn a_and_b_with_the_same_settings_stay_bit_identical_through_a_push_and_a_mu_ramp() {
    let mut w = window(&["events=[{at_s=1.0,ground_mu={to=0.3,over_s=0.5}}]"]);
    w.keep_trace();
    w.advance(400);
    w.send(Command::PinA);
    assert_eq!(w.snapshot().t_s, 0.0, "pinning starts both again");
    let mut pushed_at = None;
    for tick in 0..3000 {
        if tick == 1800 {
            w.send(Command::Push {
                force_n: DVec3::new(120.0, 0.0, 0.0),
                duration_s: 0.2,
            });
        }
        w.advance(1);
        let b = *w.trace().last().expect("B ticked");
        let a = w.pinned().unwrap().last.expect("A ticked");
        assert_eq!(row(&a), row(&b), "tick {tick}: A and B differ");
        let (pa, pb) = (a_of(&w).sim.push_n(), w.session().sim.push_n());
        assert_eq!(pa, pb, "tick {tick}: the push differs");
        if pb.x > 0.0 && pushed_at.is_none() {
            pushed_at = Some(tick);
        }
        assert_eq!(
            a_of(&w).sim.ground().mu.to_bits(),
            w.session().sim.ground().mu.to_bits()
        );
    }
    assert_eq!(pushed_at, Some(1800), "the push starts at the next tick");
    assert!(
        (w.session().sim.ground().mu - 0.3).abs() < 1e-12,
        "the ramp played on both"
    );
    let view = w.snapshot().ab.expect("A shown");
    assert!(view.differences.is_empty(), "{:?}", view.differences);
    assert!(
        view.score.iter().all(|r| r.better.is_none()),
        "no row better on either side"
    );
}

/// Pinned, then Delta changed: only B follows, the robots' states differ after 3 s, the score
/// has both robots' values and lists the setting that differs; a push reaches both on the same
/// tick; reset restarts both identically; unpin leaves one robot.
#[test]
fn pin_change_delta_push_reset_and_unpin() {
    let mut w = window(&[]);
    w.send(Command::PinA);
    let delta = registry::id("gains.boundary_layer");
    let pinned_delta = w.settings().get(delta);
    w.send(Command::Set(delta, 2.0));
    assert_eq!(w.session().controller.config().gains.boundary_layer, 2.0);
    assert_eq!(
        a_of(&w).controller.config().gains.boundary_layer,
        pinned_delta,
        "A keeps the pinned value"
    );
    w.advance(3000);
    let view = w.snapshot().ab.expect("A shown");
    let tb = w.snapshot().truth;
    assert!(view.fault.is_none());
    assert_ne!(
        view.truth.torso_com_m, tb.torso_com_m,
        "the two robots' states differ"
    );
    assert_eq!(view.differences.len(), 1, "{:?}", view.differences);
    assert_eq!(view.differences[0].id, delta);
    assert_eq!(
        (view.differences[0].a, view.differences[0].b),
        (pinned_delta, 2.0)
    );
    let chatter = view
        .score
        .iter()
        .find(|r| r.metric == Metric::ChatterTv)
        .expect("chattering scored");
    let (ca, cb) = (chatter.a.number().unwrap(), chatter.b.number().unwrap());
    assert!(ca > 0.0 && cb > 0.0 && ca != cb, "A {ca}, B {cb}");
    assert_eq!(
        chatter.better,
        Some(if ca < cb { Side::A } else { Side::B })
    );

    // a push from the window: both robots feel it from the same tick, for the same ticks
    w.send(Command::Push {
        force_n: DVec3::new(100.0, 0.0, 0.0),
        duration_s: 0.1,
    });
    let mut on = (Vec::new(), Vec::new());
    for tick in 0..300 {
        w.advance(1);
        if a_of(&w).sim.push_n().x > 0.0 {
            on.0.push(tick);
        }
        if w.session().sim.push_n().x > 0.0 {
            on.1.push(tick);
        }
    }
    assert_eq!(on.0.len(), 100, "0.1 s at 1 kHz");
    assert_eq!(on.0, on.1, "the same ticks");
    w.advance(2000);
    let dev = w.snapshot().ab.unwrap().score;
    let dev = dev
        .iter()
        .find(|r| r.metric == Metric::PushPitchDev)
        .unwrap();
    assert!(
        dev.a.number().is_some() && dev.b.number().is_some(),
        "the window's push is scored for both: {dev:?}"
    );

    // reset: both from the same start, A still pinned, their first ticks equal but for Delta
    w.send(Command::Reset);
    assert_eq!(w.snapshot().t_s, 0.0);
    assert_eq!(a_of(&w).sim.time_s(), 0.0);
    assert_eq!(
        w.snapshot().ab.unwrap().truth,
        w.snapshot().truth,
        "the same start"
    );
    w.advance(1);
    assert_eq!(
        a_of(&w).controller.config().gains.boundary_layer,
        pinned_delta
    );

    w.send(Command::Unpin);
    assert!(w.snapshot().ab.is_none(), "one robot");
    w.advance(100);
    assert_eq!(w.snapshot().state, RunState::Running);
}

/// A that falls stops where it fell, with the reason shown; B runs on.
#[test]
fn a_that_falls_stops_and_b_runs_on() {
    let mut w = window(&[]);
    // A pinned with no pitch control: it falls; B gets the paper's gains back
    let (kp, kd) = (
        registry::id("gains.kp_pitch"),
        registry::id("gains.kd_pitch"),
    );
    let paper = (w.settings().get(kp), w.settings().get(kd));
    w.send(Command::Set(kp, 0.0));
    w.send(Command::Set(kd, 0.0));
    w.send(Command::PinA);
    w.send(Command::Set(kp, paper.0));
    w.send(Command::Set(kd, paper.1));
    w.advance(6000);
    let snap = w.snapshot();
    let view = snap.ab.expect("A shown");
    assert_eq!(snap.state, RunState::Running, "B runs on");
    let why = view.fault.expect("A fell");
    assert!(why.contains("fell") || why.contains("diverged"), "{why}");
    let fell = view
        .score
        .iter()
        .find(|r| r.metric == Metric::Fell)
        .unwrap();
    assert_eq!(fell.better, Some(Side::B));
}

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_wlr-studio")
}

/// `run --ab PRESET`: A = the scenario with the preset, B = the scenario; both runs' files in
/// `a/` and `b/`, each the run `run` gives alone, and the score on the terminal.
#[test]
fn run_ab_writes_both_runs_and_the_score() {
    let dir = TmpDir::new("ab", "run");
    let out = dir.join("out");
    let preset = dir.join("soft.toml");
    std::fs::write(&preset, "[gains]\nboundary_layer = 2.0\n").unwrap();
    let o = Process::new(bin())
        .args([
            "run",
            "assets/scenarios/paper_velocity.toml",
            "--set",
            "duration_s=2.0",
        ])
        .arg("--ab")
        .arg(&preset)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    for side in ["a", "b"] {
        for f in ["trace.csv", "metrics.json"] {
            assert!(out.join(side).join(f).is_file(), "{side}/{f}");
        }
    }
    assert!(stdout.contains("gains.boundary_layer"), "{stdout}");
    assert!(stdout.contains("chatter_torque_tv_nm_per_s"), "{stdout}");
    // B is the scenario as `run` gives it alone, A the scenario with the preset
    let alone = dir.join("alone");
    let o = Process::new(bin())
        .args([
            "run",
            "assets/scenarios/paper_velocity.toml",
            "--set",
            "duration_s=2.0",
        ])
        .arg("--out")
        .arg(&alone)
        .output()
        .unwrap();
    assert!(o.status.success());
    let read = |p: &Path| std::fs::read(p).unwrap();
    assert_eq!(
        read(&out.join("b/trace.csv")),
        read(&alone.join("trace.csv"))
    );
    assert_ne!(
        read(&out.join("a/trace.csv")),
        read(&alone.join("trace.csv"))
    );
}

/// A preset that does not exist: exit 2 naming it, nothing written.
#[test]
fn run_ab_with_a_missing_preset_is_refused() {
    let dir = TmpDir::new("ab", "missing");
    let out = dir.join("out");
    let o = Process::new(bin())
        .args([
            "run",
            "assets/scenarios/paper_velocity.toml",
            "--ab",
            "nope.toml",
        ])
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("nope.toml"), "{stderr}");
    assert!(!out.exists(), "nothing written");
}
