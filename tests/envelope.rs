//! The friction envelope: a grid over ground mu, target speed and ramp time, run with the
//! predictor on, each cell checked for no fall, no slip beyond a short recovery, the reference
//! reaching its target, and the demanded F/N back inside the cone after each replanning; and
//! the same grid with the predictor assuming a mu 30 % above the truth, checked for no fall
//! and recovery from slip. `cargo test` runs a coarse grid; `WLR_ENVELOPE=full cargo test
//! --release --test envelope -- --nocapture` runs the README's full grid and prints its
//! tables.

use std::path::Path;
use std::sync::atomic::AtomicBool;
use wlr_studio::headless;
use wlr_studio::scenario::Scenario;

/// The longest a slip may last before the wheel grips again (s): about one period of the
/// lean mode (2-3 Hz), whose swing a slip rides on; traction control damps it within that.
const RECOVERY_S: f64 = 0.3;
/// How soon after a replanning the demanded F/N must be back under mu - eps (s): the blend
/// into x_bmax'' takes 0.3 s, the lean mode settles in about one more period (0.4 s).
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

/// Cells the controller does not hold yet (mu, target, ramp, belief): listed in the README
/// with what happens; the test keeps every other cell passing. None with the defaults (with
/// `slip.traction=false`, the paper's controller, 48 cells of the mismatched grid fall,
/// measured 2026-12-17).
const NOT_YET: &[(f64, f64, f64, f64)] = &[];

fn known(c: &Cell) -> bool {
    NOT_YET
        .iter()
        .any(|&(mu, t, r, b)| (mu, t, r, b) == (c.mu, c.target_mps, c.ramp_s, c.belief))
}

fn check(results: &[(Cell, Outcome)], mismatch: bool) {
    let bad: Vec<String> = results
        .iter()
        .filter(|(c, o)| !o.passes(mismatch) && (full() || !known(c)))
        .map(|(c, o)| format!("{c:?}: {o:?}"))
        .collect();
    assert!(
        bad.is_empty(),
        "{} cells fail:\n{}",
        bad.len(),
        bad.join("\n")
    );
}

fn full() -> bool {
    std::env::var("WLR_ENVELOPE").is_ok_and(|v| v == "full")
}

#[test]
fn the_envelope_holds_with_the_predictor_on() {
    let (mus, targets, ramps): (Vec<f64>, Vec<f64>, Vec<f64>) = if full() {
        (
            vec![0.1, 0.15, 0.2, 0.25, 0.3, 0.4, 0.5, 0.7, 1.0],
            vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0],
            vec![1.0, 2.0, 3.0, 4.0],
        )
    } else {
        (
            vec![0.1, 0.25, 0.5, 1.0],
            vec![1.0, 3.5, 6.0],
            vec![1.0, 4.0],
        )
    };
    let results = grid(&mus, &targets, &ramps, 1.0);
    println!("{}", table(&results, &ramps, false));
    check(&results, false);
}

#[test]
fn a_predictor_that_assumes_too_much_friction_recovers() {
    let (mus, targets, ramps): (Vec<f64>, Vec<f64>, Vec<f64>) = if full() {
        (
            vec![0.1, 0.15, 0.2, 0.25, 0.3, 0.4, 0.5, 0.7, 1.0],
            vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0],
            vec![1.0, 2.0, 3.0, 4.0],
        )
    } else {
        (vec![0.15, 0.5], vec![1.0, 4.0], vec![1.0, 3.0])
    };
    let results = grid(&mus, &targets, &ramps, 1.3);
    println!("{}", table(&results, &ramps, true));
    check(&results, true);
}
