//! `wlr-studio tune`: CMA-ES ([`super::optimiser`]) over some of the registry's preset
//! parameters, each candidate a headless run of every given scenario, its cost the sum over
//! the scenarios of a cost expression ([`super::cost`]).
//!
//! The search is in log scale: a candidate's coordinates are the natural logs of the values,
//! starting at the first scenario's values (after `--set`) with step size [`SIGMA0_LN`], kept
//! within the registry's range (a range that starts at 0 starts its log search at
//! [`LOG_FLOOR`] of its top): a coordinate outside is clamped to it and the candidate pays
//! [`BOUND_PENALTY`] per squared log unit clamped. Evaluation 0 is the start itself, so the
//! best is never worse than the start. A generation's candidates x scenarios run together on
//! the run pool; costs are gathered by index, so the history, the optimiser's path and every
//! file are the same bytes whatever the number of threads.

use super::backend::{Backend, Job};
use super::cost::CostExpr;
use super::optimiser::{Cmaes, Optimiser};
use super::tasks::{apply_values, BaseSpec, Fit, RunValues};
use super::{Progress, Values};
use crate::metrics::{Metric, MetricSource};
use crate::output::{write_atomic, OutputError};
use crate::plot::{self, PlotError};
use crate::presets::Preset;
use crate::registry::{self, Kind, ParamId, RangeError};
use crate::scenario::Scenario;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex};

/// The initial step size in natural-log units: a candidate's values start about a factor
/// e^0.5 = 1.65 from the start point (one standard deviation).
pub const SIGMA0_LN: f64 = 0.5;

/// The cost added per squared natural-log unit a candidate lies outside a range.
pub const BOUND_PENALTY: f64 = 100.0;

/// Where a range starts at 0, the log search starts at this share of its top.
pub const LOG_FLOOR: f64 = 1e-6;

/// The metrics `history.csv` keeps per scenario (besides its cost).
pub const HISTORY_METRICS: [Metric; 5] = [
    Metric::Fell,
    Metric::SpeedErrorMaxAbs,
    Metric::ChatterTv,
    Metric::SlipSpeedMax,
    Metric::TargetReached,
];

