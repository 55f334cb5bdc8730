//! A window session recorded so that it replays: the settings at its start (the scenario as
//! it was at the last reset or load) and what the user did since, each as an event at the
//! simulated time it took effect (a push, the drag's force as it changed, a slider or a
//! preset's values, the friction patches, a speed plan, the steering, a NaN injected). Saved,
//! it is a scenario file: `wlr-studio run FILE` steps the same ticks with the same inputs, and
//! so gives the window's trace bit for bit (the window's real-time pacing never enters the
//! physics: the live thread steps whole control ticks, and every command takes effect between
//! two of them).
//!
//! Where the replay can differ: a user's value set on the very tick a scripted `set` of the
//! scenario fires, both acting on related values, replays with the user's first (as it was
//! live), which holds only when the scripted event's time is on the tick grid (a time between
//! two ticks sorts before the user's).

use crate::events::{Action, Event};
use crate::registry::{Apply, ParamId, Settings};
use crate::scenario::Scenario;
use std::path::Path;

/// Rounds of writing the values that differ and reading the file back (`scenario_toml`): one
/// for a value, one more for a default that depends on another value; more never happened.
const MAX_ROUNDS: usize = 4;

/// A session's record since its start.
#[derive(Debug, Clone)]
pub struct Recording {
    /// The settings at the start (their own scripted events included).
    start: Settings,
    /// The user's actions, in the order they took effect.
    events: Vec<Event>,
}

/// Why a recording could not be saved.
#[derive(Debug, thiserror::Error)]
pub enum RecordingError {
    #[error("cannot read {path}, the scenario the session started from: {message}")]
    Source { path: String, message: String },
    #[error(transparent)]
    Output(#[from] crate::output::OutputError),
}

impl Recording {
    /// A record starting now from `start`, with what is held at the start (a drag's force, a
    /// steer) as its first events.
    pub fn start(start: &Settings, held: Vec<Action>) -> Recording {
        Recording {
            start: start.clone(),
            events: held
                .into_iter()
                .map(|action| Event { at_s: 0.0, action })
                .collect(),
        }
    }

    /// `action` took effect before the tick at `at_s`.
    pub fn add(&mut self, at_s: f64, action: Action) {
        self.events.push(Event { at_s, action });
    }

    /// The values `changed` now have in `settings`, as `set` events at `at_s`: those that
    /// apply while running (one that applies at reset changes nothing until the next start,
    /// whose settings carry it).
    pub fn add_sets(&mut self, at_s: f64, settings: &Settings, changed: &[ParamId]) {
        for &id in changed {
            if id.param().apply != Apply::Reset {
                self.add(
                    at_s,
                    Action::Set {
                        id,
                        to: settings.get(id),
                    },
                );
            }
        }
    }

    /// How many actions were recorded.
    pub fn len(&self) -> usize {
        self.events.len()
    }

    /// Whether nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.events.is_empty()
    }

    /// The scenario file that replays the session up to `end_s` (the ticks before it): the
    /// file it started from, with the values that differed at the start, `duration_s` =
    /// `end_s`, and the user's events before the scenario's own (so that on a tick they share,
    /// the user's come first, as they did live); a push running past the end is cut there.
    /// `to_dir` is the folder it will be written into: the robot's `urdf` and `[robot]
    /// package_paths`, relative to the scenario's folder, are rewritten relative to it.
    pub fn scenario_toml(
        &self,
        scenario: &Scenario,
        end_s: f64,
        to_dir: &Path,
    ) -> Result<String, RecordingError> {
        let source = &scenario.source;
        let failed = |message: String| RecordingError::Source {
            path: source.display().to_string(),
            message,
        };
        let text = std::fs::read_to_string(source).map_err(|e| failed(e.to_string()))?;
        let mut table: toml::Table = text
            .parse()
            .map_err(|e: toml::de::Error| failed(e.to_string()))?;
        let start = &self.start;
        // the values that differ from what the file gives, until none does: a default can
        // depend on another value (the realistic sensor profile's noise), so a value equal to
        // the first file's may differ once another is written
        for round in 0..=MAX_ROUNDS {
            let text = toml::to_string(&table).map_err(|e| failed(e.to_string()))?;
            let file = Scenario::from_str(&text, source, &[]).map_err(|e| failed(e.to_string()))?;
            let mut differed = false;
            if round == MAX_ROUNDS {
                // one more read: whether the last round's values read back
                differed = ParamId::all()
                    .any(|id| start.get(id).to_bits() != file.settings.get(id).to_bits());
                if differed {
                    return Err(failed(
                        "its values do not read back the same from a file".into(),
                    ));
                }
                break;
            }
            for id in ParamId::all() {
                let (now, then) = (start.get(id), file.settings.get(id));
                if now.to_bits() != then.to_bits() {
                    let p = id.param();
                    put(&mut table, p.id, p.to_toml(now));
                    differed = true;
                }
            }
            let plan = &start.controller.reference.segments;
            if *plan != file.settings.controller.reference.segments {
                let v = toml::Value::try_from(plan).map_err(|e| failed(e.to_string()))?;
                put(&mut table, "reference.segments", v);
                differed = true;
            }
            if start.ground.patches != file.settings.ground.patches {
                let v = toml::Value::try_from(&start.ground.patches)
                    .map_err(|e| failed(e.to_string()))?;
                put(&mut table, "ground.patch", v);
                differed = true;
            }
            if !differed {
                break;
            }
        }
        if end_s > 0.0 {
            put(&mut table, "duration_s", toml::Value::Float(end_s));
        }
        self.put_events(&mut table, end_s);
        let from_dir = source.parent().unwrap_or(Path::new("."));
        rebase_robot_paths(&mut table, from_dir, to_dir);
        let header = format!(
            "# A window session recorded from {} (0 to {end_s} s, {} actions of the user's).\n\
             # `wlr-studio run THIS_FILE` replays it tick for tick.\n\n",
            source.display(),
            self.events.len()
        );
        Ok(header + &toml::to_string(&table).map_err(|e| failed(e.to_string()))?)
    }

