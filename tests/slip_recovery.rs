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
/// slip lasting over 0.3 s, the robot crossing the patch. (Met while still accelerating
/// beyond what the patch allows, the robot does not hold yet: README, "Friction envelope".)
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
    let (mut longest, mut since): (f64, Option<f64>) = (0.0, None);
    for rec in &r.trace {
        match (slip(rec) > 0.05, since) {
            (true, None) => since = Some(rec.t_s),
            (false, Some(t0)) => {
                longest = longest.max(rec.t_s - t0);
                since = None;
            }
            _ => {}
        }
    }
    assert!(since.is_none() && longest <= 0.3, "slip lasted {longest} s");
}
