//! `wlr-studio sweep`: one to three registry parameters over a grid (or Latin-hypercube
//! samples), every combination a headless run, on every core. Writes `sweep.csv` (one row
//! per run: the values and every metric) and, for a grid of two parameters, a heat map per
//! chosen metric (for one, the metric against it; for three, a map of the last two per value
//! of the first).
//!
//! The file is the state: a rerun into the same folder skips the rows already there (by run
//! index and values), Ctrl-C leaves the finished rows, and the finished file is sorted by run
//! index, so its bytes do not depend on the number of threads.

use super::backend::{Backend, Job};
use super::tasks::{BaseSpec, Fit, Outcome, RunValues, Task};
use super::{with_values, Progress, Values};
use crate::metrics::{self, Metric};
use crate::output::{write_atomic, OutputError};
use crate::plot::{self, Axis, Cell};
use crate::registry::{self, Kind, ParamId};
use crate::scenario::Scenario;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

/// The metrics mapped when `--maps` is not given.
pub const DEFAULT_MAPS: [Metric; 3] = [
    Metric::SpeedErrorMaxAbs,
    Metric::ChatterTv,
    Metric::SOutsideBoundary,
];

/// The metrics named by `--maps`, checked against the catalogue's results of a run.
pub fn parse_maps(names: &[String]) -> Result<Vec<Metric>, SweepError> {
    let known = metrics::run_metrics();
    names
        .iter()
        .map(|m| {
            metrics::lookup(m)
                .filter(|k| known.contains(k))
                .ok_or_else(|| {
                    let names: Vec<&str> = known.iter().map(|k| k.name()).collect();
                    SweepError::Plan(format!(
                        "--maps: unknown metric `{m}`, expected one of: {}",
                        names.join(", ")
                    ))
                })
        })
        .collect()
}

/// One swept parameter: `ID=LO..HI:N` (`:N` left out with `--random`).
#[derive(Debug, Clone, PartialEq)]
pub struct SweepRange {
    pub id: ParamId,
    pub lo: f64,
    pub hi: f64,
    pub n: Option<usize>,
    pub log: bool,
}

/// Input a sweep refuses before any run (exit status 2).
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    #[error("--param {arg}: {message}")]
    Param { arg: String, message: String },
    #[error("{0}")]
    Plan(String),
    #[error("run {run} ({values}): {source}")]
    Point {
        run: usize,
        values: String,
        source: crate::registry::RangeError,
    },
    #[error("{0}")]
    Output(#[from] OutputError),
}

/// Parses `ID=LO..HI[:N]`; the id and the range are checked against the registry.
pub fn parse_range(arg: &str) -> Result<SweepRange, SweepError> {
    let bad = |message: String| SweepError::Param {
        arg: arg.to_string(),
        message,
    };
    let (id, rest) = arg
        .split_once('=')
        .ok_or_else(|| bad("expected ID=LO..HI:N, e.g. gains.lambda=20..200:12".into()))?;
    let pid = registry::lookup(id.trim()).ok_or_else(|| {
        let all: Vec<&str> = ParamId::all().map(|p| p.param().id).collect();
        bad(format!(
            "unknown parameter `{id}`, expected one of: {}",
            all.join(", ")
        ))
    })?;
    let p = pid.param();
    if p.kind == Kind::Switch {
        return Err(bad(format!(
            "`{id}` is a switch: sweep it with --set instead"
        )));
    }
    let (range, n) = match rest.split_once(':') {
        Some((r, n)) => {
            let n: usize = n
                .trim()
                .parse()
                .ok()
                .filter(|&n| n >= 1)
                .ok_or_else(|| bad(format!("N = `{n}` is not a whole number >= 1")))?;
            (r, Some(n))
        }
        None => (rest, None),
    };
    let (lo, hi) = range
        .split_once("..")
        .ok_or_else(|| bad("expected LO..HI".into()))?;
    let num = |s: &str| {
        s.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| bad(format!("`{s}` is not a number")))
    };
    let (lo, hi) = (num(lo)?, num(hi)?);
    if lo > hi {
        return Err(bad(format!("LO = {lo} is above HI = {hi}")));
    }
    for v in [lo, hi] {
        if !p.range.contains(v) {
            return Err(bad(format!(
                "{v} {} is outside {}'s range {}",
                p.unit,
                p.id,
                p.range.describe()
            )));
        }
    }
    Ok(SweepRange {
        id: pid,
        lo,
        hi,
        n,
        log: false,
    })
}

