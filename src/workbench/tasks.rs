//! The run specifications every backend executes and the results it hands back, one JSON line
//! each: what `sweep` and `tune` send out (`--emit-tasks`), what `wlr-studio run-batch` runs on
//! any machine, and what comes back (`--results`, the Ray driver's stream). The local backend
//! produces the same [`RunValues`] in process, so the CSV, the maps, the costs and the best
//! preset come from one code path whatever ran the runs.
//!
//! A task names its scenario file (absolute: every node must see it at that path, or on shared
//! storage), the preset and `--set` overrides applied to it, and the run's registry values;
//! numbers travel as strings in Rust's shortest round-trip form, so a value or a metric reads
//! back to the same bits (JSON parsers need not round floats exactly).
//!
//! A result line: `{"run": 3, "metrics": {...}}`, each run metric of the catalogue
//! ([`crate::metrics::run_metrics`]) as a string (a number), a boolean (a flag), `{"text":
//! ...}`, an array of strings (a list of times) or null (no value); or `{"run": 3, "error":
//! "..."}` for a run that could not be run.

use super::with_values;
use crate::metrics::{self, Metric, MetricSource, Metrics, Value};
use crate::presets::{Preset, PresetError};
use crate::registry::{self, OutOfRange, ParamId};
use crate::scenario::{Scenario, ScenarioError};
use serde_json::{json, Map, Value as Json};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

/// How a task's values that lie outside their allowed range are treated: refused (a sweep's
/// point) or clamped into it (a tune's candidate, whose c0 may exceed its M).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fit {
    Refuse,
    Clamp,
}

/// One run: a scenario file with its preset and overrides, and the run's registry values.
#[derive(Debug, Clone, PartialEq)]
pub struct Task {
    /// The run's index in its sweep or tune: results are matched by it.
    pub run: usize,
    pub scenario: PathBuf,
    pub preset: Option<PathBuf>,
    pub sets: Vec<String>,
    pub values: Vec<(ParamId, f64)>,
    pub fit: Fit,
    /// Where to write the run's `trace.csv` and `metrics.json` (a sweep's `--traces`).
    pub trace_dir: Option<PathBuf>,
}

/// Why a scenario with its preset and overrides cannot be loaded.
#[derive(Debug, thiserror::Error)]
pub enum BaseError {
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    #[error(transparent)]
    Preset(#[from] PresetError),
}

/// The scenario at `path` with `preset` (its values as `--set`s) and then `sets` applied:
/// what `run`, `sweep` and a task start from.
pub fn load_base(
    path: &Path,
    preset: Option<&Path>,
    sets: &[String],
) -> Result<Scenario, BaseError> {
    let mut all = match preset {
        Some(p) => Preset::load(p)?.to_sets(),
        None => Vec::new(),
    };
    all.extend(sets.iter().cloned());
    Ok(Scenario::load(path, &all)?)
}

/// What every run of a sweep or a tune starts from: a scenario file, a preset and overrides.
/// The paths are absolute, so a task means the same on any node that sees them.
#[derive(Debug, Clone, PartialEq)]
pub struct BaseSpec {
    pub scenario: PathBuf,
    pub preset: Option<PathBuf>,
    pub sets: Vec<String>,
}

impl BaseSpec {
    pub fn new(scenario: &Path, preset: Option<&Path>, sets: &[String]) -> BaseSpec {
        let abs = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
        BaseSpec {
            scenario: abs(scenario),
            preset: preset.map(abs),
            sets: sets.to_vec(),
        }
    }

    /// The scenario with the preset and the overrides applied.
    pub fn load(&self) -> Result<Scenario, BaseError> {
        load_base(&self.scenario, self.preset.as_deref(), &self.sets)
    }

