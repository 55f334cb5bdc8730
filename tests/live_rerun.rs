//! The window's Rerun stream, read back with Rerun's own tooling: the live simulation (its
//! hand-stepped twin, the same runner as the window's thread) records every control tick, or
//! every N-th, with `step` counting control ticks and every replanning, deceleration and
//! settings change kept as an event.

mod rerun_tools;
use rerun_tools::{venv, verify};
use std::path::Path;
use std::process::Command as Process;
use wlr_studio::live::{Command, Stepped};
use wlr_studio::registry;
use wlr_studio::scenario::Scenario;
use wlr_studio::telemetry::{Sink, Telemetry};

/// Streams `seconds` of `paper_ice` from the live runner, every `every`-th tick, with a gain
/// change at 1 s; returns the checker's JSON summary.
fn stream(seconds: f64, every: u64) -> serde_json::Value {
    let dir = std::env::temp_dir().join(format!("wlr-live-rerun-{}-{every}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let rrd = dir.join("live.rrd");
    let scenario =
        Scenario::load(Path::new("assets/scenarios/paper_ice.toml"), &[]).expect("scenario");
    let mut sim = Stepped::new(scenario.clone());
    let (t, warning) = Telemetry::open(
        &Sink::Save(rrd.clone()),
        &scenario.name,
        &scenario.description,
        &scenario.settings,
        every,
    )
    .unwrap();
    assert!(warning.is_none());
    sim.send(Command::Stream(Some(Box::new(t))));
    let ticks = (seconds * 1000.0).round() as usize;
    sim.advance(1000);
    sim.send(Command::Set(registry::id("gains.lambda"), 60.0));
    sim.advance(ticks - 1000);
    sim.finish();
    verify(&rrd);
    let rows = ticks.div_ceil(every as usize);
    let o = Process::new(venv().join("bin/python"))
        .arg("tests/live_rerun_check.py")
        .arg(&rrd)
        .arg(rows.to_string())
        .arg(every.to_string())
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "live_rerun_check.py: {}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&o.stdout).unwrap()
}

fn texts<'a>(v: &'a serde_json::Value, path: &str) -> Vec<&'a str> {
    v[path]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|t| t.as_str())
        .collect()
}

#[test]
fn ten_seconds_live_give_one_row_per_control_tick_and_every_event() {
    let v = stream(10.0, 1);
    assert_eq!(v["rows"], 10_000);
    let events = texts(&v, "/events");
    assert!(
        events.iter().any(|t| t.starts_with("replanned")),
        "{events:?}"
    );
    assert!(
        events.iter().any(|t| t.contains("deceleration")),
        "{events:?}"
    );
    let changes = texts(&v, "/config/changes");
    assert!(
        changes
            .iter()
            .any(|t| t.contains("gains.lambda = 60 1/s (was 75 1/s)")),
        "{changes:?}"
    );
}

#[test]
fn every_nth_tick_when_asked_and_the_events_still_kept() {
    let v = stream(3.0, 10);
    assert_eq!(v["rows"], 300);
    assert!(
        !texts(&v, "/events").is_empty(),
        "the replanning at 0.68 s is kept"
    );
}
