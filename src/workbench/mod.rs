//! The workbench: many headless runs of a scenario with different registry values, on every
//! core. The sweep (`sweep`) and the tuner build on the pieces here: a run's values applied
//! by the registry's rules, a pool of runs whose results do not depend on the number of
//! threads, and a progress display. The metrics' columns are the catalogue's
//! (`crate::metrics::columns`).

pub mod backend;
pub mod background;
pub mod cost;
pub mod optimiser;
pub mod sweep;
pub mod tasks;
pub mod tune;

use crate::headless;
use crate::metrics::Metrics;
use crate::registry::{self, OutOfRange, ParamId, RangeError};
use crate::scenario::Scenario;
use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Registry values of one run, applied over its base scenario in this order.
pub type Values = Vec<(ParamId, f64)>;

/// `base` with `values` applied by the registry's rules (`registry::set_all`: the predictor's
/// mu follows the ground's while they are equal, and so on), each checked against its range.
pub fn with_values(base: &Scenario, values: &[(ParamId, f64)]) -> Result<Scenario, RangeError> {
    let mut s = base.clone();
    registry::set_all(&mut s.settings, values, OutOfRange::Refuse)?;
    registry::validate(&s.settings)?;
    Ok(s)
}

/// The number of threads the machine offers (at least 1).
pub fn available_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Runs every `(index, scenario)` on a pool of `threads` threads, calling `done` on the
/// calling thread as each run finishes, in the order they finish. Each run is a normal
/// headless run with no trace; its metrics do not depend on the pool (a run shares nothing).
/// Once `stop` is set no run starts, the running ones stop at their next tick, and the
/// interrupted ones are not passed to `done`.
pub fn run_pool(
    jobs: Vec<(usize, Scenario)>,
    threads: usize,
    stop: &AtomicBool,
    done: impl FnMut(usize, Metrics),
) -> Result<(), String> {
    run_pool_with(
        jobs,
        threads,
        stop,
        |_, s, stop| {
            let m = headless::simulate_metrics(s, stop);
            (!m.interrupted).then_some(m)
        },
        done,
    )
}

/// [`run_pool`] with the work of a run given: `work` returns None for a run to leave out
/// (interrupted).
pub fn run_pool_with<J: Send, R: Send>(
    jobs: Vec<(usize, J)>,
    threads: usize,
    stop: &AtomicBool,
    work: impl Fn(usize, J, &AtomicBool) -> Option<R> + Sync,
    mut done: impl FnMut(usize, R),
) -> Result<(), String> {
    use rayon::prelude::*;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .thread_name(|i| format!("wlr-run-{i}"))
        .build()
        .map_err(|e| format!("cannot start {threads} worker threads: {e}"))?;
    let (tx, rx) = std::sync::mpsc::channel::<(usize, R)>();
    std::thread::scope(|scope| {
        let work = &work;
        scope.spawn(move || {
            pool.install(|| {
                jobs.into_par_iter()
                    .with_max_len(1)
                    .for_each_with(tx, |tx, (i, s)| {
                        if stop.load(Ordering::Relaxed) {
                            return;
                        }
                        if let Some(r) = work(i, s, stop) {
                            let _ = tx.send((i, r));
                        }
                    })
            })
        });
        for (i, r) in rx {
            done(i, r);
        }
    });
    Ok(())
}

/// Progress of a batch of runs on stderr: a bar with the ETA on a terminal, plain lines
/// (about twenty per batch, and at least one every 10 s) otherwise.
pub struct Progress {
    bar: Option<indicatif::ProgressBar>,
    total: u64,
    done: u64,
    label: String,
    start: Instant,
    last_line: Instant,
}

impl Progress {
    /// `already`: runs done before this one started (a resumed sweep).
    pub fn new(label: &str, total: u64, already: u64) -> Self {
        let bar = std::io::stderr().is_terminal().then(|| {
            let bar = indicatif::ProgressBar::new(total);
            bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "{prefix} [{bar:30}] {pos}/{len} runs, {elapsed} elapsed, ETA {eta} {msg}",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
                .progress_chars("=> "),
            );
            bar.set_prefix(label.to_string());
            bar.set_position(already);
            bar.reset_eta();
            bar
        });
        Progress {
            bar,
            total,
            done: already,
            label: label.to_string(),
            start: Instant::now(),
            last_line: Instant::now(),
        }
    }

    /// One more run done; `msg` is shown beside the count (e.g. the best cost so far).
    pub fn inc(&mut self, msg: &str) {
        self.done += 1;
        if let Some(bar) = &self.bar {
            bar.set_message(msg.to_string());
            bar.inc(1);
            return;
        }
        let step = (self.total / 20).max(1);
        if self.done.is_multiple_of(step)
            || self.done == self.total
            || self.last_line.elapsed().as_secs_f64() > 10.0
        {
            self.last_line = Instant::now();
            let elapsed = self.start.elapsed().as_secs_f64();
            eprintln!(
                "{}: {}/{} runs, {:.1} s elapsed {}",
                self.label, self.done, self.total, elapsed, msg
            );
        }
    }

    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}