    /// The task of run `run` with `values`.
    pub fn task(&self, run: usize, values: Vec<(ParamId, f64)>, fit: Fit) -> Task {
        Task {
            run,
            scenario: self.scenario.clone(),
            preset: self.preset.clone(),
            sets: self.sets.clone(),
            values,
            fit,
            trace_dir: None,
        }
    }
}

/// `base` with `values` applied by the registry's rules, refused or clamped into range.
pub fn apply_values(
    base: &Scenario,
    values: &[(ParamId, f64)],
    fit: Fit,
) -> Result<Scenario, registry::RangeError> {
    match fit {
        Fit::Refuse => with_values(base, values),
        Fit::Clamp => {
            let mut s = base.clone();
            registry::set_all(&mut s.settings, values, OutOfRange::Clamp)?;
            registry::validate(&s.settings)?;
            Ok(s)
        }
    }
}

/// A number as it travels: Rust's shortest form that parses back to the same bits.
fn num(v: f64) -> Json {
    Json::String(format!("{v}"))
}

fn parse_num(j: &Json, what: &str) -> Result<f64, String> {
    j.as_str()
        .and_then(|s| s.parse::<f64>().ok())
        .ok_or_else(|| format!("{what}: expected a number as a string, got {j}"))
}

impl Task {
    /// The task as one JSON line.
    pub fn to_json(&self) -> String {
        let values: Vec<Json> = self
            .values
            .iter()
            .map(|&(id, v)| json!([id.param().id, num(v)]))
            .collect();
        let mut o = Map::new();
        o.insert("run".into(), json!(self.run));
        o.insert(
            "scenario".into(),
            json!(self.scenario.display().to_string()),
        );
        if let Some(p) = &self.preset {
            o.insert("preset".into(), json!(p.display().to_string()));
        }
        o.insert("sets".into(), json!(self.sets));
        o.insert("values".into(), Json::Array(values));
        let fit = match self.fit {
            Fit::Refuse => "refuse",
            Fit::Clamp => "clamp",
        };
        o.insert("fit".into(), json!(fit));
        if let Some(d) = &self.trace_dir {
            o.insert("trace_dir".into(), json!(d.display().to_string()));
        }
        Json::Object(o).to_string()
    }

    /// Parses one line of a tasks file; the error names the field.
    pub fn from_json(line: &str) -> Result<Task, String> {
        let j: Json = serde_json::from_str(line).map_err(|e| format!("not JSON: {e}"))?;
        let field = |k: &str| j.get(k);
        let text = |k: &str| -> Result<Option<PathBuf>, String> {
            match field(k) {
                None | Some(Json::Null) => Ok(None),
                Some(Json::String(s)) => Ok(Some(PathBuf::from(s))),
                Some(other) => Err(format!("`{k}`: expected a path, got {other}")),
            }
        };
        let run = field("run")
            .and_then(Json::as_u64)
            .ok_or("`run`: expected a whole number >= 0")? as usize;
        let scenario = text("scenario")?.ok_or("`scenario`: missing")?;
        let sets = match field("sets") {
            None => Vec::new(),
            Some(Json::Array(a)) => a
                .iter()
                .map(|s| s.as_str().map(str::to_string))
                .collect::<Option<Vec<_>>>()
                .ok_or("`sets`: expected an array of KEY=VALUE strings")?,
            Some(other) => return Err(format!("`sets`: expected an array, got {other}")),
        };
        let mut values = Vec::new();
        if let Some(v) = field("values") {
            let pairs = v
                .as_array()
                .ok_or("`values`: expected [[ID, \"VALUE\"], ...]")?;
            for p in pairs {
                let (id, v) = match p.as_array().map(Vec::as_slice) {
                    Some([Json::String(id), v]) => (id, v),
                    _ => return Err(format!("`values`: expected [ID, \"VALUE\"], got {p}")),
                };
                let pid = registry::lookup(id)
                    .ok_or_else(|| format!("`values`: unknown parameter `{id}`"))?;
                values.push((pid, parse_num(v, &format!("`values` {id}"))?));
            }
        }
        let fit = match field("fit").and_then(Json::as_str) {
            None | Some("refuse") => Fit::Refuse,
            Some("clamp") => Fit::Clamp,
            Some(other) => return Err(format!("`fit`: `{other}`, expected refuse or clamp")),
        };
        Ok(Task {
            run,
            scenario,
            preset: text("preset")?,
            sets,
            values,
            fit,
            trace_dir: text("trace_dir")?,
        })
    }

