//! A held-out family (issue 11): 20 runs with the realistic sensors and motors, each with its
//! own noise seed, target speed, ground friction and a push from a random direction at a
//! random time, all on the default gains. None may fall; the worst of each metric is printed
//! (`cargo test --release --test noise_family -- --nocapture`) and quoted in docs/results.md.

use glam::DVec3;
use rand::{Rng, SeedableRng};
use std::path::Path;
use wlr_studio::headless;
use wlr_studio::metrics::Metrics;
use wlr_studio::scenario::Scenario;

/// One member of the family, drawn from `seed`.
#[derive(Debug, Clone, Copy)]
struct Member {
    seed: u32,
    target_mps: f64,
    ramp_s: f64,
    mu: f64,
    push_at_s: f64,
    push_n: DVec3,
}

/// The push lasts this long (s). Its force is 30-60 N, an impulse of 6-12 N s: a shove by
/// hand. Larger pushes are where the controller's limit lies, with or without noise (docs/results.md,
/// "A held-out family, and pushes": from about 90 N over 0.2 s, sideways pushes unload a
/// wheel that then spins up, and on lower friction the lean mode a push starts outgrows the
/// ground's friction; the robot can fall, in the ideal mode too).
const PUSH_S: f64 = 0.2;
const DURATION_S: f64 = 8.0;

fn member(seed: u32) -> Member {
    member_scaled(seed, 1.0)
}

/// The member of `seed` with its push's force scaled by `push_scale` (everything else drawn
/// as in the family).
fn member_scaled(seed: u32, push_scale: f64) -> Member {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1000 + seed as u64);
    let heading = rng.random_range(0.0..std::f64::consts::TAU);
    let force = push_scale * rng.random_range(30.0..60.0);
    Member {
        seed,
        target_mps: rng.random_range(0.5..3.0),
        ramp_s: rng.random_range(2.0..3.5),
        mu: rng.random_range(0.5..1.0),
        push_at_s: rng.random_range(3.5..6.0),
        push_n: DVec3::new(heading.cos() * force, heading.sin() * force, 0.0),
    }
}

fn run(m: &Member) -> Metrics {
    run_with(m, true, &[])
}

/// One member's run: with both realistic profiles or in the ideal mode, and `extra` `--set`s.
fn run_with(m: &Member, realistic: bool, extra: &[&str]) -> Metrics {
    let mut sets = Vec::new();
    if realistic {
        sets.push("sensors.profile=\"realistic\"".to_string());
        sets.push("motors.profile=\"realistic\"".to_string());
    }
    sets.extend(extra.iter().map(|s| s.to_string()));
    sets.extend([
        format!("sensors.seed={}", m.seed),
        format!("ground.mu={}", m.mu),
        format!(
            "reference.segments=[{{to_mps={},over_s={}}}]",
            m.target_mps, m.ramp_s
        ),
        format!("duration_s={DURATION_S}"),
        // the push as a scripted event: on the torso's CoM, world frame
        format!(
            "events=[{{at_s={:?},push={{force_n=[{:?},{:?},0.0],for_s={PUSH_S:?}}}}}]",
            m.push_at_s, m.push_n.x, m.push_n.y
        ),
    ]);

    let scenario = Scenario::load(Path::new("assets/scenarios/paper_velocity.toml"), &sets)
        .expect("scenario loads");
    headless::simulate_metrics(scenario, &std::sync::atomic::AtomicBool::new(false))
}

