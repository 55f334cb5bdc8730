//! Heading control (beyond the planar paper, `control::heading`): the paper's scenarios run
//! for a minute hold their heading and their line, and a commanded turn is followed.

use std::path::Path;
use wlr_studio::headless;
use wlr_studio::metrics::Metrics;
use wlr_studio::scenario::Scenario;
use wlr_studio::session::TickRecord;
use wlr_studio::signals::Sig;

const ICE: &str = "assets/scenarios/paper_ice.toml";
const VELOCITY: &str = "assets/scenarios/paper_velocity.toml";

/// The issue's bars: the heading within 0.5 degrees, the lateral drift under 5 cm.
const HEADING_MAX_RAD: f64 = 0.5 * std::f64::consts::PI / 180.0;
const DRIFT_MAX_M: f64 = 0.05;

fn run(scenario: Scenario) -> (Metrics, Vec<TickRecord>) {
    let r = headless::simulate(scenario, |_, _| {});
    println!(
        "{}: heading error max {:.4} deg, lateral drift max {:.4} m",
        r.metrics.scenario,
        r.metrics.heading_error_max_rad.to_degrees(),
        r.metrics.lateral_drift_max_m
    );
    (r.metrics, r.trace)
}

fn load(file: &str, sets: &[&str]) -> Scenario {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Scenario::load(Path::new(file), &sets).expect("scenario loads")
}

fn holds_its_line(file: &str) {
    let (m, _) = run(load(file, &["duration_s=60"]));
    assert!(!m.fell, "{:?}", m.fault);
    assert!(
        m.heading_error_max_rad <= HEADING_MAX_RAD,
        "heading error {} deg",
        m.heading_error_max_rad.to_degrees()
    );
    assert!(
        m.lateral_drift_max_m < DRIFT_MAX_M,
        "drift {} m",
        m.lateral_drift_max_m
    );
}

/// Section IV-B's manoeuvre, then 3 m/s held on ice for the rest of the minute (about 170 m).
#[test]
fn paper_ice_holds_its_heading_and_line_for_a_minute() {
    holds_its_line(ICE);
}

/// Section IV-A's manoeuvre, then standing for the rest of the minute.
#[test]
fn paper_velocity_holds_its_heading_and_line_for_a_minute() {
    holds_its_line(VELOCITY);
}

/// The paper's planar controller (every heading gain 0, the turn feedforward off): the robot
/// wanders past both bars on ice, so the tests above can fail.
const PLANAR: &[&str] = &[
    "gains.kp_yaw=0",
    "gains.kd_yaw=0",
    "gains.ki_yaw=0",
    "gains.turn_feedforward=false",
];

#[test]
fn without_the_heading_loop_the_robot_wanders() {
    let sets: Vec<&str> = [&["duration_s=60"], PLANAR].concat();
    let (m, _) = run(load(ICE, &sets));
    assert!(!m.fell, "{:?}", m.fault);
    assert!(
        m.heading_error_max_rad > HEADING_MAX_RAD && m.lateral_drift_max_m > DRIFT_MAX_M,
        "{m:?}"
    );
}

/// 1 m/s, then a segment turning at 0.5 rad/s for 2 s, then 3 s straight: the heading turns
/// by 1 rad.
#[test]
fn a_commanded_turn_is_followed() {
    let text = r#"
name = "turn"
duration_s = 7.0
[ground]
mu = 1.0
[reference]
height_m = 1.14
segments = [
  { to_mps = 1.0, over_s = 2.0 },
  { to_mps = 1.0, over_s = 2.0, yaw_rate_radps = 0.5 },
  { to_mps = 1.0, over_s = 3.0 },
]
"#;
    let scenario = Scenario::from_str(text, Path::new("turn.toml"), &[]).unwrap();
    let (m, trace) = run(scenario);
    assert!(!m.fell, "{:?}", m.fault);
    let at = |t: f64| trace.iter().find(|r| r.t_s >= t - 1e-9).unwrap();
    let yaw = |t: f64| Sig::Yaw.read(at(t));
    let yaw_ref = |t: f64| Sig::YawRef.read(at(t));
    // the reference integrates 0.5 rad/s over the segment's 2000 ticks: 1 rad
    assert!(
        (yaw_ref(6.9) - yaw_ref(1.9) - 1.0).abs() < 1e-3,
        "reference turned {}",
        yaw_ref(6.9) - yaw_ref(1.9)
    );
    // the robot follows: 3 s after the turn the heading is within the straight runs' bar
    let turned = yaw(6.9) - yaw(1.9);
    println!("turned {turned} rad");
    assert!(
        (turned - 1.0).abs() < HEADING_MAX_RAD,
        "turned {turned} rad"
    );
    // and lags the reference by little during the turn
    assert!(
        m.heading_error_max_rad < 0.05,
        "{}",
        m.heading_error_max_rad
    );
    // the lateral drift measures against the turning reference path, not the start line: a
    // heading lag under the 0.05 rad above for the turn's 2 s at 1 m/s is under 0.1 m
    assert!(m.lateral_drift_max_m < 0.1, "{}", m.lateral_drift_max_m);
}

/// A segment's yaw rate is checked like every other value.
#[test]
fn a_yaw_rate_out_of_range_is_refused() {
    let e = Scenario::load(
        Path::new(VELOCITY),
        &["reference.segments=[{to_mps=1.0,over_s=1.0,yaw_rate_radps=9.0}]".to_string()],
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("reference.segments[0].yaw_rate_radps") && e.contains("[-5, 5]"),
        "{e}"
    );
}