    /// The task's scenario, loaded and with its values applied: the error says why not.
    pub fn scenario(&self) -> Result<Scenario, String> {
        let base = load_base(&self.scenario, self.preset.as_deref(), &self.sets)
            .map_err(|e| e.to_string())?;
        apply_values(&base, &self.values, self.fit).map_err(|e| e.to_string())
    }
}

/// Parses a tasks file's text (`name` in errors): one task per non-empty line; the error
/// names the line.
pub fn parse_tasks(text: &str, name: &str) -> Result<Vec<Task>, String> {
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| Task::from_json(l).map_err(|e| format!("{name} line {}: {e}", i + 1)))
        .collect()
}

/// The tasks as a file's text, one line each.
pub fn tasks_text(tasks: &[Task]) -> String {
    tasks.iter().map(|t| t.to_json() + "\n").collect()
}

/// Runs `tasks` here on `threads` threads (`run-batch`), calling `done` on this thread as each
/// finishes; a task interrupted by `stop` is not passed to it.
pub fn run_batch(
    tasks: Vec<Task>,
    threads: usize,
    stop: &AtomicBool,
    done: impl FnMut(usize, Outcome),
) -> Result<(), String> {
    let jobs = tasks.into_iter().map(|t| (t.run, t)).collect();
    super::run_pool_with(
        jobs,
        threads,
        stop,
        |_, t: Task, stop| run_task(&t, stop),
        done,
    )
}

/// A run's results as the workbench reads them: every run metric of the catalogue, in
/// [`metrics::run_metrics`] order.
#[derive(Debug, Clone, PartialEq)]
pub struct RunValues {
    values: Vec<(Metric, Value)>,
}

impl RunValues {
    pub fn of(m: &Metrics) -> RunValues {
        RunValues {
            values: metrics::run_metrics()
                .into_iter()
                .map(|k| (k, k.of(m)))
                .collect(),
        }
    }

    /// A run that could not be run: no value but the fault, which says why. Its `fell` has no
    /// value either, which marks the row as not done (a rerun runs it again).
    pub fn failed(message: &str) -> RunValues {
        RunValues {
            values: metrics::run_metrics()
                .into_iter()
                .map(|k| {
                    let v = if k == Metric::Fault {
                        Value::Text(format!("task failed: {message}"))
                    } else {
                        Value::Missing
                    };
                    (k, v)
                })
                .collect(),
        }
    }

    /// The values in order, as CSV cells.
    pub fn csv_cells(&self) -> impl Iterator<Item = String> + '_ {
        self.values.iter().map(|(_, v)| v.csv())
    }

    /// Whether the run fell (false for a failed task, which did not run).
    pub fn fell(&self) -> bool {
        self.metric(Metric::Fell) == Value::Flag(true)
    }

    fn to_json(&self) -> Json {
        let mut o = Map::new();
        for (k, v) in &self.values {
            let j = match v {
                Value::Number(x) => num(*x),
                Value::Flag(b) => Json::Bool(*b),
                Value::Text(t) => json!({ "text": t }),
                Value::List(l) => Json::Array(l.iter().map(|&x| num(x)).collect()),
                Value::Missing => Json::Null,
            };
            o.insert(k.name().into(), j);
        }
        Json::Object(o)
    }

    fn from_json(j: &Json) -> Result<RunValues, String> {
        let o = j.as_object().ok_or("`metrics`: expected an object")?;
        let values = metrics::run_metrics()
            .into_iter()
            .map(|k| {
                let name = k.name();
                let v = match o.get(name) {
                    None => return Err(format!("`metrics`: `{name}` missing")),
                    Some(Json::Null) => Value::Missing,
                    Some(Json::Bool(b)) => Value::Flag(*b),
                    Some(n @ Json::String(_)) => Value::Number(parse_num(n, name)?),
                    Some(Json::Array(a)) => Value::List(
                        a.iter()
                            .map(|x| parse_num(x, name))
                            .collect::<Result<_, _>>()?,
                    ),
                    Some(Json::Object(t)) => match t.get("text").and_then(Json::as_str) {
                        Some(s) => Value::Text(s.to_string()),
                        None => return Err(format!("`{name}`: expected {{\"text\": ...}}")),
                    },
                    Some(other) => return Err(format!("`{name}`: unexpected {other}")),
                };
                Ok((k, v))
            })
            .collect::<Result<_, _>>()?;
        Ok(RunValues { values })
    }
}