/// Why a tune cannot start or finish.
#[derive(Debug, thiserror::Error)]
pub enum TuneError {
    /// Bad input, found before any run (exit status 2).
    #[error("{0}")]
    Input(String),
    /// The output folder cannot be written, found before any run (exit status 2).
    #[error("--out: {0}")]
    Dir(OutputError),
    #[error(transparent)]
    Output(#[from] OutputError),
    #[error(transparent)]
    Plot(#[from] PlotError),
    #[error(transparent)]
    Preset(#[from] crate::presets::PresetError),
    #[error("{0}")]
    Pool(String),
}

impl TuneError {
    /// Whether the input was refused before any run.
    pub fn is_bad_input(&self) -> bool {
        matches!(self, TuneError::Input(_) | TuneError::Dir(_))
    }
}

/// The parameters a tune may search: the registry's real-valued preset parameters.
pub fn tunable() -> Vec<ParamId> {
    ParamId::all()
        .filter(|id| id.param().preset && id.param().kind == Kind::Real)
        .collect()
}

/// `--params ID,ID,...`: each a tunable registry parameter, none twice.
pub fn parse_params(arg: &str) -> Result<Vec<ParamId>, TuneError> {
    let names = || {
        tunable()
            .iter()
            .map(|id| id.param().id)
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut out = Vec::new();
    for name in arg.split(',').map(str::trim) {
        let bad =
            |why: &str| TuneError::Input(format!("--params: {why}; a tune searches {}", names()));
        let id =
            registry::lookup(name).ok_or_else(|| bad(&format!("unknown parameter `{name}`")))?;
        let p = id.param();
        if !p.preset {
            return Err(bad(&format!(
                "`{name}` is not a preset parameter (it belongs to the scenario)"
            )));
        }
        if p.kind != Kind::Real {
            return Err(bad(&format!("`{name}` is a switch, not a number")));
        }
        if out.contains(&id) {
            return Err(TuneError::Input(format!("--params: `{name}` given twice")));
        }
        out.push(id);
    }
    Ok(out)
}

/// One searched parameter: its id and its log range.
#[derive(Debug, Clone, Copy)]
struct Dim {
    id: ParamId,
    lo_ln: f64,
    hi_ln: f64,
}

impl Dim {
    fn new(id: ParamId) -> Self {
        let r = id.param().range;
        let lo = if r.min > 0.0 {
            r.min
        } else {
            LOG_FLOOR * r.max
        };
        Dim {
            id,
            lo_ln: r.clamp(lo).ln(),
            hi_ln: r.clamp(r.max).ln(),
        }
    }
    /// The registry value of coordinate `x` (clamped) and the squared distance clamped.
    fn value(&self, x: f64) -> (f64, f64) {
        let c = x.clamp(self.lo_ln, self.hi_ln);
        (self.id.param().range.clamp(c.exp()), (x - c).powi(2))
    }
}

/// `values` over `base` with the registry's rules; a value outside its allowed range (a
/// candidate's c0 above its M) is clamped into it (`registry::OutOfRange::Clamp`).
fn apply(base: &Scenario, values: &[(ParamId, f64)]) -> Result<Scenario, RangeError> {
    apply_values(base, values, Fit::Clamp)
}

/// One evaluated candidate.
#[derive(Debug, Clone)]
pub struct Candidate {
    pub generation: usize,
    pub index: usize,
    /// The values run (after clamping), in `--params` order.
    pub values: Vec<f64>,
    pub bound_penalty: f64,
    /// The total: the scenarios' costs and the bound penalty.
    pub cost: f64,
    /// Per scenario: its cost and the [`HISTORY_METRICS`] as CSV cells.
    pub scenarios: Vec<(f64, Vec<String>)>,
}

/// What a running tune has done so far, shared with whoever watches it (the window's tune
/// panel, `super::background`): updated as each run and each generation finishes.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TuneWatch {
    /// Runs finished (a candidate runs every scenario, an earlier tune's taken from its
    /// history count as finished) and in all.
    pub runs_done: usize,
    pub runs_total: usize,
    /// Each evaluated candidate's cost, in evaluation order (the start's first).
    pub costs: Vec<f64>,
    /// The best candidate so far: its cost and its values.
    pub best: Option<(f64, Values)>,
}

/// A tune ready to run: every input checked, the output folder writable.
pub struct Tune {
    /// Told of the progress, if anyone watches ([`Tune::watched_by`]).
    watch: Option<Arc<Mutex<TuneWatch>>>,
    scenarios: Vec<Scenario>,
    /// What each scenario's tasks load (a remote backend's runs).
    specs: Vec<BaseSpec>,
    /// Where every generation's tasks are appended as they are sent (`--emit-tasks`).
    emit_tasks: Option<PathBuf>,
    dims: Vec<Dim>,
    cost: CostExpr,
    budget: usize,
    seed: u64,
    dir: PathBuf,
    /// History column names per scenario (its name, or `name#k` when names repeat).
    labels: Vec<String>,
}

/// What a finished (or interrupted) tune did.
#[derive(Debug)]
pub struct TuneOutcome {
    pub evaluations: usize,
    pub start_cost: f64,
    pub best: Candidate,
    /// The tuned parameters' best values.
    pub best_values: Values,
    pub interrupted: bool,
    pub files: Vec<PathBuf>,
}

impl Tune {
    /// Checks everything before any run: at least one scenario and parameter, the budget,
    /// the cost expression against the metric names, the start values, the output folder.
    pub fn prepare(
        scenarios: Vec<(BaseSpec, Scenario)>,
        params: Vec<ParamId>,
        cost: &str,
        budget: usize,
        seed: u64,
        dir: &Path,
    ) -> Result<Tune, TuneError> {
        if scenarios.is_empty() {
            return Err(TuneError::Input("tune needs at least one scenario".into()));
        }
        let (specs, scenarios): (Vec<BaseSpec>, Vec<Scenario>) = scenarios.into_iter().unzip();
        if params.is_empty() {
            return Err(TuneError::Input("--params: give at least one id".into()));
        }
        if budget < 1 {
            return Err(TuneError::Input(format!(
                "--budget {budget}: N must be >= 1"
            )));
        }
        let cost = CostExpr::parse(cost).map_err(|e| TuneError::Input(e.to_string()))?;
        let dims: Vec<Dim> = params.iter().map(|&id| Dim::new(id)).collect();
        let labels = scenarios
            .iter()
            .enumerate()
            .map(|(k, s)| {
                if scenarios.iter().filter(|o| o.name == s.name).count() > 1 {
                    format!("{}#{k}", s.name)
                } else {
                    s.name.clone()
                }
            })
            .collect();
        let tune = Tune {
            watch: None,
            scenarios,
            specs,
            emit_tasks: None,
            dims,
            cost,
            budget,
            seed,
            dir: dir.to_path_buf(),
            labels,
        };
        // the start must run on every scenario
        let start = tune.start_values();
        for s in &tune.scenarios {
            apply(s, &start).map_err(|e| TuneError::Input(format!("start point: {e}")))?;
        }
        crate::output::prepare_out_dir(dir).map_err(TuneError::Dir)?;
        Ok(tune)
    }

    /// Reports the progress to `watch` as the tune runs.
    pub fn watched_by(mut self, watch: Arc<Mutex<TuneWatch>>) -> Self {
        self.watch = Some(watch);
        self
    }

    /// `f` applied to the watch, if anyone watches (a watcher that panicked holding it is
    /// not told more).
    fn tell_watch(&self, f: impl FnOnce(&mut TuneWatch)) {
        if let Some(mut w) = self.watch.as_ref().and_then(|w| w.lock().ok()) {
            f(&mut w);
        }
    }

    /// Appends every generation's tasks to `path` as they are sent (the file starts empty).
    pub fn emit_tasks_to(mut self, path: PathBuf) -> Self {
        self.emit_tasks = Some(path);
        self
    }

    /// Appends `jobs`' tasks to the `--emit-tasks` file, if any.
    fn emit(&self, jobs: &[Job]) -> Result<(), TuneError> {
        let Some(path) = &self.emit_tasks else {
            return Ok(());
        };
        let io = |source| OutputError::Io {
            path: path.display().to_string(),
            source,
        };
        let mut f = std::fs::OpenOptions::new()
            .append(true)
            .create(true)
            .open(path)
            .map_err(io)?;
        let text: String = jobs.iter().map(|j| j.task.to_json() + "\n").collect();
        std::io::Write::write_all(&mut f, text.as_bytes()).map_err(io)?;
        Ok(())
    }

    /// The start point: the first scenario's values, each clamped into its log range.
    fn start_values(&self) -> Values {
        self.dims
            .iter()
            .map(|d| {
                let v = self.scenarios[0].settings.get(d.id);
                (d.id, v.clamp(d.lo_ln.exp(), d.hi_ln.exp()))
            })
            .collect()
    }

    /// Coordinates to registry values and the bound penalty.
    fn candidate_values(&self, x: &[f64]) -> (Values, f64) {
        let mut dist = 0.0;
        let values = self
            .dims
            .iter()
            .zip(x)
            .map(|(d, &x)| {
                let (v, d2) = d.value(x);
                dist += d2;
                (d.id, v)
            })
            .collect();
        (values, BOUND_PENALTY * dist)
    }

    /// A candidate's values with their ids.
    fn values_of(&self, c: &Candidate) -> Values {
        let ids = self.dims.iter().map(|d| d.id);
        ids.zip(c.values.iter().copied()).collect()
    }

    /// The history's header.
    fn header(&self) -> String {
        let mut h = vec![
            "generation".to_string(),
            "index".into(),
            "evaluation".into(),
        ];
        h.extend(self.dims.iter().map(|d| d.id.param().id.to_string()));
        h.push("bound_penalty".into());
        h.push("cost".into());
        for l in &self.labels {
            h.push(format!("{l}.cost"));
            h.extend(HISTORY_METRICS.iter().map(|m| format!("{l}.{}", m.name())));
        }
        h.join(",")
    }

    /// Runs `candidates` (one generation: values and bound penalty) on every scenario;
    /// returns those whose runs all finished, in order (fewer only when `stop` was set).
    fn evaluate(
        &self,
        generation: usize,
        candidates: Vec<(usize, Values, f64)>,
        backend: &mut Backend,
        stop: &AtomicBool,
        progress: &mut Progress,
        best_cost: &mut f64,
    ) -> Result<Vec<Candidate>, TuneError> {
        let n_s = self.scenarios.len();
        let n_c = candidates.len();
        let mut jobs = Vec::with_capacity(n_c * n_s);
        for (c, (_, values, _)) in candidates.iter().enumerate() {
            for (k, (spec, s)) in self.specs.iter().zip(&self.scenarios).enumerate() {
                // the values are inside their ranges by construction
                let scenario = apply(s, values).map_err(|e| TuneError::Pool(e.to_string()))?;
                let task = spec.task(c * n_s + k, values.clone(), Fit::Clamp);
                jobs.push(Job { task, scenario });
            }
        }
        self.emit(&jobs)?;
        let prepared = candidates;
        let mut metrics: Vec<Option<RunValues>> = vec![None; n_c * n_s];
        let mut left = vec![n_s; n_c];
        let mut partial = vec![0.0; n_c];
        backend
            .run(jobs, stop, |i, outcome| {
                // a run that could not be run has no values: it costs NOT_FINITE_COST
                let m = outcome.unwrap_or_else(|e| RunValues::failed(&e));
                let c = i / n_s;
                partial[c] += self.cost.cost(&m);
                metrics[i] = Some(m);
                left[c] -= 1;
                if left[c] == 0 {
                    // display only: the history's costs are summed in scenario order below
                    *best_cost = best_cost.min(partial[c] + prepared[c].2);
                }
                progress.inc(&format!("best cost {best_cost:.4}"));
                self.tell_watch(|w| w.runs_done += 1);
            })
            .map_err(|e| TuneError::Pool(e.to_string()))?;
        let mut out = Vec::new();
        for (c, (index, values, penalty)) in prepared.into_iter().enumerate() {
            let runs = &metrics[c * n_s..(c + 1) * n_s];
            if runs.iter().any(Option::is_none) {
                continue;
            }
            let mut total = penalty;
            let scenarios = runs
                .iter()
                .flatten()
                .map(|m| {
                    let cost = self.cost.cost(m);
                    total += cost;
                    let cells = HISTORY_METRICS.iter().map(|&k| m.metric(k).csv()).collect();
                    (cost, cells)
                })
                .collect();
            out.push(Candidate {
                generation,
                index,
                values: values.iter().map(|(_, v)| *v).collect(),
                bound_penalty: penalty,
                cost: total,
                scenarios,
            });
        }
        Ok(out)
    }

    /// Runs the tune on `threads` threads: the start, then CMA-ES generations until the
    /// budget is spent (the last generation cut to what is left) or `stop` is set. Writes
    /// `history.csv` and `best.toml` after every generation, `convergence.png` at the end.
    pub fn run(self, backend: &mut Backend, stop: &AtomicBool) -> Result<TuneOutcome, TuneError> {
        if let Some(path) = &self.emit_tasks {
            write_atomic(path, b"")?;
        }
        let mut cached = self.resume()?;
        let n_s = self.scenarios.len();
        let kept = cached.len().min(self.budget);
        let mut progress = Progress::new("tune", (self.budget * n_s) as u64, (kept * n_s) as u64);
        self.tell_watch(|w| {
            *w = TuneWatch {
                runs_total: self.budget * n_s,
                ..TuneWatch::default()
            }
        });
        let mut shown_best = f64::INFINITY;
        let mut history: Vec<Candidate> = Vec::new();
        let mut best: Option<Candidate> = None;
        let start = self.start_values();
        let start_ln: Vec<f64> = start.iter().map(|(_, v)| v.ln()).collect();
        let mut opt = Cmaes::new(&start_ln, SIGMA0_LN, self.seed);
        let mut generation = 0;
        // the start runs at its exact values (exp(ln v) may differ from v in the last bit)
        let mut pending = vec![(start, 0.0)];
        let mut interrupted = false;
        loop {
            let take = pending.len().min(self.budget - history.len());
            let asked = pending.len();
            pending.truncate(take);
            // what an earlier, interrupted tune of the same spec already ran is taken from
            // its history (the runs are deterministic: the same values give the same costs)
            let (mut done, to_run) = take_cached(&mut cached, generation, pending);
            let cached_runs = done.len() * n_s;
            done.extend(self.evaluate(
                generation,
                to_run,
                backend,
                stop,
                &mut progress,
                &mut shown_best,
            )?);
            done.sort_by_key(|c| c.index);
            let whole = done.len() == take;
            for c in &done {
                if best.as_ref().is_none_or(|b| c.cost < b.cost) {
                    best = Some(c.clone());
                }
            }
            if generation > 0 && whole && take == asked {
                opt.tell(&done.iter().map(|c| c.cost).collect::<Vec<_>>());
            }
            history.extend(done);
            self.tell_watch(|w| {
                w.runs_done += cached_runs;
                w.costs = history.iter().map(|c| c.cost).collect();
                w.best = best.as_ref().map(|b| (b.cost, self.values_of(b)));
            });
            self.write_history(&history)?;
            if let Some(b) = &best {
                self.write_best(b, history.len())?;
            }
            if !whole {
                interrupted = true;
                break;
            }
            if history.len() >= self.budget {
                break;
            }
            generation += 1;
            pending = opt.ask().iter().map(|x| self.candidate_values(x)).collect();
        }
        progress.finish();
        let Some(best) = best else {
            // stopped before the start point's runs finished: nothing to write but the header
            return Err(TuneError::Pool(
                "interrupted before the start point was evaluated".into(),
            ));
        };
        self.outcome(history, best, interrupted)
    }

    /// The convergence plot written, and what the tune did.
    fn outcome(
        &self,
        history: Vec<Candidate>,
        best: Candidate,
        interrupted: bool,
    ) -> Result<TuneOutcome, TuneError> {
        let convergence = self.dir.join("convergence.png");
        write_atomic(&convergence, &convergence_png(&history)?)?;
        Ok(TuneOutcome {
            evaluations: history.len(),
            start_cost: history[0].cost,
            best_values: self.values_of(&best),
            best,
            interrupted,
            files: vec![
                self.dir.join("best.toml"),
                self.dir.join("history.csv"),
                convergence,
            ],
        })
    }

    /// What identifies this tune for a resume: the scenarios as their tasks load them (file,
    /// preset, sets), the parameters, the cost and the seed. Kept as `tune.json`.
    fn spec_json(&self) -> String {
        let scenarios: Vec<serde_json::Value> = self
            .specs
            .iter()
            .map(|s| {
                let task = s.task(0, Vec::new(), Fit::Clamp).to_json();
                serde_json::from_str(&task).unwrap_or_default()
            })
            .collect();
        let params: Vec<&str> = self.dims.iter().map(|d| d.id.param().id).collect();
        let spec = serde_json::json!({
            "scenarios": scenarios,
            "params": params,
            "cost": self.cost.text(),
            "seed": self.seed,
        });
        serde_json::to_string_pretty(&spec).unwrap_or_default() + "\n"
    }

    /// The evaluations an earlier run of this same tune (`tune.json` equal) left in
    /// `history.csv`, by generation and index, to be taken instead of run again; then
    /// `tune.json` written for this one. Another tune's files are started afresh, as before.
    fn resume(&self) -> Result<BTreeMap<(usize, usize), Candidate>, TuneError> {
        let spec_path = self.dir.join("tune.json");
        let spec = self.spec_json();
        let mut cached = BTreeMap::new();
        let history = std::fs::read_to_string(self.dir.join("history.csv")).ok();
        match (std::fs::read_to_string(&spec_path).ok(), history) {
            (Some(old), Some(text)) if old == spec => {
                cached = self.parse_history(&text);
                eprintln!(
                    "tune: {} evaluations taken from {}",
                    cached.len(),
                    self.dir.join("history.csv").display()
                );
            }
            (Some(_), Some(_)) => eprintln!(
                "tune: {} held another tune (its scenarios, parameters, cost or seed \
                 differ): starting afresh",
                self.dir.display()
            ),
            _ => {}
        }
        write_atomic(&spec_path, spec.as_bytes())?;
        Ok(cached)
    }

    /// `history.csv`'s whole rows (ended by their newline, with every cell) as candidates,
    /// when its header is this tune's; a row that does not parse is run again.
    fn parse_history(&self, text: &str) -> BTreeMap<(usize, usize), Candidate> {
        let mut out = BTreeMap::new();
        if text.lines().next() != Some(self.header().as_str()) {
            return out;
        }
        let (n_d, n_m) = (self.dims.len(), HISTORY_METRICS.len());
        let width = 3 + n_d + 2 + self.scenarios.len() * (1 + n_m);
        let rows = text
            .split_inclusive('\n')
            .skip(1)
            .filter_map(|l| l.strip_suffix('\n'));
        for line in rows {
            let cells: Vec<&str> = line.split(',').collect();
            if cells.len() != width || line.contains('"') {
                continue;
            }
            let num = |i: usize| cells[i].parse::<f64>().ok();
            let (Ok(generation), Ok(index)) = (cells[0].parse(), cells[1].parse()) else {
                continue;
            };
            let Some(values) = (3..3 + n_d).map(num).collect::<Option<Vec<f64>>>() else {
                continue;
            };
            let (Some(bound_penalty), Some(cost)) = (num(3 + n_d), num(4 + n_d)) else {
                continue;
            };
            let scenarios: Option<Vec<(f64, Vec<String>)>> = (0..self.scenarios.len())
                .map(|k| {
                    let at = 5 + n_d + k * (1 + n_m);
                    let metrics = cells[at + 1..at + 1 + n_m].iter().map(|c| c.to_string());
                    num(at).map(|c| (c, metrics.collect()))
                })
                .collect();
            let Some(scenarios) = scenarios else { continue };
            let c = Candidate {
                generation,
                index,
                values,
                bound_penalty,
                cost,
                scenarios,
            };
            out.insert((generation, index), c);
        }
        out
    }

    fn write_history(&self, history: &[Candidate]) -> Result<(), TuneError> {
        let mut text = self.header();
        text.push('\n');
        for (e, c) in history.iter().enumerate() {
            let mut cells = vec![c.generation.to_string(), c.index.to_string(), e.to_string()];
            cells.extend(c.values.iter().map(|v| format!("{v}")));
            cells.push(format!("{}", c.bound_penalty));
            cells.push(format!("{}", c.cost));
            for (cost, metrics) in &c.scenarios {
                cells.push(format!("{cost}"));
                cells.extend(metrics.iter().cloned());
            }
            text.push_str(&cells.join(","));
            text.push('\n');
        }
        write_atomic(&self.dir.join("history.csv"), text.as_bytes())?;
        Ok(())
    }

    /// `best.toml`: every preset value of the first scenario (after `--set`) with the best
    /// candidate's values, as a preset.
    fn write_best(&self, best: &Candidate, evaluations: usize) -> Result<(), TuneError> {
        let s = apply(&self.scenarios[0], &self.values_of(best))
            .map_err(|e| TuneError::Pool(e.to_string()))?;
        let names: Vec<&str> = self.scenarios.iter().map(|s| s.name.as_str()).collect();
        let ids: Vec<&str> = self.dims.iter().map(|d| d.id.param().id).collect();
        let text = format!(
            "# wlr-studio tune: best of {evaluations} evaluations (generation {}, candidate {}), \
             cost {} on {}\n# searched: {}; seed {}\n# cost: {}\n{}",
            best.generation,
            best.index,
            best.cost,
            names.join(", "),
            ids.join(", "),
            self.seed,
            self.cost.text(),
            Preset::of(&s.settings).to_toml()
        );
        write_atomic(&self.dir.join("best.toml"), text.as_bytes())?;
        Ok(())
    }
}

/// Splits a generation's candidates into those `cached` holds at the same generation and
/// index with the same values and penalty (taken out of it) and those to run, with their
/// indices.
#[allow(clippy::type_complexity)]
fn take_cached(
    cached: &mut BTreeMap<(usize, usize), Candidate>,
    generation: usize,
    pending: Vec<(Values, f64)>,
) -> (Vec<Candidate>, Vec<(usize, Values, f64)>) {
    let mut done = Vec::new();
    let mut to_run = Vec::new();
    for (index, (values, penalty)) in pending.into_iter().enumerate() {
        let same = |c: &Candidate| {
            c.bound_penalty == penalty && c.values.iter().copied().eq(values.iter().map(|v| v.1))
        };
        match cached.remove(&(generation, index)) {
            Some(c) if same(&c) => done.push(c),
            _ => to_run.push((index, values, penalty)),
        }
    }
    (done, to_run)
}

/// The best cost so far against the evaluations, every candidate a point (log cost axis
/// when every cost is positive).
pub fn convergence_png(history: &[Candidate]) -> Result<Vec<u8>, PlotError> {
    use plot::chart::{Chart, ChartAxis, ChartStyle, Mark, Series, Ticks};
    use plotters::prelude::SeriesLabelPosition;
    use plotters::style::{RGBColor, RED};
    let points: Vec<(f64, f64)> = history
        .iter()
        .enumerate()
        .map(|(e, c)| (e as f64, c.cost))
        .collect();
    let mut best = Vec::new();
    let mut so_far = f64::INFINITY;
    for &(e, c) in &points {
        so_far = so_far.min(c);
        best.push((e, so_far));
    }
    let lo = points.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
    let hi = points.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
    let log = lo > 0.0 && hi.is_finite();
    let y_range = if log {
        (lo / 1.2, hi * 1.2)
    } else {
        let pad = 0.05 * (hi - lo).abs().max(1e-9);
        (lo - pad, hi + pad)
    };
    Chart {
        title: format!(
            "tune: best cost {:.4} after {} evaluations",
            so_far,
            points.len()
        ),
        size: (900, 600),
        style: ChartStyle::WORKBENCH,
        x: ChartAxis {
            label: "evaluation".into(),
            range: (0.0, (points.len().max(2) - 1) as f64),
            log: false,
            ticks: Ticks::Whole,
        },
        y: ChartAxis {
            label: "cost".into(),
            range: y_range,
            log,
            ticks: Ticks::Plain,
        },
        verticals: vec![],
        series: vec![
            Series {
                label: "candidate".into(),
                colour: RGBColor(120, 150, 200),
                mark: Mark::Dots(3),
                points,
            },
            Series {
                label: "best so far".into(),
                colour: RED,
                mark: Mark::Line(2),
                points: best,
            },
        ],
        // plotters' default place for a legend
        legend: Some(SeriesLabelPosition::MiddleRight),
    }
    .png()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::registry::ids;

    #[test]
    fn params_must_be_known_real_preset_values() {
        let msg = |a: &str| parse_params(a).unwrap_err().to_string();
        assert_eq!(
            parse_params("gains.lambda, gains.kp_z").unwrap(),
            vec![registry::id("gains.lambda"), registry::id("gains.kp_z")]
        );
        let m = msg("gains.lamda");
        assert!(
            m.contains("unknown parameter `gains.lamda`") && m.contains("gains.kp_pitch"),
            "{m}"
        );
        assert!(msg("ground.mu").contains("not a preset parameter"));
        assert!(msg("slip.mu").contains("not a preset parameter"));
        assert!(msg("gains.accel_feedforward").contains("is a switch"));
        assert!(msg("gains.lambda,gains.lambda").contains("given twice"));
    }

    #[test]
    fn the_log_search_clamps_to_the_range_and_pays_for_it() {
        let d = Dim::new(registry::id("gains.kp_z")); // [0, 100000]: log search from 0.1
        assert!((d.lo_ln - 0.1f64.ln()).abs() < 1e-12);
        let (v, pen) = d.value(75.0f64.ln());
        assert!((v - 75.0).abs() < 1e-9 && pen == 0.0);
        let (v, pen) = d.value(100000f64.ln() + 2.0);
        assert_eq!(v, 100000.0);
        assert!((pen - 4.0).abs() < 1e-9);
        // (0, 1]: the excluded 0 is never reached
        let d = Dim::new(registry::id("slip.x_bmax_share"));
        assert!(d.value(-100.0).0 > 0.0);
    }

    #[test]
    fn c0_is_clamped_below_the_candidates_c_max() {
        let base = Scenario::load(
            Path::new(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/assets/scenarios/paper_velocity.toml"
            )),
            &[],
        )
        .unwrap();
        let s = apply(
            &base,
            &[(registry::id("gains.c0"), 300.0), (ids::C_MAX, 200.0)],
        )
        .unwrap();
        assert_eq!(s.settings.controller.gains.c_max, 200.0);
        assert_eq!(s.settings.controller.gains.c0, 200.0);
    }
}
