//! The adaptive gain of Eq. 19 (`control::torso::adapt_c_hat`) adapting: c-hat started at 0
//! rises to what the run needs, stays within [0, M], and the speed error falls over the run,
//! on flat ground and on ice without slipping; sensor noise alone does not pump it up (the dead
//! zone); with leakage it falls again once the need is gone.

use std::path::Path;
use wlr_studio::headless;
use wlr_studio::metrics::Metrics;
use wlr_studio::scenario::Scenario;
use wlr_studio::session::TickRecord;
use wlr_studio::signals::Sig;

const VELOCITY: &str = "assets/scenarios/paper_velocity.toml";
const ICE: &str = "assets/scenarios/paper_ice.toml";
/// The default bound M of c-hat (N), `gains.c_max`.
const M: f64 = 120.0;
/// Both realistic profiles (`[sensors]`, `[motors]`).
const REALISTIC: [&str; 2] = [
    "sensors.profile=\"realistic\"",
    "motors.profile=\"realistic\"",
];

fn run(file: &str, sets: &[&str]) -> (Metrics, Vec<TickRecord>) {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let scenario = Scenario::load(Path::new(file), &sets).expect("scenario loads");
    let r = headless::simulate(scenario, |_, _| {});
    assert!(!r.metrics.fell, "{file} {sets:?}: {:?}", r.metrics.fault);
    (r.metrics, r.trace)
}

fn c_hat(r: &TickRecord) -> f64 {
    r.control.torso.c_hat
}

/// The rms of the true speed error (the engine's speed less the reference, m/s) over the
/// first and over the second half of the run.
fn rms_error_halves(trace: &[TickRecord]) -> (f64, f64) {
    let e = |r: &TickRecord| Sig::VTrue.read(r) - r.control.reference.speed_mps;
    let rms = |part: &[TickRecord]| {
        (part.iter().map(|r| e(r).powi(2)).sum::<f64>() / part.len() as f64).sqrt()
    };
    let (first, second) = trace.split_at(trace.len() / 2);
    (rms(first), rms(second))
}

/// c-hat from 0 on both paper scenarios with the default gains: it rises (the ramps without
/// acceleration feedforward need all of M: A's speed error is m_b x'' / ((1 + M/Delta) lambda)
/// at c-hat = M) and never leaves [0, M]. B (a ramp, then 3 m/s held) has a smaller error in
/// its second half than in its first. A's two halves are mirror images (0 to 5 m/s, then
/// back), so there the adaptation shows against the same run started at M: the extra error
/// c-hat's rise costs is in the first half only, and the second half's error is the same
/// within 1 %. A stays within the paper's speed and height bounds (those of
/// `tests/scenarios.rs`); B reaches its target no later than from M, and no wheel slips
/// (under the estimator's 0.05 m/s gate; at the prototype's p = 50 a wheel spun at 4.1 m/s).
#[test]
fn c_hat_from_zero_rises_bounded_and_the_error_falls_on_both_paper_scenarios() {
    for file in [VELOCITY, ICE] {
        let (m, trace) = run(file, &["gains.c0=0"]);
        assert_eq!(c_hat(&trace[0]), 0.0, "{file}: starts at 0");
        let peak = trace.iter().map(c_hat).fold(0.0, f64::max);
        let low = trace.iter().map(c_hat).fold(f64::INFINITY, f64::min);
        assert!(low >= 0.0 && peak <= M, "{file}: c-hat in [{low}, {peak}]");
        // rises: half of M within the first second
        let at_1s = c_hat(trace.iter().find(|r| r.t_s >= 1.0).unwrap());
        assert!(at_1s > 0.5 * M, "{file}: c-hat {at_1s} N at 1 s");
        let (first, second) = rms_error_halves(&trace);
        let (at_m, from_m) = run(file, &[]);
        let (first_m, second_m) = rms_error_halves(&from_m);
        assert!(
            m.slip_speed_max_mps < 0.05,
            "{file}: slip {} m/s",
            m.slip_speed_max_mps
        );
        if file == VELOCITY {
            assert!(
                first > first_m,
                "first half {first} against {first_m} m/s from M"
            );
            assert!(
                (second - second_m).abs() <= 0.01 * second_m,
                "second half {second} against {second_m} m/s from M"
            );
            // the paper's bounds (Section IV-A): 2.656 % of 5 m/s, height -2.573 .. +4.84 mm
            assert!(m.speed_error_max_pct <= 2.656, "{}", m.speed_error_max_pct);
            assert!(m.height_error_min_m >= -2.573e-3 && m.height_error_max_m <= 4.84e-3);
        } else {
            assert!(
                second < first,
                "{file}: rms error {first} then {second} m/s"
            );
            let (t0, t) = (at_m.target_reached_s.unwrap(), m.target_reached_s.unwrap());
            assert!(t <= t0 + 1e-9, "target at {t} s against {t0} s from M");
        }
    }
}

