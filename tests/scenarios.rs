//! The paper's two scenarios, run headless, against the paper's figures (Section IV).

use std::path::Path;
use wlr_studio::headless::{self, Metrics};
use wlr_studio::scenario::Scenario;
use wlr_studio::session::TickRecord;

fn run(file: &str, sets: &[&str]) -> (Metrics, Vec<TickRecord>) {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let scenario = Scenario::load(Path::new(file), &sets).expect("scenario loads");
    let r = headless::simulate(scenario, |_, _| {});
    (r.metrics, r.trace)
}

/// Section IV-A: no fall, and every error inside the paper's own figures.
#[test]
fn paper_velocity_beats_the_papers_errors() {
    let (m, _) = run("assets/scenarios/paper_velocity.toml", &[]);
    assert!(!m.fell, "{:?}", m.fault);
    assert!(
        m.speed_error_max_pct <= 2.656,
        "speed error {} %",
        m.speed_error_max_pct
    );
    assert!(
        m.height_error_min_m >= -4.84e-3 && m.height_error_max_m <= 4.84e-3,
        "height {m:?}"
    );
    assert!(
        m.pitch_error_min_rad >= -0.0184 && m.pitch_error_max_rad <= 0.0184,
        "pitch {m:?}"
    );
    // the paper's knee torque, about 45 N m standing (ours: the 1.14 m stance)
    assert!(
        (m.knee_torque_mean_first_0_2_s_nm.abs() - 45.0).abs() < 4.0,
        "knee {}",
        m.knee_torque_mean_first_0_2_s_nm
    );
    // the error has the paper's signs: behind while accelerating, ahead while braking
    assert!(m.speed_error_at_1_5_s_mps.unwrap() < 0.0 && m.speed_error_at_4_5_s_mps.unwrap() > 0.0);
}

/// Section IV-B: the predictor fires, the reference accelerates at x_bmax'' then decelerates
/// over T_para, no wheel slips, and the robot reaches and holds 3 m/s.
#[test]
fn paper_ice_replans_without_slipping_and_reaches_3_mps() {
    let (m, trace) = run("assets/scenarios/paper_ice.toml", &[]);
    assert!(!m.fell, "{:?}", m.fault);
    let fired = *m.replan_times_s.first().expect("the predictor fired");
    let decel = *m.decel_start_times_s.first().expect("a deceleration phase");
    assert!(decel > fired);
    // phases in order: nominal (0) before the firing, max-acceleration (1), deceleration (2)
    let phase_at = |t: f64| {
        trace
            .iter()
            .find(|r| r.t_s >= t)
            .unwrap()
            .control
            .phase
            .code()
    };
    assert_eq!(phase_at(fired - 0.01), 0);
    assert_eq!(phase_at(0.5 * (fired + decel)), 1);
    assert_eq!(phase_at(decel + 0.5), 2);
    // Eq. 29: the reference's acceleration falls linearly to zero over T_para = 1.8 s
    let a0 = trace
        .iter()
        .find(|r| r.t_s >= decel)
        .unwrap()
        .control
        .reference
        .accel_mps2;
    let a_mid = trace
        .iter()
        .find(|r| r.t_s >= decel + 0.9)
        .unwrap()
        .control
        .reference
        .accel_mps2;
    assert!(
        (a_mid - a0 / 2.0).abs() < 0.01 * a0.abs().max(1e-3) + 1e-3,
        "a0 {a0} mid {a_mid}"
    );
    // The engine's friction never exceeds mu (rapier caps it exactly; 1e-4 for f32 rounding).
    assert!(
        m.friction_ratio_max <= 0.15 + 1e-4,
        "F/N {}",
        m.friction_ratio_max
    );
    assert!(
        m.slip_speed_max_mps <= 0.05,
        "slip {}",
        m.slip_speed_max_mps
    );
    let reached = m.target_reached_s.expect("reaches and holds 3 m/s");
    assert!(reached < 6.0, "reached at {reached}");
    let last = trace.last().unwrap();
    assert!((last.truth.torso_vel_mps.x - 3.0).abs() < 0.06);
}

/// The predictor's value: the same ice run without it spins the wheels out (or falls).
#[test]
fn paper_ice_without_the_predictor_slips() {
    let (m, _) = run("assets/scenarios/paper_ice.toml", &["slip.enabled=false"]);
    assert!(m.replan_times_s.is_empty());
    assert!(
        m.slip_speed_max_mps > 0.2 || m.fell,
        "slip {} fell {}",
        m.slip_speed_max_mps,
        m.fell
    );
}

/// Eq. 11's normal force against the engine's: within 2 % of the robot's weight standing,
/// within 5 % during the 2.5 m/s^2 phases of scenario A.
#[test]
fn contact_force_estimate_agrees_with_the_engine() {
    let (_, trace) = run("assets/scenarios/paper_velocity.toml", &[]);
    let weight = 48.0 * 9.81;
    let worst = |lo: f64, hi: f64| {
        trace
            .iter()
            .filter(|r| r.t_s >= lo && r.t_s <= hi)
            .flat_map(|r| {
                (0..2).map(move |w| {
                    (r.control.contact_est[w].normal_n - r.truth.contacts[w].normal_n).abs()
                })
            })
            .fold(0.0f64, f64::max)
    };
    let (standing, still) = run(
        "assets/scenarios/paper_velocity.toml",
        &[
            "reference.segments=[{to_mps=0.0,over_s=1.0}]",
            "duration_s=1.0",
        ],
    );
    let still_worst = still
        .iter()
        .flat_map(|r| {
            (0..2).map(move |w| {
                (r.control.contact_est[w].normal_n - r.truth.contacts[w].normal_n).abs()
            })
        })
        .fold(0.0f64, f64::max);
    assert!(!standing.fell);
    assert!(still_worst < 0.02 * weight, "standing: {still_worst} N");
    let accel = worst(1.3, 1.7).max(worst(4.3, 4.7));
    assert!(accel < 0.05 * weight, "accelerating: {accel} N");
}

/// Same input, same output: two runs give byte-identical traces.
#[test]
fn same_scenario_gives_byte_identical_trace() {
    let (_, a) = run("assets/scenarios/paper_ice.toml", &["duration_s=2.0"]);
    let (_, b) = run("assets/scenarios/paper_ice.toml", &["duration_s=2.0"]);
    assert!(headless::trace_csv(&a) == headless::trace_csv(&b));
}

/// A minute of standing after the paper's manoeuvre: the two legs' posture difference (a
/// neutral mode of the planar controller) must not drift into a fall. Without the roll term
/// (`--set gains.kp_roll=0 --set gains.kd_roll=0`) the robot fell sideways at 23 s.
#[test]
fn a_minute_of_standing_does_not_drift_into_a_fall() {
    let (m, _) = run("assets/scenarios/paper_velocity.toml", &["duration_s=60"]);
    assert!(!m.fell, "{:?}", m.fault);
    assert!(
        m.height_error_min_m > -0.005,
        "the torso sank by {} m",
        -m.height_error_min_m
    );
}
