//! The state estimator (`control::estimator`: pitch from the IMU, height from the leg
//! kinematics, speed from the complementary filter with its slip gate) against the engine's
//! truth, on both paper scenarios and on ice with the wheels spinning out. Each record pairs
//! the estimate with the engine's state of the same instant (`session::Session::step`).

use std::path::Path;
use wlr_studio::control::estimator::SLIP_GATE_MPS;
use wlr_studio::headless;
use wlr_studio::scenario::Scenario;
use wlr_studio::session::TickRecord;
use wlr_studio::signals::Sig;

fn run(file: &str, sets: &[&str]) -> Vec<TickRecord> {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let scenario = Scenario::load(Path::new(file), &sets).expect("scenario loads");
    let r = headless::simulate(scenario, |_, _| {});
    assert!(!r.metrics.fell, "{file} {sets:?}: {:?}", r.metrics.fault);
    r.trace
}

const PAPER: [&str; 2] = [
    "assets/scenarios/paper_velocity.toml",
    "assets/scenarios/paper_ice.toml",
];

/// Speed estimate's tolerance (m/s). Odometry assumes the wheel rolls on its radius r, but
/// the engine lets a loaded wheel sink about 0.5 mm into the ground (the height estimate's
/// offset, below), so it rolls on about r - 0.5 mm and odometry reads about 0.3 % fast: up
/// to 17 mm/s at scenario A's 5 m/s. 0.02 m/s covers that; it is a sixth of scenario A's
/// speed error (0.13 m/s), so the controller's error is not the estimator's.
const SPEED_TOL_MPS: f64 = 0.02;

/// Height estimate's tolerance (m): the leg kinematics put the wheel's centre r above flat
/// ground; the engine's contact lets the loaded wheel sink about 0.5 mm. Twice that.
const HEIGHT_TOL_M: f64 = 1e-3;

fn max_abs(trace: &[TickRecord], f: impl Fn(&TickRecord) -> f64) -> f64 {
    trace.iter().map(|r| f(r).abs()).fold(0.0, f64::max)
}
/// The estimate is the forward speed, along the heading: the engine's likewise (`Sig::VTrue`).
fn speed_err(r: &TickRecord) -> f64 {
    r.control.estimate.torso.speed_mps - Sig::VTrue.read(r)
}

/// The IMU reports the engine's attitude without noise, so the pitch estimate is the
/// engine's pitch exactly, provided the record pairs them at one instant: paired with the
/// state after the step (as before), they differ by pitch rate x dt.
#[test]
fn pitch_estimate_is_the_engines_pitch_at_the_same_instant() {
    for file in PAPER {
        let t = run(file, &[]);
        let e = max_abs(&t, |r| {
            r.control.estimate.torso.pitch_rad - r.truth.pitch_rad
        });
        // the pitch moves by more than rounding each step, so a step's offset would show
        let step = t
            .windows(2)
            .map(|w| (w[1].truth.pitch_rad - w[0].truth.pitch_rad).abs())
            .fold(0.0, f64::max);
        assert!(e <= 1e-12, "{file}: pitch estimate off by {e} rad");
        assert!(
            step > 1e-6,
            "{file}: largest pitch change per step {step} rad"
        );
    }
}

/// Height from the leg kinematics against the engine's torso CoM height.
#[test]
fn height_estimate_follows_the_engine() {
    for file in PAPER {
        let t = run(file, &[]);
        let e = max_abs(&t, |r| {
            r.control.estimate.torso.height_m - r.truth.torso_com_m.z
        });
        assert!(e <= HEIGHT_TOL_M, "{file}: height estimate off by {e} m");
    }
}

/// The complementary filter's speed against the engine's torso speed, wheels rolling.
#[test]
fn speed_estimate_follows_the_engine() {
    for file in PAPER {
        let t = run(file, &[]);
        let e = max_abs(&t, speed_err);
        assert!(e <= SPEED_TOL_MPS, "{file}: speed estimate off by {e} m/s");
        // the wheels roll: the gate never rejects a leg's odometry
        let gated = t
            .iter()
            .filter(|r| r.control.estimate.legs.iter().any(|l| l.odometry_slipping))
            .count();
        assert_eq!(gated, 0, "{file}: odometry rejected on {gated} ticks");
    }
}

/// On ice without the predictor and traction control (the paper's controller, replanning
/// off) the wheels spin out (slip speeds of 100 m/s): their odometry is wrong by as much, and
/// the slip gate must keep it out of the speed estimate. (With traction control on, the
/// default, the wheels do not spin out here.)
#[test]
fn speed_estimate_ignores_spinning_wheels() {
    // 4.5 s: the uncontrolled spin-out (both wheels slipping from 1.06 s, the robot spinning
    // about its yaw) topples the robot at 5.05 s with the heading loop, whose moment is off
    // while the wheels slip; the planar controller survived it to 7 s by chance (a changed
    // gain, ki_yaw = 0, survives too). The estimator is tested while the wheels spin.
    let t = run(
        "assets/scenarios/paper_ice.toml",
        &[
            "slip.enabled=false",
            "slip.traction=false",
            "duration_s=4.5",
        ],
    );
    let odometry_err = |r: &TickRecord, i: usize| {
        (r.control.estimate.legs[i].odometry_speed_mps - Sig::VTrue.read(r)).abs()
    };
    // odometry wrong by over 1 m/s on more than a second of ticks: the case is exercised
    let wrong = t
        .iter()
        .filter(|r| (0..2).any(|i| odometry_err(r, i) > 1.0))
        .count();
    assert!(wrong > 1000, "odometry wrong on only {wrong} ticks");
    let e = max_abs(&t, speed_err);
    assert!(e <= SPEED_TOL_MPS, "speed estimate off by {e} m/s");
    // The gate compares odometry with the prediction (last estimate plus the IMU's a dt,
    // which is the engine's speed change), so the prediction is within SPEED_TOL_MPS of the
    // truth, and odometry further than the gate plus that from the truth must be rejected.
    for r in &t {
        for (i, leg) in r.control.estimate.legs.iter().enumerate() {
            let off_mps = odometry_err(r, i);
            if off_mps > SLIP_GATE_MPS + SPEED_TOL_MPS {
                assert!(
                    leg.odometry_slipping,
                    "t = {} s: leg {i}'s odometry, {off_mps} m/s off, not rejected",
                    r.t_s
                );
            }
        }
    }
}