/// The runs of a sweep: the ranges and each run's values (one per range, in order).
#[derive(Debug, Clone, PartialEq)]
pub struct SweepPlan {
    pub ranges: Vec<SweepRange>,
    pub points: Vec<Vec<f64>>,
    /// A full grid (maps are drawn only for grids).
    pub grid: bool,
}

/// `n` values from `lo` to `hi`, evenly spaced (geometrically on a log axis); whole numbers
/// for counts.
fn axis_values(r: &SweepRange, n: usize) -> Vec<f64> {
    let at = |u: f64| {
        let v = if r.log {
            (r.lo.ln() + u * (r.hi.ln() - r.lo.ln())).exp()
        } else {
            r.lo + u * (r.hi - r.lo)
        };
        // ten significant digits: exp(ln x) lands an ulp off (0.1 as 0.10000000000000002)
        let v = format!("{v:.9e}")
            .parse::<f64>()
            .unwrap_or(v)
            .clamp(r.lo, r.hi);
        if r.id.param().kind == Kind::Count {
            v.round()
        } else {
            v
        }
    };
    if n == 1 {
        return vec![r.lo];
    }
    (0..n).map(|k| at(k as f64 / (n - 1) as f64)).collect()
}

impl SweepPlan {
    /// Every combination of the ranges' values, the first range varying slowest.
    pub fn grid(ranges: Vec<SweepRange>) -> Result<SweepPlan, SweepError> {
        check_ranges(&ranges)?;
        let mut points: Vec<Vec<f64>> = vec![vec![]];
        for r in &ranges {
            let n = r.n.ok_or_else(|| SweepError::Param {
                arg: r.id.param().id.to_string(),
                message: "give the number of values, ID=LO..HI:N (or use --random N)".into(),
            })?;
            let vals = axis_values(r, n);
            points = points
                .into_iter()
                .flat_map(|p| {
                    vals.iter().map(move |&v| {
                        let mut q = p.clone();
                        q.push(v);
                        q
                    })
                })
                .collect();
        }
        Ok(SweepPlan {
            ranges,
            points,
            grid: true,
        })
    }

    /// `n` Latin-hypercube samples seeded by `seed`: each range cut into `n` equal strata (in
    /// log scale on a log axis), one sample in each, the strata paired by a random
    /// permutation per range (McKay, Beckman and Conover 1979).
    pub fn latin_hypercube(
        ranges: Vec<SweepRange>,
        n: usize,
        seed: u64,
    ) -> Result<SweepPlan, SweepError> {
        check_ranges(&ranges)?;
        if n < 1 {
            return Err(SweepError::Plan("--random N: N must be >= 1".into()));
        }
        if let Some(r) = ranges.iter().find(|r| r.n.is_some()) {
            return Err(SweepError::Param {
                arg: r.id.param().id.to_string(),
                message: "--random N sets the number of runs: leave `:N` out".into(),
            });
        }
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut points = vec![Vec::with_capacity(ranges.len()); n];
        for r in &ranges {
            let mut strata: Vec<usize> = (0..n).collect();
            strata.shuffle(&mut rng);
            for (p, k) in points.iter_mut().zip(strata) {
                let u = (k as f64 + rng.random::<f64>()) / n as f64;
                let one = SweepRange {
                    n: Some(2),
                    ..r.clone()
                };
                // the value at fraction u of the (log) span
                let v = axis_values(&one, 2);
                let v = if r.log {
                    (v[0].ln() + u * (v[1].ln() - v[0].ln())).exp()
                } else {
                    v[0] + u * (v[1] - v[0])
                };
                let v = if r.id.param().kind == Kind::Count {
                    v.round()
                } else {
                    format!("{v:.9e}").parse::<f64>().unwrap_or(v)
                };
                p.push(v.clamp(r.lo, r.hi));
            }
        }
        Ok(SweepPlan {
            ranges,
            points,
            grid: false,
        })
    }