/// With the acceleration feedforward (m_b x_ref'' in f_x) the model carries the ramp, and
/// c-hat rises only to what the rest needs: on ice it settles well below M, and the error's
/// second half is under three quarters of its first (measured: 0.0072 then 0.0040 m/s).
#[test]
fn with_the_model_carrying_the_ramp_c_hat_settles_below_its_bound() {
    let (m, trace) = run(ICE, &["gains.c0=0", "gains.accel_feedforward=true"]);
    let end = c_hat(trace.last().unwrap());
    // measured: 88 N
    assert!(end > 0.2 * M && end < 0.9 * M, "c-hat ends at {end} N");
    let (first, second) = rms_error_halves(&trace);
    assert!(second < 0.75 * first, "rms error {first} then {second} m/s");
    assert!(
        m.slip_speed_max_mps < 0.05,
        "slip {} m/s",
        m.slip_speed_max_mps
    );
}

/// Standing still with the realistic sensors, c-hat from 0: the noise on s (rms 0.7-0.8 m/s^2,
/// peaks about 1.5 m/s^2) stays inside the 1.5 m/s^2 dead zone and c-hat stays near 0; with
/// the dead zone off (the paper's law) the same noise pumps it most of the way to M.
#[test]
fn sensor_noise_does_not_pump_c_hat_up() {
    let stand = [
        "gains.c0=0",
        "reference.segments=[{to_mps=0.0,over_s=1.0}]",
        "duration_s=5.0",
        REALISTIC[0],
        REALISTIC[1],
    ];
    let (_, robust) = run(VELOCITY, &stand);
    let peak = robust.iter().map(c_hat).fold(0.0, f64::max);
    // a few outliers above delta may add a little: 5 % of M is far below what a ramp takes
    assert!(peak < 0.05 * M, "with the dead zone c-hat reached {peak} N");
    let mut plain = stand.to_vec();
    plain.push("gains.adapt_dead_zone=0");
    let (_, plain) = run(VELOCITY, &plain);
    let end = c_hat(plain.last().unwrap());
    assert!(
        end > 0.5 * M,
        "without the dead zone c-hat reached only {end} N"
    );
}

/// Leakage: with sigma = 1/s, c-hat rises on the ice run's ramp and decays once the speed is
/// held (measured: 86 N at most, 0.1 N at the end), so it follows the need down as well as up.
#[test]
fn with_leakage_c_hat_falls_when_the_need_is_gone() {
    let (m, trace) = run(
        ICE,
        &[
            "gains.c0=0",
            "gains.accel_feedforward=true",
            "gains.c_leak=1",
        ],
    );
    let peak = trace.iter().map(c_hat).fold(0.0, f64::max);
    let end = c_hat(trace.last().unwrap());
    assert!(peak > 0.2 * M, "c-hat rose to {peak} N only");
    // 2.5 s of holding 3 m/s at sigma = 1/s: e^-2.5 = 8 % of the peak at most
    assert!(end < 0.1 * peak, "c-hat {end} N at the end, peak {peak} N");
    assert!(
        m.slip_speed_max_mps < 0.05,
        "slip {} m/s",
        m.slip_speed_max_mps
    );
}
