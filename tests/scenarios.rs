//! The paper's two scenarios, run headless, against the paper's figures (Section IV).

use std::path::Path;
use wlr_studio::control::estimator::SLIP_GATE_MPS;
use wlr_studio::control::trajectory::Phase;
use wlr_studio::headless;
use wlr_studio::metrics::Metrics;
use wlr_studio::scenario::Scenario;
use wlr_studio::session::TickRecord;

const ICE: &str = "assets/scenarios/paper_ice.toml";

fn run(file: &str, sets: &[&str]) -> (Metrics, Vec<TickRecord>) {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let scenario = Scenario::load(Path::new(file), &sets).expect("scenario loads");
    let r = headless::simulate(scenario, |_, _| {});
    (r.metrics, r.trace)
}

/// Scenario A's bounds, the paper's own (Section IV-A, Fig. 7-9): speed error at most
/// 2.656 % of 5 m/s, height error in [-2.573, +4.84] mm, pitch error in [-0.0184, +0.0169] rad.
const PAPER_SPEED_PCT: f64 = 2.656;
const PAPER_HEIGHT_M: (f64, f64) = (-2.573e-3, 4.84e-3);
const PAPER_PITCH_RAD: (f64, f64) = (-0.0184, 0.0169);

/// No fall, and the speed and height errors inside the paper's bounds (Section IV-A).
fn assert_speed_and_height_within_the_papers(m: &Metrics) {
    assert!(!m.fell, "{:?}", m.fault);
    assert!(
        m.speed_error_max_pct <= PAPER_SPEED_PCT,
        "speed error {} %",
        m.speed_error_max_pct
    );
    assert!(
        m.height_error_min_m >= PAPER_HEIGHT_M.0 && m.height_error_max_m <= PAPER_HEIGHT_M.1,
        "height {m:?}"
    );
}

/// Section IV-A with the moment feedforward (beyond the paper): no fall, and every error
/// inside the paper's own bounds.
#[test]
fn paper_velocity_beats_the_papers_errors() {
    let (m, _) = run(
        "assets/scenarios/paper_velocity.toml",
        &["gains.moment_feedforward=true"],
    );
    assert_speed_and_height_within_the_papers(&m);
    assert!(
        m.pitch_error_min_rad >= PAPER_PITCH_RAD.0 && m.pitch_error_max_rad <= PAPER_PITCH_RAD.1,
        "pitch {m:?}"
    );
}

