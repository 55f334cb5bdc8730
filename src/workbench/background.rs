//! A tune on a background thread, for the window: the workbench's own [`Tune`] (the same code
//! as `wlr-studio tune`, its files included) on the local run pool, its threads at the lowest
//! scheduling priority ([`crate::priority::BATCH`]) so that the simulation and the window go
//! first; watched as it runs ([`TuneWatch`]), cancelled cleanly (the runs under way stop, the
//! files keep what finished), joined when dropped.

use super::backend::Backend;
use super::tune::{Tune, TuneError, TuneOutcome, TuneWatch};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

/// Where a background tune is.
#[derive(Debug, Clone, PartialEq)]
pub enum TuneState {
    Running,
    /// Every evaluation of the budget done.
    Finished,
    /// Cancelled: the evaluations that finished are kept.
    Cancelled,
    /// It could not go on (a file that could not be written, the pool): why.
    Failed(String),
}

/// A tune running (or done) on its own thread.
pub struct BackgroundTune {
    watch: Arc<Mutex<TuneWatch>>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<Result<TuneOutcome, TuneError>>>,
    state: TuneState,
    outcome: Option<TuneOutcome>,
}

impl BackgroundTune {
    /// Starts `tune` (prepared, so its inputs are already checked) on `threads` worker threads.
    pub fn start(tune: Tune, threads: usize) -> Result<BackgroundTune, TuneError> {
        let watch = Arc::new(Mutex::new(TuneWatch::default()));
        let stop = Arc::new(AtomicBool::new(false));
        let tune = tune.watched_by(watch.clone());
        let thread_stop = stop.clone();
        let thread = std::thread::Builder::new()
            .name("wlr-tune".into())
            .spawn(move || {
                // the pool's worker threads are spawned from here and inherit the priority
                crate::priority::lower_thread_priority(crate::priority::BATCH);
                let mut backend = Backend::Local {
                    threads: threads.max(1),
                };
                tune.run(&mut backend, &thread_stop)
            })
            .map_err(|e| TuneError::Pool(format!("cannot start the tune's thread: {e}")))?;
        Ok(BackgroundTune {
            watch,
            stop,
            thread: Some(thread),
            state: TuneState::Running,
            outcome: None,
        })
    }

    /// What it has done so far.
    pub fn watch(&self) -> TuneWatch {
        match self.watch.lock() {
            Ok(w) => w.clone(),
            Err(poisoned) => poisoned.into_inner().clone(),
        }
    }

    /// Asks it to stop: no run starts, the runs under way stop at their next tick.
    pub fn cancel(&self) {
        self.stop.store(true, Ordering::Relaxed);
    }

    /// Where it is; once its thread has ended, joined and its outcome kept.
    pub fn poll(&mut self) -> &TuneState {
        if self.thread.as_ref().is_some_and(|t| t.is_finished()) {
            self.join();
        }
        &self.state
    }

    /// The finished tune's outcome (its best, its files), once [`BackgroundTune::poll`] has
    /// seen it end.
    pub fn outcome(&self) -> Option<&TuneOutcome> {
        self.outcome.as_ref()
    }

    fn join(&mut self) {
        let Some(thread) = self.thread.take() else {
            return;
        };
        let cancelled = self.stop.load(Ordering::Relaxed);
        self.state = match thread.join() {
            Ok(Ok(o)) => {
                let state = if o.interrupted || cancelled {
                    TuneState::Cancelled
                } else {
                    TuneState::Finished
                };
                self.outcome = Some(o);
                state
            }
            // cancelled before the start point's runs finished: nothing to apply
            Ok(Err(_)) if cancelled => TuneState::Cancelled,
            Ok(Err(e)) => TuneState::Failed(e.to_string()),
            Err(_) => TuneState::Failed("the tune's thread panicked".into()),
        };
    }
}

impl Drop for BackgroundTune {
    /// A window closed during a tune: the tune stops and its thread is joined.
    fn drop(&mut self) {
        self.cancel();
        self.join();
    }
}