/// Zero falls in the family; the worst metrics printed. The bounds, each with its own reason:
/// - speed error under 0.25 m/s: the push's own effect, the largest impulse (60 N for 0.2 s,
///   12 N s) over the robot's 48 kg, before the loop can answer; the paper's ramp error (a few
///   cm/s) is small beside it;
/// - heading error under 0.05 rad (3 degrees, what an operator would see as a turn): the push
///   acts at the torso's CoM and has no yaw moment of its own, so the heading moves only by
///   the wheels' unequal grip while it lasts;
/// - slip under the estimator's gate (0.05 m/s, `control::estimator::SLIP_GATE_MPS`), below
///   which the odometry is believed: the family is on ground of mu 0.5-1.
#[test]
fn twenty_seeds_of_noise_and_a_push_each_and_no_fall() {
    let members: Vec<Member> = (1..=20).map(member).collect();
    let results: Vec<Metrics> = members.iter().map(run).collect();
    let mut falls = Vec::new();
    for (m, r) in members.iter().zip(&results) {
        if r.fell {
            falls.push(format!("seed {}: {:?} ({m:?})", m.seed, r.fault));
        }
    }
    let worst = |f: &dyn Fn(&Metrics) -> f64| {
        results
            .iter()
            .zip(&members)
            .map(|(r, m)| (f(r), m.seed))
            .fold((0.0, 0), |a, b| if b.0 > a.0 { b } else { a })
    };
    let speed = worst(&|r| r.speed_error_max_abs_mps);
    let height = worst(&|r| r.height_error_min_m.abs().max(r.height_error_max_m.abs()));
    let pitch = worst(&|r| r.pitch_error_min_rad.abs().max(r.pitch_error_max_rad.abs()));
    let slip = worst(&|r| r.slip_speed_max_mps);
    let heading = worst(&|r| r.heading_error_max_rad);
    let chatter = worst(&|r| r.chatter_torque_tv_nm_per_s);
    eprintln!("worst of 20 (value, seed):");
    eprintln!("  speed error      {:.3} m/s (seed {})", speed.0, speed.1);
    eprintln!(
        "  height error     {:.2} mm (seed {})",
        height.0 * 1e3,
        height.1
    );
    eprintln!("  pitch error      {:.4} rad (seed {})", pitch.0, pitch.1);
    eprintln!("  slip speed       {:.3} m/s (seed {})", slip.0, slip.1);
    eprintln!(
        "  heading error    {:.4} rad (seed {})",
        heading.0, heading.1
    );
    eprintln!(
        "  torque variation {:.0} N m/s (seed {})",
        chatter.0, chatter.1
    );
    assert!(falls.is_empty(), "falls: {falls:#?}");
    assert!(speed.0 < 0.25, "speed error {speed:?}");
    assert!(heading.0 < 0.05, "heading error {heading:?}");
    assert!(
        slip.0 < wlr_studio::control::estimator::SLIP_GATE_MPS,
        "slip {slip:?}"
    );
}

/// Twice the family's pushes (60-120 N for 0.2 s, 12-24 N s) find the controller's limit
/// (docs/results.md, "A held-out family, and pushes"). Printed (`-- --nocapture`): the falls of the 20,
/// in the ideal mode and with both realistic profiles, with the lean damping of the traction
/// control and without it (`slip.traction=false`), and the smallest push that felled one.
/// Asserted: the lean damping keeps more of them standing in both modes, and with it no push
/// under 80 N fells the robot: a third above the family's largest push (60 N), the margin by
/// which a shove by hand may exceed its estimate, must stay survivable.
#[test]
fn twice_the_pushes_find_the_limit_and_the_lean_damping_raises_it() {
    let members: Vec<Member> = (1..=20).map(|seed| member_scaled(seed, 2.0)).collect();
    let falls = |realistic: bool, extra: &[&str]| -> Vec<f64> {
        members
            .iter()
            .filter(|m| run_with(m, realistic, extra).fell)
            .map(|m| m.push_n.length())
            .collect()
    };
    let mut counts = Vec::new();
    for (mode, realistic) in [("ideal", false), ("realistic", true)] {
        let with = falls(realistic, &[]);
        let without = falls(realistic, &["slip.traction=false"]);
        let first = |f: &[f64]| f.iter().copied().fold(f64::INFINITY, f64::min);
        eprintln!(
            "{mode:>9}: {} of 20 fall with the lean damping (the smallest push {:.0} N), {} without it ({:.0} N)",
            with.len(),
            first(&with),
            without.len(),
            first(&without),
        );
        counts.push((mode, with, without));
    }
    for (mode, with, without) in &counts {
        assert!(
            with.len() < without.len(),
            "{mode}: {} falls with the lean damping, {} without",
            with.len(),
            without.len()
        );
        assert!(
            with.iter().all(|&f| f >= 80.0),
            "{mode}: a push under 80 N felled the robot: {with:?}"
        );
    }
}
