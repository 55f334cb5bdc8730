//! Headless runs: a scenario as fast as it goes, to its end or to a fault, with its metrics
//! and (optionally) its trace and frames; the files they are written to
//! ([`trace_csv`], `metrics.json` through `crate::output`) and the summary on the terminal.

mod screenshots;
mod summary;

pub use screenshots::{frame_name, simulate_with_screenshots, Frame, ScreenshotPlan};
pub use summary::summary;

use crate::metrics::{Metrics, MetricsBuilder};
use crate::scenario::Scenario;
use crate::session::{Session, TickRecord};
use crate::signals::SIGNALS;
use std::sync::atomic::{AtomicBool, Ordering};

/// A run's results in memory.
pub struct RunResult {
    pub metrics: Metrics,
    pub trace: Vec<TickRecord>,
}

/// Runs `scenario` to its end or to a fault, calling `each` after every tick (for
/// screenshots). A fall ends the run and is reported in the metrics.
pub fn simulate(scenario: Scenario, each: impl FnMut(&Session, &TickRecord)) -> RunResult {
    simulate_until(scenario, &AtomicBool::new(false), each)
}

/// [`simulate`], stopping early (and saying so in the metrics) once `stop` is set: Ctrl-C.
pub fn simulate_until(
    scenario: Scenario,
    stop: &AtomicBool,
    mut each: impl FnMut(&Session, &TickRecord),
) -> RunResult {
    let mut trace = Vec::with_capacity(scenario.steps() as usize);
    let metrics = run_loop(scenario, stop, |session, rec| {
        each(session, rec);
        trace.push(*rec);
    });
    RunResult { metrics, trace }
}

/// A run's metrics only, keeping no trace (the sweeps' and the tuner's runs).
pub fn simulate_metrics(scenario: Scenario, stop: &AtomicBool) -> Metrics {
    run_loop(scenario, stop, |_, _| {})
}

fn run_loop(
    scenario: Scenario,
    stop: &AtomicBool,
    mut each: impl FnMut(&Session, &TickRecord),
) -> Metrics {
    let steps = scenario.steps();
    let mut metrics = MetricsBuilder::new(&scenario);
    let mut session = Session::new(scenario);
    let start = std::time::Instant::now();
    for _ in 0..steps {
        if stop.load(Ordering::Relaxed) {
            metrics.interrupted(session.sim.time_s());
            break;
        }
        match session.step() {
            Ok(rec) => {
                metrics.add(&rec);
                each(&session, &rec);
                if let Err(f) = session.sim.fall_check() {
                    metrics.fault(&f);
                    break;
                }
            }
            Err(f) => {
                metrics.fault(&f);
                break;
            }
        }
    }
    metrics.finish(start.elapsed().as_secs_f64())
}

/// The trace as CSV text: a header (`t_s`, then every signal's column), then one row per
/// control tick. Numbers are printed in Rust's shortest round-trip form, so equal runs give
/// equal bytes.
pub fn trace_csv(trace: &[TickRecord]) -> String {
    use std::fmt::Write as _;
    let mut out = String::with_capacity((trace.len() + 1) * (SIGNALS.len() + 1) * 12);
    out.push_str("t_s");
    for s in SIGNALS {
        out.push(',');
        out.push_str(s.csv);
    }
    out.push('\n');
    for r in trace {
        let _ = write!(out, "{}", r.t_s);
        for s in SIGNALS {
            let _ = write!(out, ",{}", (s.read)(r));
        }
        out.push('\n');
    }
    out
}