    /// The run's values as registry values.
    pub fn values(&self, run: usize) -> Values {
        self.ranges
            .iter()
            .zip(&self.points[run])
            .map(|(r, &v)| (r.id, v))
            .collect()
    }
}

fn check_ranges(ranges: &[SweepRange]) -> Result<(), SweepError> {
    if ranges.is_empty() || ranges.len() > 3 {
        return Err(SweepError::Plan(format!(
            "a sweep takes one to three --param, got {}",
            ranges.len()
        )));
    }
    for (i, r) in ranges.iter().enumerate() {
        let id = r.id.param().id;
        if ranges[..i].iter().any(|q| q.id == r.id) {
            return Err(SweepError::Plan(format!("--param {id} given twice")));
        }
        if r.log && r.lo <= 0.0 {
            return Err(SweepError::Param {
                arg: id.to_string(),
                message: format!("--log needs LO > 0, got {}", r.lo),
            });
        }
    }
    Ok(())
}

/// A sweep ready to run: its plan, the scenario of every run, the CSV so far.
pub struct Sweep {
    pub plan: SweepPlan,
    /// What every run's task loads.
    base: BaseSpec,
    pub dir: PathBuf,
    scenarios: Vec<Scenario>,
    header: String,
    /// Finished rows by run index (read back from a previous run into the same folder).
    rows: BTreeMap<usize, String>,
    maps: Vec<Metric>,
    /// The base scenario's values of the two swept parameters, marked on the maps when they
    /// lie inside the swept ranges.
    base_point: Option<(f64, f64)>,
}

/// What a finished (or interrupted) sweep did.
#[derive(Debug)]
pub struct SweepOutcome {
    pub runs: usize,
    /// Rows that were already in `sweep.csv` and were not run again.
    pub skipped: usize,
    pub fell: usize,
    /// Rows of runs that could not be run (their `fault` says why; a rerun runs them again).
    pub failed: usize,
    pub interrupted: bool,
    pub csv: PathBuf,
    pub maps: Vec<PathBuf>,
}

fn fmt_values(plan: &SweepPlan, run: usize) -> Vec<String> {
    plan.points[run].iter().map(|v| format!("{v}")).collect()
}

