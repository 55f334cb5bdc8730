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
    // The paper's controller entirely: no torque limits either. With them the spinning wheel
    // is held below the motor's 60 rad/s when driving, and this uncontrolled run falls at
    // 1.9 s instead.
    let t = run(
        "assets/scenarios/paper_ice.toml",
        &[
            "slip.enabled=false",
            "slip.traction=false",
            "gains.torque_limits=false",
            "duration_s=4.5",
        ],
    );
    spinning_wheels_are_rejected(&t, SPEED_TOL_MPS, 1000);
}

/// The slip gate on a run whose wheels spin out:
/// - odometry wrong by over 1 m/s on more than `min_wrong` ticks (the case is exercised);
/// - every reading further from the truth than `SLIP_GATE_FAST_MPS` plus the speed estimate's
///   tolerance `tol` rejected on its own tick;
/// - no reading further than the gate plus `tol` let in for more than [`ONSET_TICKS`] ticks in
///   a row: the gate's 10 Hz filter (time constant 16 ms) meets a spin-up whose innovation
///   grows by about 0.1 m/s per 5 ms and crosses the gate within a few ms (measured: 7 ticks
///   with exact sensors, 4 with the realistic profiles);
///   a good wheel's noise (the realistic profile's) crosses it for a tick or three;
/// - the speed estimate within `tol` plus what those onsets let in: at most `ONSET_TICKS`
///   readings with the blend's weight dt / `ODOMETRY_BLEND_S` = 0.01 and about 0.1 m/s
///   more than `tol` each, 0.015 m/s (measured: 0.015 m/s in all with exact sensors, within
///   `tol` alone).
fn spinning_wheels_are_rejected(t: &[TickRecord], tol: f64, min_wrong: usize) {
    use wlr_studio::control::estimator::SLIP_GATE_FAST_MPS;
    const ONSET_TICKS: usize = 15;
    let odometry_err = |r: &TickRecord, i: usize| {
        (r.control.estimate.legs[i].odometry_speed_mps - Sig::VTrue.read(r)).abs()
    };
    let wrong = t
        .iter()
        .filter(|r| (0..2).any(|i| odometry_err(r, i) > 1.0))
        .count();
    assert!(wrong > min_wrong, "odometry wrong on only {wrong} ticks");
    let mut let_in = [0usize; 2];
    let mut longest = 0;
    for r in t {
        for (i, leg) in r.control.estimate.legs.iter().enumerate() {
            let off_mps = odometry_err(r, i);
            if off_mps > SLIP_GATE_FAST_MPS + tol {
                assert!(
                    leg.odometry_slipping,
                    "t = {} s: leg {i}'s odometry, {off_mps} m/s off, not rejected",
                    r.t_s
                );
            }
            if off_mps > SLIP_GATE_MPS + tol && !leg.odometry_slipping {
                let_in[i] += 1;
                longest = longest.max(let_in[i]);
                assert!(
                    let_in[i] <= ONSET_TICKS,
                    "t = {} s: leg {i}'s odometry, {off_mps} m/s off, let in {} ticks running",
                    r.t_s,
                    let_in[i]
                );
            } else {
                let_in[i] = 0;
            }
        }
    }
    let e = max_abs(t, speed_err);
    println!("spin-out: odometry let in for at most {longest} ticks running; speed estimate off by {e:.4} m/s");
    assert!(e <= tol + 0.015, "speed estimate off by {e} m/s");
}

// ---------------------------------------------------------------------------------------
// Under noise: the realistic sensor and motor profiles (`hardware`, `[sensors]`, `[motors]`)

use wlr_studio::hardware::ATTITUDE_GAIN_PER_S;
use wlr_studio::world::SensorParams;

const REALISTIC: [&str; 2] = [
    "sensors.profile=\"realistic\"",
    "motors.profile=\"realistic\"",
];

fn run_realistic(file: &str, more: &[&str]) -> Vec<TickRecord> {
    let mut sets = REALISTIC.to_vec();
    sets.extend_from_slice(more);
    run(file, &sets)
}

/// The pitch estimate is the IMU's own attitude filter (`hardware`): the gyro integrated,
/// pulled towards the accelerometer's tilt at k = `ATTITUDE_GAIN_PER_S`. Its error has two
/// parts, each bounded from the datasheet values:
/// - the gyro's white noise N integrates into an angle random walk that the filter's
///   correction holds at a steady sigma = N / sqrt(2 k) (a first-order loop driven by white
///   noise); three sigma of it;
/// - while the robot accelerates the accelerometer's "down" tilts by a/g; the filter corrects
///   only while the specific force is within its gate of g, and at most towards that tilt, so
///   the pull it adds is at most k times the integral of a/g, which is k v / g at speed v
///   (the bias walk adds 1e-5 rad over a run: left out).
#[test]
fn pitch_estimate_under_noise_within_the_imu_filters_bound() {
    let n_gyro = SensorParams::REALISTIC.gyro_noise;
    let k = ATTITUDE_GAIN_PER_S;
    let random_walk = 3.0 * n_gyro / (2.0 * k).sqrt();
    for file in PAPER {
        let t = run_realistic(file, &[]);
        let v_max = max_abs(&t, |r| Sig::VTrue.read(r));
        let bound = random_walk + k * v_max / 9.81;
        let e = max_abs(&t, |r| {
            r.control.estimate.torso.pitch_rad - r.truth.pitch_rad
        });
        assert!(
            e <= bound,
            "{file}: pitch estimate off by {e} rad, bound {bound}"
        );
        // and the noise is really there: the estimate is not the engine's pitch
        assert!(e > 1e-5, "{file}: pitch error {e} rad: no noise?");
    }
}