    /// The user's events, then the scenario's own, before `end_s` as `[[events]]` (none
    /// where there are none).
    fn put_events(&self, table: &mut toml::Table, end_s: f64) {
        let events: Vec<toml::Value> = self
            .events
            .iter()
            .chain(&self.start.events)
            .filter(|e| e.at_s < end_s)
            .map(|e| toml::Value::Table(cut_at(e, end_s).to_toml()))
            .collect();
        table.remove("events");
        if !events.is_empty() {
            table.insert("events".into(), toml::Value::Array(events));
        }
    }

    /// Writes [`Recording::scenario_toml`] to `path`, whole or not at all.
    pub fn save(&self, scenario: &Scenario, end_s: f64, path: &Path) -> Result<(), RecordingError> {
        let dir = path.parent().filter(|d| !d.as_os_str().is_empty());
        if let Some(dir) = dir {
            // its folder made as an output folder is (`out/` by default)
            crate::output::prepare_out_dir(dir)?;
        }
        let text = self.scenario_toml(scenario, end_s, dir.unwrap_or(Path::new(".")))?;
        crate::output::write_atomic(path, text.as_bytes())?;
        Ok(())
    }
}

/// The scenario's `urdf` and `[robot] package_paths` (relative to `from`, the folder of the
/// file they were read from) made relative to `to`, the folder of the file being written, so
/// that it names the same robot from there; absolute paths stay, and a path that cannot be
/// resolved becomes absolute.
fn rebase_robot_paths(table: &mut toml::Table, from: &Path, to: &Path) {
    let rebase = |v: &mut toml::Value| {
        if let Some(p) = v.as_str().map(Path::new).filter(|p| p.is_relative()) {
            let target = from.join(p);
            let rebased = crate::output::relative_path(to, &target).unwrap_or_else(|_| {
                let absolute = std::path::absolute(&target).unwrap_or(target);
                absolute.display().to_string()
            });
            *v = toml::Value::String(rebased);
        }
    };
    if let Some(u) = table.get_mut("urdf") {
        rebase(u);
    }
    let paths = table
        .get_mut("robot")
        .and_then(|r| r.as_table_mut())
        .and_then(|r| r.get_mut("package_paths"))
        .and_then(|p| p.as_array_mut());
    for p in paths.into_iter().flatten() {
        rebase(p);
    }
}

/// `e` with a push that runs past `end_s` cut there (the file's checks ask a push to end
/// within the run; the ticks after the end are not stepped).
fn cut_at(e: &Event, end_s: f64) -> Event {
    match e.action {
        Action::Push { force_n, for_s } if e.at_s + for_s > end_s => Event {
            at_s: e.at_s,
            action: Action::Push {
                force_n,
                for_s: end_s - e.at_s,
            },
        },
        _ => e.clone(),
    }
}

/// Sets the dotted `key` (`gains.lambda`) of `table` to `value`, making the tables on the way.
fn put(table: &mut toml::Table, key: &str, value: toml::Value) {
    let mut parts: Vec<&str> = key.split('.').collect();
    let last = parts.pop().unwrap_or(key);
    let mut cur = table;
    for part in parts {
        let entry = cur
            .entry(part.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        if !entry.is_table() {
            *entry = toml::Value::Table(toml::Table::new());
        }
        cur = entry.as_table_mut().expect("made a table just above");
    }
    cur.insert(last.to_string(), value);
}