impl Sweep {
    /// Checks everything before any run: every run's values against the registry's ranges
    /// and rules, the map metrics' names, the output folder (created and written to), and a
    /// `sweep.csv` already there (its header must be this sweep's).
    pub fn prepare(
        base: &Scenario,
        spec: BaseSpec,
        plan: SweepPlan,
        maps: Vec<Metric>,
        dir: &Path,
    ) -> Result<Sweep, SweepError> {
        let mut scenarios = Vec::with_capacity(plan.points.len());
        for run in 0..plan.points.len() {
            let s = with_values(base, &plan.values(run)).map_err(|source| SweepError::Point {
                run,
                values: describe(&plan.values(run)),
                source,
            })?;
            scenarios.push(s);
        }
        let mut header = vec!["run".to_string()];
        header.extend(plan.ranges.iter().map(|r| r.id.param().id.to_string()));
        header.extend(metrics::run_metrics().iter().map(|k| k.name().to_string()));
        let header = header.join(",");
        crate::output::prepare_out_dir(dir)?;
        let csv = dir.join("sweep.csv");
        let mut rows = BTreeMap::new();
        if let Ok(text) = std::fs::read_to_string(&csv) {
            if text.lines().next() != Some(header.as_str()) {
                return Err(SweepError::Plan(format!(
                    "{} is from another sweep (its header differs): use another --out or \
                     remove it",
                    csv.display()
                )));
            }
            let width = header.split(',').count();
            let fell_at = header
                .split(',')
                .position(|h| h == Metric::Fell.name())
                .unwrap_or(0);
            // only lines ended by their newline: a row cut by a killed process or a full
            // disk has lost its end (fewer cells, or its last number shortened)
            let whole = text
                .split_inclusive('\n')
                .skip(1)
                .filter_map(|l| l.strip_suffix('\n'));
            for line in whole {
                // a row is kept when its run index and values are this plan's (and it is
                // whole: see above)
                let cells = split_csv(line);
                let Some(run) = cells.first().and_then(|c| c.parse::<usize>().ok()) else {
                    continue;
                };
                // a failed run (no `fell`) is run again
                if cells.len() == width
                    && !cells[fell_at].is_empty()
                    && run < plan.points.len()
                    && cells[1..=plan.ranges.len()] == fmt_values(&plan, run)[..]
                {
                    rows.insert(run, line.to_string());
                }
            }
        }
        let base_point = match &plan.ranges[..] {
            [x, y] => {
                let at = |r: &SweepRange| {
                    let v = (r.id.param().get)(&base.settings);
                    (r.lo..=r.hi).contains(&v).then_some(v)
                };
                at(x).zip(at(y))
            }
            _ => None,
        };
        Ok(Sweep {
            base: spec,
            base_point,
            plan,
            dir: dir.to_path_buf(),
            scenarios,
            header,
            rows,
            maps,
        })
    }

    /// The rows already done (from a previous run into the same folder).
    pub fn already_done(&self) -> usize {
        self.rows.len()
    }

    /// The tasks of the runs not done yet (with `traces`, each writing its trace to
    /// `DIR/runs/<run>/`): what `--emit-tasks` writes and a backend runs.
    pub fn tasks(&self, traces: bool) -> Vec<Task> {
        // absolute: a remote node writes there (shared storage)
        let runs_dir = std::path::absolute(self.dir.join("runs")).unwrap_or(self.dir.join("runs"));
        (0..self.plan.points.len())
            .filter(|r| !self.rows.contains_key(r))
            .map(|run| Task {
                trace_dir: traces.then(|| runs_dir.join(run.to_string())),
                ..self.base.task(run, self.plan.values(run), Fit::Refuse)
            })
            .collect()
    }

    /// Takes results computed elsewhere (`--results`: `run-batch`'s or the Ray driver's
    /// lines for this sweep's tasks) as done rows; a failed one is a failed row. Returns how
    /// many rows it took.
    pub fn import(&mut self, results: Vec<(usize, Outcome)>) -> usize {
        let mut n = 0;
        for (run, outcome) in results {
            if run < self.plan.points.len() {
                let values = outcome.unwrap_or_else(|e| RunValues::failed(&e));
                self.rows.insert(run, row(&self.plan, run, &values));
                n += 1;
            }
        }
        n
    }

