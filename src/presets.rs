//! Gain presets: the controller's tuning (every registry parameter marked `preset`: the gains
//! and the predictor's timing) as TOML in the scenario format's `[gains]` and `[slip]` tables,
//! so a preset can be pasted into a scenario and back. The predictor's friction belief
//! (`slip.mu`, `slip.eps`) belongs to the ground and stays with the scenario: loading a preset
//! on ice keeps the predictor's mu. The window saves and loads presets, and keeps the last used
//! values in [`last_used_path`]; `run --preset FILE` applies one.

use crate::registry::{self, ParamId, Settings};
use std::path::{Path, PathBuf};

/// A preset: values of some preset parameters (a file may give only a few).
#[derive(Debug, Clone, PartialEq)]
pub struct Preset {
    pub values: Vec<(ParamId, f64)>,
}

/// Why a preset could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum PresetError {
    #[error("cannot read preset {path}: {source}")]
    Read {
        path: String,
        source: std::io::Error,
    },
    #[error("cannot write preset {path}: {source}")]
    Write {
        path: String,
        source: std::io::Error,
    },
    #[error("preset {path}: {message}")]
    Parse { path: String, message: String },
}

impl Preset {
    /// Every preset parameter's value in `s`.
    pub fn of(s: &Settings) -> Self {
        Preset {
            values: ParamId::all()
                .filter(|id| id.param().preset)
                .map(|id| (id, s.get(id)))
                .collect(),
        }
    }

    /// Applies the preset to `s` with the registry's rules (`registry::set_all`); returns what
    /// changed.
    pub fn apply(&self, s: &mut Settings) -> Result<Vec<ParamId>, registry::FieldError> {
        Ok(registry::set_all(
            s,
            &self.values,
            registry::OutOfRange::Refuse,
        )?)
    }

    /// The preset as `--set` arguments (`gains.lambda=75.0`), for a scenario file.
    pub fn to_sets(&self) -> Vec<String> {
        self.values
            .iter()
            .map(|(id, v)| format!("{}={}", id.param().id, id.param().to_toml(*v)))
            .collect()
    }

    pub fn to_toml(&self) -> String {
        let mut root = toml::Table::new();
        for (id, v) in &self.values {
            let p = id.param();
            let (t, key) = p.table_key();
            let table = root
                .entry(t.to_string())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            if let toml::Value::Table(table) = table {
                table.insert(key.to_string(), p.to_toml(*v));
            }
        }
        format!(
            "# wlr-studio gain preset: the scenario format's [gains] and [slip] tables\n{}",
            toml::to_string(&root).unwrap_or_default()
        )
    }

    /// Parses and validates preset text (`path` names it in errors).
    pub fn from_toml(text: &str, path: &Path) -> Result<Self, PresetError> {
        let shown = path.display().to_string();
        let err = |message: String| PresetError::Parse {
            path: shown.clone(),
            message,
        };
        let table: toml::Table = text
            .parse()
            .map_err(|e: toml::de::Error| err(e.to_string().lines().next().unwrap_or("").into()))?;
        let mut values = Vec::new();
        let defaults = Settings::defaults(&crate::model::description::RobotDescription::paper());
        for (t, inner) in &table {
            let toml::Value::Table(inner) = inner else {
                return Err(err(format!("`{t}` is not a table")));
            };
            for (key, v) in inner {
                let id = format!("{t}.{key}");
                let pid = registry::lookup(&id)
                    .filter(|p| p.param().preset)
                    .ok_or_else(|| {
                        let known: Vec<&str> = registry::PARAMS
                            .iter()
                            .filter(|p| p.preset)
                            .map(|p| p.id)
                            .collect();
                        err(format!(
                            "`{id}` is not a preset value; a preset holds {}",
                            known.join(", ")
                        ))
                    })?;
                let x = pid.param().parse(v).map_err(|e| err(e.to_string()))?;
                pid.param()
                    .range
                    .check(pid.param().id, x)
                    .map_err(|e| err(e.to_string()))?;
                values.push((pid, x));
            }
        }
        // the values together must be a valid tuning (c0 <= M)
        let mut s = defaults;
        Preset {
            values: values.clone(),
        }
        .apply(&mut s)
        .map_err(|e| err(e.to_string()))?;
        registry::validate(&s).map_err(|e| err(e.to_string()))?;
        values.sort_by_key(|(id, _)| *id);
        Ok(Preset { values })
    }

    pub fn load(path: &Path) -> Result<Self, PresetError> {
        let text = std::fs::read_to_string(path).map_err(|source| PresetError::Read {
            path: path.display().to_string(),
            source,
        })?;
        Self::from_toml(&text, path)
    }