impl MetricSource for RunValues {
    fn metric(&self, k: Metric) -> Value {
        self.values
            .iter()
            .find(|(m, _)| *m == k)
            .map_or(Value::Missing, |(_, v)| v.clone())
    }
}

/// What became of one task: its results, or why it could not be run.
pub type Outcome = Result<RunValues, String>;

/// A result as one JSON line.
pub fn result_line(run: usize, outcome: &Outcome) -> String {
    match outcome {
        Ok(v) => json!({ "run": run, "metrics": v.to_json() }).to_string(),
        Err(e) => json!({ "run": run, "error": e }).to_string(),
    }
}

/// Parses a result line: the run and its outcome.
pub fn parse_result(line: &str) -> Result<(usize, Outcome), String> {
    let j: Json = serde_json::from_str(line).map_err(|e| format!("not JSON: {e}"))?;
    let run = j
        .get("run")
        .and_then(Json::as_u64)
        .ok_or("`run`: expected a whole number >= 0")? as usize;
    if let Some(e) = j.get("error") {
        let e = e.as_str().map_or_else(|| e.to_string(), str::to_string);
        return Ok((run, Err(e)));
    }
    let m = j.get("metrics").ok_or("neither `metrics` nor `error`")?;
    Ok((run, Ok(RunValues::from_json(m)?)))
}

/// Reads results files (`--results`): the outcome of each run they hold (a later line for the
/// same run wins); the error names the file and line.
pub fn read_results(paths: &[PathBuf]) -> Result<Vec<(usize, Outcome)>, String> {
    let mut out = Vec::new();
    for path in paths {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        for (i, line) in text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty())
        {
            out.push(
                parse_result(line)
                    .map_err(|e| format!("{} line {}: {e}", path.display(), i + 1))?,
            );
        }
    }
    Ok(out)
}

/// Runs one task here: loads it, runs it (writing its trace when it asks), and returns its
/// results; None when `stop` interrupted it.
pub fn run_task(task: &Task, stop: &AtomicBool) -> Option<Outcome> {
    let scenario = match task.scenario() {
        Ok(s) => s,
        Err(e) => return Some(Err(e)),
    };
    run_scenario(scenario, task.trace_dir.as_deref(), stop)
}

