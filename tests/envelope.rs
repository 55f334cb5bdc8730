//! The friction envelope: a grid over ground mu, target speed and ramp time, run with the
//! predictor on, each cell checked for no fall, no slip beyond a short recovery, the reference
//! reaching its target, and the demanded F/N back inside the cone after each replanning; and
//! the same grid with the predictor assuming a mu 30 % above the truth, checked for no fall
//! and recovery from slip. Both grids run in full in CI (432 runs); `cargo test --release
//! --test envelope -- --nocapture` prints the tables docs/results.md shows.

use std::path::Path;
use std::sync::atomic::AtomicBool;
use wlr_studio::headless;
use wlr_studio::scenario::Scenario;

/// The longest a slip may last before the wheel grips again (s). Derived, not observed: the
/// torso balances as an inverted pendulum of CoM height h = 1.14 m (the envelope's stance),
/// whose unbalanced lean grows e-fold in sqrt(h / g) = sqrt(1.14 / 9.81) = 0.34 s; a slip that
/// outlasts that leaves the balance to luck. The bound sits a margin under it.
const RECOVERY_S: f64 = 0.3;
/// How soon after a replanning the demanded F/N must be back under mu - eps (s): the
/// generator's blend into x_bmax'' (`trajectory::DEFAULT_BLEND_S`, 0.3 s) plus the lean's
/// e-fold time above (0.34 s) for the torso to follow, rounded up to the next 0.1 s.
const BACK_IN_CONE_S: f64 = 0.7;

#[derive(Debug, Clone, Copy)]
struct Cell {
    mu: f64,
    target_mps: f64,
    ramp_s: f64,
    /// The predictor's mu over the ground's.
    belief: f64,
}

#[derive(Debug)]
struct Outcome {
    fell: bool,
    slip_max_mps: f64,
    /// The longest stretch of slip above `headless::SLIP_STRETCH_MPS` (s).
    slip_longest_s: f64,
    reached: bool,
    /// The longest time from a replanning to F/N back under mu - eps (s).
    back_in_cone_s: f64,
}

impl Outcome {
    fn passes(&self, mismatch: bool) -> bool {
        let slip_ok = self.slip_longest_s <= RECOVERY_S;
        if mismatch {
            !self.fell && slip_ok
        } else {
            !self.fell && slip_ok && self.reached && self.back_in_cone_s <= BACK_IN_CONE_S
        }
    }
}

/// The cell as `wlr-studio sweep` makes it: `assets/scenarios/envelope.toml` with the
/// registry's values set.
fn scenario(c: Cell) -> Scenario {
    let eps_frac = 0.2;
    // long enough: the ramp, the target at the cone's acceleration, T_para, 3 s to settle
    let a = (1.0 - eps_frac) * c.mu * 9.81;
    let duration = c.ramp_s + 1.3 * c.target_mps / a + 1.8 + 3.0;
    let mut sets = vec![
        format!("duration_s={duration}"),
        format!("ground.mu={}", c.mu),
        format!("slip.mu={}", c.mu * c.belief),
        format!("reference.target_mps={}", c.target_mps),
        format!("reference.ramp_s={}", c.ramp_s),
    ];
    // WLR_ENVELOPE_SET="slip.traction=false;..." adds overrides, for comparing variants
    if let Ok(v) = std::env::var("WLR_ENVELOPE_SET") {
        sets.extend(v.split(';').filter(|s| !s.is_empty()).map(String::from));
    }
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/envelope.toml");
    Scenario::load(&path, &sets).expect("a valid cell")
}

/// One cell, judged by the run's own metrics (`slip_longest_s`, `back_in_cone_max_s`: the
/// same checks `wlr-studio sweep` writes for every run).
fn run(c: Cell) -> Outcome {
    let m = headless::simulate_metrics(scenario(c), &AtomicBool::new(false));
    Outcome {
        fell: m.fell,
        slip_max_mps: m.slip_speed_max_mps,
        slip_longest_s: m.slip_longest_s,
        reached: m.reference_done_s.is_some(),
        back_in_cone_s: m.back_in_cone_max_s.unwrap_or(f64::INFINITY),
    }
}

