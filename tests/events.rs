//! Scripted disturbances (`[[events]]`): each kind works headless and does what it says at
//! its tick, a scripted push is the same push applied by hand, the disturbance-rejection
//! metrics answer, and every bad field is refused with its name and range.

mod tempdir;

use glam::DVec3;
use std::path::Path;
use std::process::Command;
use std::sync::atomic::AtomicBool;
use wlr_studio::events::{Action, Event};
use wlr_studio::headless;
use wlr_studio::scenario::Scenario;
use wlr_studio::session::Session;
use wlr_studio::workbench::cost::CostExpr;

const BIN: &str = env!("CARGO_BIN_EXE_wlr-studio");
const VELOCITY: &str = "assets/scenarios/paper_velocity.toml";
const DISTURBANCES: &str = "assets/scenarios/disturbances.toml";

fn load(path: &str, sets: &[&str]) -> Scenario {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Scenario::load(Path::new(path), &sets).unwrap()
}

/// A push scripted as an event and the same force applied by hand on the same ticks (as the
/// window's push is) give the same trace, bit for bit.
#[test]
fn a_scripted_push_is_the_push_applied_by_hand() {
    let push = "events=[{at_s=1.0,push={force_n=[60.0,-20.0,0.0],for_s=0.2}}]";
    let scripted = headless::simulate(load(VELOCITY, &["duration_s=2", push]), |_, _| {});
    let mut by_hand = Session::new(load(VELOCITY, &["duration_s=2"]));
    let mut trace = Vec::new();
    for _ in 0..scripted.trace.len() {
        let t = by_hand.sim.time_s();
        let on = (1.0 - 1e-9..1.2 - 1e-9).contains(&t);
        by_hand.external_push_n = if on {
            DVec3::new(60.0, -20.0, 0.0)
        } else {
            DVec3::ZERO
        };
        trace.push(by_hand.step().unwrap());
    }
    assert_eq!(
        headless::trace_csv(&scripted.trace),
        headless::trace_csv(&trace)
    );
    // and the push did something: the speed error moved
    let quiet = headless::simulate(load(VELOCITY, &["duration_s=2"]), |_, _| {});
    assert_ne!(
        headless::trace_csv(&quiet.trace),
        headless::trace_csv(&trace)
    );
}

/// The ground's mu ramps for the engine (its friction ratio capped by it from then on) while
/// the predictor keeps assuming the scenario's; a set changes the controller at its tick.
#[test]
fn a_mu_ramp_reaches_the_engine_and_a_set_the_controller() {
    let s = load(
        VELOCITY,
        &[
            "duration_s=3",
            "events=[{at_s=1.0,ground_mu={to=0.12,over_s=0.0}},\
             {at_s=2.0,set={id=\"gains.lambda\",to=120.0}}]",
        ],
    );
    let lambda_before = s.settings.controller.gains.lambda;
    assert_ne!(lambda_before, 120.0);
    let r = headless::simulate(s, |session, rec| {
        let lambda = session.controller.config().gains.lambda;
        if rec.t_s < 2.0 - 1e-9 {
            assert_eq!(lambda, lambda_before, "t = {}", rec.t_s);
        } else {
            assert_eq!(lambda, 120.0, "t = {}", rec.t_s);
        }
    });
    let ratio_max = |from: f64, to: f64| {
        r.trace
            .iter()
            .filter(|t| t.t_s >= from && t.t_s < to)
            .flat_map(|t| t.truth.contacts.map(|c| c.force().friction_ratio()))
            .flatten()
            .fold(0.0, f64::max)
    };
    // accelerating at 5/3 m/s^2 needs |F|/N of about 0.2 (0.26 measured): above the new mu
    assert!(ratio_max(0.0, 1.0) > 0.15, "{}", ratio_max(0.0, 1.0));
    // Coulomb's cap, to the solver's tolerance
    assert!(
        ratio_max(1.0 + 0.002, 3.0) <= 0.12 + 1e-3,
        "{}",
        ratio_max(1.0, 3.0)
    );
    assert!(
        r.trace.iter().all(|t| t.control.mu_assumed == 1.0),
        "the robot is not told"
    );
}