/// Runs a prepared scenario (writing its trace to `trace_dir` when given); None when `stop`
/// interrupted it.
pub fn run_scenario(s: Scenario, trace_dir: Option<&Path>, stop: &AtomicBool) -> Option<Outcome> {
    let Some(dir) = trace_dir else {
        let m = crate::headless::simulate_metrics(s, stop);
        return (!m.interrupted).then(|| Ok(RunValues::of(&m)));
    };
    let r = crate::headless::simulate_until(s, stop, |_, _| {});
    if r.metrics.interrupted {
        return None;
    }
    Some(
        super::sweep::write_run(dir, &r)
            .map(|_| RunValues::of(&r.metrics))
            .map_err(|e| e.to_string()),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn id(name: &str) -> ParamId {
        registry::lookup(name).unwrap()
    }

    fn task() -> Task {
        Task {
            run: 7,
            scenario: PathBuf::from("/abs/scenarios/paper_velocity.toml"),
            preset: Some(PathBuf::from("/abs/presets/tuned.toml")),
            sets: vec![
                "duration_s=3".into(),
                "ground.patch=[{from_m=1.0,to_m=2.0,mu=0.2}]".into(),
            ],
            // values whose shortest decimal forms need all 17 digits, or none
            values: vec![
                (id("gains.lambda"), 0.1 + 0.2),
                (id("gains.boundary_layer"), 1e-300),
                (id("gains.kp_z"), -0.0),
                (id("gains.kp_pitch"), 123456.78901234567),
            ],
            fit: Fit::Clamp,
            trace_dir: Some(PathBuf::from("/abs/out/runs/7")),
        }
    }

    #[test]
    fn a_task_reads_back_to_the_same_bits() {
        let t = task();
        let back = Task::from_json(&t.to_json()).unwrap();
        assert_eq!(back, t);
        for ((_, a), (_, b)) in t.values.iter().zip(&back.values) {
            assert_eq!(a.to_bits(), b.to_bits());
        }
        // the defaults: no preset, no sets, refuse, no trace
        let minimal = r#"{"run": 0, "scenario": "/s.toml"}"#;
        let m = Task::from_json(minimal).unwrap();
        assert_eq!(
            (m.preset, m.sets.len(), m.fit, m.trace_dir),
            (None, 0, Fit::Refuse, None)
        );
    }

    #[test]
    fn a_bad_task_names_its_field() {
        for (line, field) in [
            ("[1, 2]", "`run`"),
            (r#"{"run": -1, "scenario": "/s"}"#, "`run`"),
            (r#"{"run": 1}"#, "`scenario`"),
            (r#"{"run": 1, "scenario": 3}"#, "`scenario`"),
            (r#"{"run": 1, "scenario": "/s", "sets": "a=1"}"#, "`sets`"),
            (
                r#"{"run": 1, "scenario": "/s", "values": [["gains.lamda", "3"]]}"#,
                "gains.lamda",
            ),
            (
                r#"{"run": 1, "scenario": "/s", "values": [["gains.lambda", 3]]}"#,
                "gains.lambda",
            ),
            (r#"{"run": 1, "scenario": "/s", "fit": "squeeze"}"#, "`fit`"),
            ("not json", "not JSON"),
        ] {
            let e = Task::from_json(line).unwrap_err();
            assert!(e.contains(field), "{line}: {e}");
        }
        let e = parse_tasks(
            "\n{\"run\": 0, \"scenario\": \"/s\"}\n{\"run\": 1}\n",
            "t.jsonl",
        )
        .unwrap_err();
        assert!(e.starts_with("t.jsonl line 3: `scenario`"), "{e}");
    }

    #[test]
    fn results_read_back_to_the_same_values_and_cells() {
        let s = Scenario::load(
            Path::new("assets/scenarios/paper_ice.toml"),
            &["duration_s=1.5".into()],
        )
        .unwrap();
        let m = crate::headless::simulate_metrics(s, &AtomicBool::new(false));
        let v = RunValues::of(&m);
        // every kind of value: numbers, flags, a list, missing ones
        assert!(matches!(v.metric(Metric::Fell), Value::Flag(false)));
        assert!(matches!(v.metric(Metric::ReplanTimes), Value::List(ref l) if l.len() == 1));
        assert_eq!(v.metric(Metric::TargetReached), Value::Missing);
        let line = result_line(3, &Ok(v.clone()));
        let (run, back) = parse_result(&line).unwrap();
        assert_eq!(run, 3);
        let back = back.unwrap();
        assert_eq!(back, v);
        assert_eq!(
            back.csv_cells().collect::<Vec<_>>(),
            v.csv_cells().collect::<Vec<_>>()
        );
        // a failed run: only its fault, and no `fell` (a rerun runs it again)
        let failed = RunValues::failed("gains.kp_z = NaN is out of range");
        let (_, f) = parse_result(&result_line(4, &Err("boom".into()))).unwrap();
        assert_eq!(f, Err("boom".to_string()));
        assert!(!failed.fell());
        assert_eq!(failed.metric(Metric::Fell), Value::Missing);
        assert!(matches!(failed.metric(Metric::Fault), Value::Text(t) if t.contains("kp_z")));
        // a line that lacks a metric is refused with its name
        let cut = line.replace("\"fell\":false,", "");
        assert!(parse_result(&cut).unwrap_err().contains("`fell`"));
    }
}