    /// Runs what is not done yet on `backend`; writes each row as it finishes, then the whole
    /// file sorted by run, then the maps. With `traces`, each run's `trace.csv` and
    /// `metrics.json` go to `DIR/runs/<run>/`. Ctrl-C (`stop`) keeps the finished rows. A run
    /// that could not be run is a row with its error in `fault` and no other value.
    pub fn run(
        mut self,
        backend: &mut Backend,
        traces: bool,
        stop: &AtomicBool,
    ) -> Result<SweepOutcome, SweepError> {
        let csv_path = self.dir.join("sweep.csv");
        let skipped = self.rows.len();
        // the file as it stands (header and kept rows), then rows appended as runs finish
        write_atomic(&csv_path, self.csv_text().as_bytes())?;
        let io = |source| OutputError::Io {
            path: csv_path.display().to_string(),
            source,
        };
        let mut file = std::fs::OpenOptions::new()
            .append(true)
            .open(&csv_path)
            .map_err(io)?;
        let jobs: Vec<Job> = self
            .tasks(traces)
            .into_iter()
            .map(|task| Job {
                scenario: self.scenarios[task.run].clone(),
                task,
            })
            .collect();
        let mut progress = Progress::new("sweep", self.plan.points.len() as u64, skipped as u64);
        let mut write_err = None;
        let plan = &self.plan;
        let rows = &mut self.rows;
        backend
            .run(jobs, stop, |run, outcome| {
                let note = match &outcome {
                    Ok(v) if v.fell() => "(fell)",
                    Ok(_) => "",
                    Err(_) => "(failed)",
                };
                let values = outcome.unwrap_or_else(|e| RunValues::failed(&e));
                let line = row(plan, run, &values);
                // one write per whole line: an interrupted sweep leaves only whole rows
                if let Err(e) = file.write_all(format!("{line}\n").as_bytes()) {
                    write_err.get_or_insert(io(e));
                }
                rows.insert(run, line);
                progress.inc(note);
            })
            .map_err(|e| SweepError::Plan(e.to_string()))?;
        progress.finish();
        if let Some(e) = write_err {
            return Err(e.into());
        }
        drop(file);
        self.finish(csv_path, skipped)
    }

    /// The whole file sorted by run, then the maps unless interrupted.
    fn finish(self, csv_path: PathBuf, skipped: usize) -> Result<SweepOutcome, SweepError> {
        write_atomic(&csv_path, self.csv_text().as_bytes())?;
        let interrupted = self.rows.len() < self.plan.points.len();
        let maps = if interrupted {
            Vec::new()
        } else {
            self.draw_maps()?
        };
        let fell_cells: Vec<Option<String>> = self
            .rows
            .values()
            .map(|l| cell(&self.header, l, Metric::Fell.name()))
            .collect();
        let fell = fell_cells
            .iter()
            .filter(|c| c.as_deref() == Some("true"))
            .count();
        // a run that could not be run has no `fell`
        let failed = fell_cells
            .iter()
            .filter(|c| c.as_deref() == Some(""))
            .count();
        Ok(SweepOutcome {
            runs: self.rows.len() - skipped,
            skipped,
            fell,
            failed,
            interrupted,
            csv: csv_path,
            maps,
        })
    }

    fn csv_text(&self) -> String {
        let mut out = self.header.clone();
        out.push('\n');
        for line in self.rows.values() {
            out.push_str(line);
            out.push('\n');
        }
        out
    }

    /// For a grid of two parameters, `map_<metric>.png` per chosen metric; for one, the
    /// metric against it (`plot_<metric>.png`); none for three or for random samples.
    fn draw_maps(&self) -> Result<Vec<PathBuf>, SweepError> {
        let plan = &self.plan;
        if !plan.grid {
            return Ok(Vec::new());
        }
        let mut out = Vec::new();
        let mut lines = Vec::new();
        for metric in self.maps.iter().map(|k| k.name()) {
            let values = self.metric_values(metric);
            let title = format!("{} over {} runs", metric, values.len());
            match &plan.ranges[..] {
                [first, x, y] => out.extend(self.draw_slices(metric, &values, first, x, y)?),
                [x, y] => {
                    let cells = self.cells(&values, (0, 1), |_| true);
                    let marker = self.base_point.map(|(x, y)| (x, y, " scenario"));
                    let png = plot::heat_map(
                        &title,
                        &axis(x),
                        &axis(y),
                        metric,
                        &cells,
                        marker,
                        (900, 700),
                    );
                    out.push(self.write_png(&format!("map_{metric}.png"), png)?);
                }
                _ => {
                    let pts: Vec<plot::Point> = values
                        .iter()
                        .map(|&(run, v, fell)| (plan.points[run][0], v, fell))
                        .collect();
                    let png = plot::line(&title, &axis(&plan.ranges[0]), metric, &pts, (900, 600));
                    out.push(self.write_png(&format!("plot_{metric}.png"), png)?);
                    lines.push((metric.to_string(), pts));
                }
            }
        }
        // one parameter: the first two metrics on one plot, the trade-off between them
        if let [(a, pa), (b, pb), ..] = lines.as_slice() {
            let title = format!("{a} and {b} over {} runs", pa.len());
            let png = plot::two_lines(&title, &axis(&plan.ranges[0]), (a, pa), (b, pb), (900, 600));
            out.push(self.write_png("plot_trade_off.png", png)?);
        }
        Ok(out)
    }