#[test]
fn the_disturbance_metrics_rate_pushes_and_a_fall_after_one() {
    let m = headless::simulate_metrics(load(DISTURBANCES, &[]), &AtomicBool::new(false));
    assert!(!m.fell, "{:?}", m.fault);
    let pitch = m.push_pitch_dev_max_rad.expect("pushes happened");
    let speed = m.push_speed_dev_max_mps.unwrap();
    let settle = m.push_settle_max_s.expect("every push settled");
    eprintln!(
        "disturbances.toml: pitch {pitch:.4} rad, speed {speed:.3} m/s, settle {settle:.2} s"
    );
    // a 60 N push over 0.2 s is 12 N s on 48 kg: about 0.25 m/s before the loop answers
    assert!((0.05..0.5).contains(&speed), "{speed}");
    assert!(pitch > 0.005 && pitch < 0.3, "{pitch}");
    // settled before the next push (2 s later) or the run's end
    assert!(settle > 0.0 && settle < 2.0, "{settle}");
    assert!(!m.push_fell);
    // none without pushes
    let quiet = headless::simulate_metrics(load(VELOCITY, &[]), &AtomicBool::new(false));
    assert_eq!(
        (
            quiet.push_pitch_dev_max_rad,
            quiet.push_settle_max_s,
            quiet.push_fell
        ),
        (None, None, false)
    );
    // a shove far past the controller: it falls after the push, and that is what the metric says
    let shove = "events=[{at_s=1.0,push={force_n=[0.0,900.0,0.0],for_s=0.3}}]";
    let f = headless::simulate_metrics(load(VELOCITY, &[shove]), &AtomicBool::new(false));
    assert!(f.fell && f.push_fell, "{:?}", f.fault);
    assert_eq!(f.push_settle_max_s, None);
    // the cost expressions name them
    assert!(CostExpr::parse("push_settle_max_s + 10 * push_pitch_dev_max_rad + push_fell").is_ok());
}

#[test]
fn events_keep_the_files_order_and_are_validated_after_every_value() {
    let s = load(
        VELOCITY,
        &["events=[{at_s=2.0,ground_mu={to=0.5}},{at_s=1.0,push={force_n=[1.0,0.0,0.0],for_s=0.1}}]"],
    );
    assert!(
        matches!(s.settings.events[0], Event { at_s, action: Action::GroundMu { .. } } if at_s == 2.0)
    );
    // a sweep's value that moves the run's end before an event is refused
    let e = wlr_studio::workbench::with_values(
        &load(DISTURBANCES, &[]),
        &[(wlr_studio::registry::lookup("duration_s").unwrap(), 8.0)],
    )
    .unwrap_err();
    assert_eq!(e.field, "events[3].at_s", "{e}");
}

/// Every bad field: exit 2, its name and range in the message, nothing written.
#[test]
fn bad_events_are_refused_with_field_and_range() {
    let dir = tempdir::TmpDir::new("events", "bad");
    for (events, said) in [
        (
            "[{at_s=-1.0,push={force_n=[1.0,0.0,0.0],for_s=0.1}}]",
            "events[0].at_s",
        ),
        (
            "[{at_s=7.0,ground_mu={to=0.5}}]",
            "events[0].at_s = 7 is out of range: allowed [0, duration_s = 6.5)",
        ),
        (
            "[{at_s=1.0,set={id=\"gains.lamda\",to=3.0}}]",
            "events[0].set.id",
        ),
        (
            "[{at_s=1.0,set={id=\"gains.lambda\",to=-3.0}}]",
            "events[0].set.to",
        ),
        (
            "[{at_s=1.0,set={id=\"slip.eps\",to=2.0}}]",
            "events[0].set.to",
        ),
        (
            "[{at_s=1.0,set={id=\"sim.dt_s\",to=0.002}}]",
            "applies at reset",
        ),
        (
            "[{at_s=6.0,push={force_n=[1.0,0.0,0.0],for_s=1.0}}]",
            "events[0].push.for_s",
        ),
        (
            "[{at_s=1.0,push={force_n=[1e9,0.0,0.0],for_s=0.1}}]",
            "events[0].push.force_n",
        ),
        (
            "[{at_s=1.0,push={force_n=[nan,0.0,0.0],for_s=0.1}}]",
            "events[0].push.force_n",
        ),
        ("[{at_s=1.0,ground_mu={to=0.0}}]", "events[0].ground_mu.to"),
        (
            "[{at_s=1.0,ground_mu={to=0.5,over_s=-1.0}}]",
            "events[0].ground_mu.over_s",
        ),
        ("[{at_s=1.0}]", "exactly one of push, ground_mu, set"),
        (
            "[{at_s=1.0,kick={force_n=[1.0,0.0,0.0]}}]",
            "unknown field `kick`",
        ),
        (
            "[{at_s=1.0,push={force_n=[1.0,0.0],for_s=0.1}}]",
            "events[0].push.force_n",
        ),
    ] {
        let out = dir.join("out");
        let o = Command::new(BIN)
            .args(["run", VELOCITY, "--set"])
            .arg(format!("events={events}"))
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{events}: {err}");
        assert!(err.contains(said), "{events}: expected `{said}` in: {err}");
        assert!(!out.exists(), "{events}: something was written");
    }
}