    /// Writes the preset through a temporary file and a rename.
    pub fn save(&self, path: &Path) -> Result<(), PresetError> {
        let err = |source| PresetError::Write {
            path: path.display().to_string(),
            source,
        };
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(err)?;
        }
        crate::output::write_atomic(path, self.to_toml().as_bytes())
            .map_err(|crate::output::OutputError::Io { source, .. }| err(source))
    }
}

/// Where the window keeps the last used values: `$WLR_STUDIO_STATE` if set, else
/// `$XDG_CONFIG_HOME/wlr-studio/last.toml` or `~/.config/wlr-studio/last.toml`.
pub fn last_used_path() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("WLR_STUDIO_STATE") {
        return Some(PathBuf::from(p));
    }
    let base = std::env::var_os("XDG_CONFIG_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".config")))?;
    Some(base.join("wlr-studio").join("last.toml"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::description::RobotDescription;

    fn settings() -> Settings {
        Settings::defaults(&RobotDescription::paper())
    }

    #[test]
    fn a_preset_round_trips_and_is_a_scenario_fragment() {
        let mut s = settings();
        registry::set(&mut s, registry::id("gains.lambda"), 60.0).unwrap();
        registry::set(&mut s, registry::id("gains.accel_feedforward"), 1.0).unwrap();
        let p = Preset::of(&s);
        let text = p.to_toml();
        assert!(
            text.contains("[gains]") && text.contains("[slip]"),
            "{text}"
        );
        let back = Preset::from_toml(&text, Path::new("p.toml")).unwrap();
        assert_eq!(back, p);
        // the same tables load as part of a scenario
        let scenario = format!(
            "name = \"x\"\nduration_s = 1.0\n[ground]\nmu = 0.15\n[reference]\nheight_m = 1.14\nsegments = [{{to_mps = 1.0, over_s = 1.0}}]\n{text}"
        );
        let sc = crate::scenario::Scenario::from_str(&scenario, Path::new("s.toml"), &[]).unwrap();
        assert_eq!(sc.settings.controller.gains.lambda, 60.0);
        assert!(sc.settings.controller.gains.accel_feedforward);
    }

    /// Every registry parameter marked `preset` is written and read back; the others are not
    /// part of a preset.
    #[test]
    fn every_preset_parameter_is_in_a_preset() {
        let s = settings();
        let p = Preset::of(&s);
        for id in ParamId::all() {
            let inside = p.values.iter().any(|(x, _)| *x == id);
            assert_eq!(inside, id.param().preset, "{}", id.param().id);
        }
    }

    #[test]
    fn loading_a_preset_keeps_the_predictors_mu() {
        // on ice, after the ground's mu: the predictor assumes 0.15
        let mut s = settings();
        registry::set(&mut s, registry::id("ground.mu"), 0.15).unwrap();
        let paper = Preset::load(Path::new("assets/presets/paper.toml")).unwrap();
        paper.apply(&mut s).unwrap();
        assert_eq!(s.controller.slip.mu, 0.15);
        assert!((s.controller.slip.eps - 0.03).abs() < 1e-12);
    }

    #[test]
    fn a_bad_preset_names_the_field() {
        let text = Preset::of(&settings())
            .to_toml()
            .replace("t_para_s = 1.8", "t_para_s = -1.0");
        let e = Preset::from_toml(&text, Path::new("p.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("slip.t_para_s") && e.contains("(0, 60]"), "{e}");
        let e = Preset::from_toml("[slip]\nmu = 0.3\n", Path::new("p.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("slip.mu") && e.contains("not a preset value"),
            "{e}"
        );
        let e = Preset::from_toml("[gains]\nc_max = 10.0\nc0 = 20.0\n", Path::new("p.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("gains.c0"), "{e}");
    }

    /// As `--set`s over a scenario, a preset gives the scenario the preset's values.
    #[test]
    fn a_preset_as_sets_reaches_a_scenario() {
        let mut s = settings();
        registry::set(&mut s, registry::id("gains.kp_z"), 5000.0).unwrap();
        registry::set(&mut s, registry::id("slip.enabled"), 0.0).unwrap();
        let sets = Preset::of(&s).to_sets();
        let text = "name = \"x\"\nduration_s = 1.0\n[ground]\nmu = 0.15\n[reference]\nheight_m = 1.14\nsegments = [{to_mps = 1.0, over_s = 1.0}]\n";
        let sc = crate::scenario::Scenario::from_str(text, Path::new("s.toml"), &sets).unwrap();
        assert_eq!(sc.settings.controller.gains.kp_z, 5000.0);
        assert!(!sc.settings.controller.slip.enabled);
        assert_eq!(
            sc.settings.controller.slip.mu, 0.15,
            "the scenario's ground stays"
        );
    }

    /// `assets/presets/paper.toml` holds the registry's defaults.
    #[test]
    fn the_shipped_preset_is_the_defaults() {
        let p = Preset::load(Path::new("assets/presets/paper.toml")).unwrap();
        assert_eq!(p, Preset::of(&settings()));
    }
}