    /// Each done run's value of `metric` (none where it fell or has none) and whether it fell.
    fn metric_values(&self, metric: &str) -> Vec<(usize, Option<f64>, bool)> {
        self.rows
            .iter()
            .map(|(&run, line)| {
                let fell = cell(&self.header, line, Metric::Fell.name()).as_deref() == Some("true");
                let v = cell(&self.header, line, metric)
                    .and_then(|c| c.parse::<f64>().ok())
                    .filter(|v| v.is_finite() && !fell);
                (run, v, fell)
            })
            .collect()
    }

    /// Three parameters: a map of the last two per value of the first.
    fn draw_slices(
        &self,
        metric: &str,
        values: &[(usize, Option<f64>, bool)],
        first: &SweepRange,
        x: &SweepRange,
        y: &SweepRange,
    ) -> Result<Vec<PathBuf>, SweepError> {
        let mut out = Vec::new();
        for v0 in axis_values(first, first.n.unwrap_or(1)) {
            let cells = self.cells(values, (1, 2), |point| point[0] == v0);
            let p = first.id.param();
            let title = format!(
                "{metric} at {} = {} over {} runs",
                p.id,
                p.format(v0),
                cells.len()
            );
            let png = plot::heat_map(&title, &axis(x), &axis(y), metric, &cells, None, (900, 700));
            let name = format!("map_{metric}_{}_{}.png", p.id, plot::tick(v0));
            out.push(self.write_png(&name, png)?);
        }
        Ok(out)
    }

    /// The heat map's cells of the runs whose point passes `keep`: parameters `x` and `y` of
    /// the point as the cell's centre.
    fn cells(
        &self,
        values: &[(usize, Option<f64>, bool)],
        (x, y): (usize, usize),
        keep: impl Fn(&[f64]) -> bool,
    ) -> Vec<Cell> {
        values
            .iter()
            .filter(|&&(run, ..)| keep(&self.plan.points[run]))
            .map(|&(run, value, marked)| Cell {
                x: self.plan.points[run][x],
                y: self.plan.points[run][y],
                value,
                marked,
            })
            .collect()
    }

    /// Writes a drawn plot into the sweep's folder as `name`.
    fn write_png(
        &self,
        name: &str,
        png: Result<Vec<u8>, plot::PlotError>,
    ) -> Result<PathBuf, SweepError> {
        let png = png.map_err(|e| SweepError::Plan(e.to_string()))?;
        let path = self.dir.join(name);
        write_atomic(&path, &png)?;
        Ok(path)
    }
}

/// A plot's axis for a swept parameter: its id with the unit, log as swept.
fn axis(r: &SweepRange) -> Axis {
    let p = r.id.param();
    let unit = if p.unit.is_empty() || p.unit == "1" {
        String::new()
    } else {
        format!(" ({})", p.unit)
    };
    Axis {
        label: format!("{}{unit}", p.id),
        log: r.log,
    }
}

/// A run's `trace.csv` and `metrics.json` in `dir`.
pub(super) fn write_run(dir: &Path, r: &crate::headless::RunResult) -> Result<(), OutputError> {
    crate::output::prepare_out_dir(dir)?;
    let json = serde_json::to_string_pretty(&r.metrics).unwrap_or_default();
    write_atomic(
        &dir.join("trace.csv"),
        crate::headless::trace_csv(&r.trace).as_bytes(),
    )?;
    write_atomic(&dir.join("metrics.json"), json.as_bytes())
}

