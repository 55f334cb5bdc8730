//! A window session saved as a scenario replays tick for tick: the live runner (the window's
//! own, hand-stepped) under a user's commands at chosen ticks (sliders, a preset's values, a
//! push, a drag, friction patches, a new plan, steering), saved with `SaveRecording`, then
//! `run` on the saved file (`headless::simulate`): the two traces are compared column by column,
//! bit for bit.

mod tempdir;
use glam::DVec3;
use std::path::{Path, PathBuf};
use tempdir::TmpDir;
use wlr_studio::control::trajectory::Segment;
use wlr_studio::headless;
use wlr_studio::live::{Command, Stepped};
use wlr_studio::registry;
use wlr_studio::scenario::Scenario;
use wlr_studio::world::FrictionPatch;

fn temp(name: &str) -> TmpDir {
    TmpDir::new("recording", name)
}

fn window(sets: &[&str]) -> Stepped {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let scenario =
        Scenario::load(Path::new("assets/scenarios/paper_velocity.toml"), &sets).unwrap();
    let mut w = Stepped::new(scenario);
    w.keep_trace();
    w
}

fn set(id: &str, v: f64) -> Command {
    Command::Set(registry::id(id), v)
}

/// A user's session: every kind of command the window sends that reaches the physics, at
/// ticks that are not round numbers.
fn play_a_session(w: &mut Stepped) {
    w.advance(437);
    w.send(set("gains.lambda", 60.0));
    w.advance(301);
    w.send(Command::Push {
        force_n: DVec3::new(50.0, -10.0, 0.0),
        duration_s: 0.2,
    });
    w.advance(413);
    w.send(Command::Patches(vec![FrictionPatch {
        from_m: 0.4,
        to_m: 2.5,
        mu: 0.7,
    }]));
    w.advance(250);
    // a drag: the pointer's travel changes over a few frames, then lets go
    for k in 1..=4 {
        w.send(Command::Drag(DVec3::new(0.01 * k as f64, 0.0, 0.0)));
        w.advance(17);
    }
    w.send(Command::Drag(DVec3::ZERO));
    w.advance(123);
    w.send(Command::Steer(0.15));
    w.advance(333);
    w.send(Command::Steer(0.0));
    w.send(Command::Plan(vec![Segment {
        to_mps: 1.0,
        over_s: 3.0,
        yaw_rate_radps: 0.0,
    }]));
    w.send(set("gains.boundary_layer", 0.08));
    w.send(set("slip.eps", 0.05));
    w.advance(911);
    // a push still going on when the session is saved
    w.send(Command::Push {
        force_n: DVec3::new(-40.0, 0.0, 0.0),
        duration_s: 0.5,
    });
    w.advance(101);
}

/// Saves the window's recording and runs the saved file; returns the file's text.
fn save_and_compare(w: &mut Stepped, dir: &Path) -> String {
    let path = dir.join("session.toml");
    w.send(Command::SaveRecording(path.clone()));
    let message = w.snapshot().message.unwrap_or_default();
    assert!(message.starts_with("saved"), "{message}");
    let replay = headless::simulate(Scenario::load(&path, &[]).unwrap(), |_, _| {});
    let live = headless::trace_csv(w.trace());
    let run = headless::trace_csv(&replay.trace);
    assert_same_columns(&live, &run);
    std::fs::read_to_string(&path).unwrap()
}

/// The two traces row by row and column by column; a difference names its column and time.
fn assert_same_columns(live: &str, run: &str) {
    let (live, run): (Vec<&str>, Vec<&str>) = (live.lines().collect(), run.lines().collect());
    assert_eq!(live[0], run[0], "the columns");
    assert_eq!(
        live.len(),
        run.len(),
        "the ticks: window {} against run",
        live.len()
    );
    let columns: Vec<&str> = live[0].split(',').collect();
    for (k, (a, b)) in live.iter().zip(&run).enumerate().skip(1) {
        for (c, (x, y)) in a.split(',').zip(b.split(',')).enumerate() {
            assert_eq!(x, y, "row {k} (tick {}), column {}", k - 1, columns[c]);
        }
    }
}

#[test]
fn a_window_session_saved_as_a_scenario_replays_bit_for_bit() {
    let dir = temp("session");
    let mut w = window(&["duration_s=20"]);
    play_a_session(&mut w);
    // ticks 437 + 301 + 413 + 250 + 4 * 17 + 123 + 333 + 911 + 101
    assert_eq!(w.trace().len(), 2937, "{:?}", w.state());
    let text = save_and_compare(&mut w, &dir);
    // the file says what happened: 14 actions (a set, a push, the patches, 4 drags and the
    // release, a steer and its release, the plan, 2 sets, the last push), the last push cut
    // at the end (0.101 s of its 0.5), the duration the session's (its ticks summed: 2.937
    // within rounding)
    assert!(text.contains("14 actions"), "{text}");
    let table: toml::Table = text.parse().unwrap();
    let duration = table["duration_s"].as_float().unwrap();
    assert!((duration - 2.937).abs() < 1e-9, "{duration}");
    let events = table["events"].as_array().unwrap();
    let last = events[13]["push"]["for_s"].as_float().unwrap();
    assert!((last - 0.101).abs() < 1e-9, "{last}");
    // and the session did something: the same ticks without the user's commands differ
    let quiet = headless::simulate(
        Scenario::load(
            Path::new("assets/scenarios/paper_velocity.toml"),
            &["duration_s=2.937".into()],
        )
        .unwrap(),
        |_, _| {},
    );
    assert_ne!(
        headless::trace_csv(&quiet.trace),
        headless::trace_csv(w.trace())
    );
}

/// After a reset a new recording starts, from the settings then (a gain changed before the
/// reset is in the file's values, not an event), with the drag still held as its first event.
#[test]
fn a_reset_starts_the_recording_again_from_the_settings_then() {
    let dir = temp("reset");
    let mut w = window(&["duration_s=20"]);
    w.advance(700);
    w.send(set("gains.lambda", 40.0));
    w.send(set("gains.kp_pitch", 420.0));
    w.send(Command::Drag(DVec3::new(0.02, 0.0, 0.0)));
    w.advance(200);
    w.send(Command::Reset);
    assert!(
        w.trace().is_empty(),
        "the trace restarts with the recording"
    );
    w.advance(150);
    w.send(Command::Drag(DVec3::ZERO));
    w.advance(640);
    w.send(set("gains.lambda", 90.0));
    w.advance(300);
    let text = save_and_compare(&mut w, &dir);
    let table: toml::Table = text.parse().unwrap();
    assert_eq!(table["gains"]["kp_pitch"].as_float(), Some(420.0), "{text}");
    assert_eq!(table["gains"]["lambda"].as_float(), Some(40.0), "{text}");
    let events = table["events"].as_array().unwrap();
    assert_eq!(events.len(), 3, "the held drag, its release, a set: {text}");
    assert_eq!(events[0]["at_s"].as_float(), Some(0.0));
    assert!(events[0].get("drag").is_some(), "{text}");
}

/// A recording cannot be written where the path is not writable: the message says so and
/// nothing is left.
#[test]
fn an_unwritable_recording_path_is_a_message_not_a_crash() {
    let mut w = window(&[]);
    w.advance(50);
    w.send(Command::SaveRecording(PathBuf::from(
        "/proc/no-such/session.toml",
    )));
    let message = w.snapshot().message.unwrap_or_default();
    assert!(message.contains("/proc/no-such"), "{message}");
    assert!(!Path::new("/proc/no-such/session.toml").exists());
}