fn grid(mus: &[f64], targets: &[f64], ramps: &[f64], belief: f64) -> Vec<(Cell, Outcome)> {
    let mut out = Vec::new();
    for &mu in mus {
        for &target_mps in targets {
            for &ramp_s in ramps {
                let c = Cell {
                    mu,
                    target_mps,
                    ramp_s,
                    belief,
                };
                out.push((c, run(c)));
            }
        }
    }
    out
}

/// A markdown table: one row per (mu, target), one column per ramp; a cell passes or says why.
fn table(results: &[(Cell, Outcome)], ramps: &[f64], mismatch: bool) -> String {
    let mut md = String::from("| mu | target (m/s) |");
    for r in ramps {
        md.push_str(&format!(" ramp {r} s |"));
    }
    md.push('\n');
    md.push_str(&"|---".repeat(ramps.len() + 2));
    md.push_str("|\n");
    for row in results.chunks(ramps.len()) {
        let c = row[0].0;
        md.push_str(&format!("| {} | {} |", c.mu, c.target_mps));
        for (_, o) in row {
            let cell = if o.passes(mismatch) {
                "pass".to_string()
            } else if o.fell {
                "FELL".to_string()
            } else {
                format!(
                    "FAIL: slip {:.2} m/s for {:.2} s{}{}",
                    o.slip_max_mps,
                    o.slip_longest_s,
                    if o.reached {
                        ""
                    } else {
                        ", target not reached"
                    },
                    if o.back_in_cone_s > BACK_IN_CONE_S {
                        format!(", F/N back after {:.2} s", o.back_in_cone_s)
                    } else {
                        String::new()
                    }
                )
            };
            md.push_str(&format!(" {cell} |"));
        }
        md.push('\n');
    }
    md
}

/// Every cell must pass; the worst cell's figures are printed beside the bounds, so the margin
/// is visible in the test's output.
fn check(results: &[(Cell, Outcome)], mismatch: bool) {
    let worst = |f: fn(&Outcome) -> f64| results.iter().map(|(_, o)| f(o)).fold(0.0_f64, f64::max);
    println!(
        "worst cell: slip {:.3} s (bound {RECOVERY_S} s), F/N back in the cone after {:.3} s (bound {BACK_IN_CONE_S} s{})",
        worst(|o| o.slip_longest_s),
        worst(|o| if o.back_in_cone_s.is_finite() { o.back_in_cone_s } else { 0.0 }),
        if mismatch { ", not checked with a mismatched mu" } else { "" },
    );
    let bad: Vec<String> = results
        .iter()
        .filter(|(_, o)| !o.passes(mismatch))
        .map(|(c, o)| format!("{c:?}: {o:?}"))
        .collect();
    assert!(
        bad.is_empty(),
        "{} cells fail:\n{}",
        bad.len(),
        bad.join("\n")
    );
}

/// The grid docs/results.md tabulates: the ice of the paper (0.1-0.15) to dry concrete (1.0),
/// walking pace to the robot's top speed, a brisk to a gentle ramp.
const MUS: [f64; 9] = [0.1, 0.15, 0.2, 0.25, 0.3, 0.4, 0.5, 0.7, 1.0];
const TARGETS_MPS: [f64; 6] = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
const RAMPS_S: [f64; 4] = [1.0, 2.0, 3.0, 4.0];

#[test]
fn the_envelope_holds_with_the_predictor_on() {
    let results = grid(&MUS, &TARGETS_MPS, &RAMPS_S, 1.0);
    println!("{}", table(&results, &RAMPS_S, false));
    check(&results, false);
}

#[test]
fn a_predictor_that_assumes_too_much_friction_recovers() {
    let results = grid(&MUS, &TARGETS_MPS, &RAMPS_S, 1.3);
    println!("{}", table(&results, &RAMPS_S, true));
    check(&results, true);
}