/// One CSV row: the run index, its values, every metric.
fn row(plan: &SweepPlan, run: usize, values: &RunValues) -> String {
    let mut cells = vec![run.to_string()];
    cells.extend(fmt_values(plan, run));
    cells.extend(values.csv_cells());
    cells.join(",")
}

/// `id = value unit, ...`, for errors.
pub fn describe(values: &[(ParamId, f64)]) -> String {
    values
        .iter()
        .map(|&(id, v)| format!("{} = {}", id.param().id, id.param().format(v)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// A `sweep.csv` read back (the window's sweep view): its parameters (the registry ids after
/// `run`), its metric columns, and each run's values. A flag reads as 0 or 1; an empty, text or
/// list cell as no value.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepTable {
    pub params: Vec<ParamId>,
    pub metrics: Vec<String>,
    /// Per run: its parameters' values and its metrics' (in the columns' order).
    pub rows: Vec<(Vec<f64>, Vec<Option<f64>>)>,
}

impl SweepTable {
    /// Reads `sweep.csv`'s text; a row cut short (a sweep interrupted while writing it) or with
    /// a parameter that is not a number is left out. No `run` column, no parameter column or no
    /// row is an error naming what is missing.
    pub fn parse(text: &str) -> Result<SweepTable, SweepError> {
        let bad = |m: &str| SweepError::Plan(format!("not a sweep.csv: {m}"));
        let mut lines = text.lines();
        let header = split_csv(lines.next().ok_or_else(|| bad("the file is empty"))?);
        if header.first().map(String::as_str) != Some("run") {
            return Err(bad("its first column is not `run`"));
        }
        let params: Vec<ParamId> = header[1..]
            .iter()
            .map_while(|h| registry::lookup(h))
            .collect();
        if params.is_empty() {
            return Err(bad("no registry parameter after `run`"));
        }
        let metrics: Vec<String> = header[1 + params.len()..].to_vec();
        let value = |c: &str| match c {
            "true" => Some(1.0),
            "false" => Some(0.0),
            c => c.parse::<f64>().ok(),
        };
        let rows: Vec<(Vec<f64>, Vec<Option<f64>>)> = lines
            .map(split_csv)
            .filter(|cells| cells.len() == header.len())
            .filter_map(|cells| {
                let values: Option<Vec<f64>> = cells[1..=params.len()]
                    .iter()
                    .map(|c| c.parse().ok())
                    .collect();
                let m = cells[1 + params.len()..].iter().map(|c| value(c)).collect();
                Some((values?, m))
            })
            .collect();
        if rows.is_empty() {
            return Err(bad("no whole row"));
        }
        Ok(SweepTable {
            params,
            metrics,
            rows,
        })
    }

    /// The distinct values of parameter `k`, in increasing order.
    pub fn levels(&self, k: usize) -> Vec<f64> {
        let mut v: Vec<f64> = self.rows.iter().map(|r| r.0[k]).collect();
        v.sort_by(f64::total_cmp);
        v.dedup();
        v
    }
}

/// Splits a CSV line at commas outside double quotes (the only quoting the rows use).
pub fn split_csv(line: &str) -> Vec<String> {
    let mut cells = vec![String::new()];
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '"' if quoted && chars.peek() == Some(&'"') => {
                chars.next();
                cells.last_mut().unwrap().push('"');
            }
            '"' => quoted = !quoted,
            ',' if !quoted => cells.push(String::new()),
            c => cells.last_mut().unwrap().push(c),
        }
    }
    cells
}

