//! Slip that the predictor cannot foresee, recovered: the ground's mu dragged down live while
//! the robot drives (the window's slider, through the live simulation's runner), and a patch
//! of ice more slippery than the predictor assumes, met at speed.

use std::path::Path;
use wlr_studio::control::trajectory::Segment;
use wlr_studio::headless;
use wlr_studio::live::{Command, RunState, Stepped};
use wlr_studio::registry::ids::GROUND_MU;
use wlr_studio::scenario::Scenario;
use wlr_studio::session::TickRecord;

/// The largest slip speed of a loaded wheel in `trace` (m/s).
fn slip(r: &TickRecord) -> f64 {
    (0..2)
        .filter(|&w| r.truth.contacts[w].force().bears_load())
        .map(|w| r.truth.slip_speed_mps[w].abs())
        .fold(0.0, f64::max)
}

/// The window's mu slider dragged from 1.0 to 0.15 over half a second (a value a frame,
/// 25 frames) while the robot drives at 4 m/s: no fall, and the wheels grip again within a
/// second of the drag (slip under the estimator's 0.05 m/s gate from then on).
#[test]
fn dragging_mu_down_at_4_mps_is_survived_and_the_slip_recovered() {
    let scenario = Scenario::load(Path::new("assets/scenarios/paper_velocity.toml"), &[]).unwrap();
    let mut sim = Stepped::new(scenario);
    sim.send(Command::Plan(vec![Segment {
        to_mps: 4.0,
        over_s: 3.0,
        yaw_rate_radps: 0.0,
    }]));
    sim.advance(5000); // at 4 m/s
    let v = sim.session().sim.truth().torso_vel_mps.x;
    assert!((v - 4.0).abs() < 0.1, "cruising at {v} m/s");
    for k in 1..=25 {
        let mu = 0.15 + 0.85 * (25 - k) as f64 / 25.0;
        sim.send(Command::Set(GROUND_MU, mu));
        sim.advance(20);
    }
    assert_eq!(sim.session().sim.ground().mu, 0.15);
    assert_eq!(
        sim.session().controller.config().slip.mu,
        0.15,
        "the predictor follows the ground"
    );
    // a second to recover, then 4 s that must stay gripping
    sim.advance(1000);
    let mut worst: f64 = 0.0;
    for _ in 0..4000 {
        sim.advance(1);
        let t = sim.session().sim.truth();
        worst = worst.max(
            (0..2)
                .filter(|&w| t.contacts[w].force().bears_load())
                .map(|w| t.slip_speed_mps[w].abs())
                .fold(0.0, f64::max),
        );
    }
    assert_eq!(sim.snapshot().state, RunState::Running, "no fall");
    assert!(worst < 0.05, "slip after recovery {worst} m/s");
    let v = sim.session().sim.truth().torso_vel_mps.x;
    assert!((v - 4.0).abs() < 0.2, "still at {v} m/s");
}

/// A patch of mu = 0.1 from 6 to 12 m on high-friction ground, met at the end of a ramp to
/// 3 m/s with the predictor assuming the ground's 1.0 (it cannot see the patch): no fall, no
/// slip lasting over 0.3 s, the robot crossing the patch.
#[test]
fn an_ice_patch_the_predictor_does_not_know_is_crossed_at_speed() {
    let scenario = Scenario::load(
        Path::new("assets/scenarios/paper_velocity.toml"),
        &[
            "ground.patch=[{from_m=6.0,to_m=12.0,mu=0.1}]".into(),
            "reference.segments=[{to_mps=3.0,over_s=4.0}]".into(),
            "duration_s=8".into(),
        ],
    )
    .unwrap();
    let r = headless::simulate(scenario, |_, _| {});
    assert!(!r.metrics.fell, "{:?}", r.metrics.fault);
    let last = r.trace.last().unwrap();
    assert!(
        last.truth.torso_com_m.x > 13.0,
        "crossed: x = {}",
        last.truth.torso_com_m.x
    );
    let longest = longest_slip_s(&r.trace);
    assert!(longest <= 0.3, "slip lasted {longest} s");
}