/// Height from the leg kinematics under noise: the ideal tolerance (the wheel's sinking) plus
/// what the pitch error does through the leg (the leg's angle from vertical takes the pitch,
/// so the hip height moves by about L sin(theta) times it: under 0.5 m x the pitch bound's
/// random-walk part, 3.7 mrad, 1.8 mm) plus half an encoder count at each of two joints
/// through the same lever (4e-5 m each).
#[test]
fn height_estimate_under_noise_within_its_bound() {
    let n_gyro = SensorParams::REALISTIC.gyro_noise;
    let pitch_noise = 3.0 * n_gyro / (2.0 * ATTITUDE_GAIN_PER_S).sqrt();
    let count = std::f64::consts::TAU / SensorParams::REALISTIC.encoder_cpr as f64;
    let bound = HEIGHT_TOL_M + 0.5 * pitch_noise + 2.0 * 0.5 * 0.5 * count;
    for file in PAPER {
        let t = run_realistic(file, &[]);
        let e = max_abs(&t, |r| {
            r.control.estimate.torso.height_m - r.truth.torso_com_m.z
        });
        assert!(
            e <= bound,
            "{file}: height estimate off by {e} m, bound {bound}"
        );
    }
}

/// Speed from the complementary filter under noise: the ideal tolerance, plus the lag of the
/// measurement path times the largest acceleration (the delay, and a sample period of the
/// IMU and of the encoders: 6.5 ms), plus three sigma of the odometry's quantisation noise:
/// one count per encoder sample is a rate step of q f_enc (0.19 rad/s), whose differenced
/// uniform error has sigma q f_enc / sqrt(6); the hip's rate reaches the odometry through the
/// leg (about 1 m), and the filter's blend over `ODOMETRY_BLEND_S` averages
/// 2 T f_enc samples.
/// The speed estimate's bound under the realistic profiles for a run whose largest
/// acceleration is `a_max` (m/s^2): see the test below.
fn realistic_speed_bound_mps(a_max: f64) -> f64 {
    use wlr_studio::control::estimator::ODOMETRY_BLEND_S;
    let p = SensorParams::REALISTIC;
    let dt_s = 0.001;
    let lag_s = p.delay_ticks as f64 * dt_s + 1.0 / p.imu_rate_hz + 1.0 / p.encoder_rate_hz;
    let q_rate = std::f64::consts::TAU / p.encoder_cpr as f64 * p.encoder_rate_hz;
    let odometry_sigma = q_rate / 6f64.sqrt() / (2.0 * ODOMETRY_BLEND_S * p.encoder_rate_hz).sqrt();
    SPEED_TOL_MPS + lag_s * a_max + 3.0 * odometry_sigma
}

#[test]
fn speed_estimate_under_noise_within_its_bound() {
    for file in PAPER {
        let t = run_realistic(file, &[]);
        let bound = realistic_speed_bound_mps(max_abs(&t, |r| Sig::ATrue.read(r)));
        let e = max_abs(&t, speed_err);
        assert!(
            e <= bound,
            "{file}: speed estimate off by {e} m/s, bound {bound}"
        );
    }
}

/// The slip gate under noise: on both paper scenarios (no wheel slips: the engine's slip
/// speed stays under 0.01 m/s) it rejects no good wheel's odometry; on ice with the wheels
/// spinning out it still rejects every reading further from the truth than the gate plus the
/// noisy speed estimate's bound (`realistic_speed_bound_mps`).
#[test]
fn slip_gate_under_noise_keeps_good_wheels_and_rejects_spinning_ones() {
    for file in PAPER {
        let t = run_realistic(file, &[]);
        let gated = t
            .iter()
            .filter(|r| r.control.estimate.legs.iter().any(|l| l.odometry_slipping))
            .count();
        assert_eq!(gated, 0, "{file}: good odometry rejected on {gated} ticks");
    }
    // 1.8 s: with the realistic profiles the uncontrolled spin-out (from about 1.1 s) topples
    // the robot at 1.85 s
    let t = run_realistic(
        "assets/scenarios/paper_ice.toml",
        &[
            "slip.enabled=false",
            "slip.traction=false",
            "duration_s=1.8",
        ],
    );
    let bound = realistic_speed_bound_mps(max_abs(&t, |r| Sig::ATrue.read(r)));
    spinning_wheels_are_rejected(&t, bound, 300);
}