/// The cell of `column` in `line`, by the header.
fn cell(header: &str, line: &str, column: &str) -> Option<String> {
    let i = header.split(',').position(|h| h == column)?;
    split_csv(line).into_iter().nth(i)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn range(arg: &str) -> SweepRange {
        parse_range(arg).unwrap()
    }

    /// A sweep's CSV read back: the parameters from the header, flags as 0/1, an empty cell as
    /// no value, a cut last row left out; a file that is not one says why.
    #[test]
    fn a_sweep_csv_reads_back() {
        let text = "run,gains.lambda,gains.boundary_layer,fell,speed_error_max_abs_mps,note\n\
                    0,20,2,false,0.5,\"a, b\"\n\
                    1,40,2,true,,x\n\
                    2,20,4,false,0.25,y\n\
                    3,40";
        let t = SweepTable::parse(text).unwrap();
        let ids: Vec<&str> = t.params.iter().map(|p| p.param().id).collect();
        assert_eq!(ids, ["gains.lambda", "gains.boundary_layer"]);
        assert_eq!(t.metrics, ["fell", "speed_error_max_abs_mps", "note"]);
        assert_eq!(t.rows.len(), 3);
        assert_eq!(
            t.rows[0],
            (vec![20.0, 2.0], vec![Some(0.0), Some(0.5), None])
        );
        assert_eq!(t.rows[1].1, vec![Some(1.0), None, None]);
        assert_eq!(t.levels(0), [20.0, 40.0]);
        assert_eq!(t.levels(1), [2.0, 4.0]);
        for (bad, why) in [
            ("", "empty"),
            ("x,gains.lambda\n0,1", "`run`"),
            ("run,fell\n0,true", "no registry parameter"),
            ("run,gains.lambda,fell\n", "no whole row"),
        ] {
            let e = SweepTable::parse(bad).unwrap_err().to_string();
            assert!(e.contains(why), "{bad:?}: {e}");
        }
    }

    #[test]
    fn a_grid_varies_the_last_range_fastest_and_spaces_log_axes_geometrically() {
        let mut b = range("gains.boundary_layer=0.1..10:3");
        b.log = true;
        let plan = SweepPlan::grid(vec![range("gains.lambda=10..30:2"), b]).unwrap();
        assert_eq!(plan.points.len(), 6);
        assert_eq!(plan.points[0], vec![10.0, 0.1]);
        assert!((plan.points[1][1] - 1.0).abs() < 1e-12);
        assert_eq!(plan.points[5], vec![30.0, 10.0]);
    }

    #[test]
    fn latin_hypercube_samples_fill_every_stratum_once_and_repeat_with_the_seed() {
        let r = || vec![range("gains.lambda=10..110"), range("ground.mu=0.1..1.0")];
        let a = SweepPlan::latin_hypercube(r(), 10, 7).unwrap();
        assert_eq!(a, SweepPlan::latin_hypercube(r(), 10, 7).unwrap());
        assert_ne!(a, SweepPlan::latin_hypercube(r(), 10, 8).unwrap());
        let mut strata: Vec<usize> = a
            .points
            .iter()
            .map(|p| ((p[0] - 10.0) / 10.0).floor() as usize)
            .collect();
        strata.sort();
        assert_eq!(strata, (0..10).collect::<Vec<_>>());
    }

    #[test]
    fn bad_ranges_are_refused_with_their_reason() {
        let msg = |arg: &str| parse_range(arg).unwrap_err().to_string();
        assert!(msg("gains.lamda=1..2:3").contains("unknown parameter `gains.lamda`"));
        assert!(msg("gains.lambda=1..2:0").contains("not a whole number >= 1"));
        assert!(msg("gains.lambda=5..2:3").contains("above HI"));
        assert!(msg("ground.mu=0.1..50:3").contains("outside ground.mu's range"));
        assert!(msg("gains.lambda").contains("expected ID=LO..HI:N"));
    }

    #[test]
    fn csv_cells_split_outside_quotes() {
        assert_eq!(
            split_csv("1,\"a, \"\"b\"\"\",2"),
            vec!["1", "a, \"b\"", "2"]
        );
        assert_eq!(
            cell("run,x,fell", "3,0.5,true", "fell").as_deref(),
            Some("true")
        );
    }
}