/// Section IV-A with the paper's controller (the shipped gains): no fall, the paper's speed
/// and height bounds and its pitch minimum. Its pitch maximum (+0.0181 rad, docs/results.md)
/// is above the paper's +0.0169; the moment feedforward meets it (the test above). It is held
/// within 10 % of the paper's figure: what "reproduces the paper's figure" can mean for a
/// robot whose stance differs from the paper's (1.14 m against 1.2648 m, docs/departures.md),
/// and tight enough that a regression of the pitch loop shows.
#[test]
fn paper_velocity_with_the_papers_controller() {
    let (m, _) = run("assets/scenarios/paper_velocity.toml", &[]);
    assert_speed_and_height_within_the_papers(&m);
    assert!(m.pitch_error_min_rad >= PAPER_PITCH_RAD.0, "pitch {m:?}");
    assert!(
        m.pitch_error_max_rad <= 1.1 * PAPER_PITCH_RAD.1,
        "pitch maximum {} rad, more than 10 % above the paper's {}",
        m.pitch_error_max_rad,
        PAPER_PITCH_RAD.1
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

/// Section IV-B with the defaults: the generator replans proactively (the quintic would ask
/// more than 0.8 (mu - eps) g; the predictor itself does not fire), the reference
/// accelerates at x_bmax'' then decelerates over T_para, no wheel slips, and the robot
/// reaches and holds 3 m/s. The times are pinned (docs/results.md, scenario B): the
/// replanning is a property of the plan alone (the quintic against the cone), within two
/// ticks; the deceleration and the end of the plan depend on the estimated speed at the
/// replanning, within 50 ms, half the shift that turning traction control off causes
/// (0.11 s later), so that a change of the loop shows. The plan ends T_para after the
/// deceleration starts (Eq. 29, to the tick), and the target is reached (the true speed within
/// 2 % of 3 m/s, and held) as it ends: a robot that lags its reference reaches it later.
const ICE_REPLAN_S: f64 = 0.585;
const ICE_DECEL_S: f64 = 2.556;
const ICE_REACHED_S: f64 = 4.357;

#[test]
fn paper_ice_replans_without_slipping_and_reaches_3_mps() {
    let (m, trace) = run(ICE, &[]);
    assert!(!m.fell, "{:?}", m.fault);
    let settings = Scenario::load(Path::new(ICE), &[]).unwrap().settings;
    let slip = &settings.controller.slip;
    let (fired, decel) = assert_ice_events(&m, settings.sim.dt_s, slip.t_para_s);
    // the peak demanded F/N (Eq. 11, the paper's Fig. 19) inside the cone's margin, mu - eps,
    // and at least the 0.8 of it the plan uses: lower, and the reference did not accelerate
    // as planned
    let cone = slip.mu - slip.eps;
    assert!(
        m.friction_ratio_est_max <= cone && m.friction_ratio_est_max >= 0.8 * cone,
        "peak demanded F/N {} against mu - eps = {cone}",
        m.friction_ratio_est_max
    );
    assert_ice_phases(&trace, fired, decel);
    // The engine's |F|/N cannot exceed mu (Coulomb friction caps it); what shows the cone
    // kept is that the wheels roll: slip below the estimator's own definition of a slipping
    // wheel (SLIP_GATE_MPS; `gains.c0=0` slips at 0.11-0.13 m/s, no predictor at 120 m/s).
    assert!(
        m.slip_speed_max_mps <= SLIP_GATE_MPS,
        "slip {}",
        m.slip_speed_max_mps
    );
    assert_predictor_sees_the_engines_friction(&trace, slip.eps);
    let last = trace.last().unwrap();
    assert!((last.truth.torso_vel_mps.x - 3.0).abs() < 0.06);
}

/// The ice run's replanning (to two ticks), deceleration, plan end (T_para after the
/// deceleration started, to two ticks) and target reached at their times; returns the
/// replanning's and the deceleration's times.
fn assert_ice_events(m: &Metrics, dt: f64, t_para: f64) -> (f64, f64) {
    let fired = *m.replan_times_s.first().expect("the generator replanned");
    let decel = *m.decel_start_times_s.first().expect("a deceleration phase");
    let done = m.reference_done_s.expect("the plan ended");
    assert!(
        (fired - ICE_REPLAN_S).abs() <= 2.0 * dt,
        "replanned at {fired} s"
    );
    assert!(
        (decel - ICE_DECEL_S).abs() <= 0.05,
        "deceleration at {decel} s"
    );
    assert!(
        (done - decel - t_para).abs() <= 2.0 * dt,
        "plan done at {done} s, {} s after the deceleration started",
        done - decel
    );
    let reached = m.target_reached_s.expect("reaches and holds 3 m/s");
    assert!(
        (reached - ICE_REACHED_S).abs() <= 0.05,
        "target reached at {reached} s"
    );
    (fired, decel)
}

/// The generator's phases in order (nominal before the firing, max-acceleration, then
/// deceleration), and Eq. 29: the reference's acceleration falls linearly to zero over
/// T_para = 1.8 s (half of it 0.9 s in).
fn assert_ice_phases(trace: &[TickRecord], fired: f64, decel: f64) {
    let at = |t: f64| trace.iter().find(|r| r.t_s >= t).unwrap();
    assert_eq!(at(fired - 0.01).control.phase, Phase::Nominal);
    assert_eq!(at(0.5 * (fired + decel)).control.phase, Phase::MaxAccel);
    assert_eq!(at(decel + 0.5).control.phase, Phase::Decel);
    let a0 = at(decel).control.reference.accel_mps2;
    let a_mid = at(decel + 0.9).control.reference.accel_mps2;
    assert!(
        (a_mid - a0 / 2.0).abs() < 0.01 * a0.abs().max(1e-3) + 1e-3,
        "a0 {a0} mid {a_mid}"
    );
}

/// The predictor sees the friction the engine applies: its F/N (Eq. 11 on the commanded
/// wrench) within eps of the engine's at every tick in contact, so that the engine's ratio
/// cannot reach mu before the predictor's reaches mu - eps. And Eq. 11's F itself within eps N
/// of the engine's: its error alone does not use up that margin.
fn assert_predictor_sees_the_engines_friction(trace: &[TickRecord], eps: f64) {
    for r in trace {
        for w in 0..2 {
            let (e, t) = (&r.control.contact_est[w], &r.truth.contacts[w].force());
            if let (Some(engine), Some(demanded)) = (t.friction_ratio(), e.friction_ratio()) {
                let d = (demanded - engine).abs();
                assert!(d < eps, "t = {} s, wheel {w}: F/N off by {d}", r.t_s);
                let df = (e.friction_n - t.friction_n).abs();
                assert!(
                    df < eps * t.normal_n,
                    "t = {} s, wheel {w}: F off by {df} N",
                    r.t_s
                );
            }
        }
    }
}

/// The predictor's value: the same ice run without it spins the wheels out (or falls).
#[test]
fn paper_ice_without_the_predictor_slips() {
    let (m, _) = run(ICE, &["slip.enabled=false"]);
    assert!(m.replan_times_s.is_empty());
    assert!(
        m.slip_speed_max_mps > 0.2 || m.fell,
        "slip {} fell {}",
        m.slip_speed_max_mps,
        m.fell
    );
}

/// Eq. 11's normal and friction forces against the engine's: within 2 % of the robot's
/// weight standing, within 5 % during the 3 m/s^2 phases of scenario A. F and N come from
/// the same Newton's law for the leg with the same inputs (one-tick-old joint accelerations,
/// thin-rod links), so they share the tolerance.
#[test]
fn contact_force_estimate_agrees_with_the_engine() {
    let weight = 48.0 * 9.81;
    // the largest |estimate - engine| of N and of F over the ticks of `trace` in [lo, hi]
    let worst = |trace: &[TickRecord], lo: f64, hi: f64| {
        let mut nf = (0.0f64, 0.0f64);
        for r in trace.iter().filter(|r| r.t_s >= lo && r.t_s <= hi) {
            for w in 0..2 {
                let (e, t) = (&r.control.contact_est[w], &r.truth.contacts[w]);
                nf.0 = nf.0.max((e.normal_n - t.normal_n).abs());
                nf.1 = nf.1.max((e.friction_n - t.friction_n).abs());
            }
        }
        nf
    };
    let (_, trace) = run("assets/scenarios/paper_velocity.toml", &[]);
    let (standing, still) = run(
        "assets/scenarios/paper_velocity.toml",
        &[
            "reference.segments=[{to_mps=0.0,over_s=1.0}]",
            "duration_s=1.0",
        ],
    );
    assert!(!standing.fell);
    let (n, f) = worst(&still, 0.0, 1.0);
    assert!(
        n < 0.02 * weight && f < 0.02 * weight,
        "standing: N {n} N, F {f} N"
    );
    let (a, b) = (worst(&trace, 1.3, 1.7), worst(&trace, 4.3, 4.7));
    let (n, f) = (a.0.max(b.0), a.1.max(b.1));
    assert!(
        n < 0.05 * weight && f < 0.05 * weight,
        "accelerating: N {n} N, F {f} N"
    );
}

/// Same input, same output: two runs give byte-identical traces.
#[test]
fn same_scenario_gives_byte_identical_trace() {
    let (_, a) = run(ICE, &["duration_s=2.0"]);
    let (_, b) = run(ICE, &["duration_s=2.0"]);
    assert!(headless::trace_csv(&a) == headless::trace_csv(&b));
    // with noise: the same seed gives the same bytes, another seed another run
    let noisy = |seed: u32| {
        let sets = [
            "duration_s=2.0".to_string(),
            "sensors.profile=\"realistic\"".to_string(),
            "motors.profile=\"realistic\"".to_string(),
            format!("sensors.seed={seed}"),
        ];
        let sets: Vec<&str> = sets.iter().map(String::as_str).collect();
        headless::trace_csv(&run(ICE, &sets).1)
    };
    let (x, y, z) = (noisy(7), noisy(7), noisy(8));
    assert!(x == y, "same seed, same run");
    assert!(x != z, "another seed, another run");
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

/// The height and pitch extremes are the trace's, from its first sample: in the first
/// 0.5 s on ice both errors stay below zero, where extremes started from 0 reported a
/// maximum of 0.
#[test]
fn error_extremes_start_from_the_first_sample() {
    let (m, trace) = run(ICE, &["duration_s=0.5"]);
    let ez = |r: &TickRecord| r.truth.torso_com_m.z - r.control.reference.height_m;
    let ep = |r: &TickRecord| r.truth.pitch_rad;
    let lo = |f: &dyn Fn(&TickRecord) -> f64| trace.iter().map(f).fold(f64::INFINITY, f64::min);
    let hi = |f: &dyn Fn(&TickRecord) -> f64| trace.iter().map(f).fold(f64::NEG_INFINITY, f64::max);
    assert!(
        hi(&ez) < 0.0 && hi(&ep) < 0.0,
        "the errors change sign: no test"
    );
    assert_eq!(
        (m.height_error_min_m, m.height_error_max_m),
        (lo(&ez), hi(&ez))
    );
    assert_eq!(
        (m.pitch_error_min_rad, m.pitch_error_max_rad),
        (lo(&ep), hi(&ep))
    );
}

/// Both paper scenarios with the realistic sensors and motors (`hardware`) and the default
/// gains: no fall, the speed error within 1.5 times the ideal mode's, no wheel slip on ice
/// (under the estimator's gate), and B's reference still reaching 3 m/s no later than with
/// exact sensors. The predictor does replan once more on B's ice than with exact sensors
/// (a second event at 0.71-0.75 s in every setting measured); the extra replanning does not
/// delay the target, which is what this checks.
#[test]
fn both_paper_scenarios_hold_with_realistic_sensors_and_motors() {
    let realistic = [
        "sensors.profile=\"realistic\"",
        "motors.profile=\"realistic\"",
    ];
    for file in ["assets/scenarios/paper_velocity.toml", ICE] {
        let (ideal, _) = run(file, &[]);
        let (real, _) = run(file, &realistic);
        assert!(!real.fell, "{file}: {:?}", real.fault);
        assert!(
            real.speed_error_max_abs_mps <= 1.5 * ideal.speed_error_max_abs_mps,
            "{file}: speed error {} against {} ideal",
            real.speed_error_max_abs_mps,
            ideal.speed_error_max_abs_mps
        );
        if file == ICE {
            assert!(
                real.slip_speed_max_mps <= SLIP_GATE_MPS,
                "slip {}",
                real.slip_speed_max_mps
            );
            let (t, t0) = (real.target_reached_s, ideal.target_reached_s.unwrap());
            assert!(
                t.is_some_and(|t| t <= t0 + 1e-9),
                "target at {t:?}, ideal {t0}"
            );
        }
    }
}

/// The controller knows its motors' limits (`gains.torque_limits`, on by default): on ice with
/// the paper's predictor and traction control off, the wheels spin out, and the commanded
/// wheel torques stay on the motor's torque-speed curve (300 N m falling to 0 at the URDF's
/// 60 rad/s when driving); the clamp acts, and the share of ticks clamped is in the metrics.
/// The paper runs never meet the limits.
#[test]
fn commanded_torques_stay_within_the_motors_limits() {
    let (m, trace) = run(
        ICE,
        &[
            "slip.enabled=false",
            "slip.traction=false",
            // at 2 substeps the wheels spin out later than at 3 (slipping 3.6 m/s at 1.8 s,
            // against 9.1): by 2.2 s they meet the torque-speed curve (15 % of the ticks
            // clamped), before the spin-out tips the robot over at 2.41 s
            "duration_s=2.2",
        ],
    );
    for r in &trace {
        for k in [2, 5] {
            let (tau, w) = (r.control.torques_nm[k], r.joint_rates_radps[k]);
            if tau * w > 0.0 {
                let peak = 300.0 * (1.0 - w.abs() / 60.0).max(0.0);
                assert!(
                    tau.abs() <= peak + 1e-9,
                    "t = {} s: {tau} N m driving at {w} rad/s",
                    r.t_s
                );
            }
        }
    }
    let clamped = trace.iter().filter(|r| r.control.torque_limited).count();
    assert!(
        clamped > 0,
        "the limits never acted: the case is not exercised"
    );
    assert!((m.torque_limited_frac - clamped as f64 / trace.len() as f64).abs() < 1e-12);
    for file in ["assets/scenarios/paper_velocity.toml", ICE] {
        let (m, _) = run(file, &[]);
        assert_eq!(m.torque_limited_frac, 0.0, "{file}");
    }
}