/// The longest stretch of slip above the estimator's 0.05 m/s gate (s); a slip still going at
/// the end counts as endless.
fn longest_slip_s(trace: &[TickRecord]) -> f64 {
    let (mut longest, mut since): (f64, Option<f64>) = (0.0, None);
    for rec in trace {
        match (slip(rec) > 0.05, since) {
            (true, None) => since = Some(rec.t_s),
            (false, Some(t0)) => {
                longest = longest.max(rec.t_s - t0);
                since = None;
            }
            _ => {}
        }
    }
    if since.is_some() {
        return f64::INFINITY;
    }
    longest
}

/// A patch of mu = 0.15 from 1 to 8 m met while still accelerating (3 m/s over 3 s: at 1 m
/// the robot accelerates at 1.45 m/s^2, a demanded F/N of 0.156 on 0.15), the predictor
/// assuming the ground's 1.0: the wheels slip as the patch begins (docs/results.md, "Ice
/// patches the predictor does not know") and grip again within 0.3 s; no fall, the target
/// reached and held on the patch. The peak slip is held under the robot's own speed as the
/// patch begins (asserted above 1 m/s) and 1 m/s: a wheel whose rim runs at more than twice
/// the ground speed is spinning out, not slipping. With the paper's controller
/// (`slip.traction=false`) the robot falls on it (asserted). Met at an acceleration well
/// beyond the patch's friction (mu = 0.12 or 0.1 at 1.5 m/s^2) the robot falls with and
/// without traction control (docs/results.md, "Friction envelope").
const PEAK_SLIP_CEILING_MPS: f64 = 1.0;

fn accelerating_onto_ice(extra: &[&str]) -> headless::RunResult {
    let mut sets: Vec<String> = vec![
        "ground.patch=[{from_m=1.0,to_m=8.0,mu=0.15}]".into(),
        "reference.segments=[{to_mps=3.0,over_s=3.0}]".into(),
        "duration_s=6".into(),
    ];
    sets.extend(extra.iter().map(|s| s.to_string()));
    let scenario =
        Scenario::load(Path::new("assets/scenarios/paper_velocity.toml"), &sets).unwrap();
    headless::simulate(scenario, |_, _| {})
}

#[test]
fn the_papers_controller_falls_on_an_ice_patch_met_while_accelerating() {
    let r = accelerating_onto_ice(&["slip.traction=false"]);
    assert!(
        r.metrics.fell,
        "the paper's controller stood: {:?}",
        r.metrics
    );
}

#[test]
fn an_ice_patch_met_while_accelerating_is_recovered() {
    let r = accelerating_onto_ice(&[]);
    assert!(!r.metrics.fell, "{:?}", r.metrics.fault);
    // the patch is met while accelerating, and the wheels do slip on it
    let at_patch = r
        .trace
        .iter()
        .find(|rec| rec.truth.torso_com_m.x >= 1.0)
        .unwrap();
    assert!(
        at_patch.control.reference.accel_mps2 > 1.2,
        "accelerating at {} m/s^2",
        at_patch.control.reference.accel_mps2
    );
    let worst = r.trace.iter().map(slip).fold(0.0, f64::max);
    assert!(worst > 0.1, "the case is exercised: slip {worst} m/s");
    let v_at_patch = at_patch.truth.torso_vel_mps.x;
    assert!(
        v_at_patch > PEAK_SLIP_CEILING_MPS,
        "at the patch at {v_at_patch} m/s"
    );
    assert!(
        worst <= PEAK_SLIP_CEILING_MPS,
        "peak slip {worst} m/s above {PEAK_SLIP_CEILING_MPS}"
    );
    let longest = longest_slip_s(&r.trace);
    assert!(longest <= 0.3, "slip lasted {longest} s");
    // 3 m/s reached on the patch (the ramp ends at 3 s and 4.5 m), held there and after it
    // (0.1 m/s: the speed loop's error at cruise is a few cm/s)
    for rec in r.trace.iter().filter(|rec| rec.t_s >= 3.5) {
        let v = rec.truth.torso_vel_mps.x;
        assert!((v - 3.0).abs() < 0.1, "t = {} s: {v} m/s", rec.t_s);
    }
    let x_at = |t_s: f64| {
        r.trace
            .iter()
            .find(|rec| rec.t_s >= t_s)
            .unwrap()
            .truth
            .torso_com_m
            .x
    };
    assert!(
        x_at(3.5) < 8.0 && x_at(5.9) > 8.0,
        "on the patch at 3.5 s, past it at 5.9 s"
    );
}
