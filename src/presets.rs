//! Gain presets: every gain and slippage setting as a TOML file with the scenario format's
//! `[gains]` and `[slip]` tables, so a preset can be pasted into a scenario and back. The
//! window saves and loads them, and keeps the last used values in [`last_used_path`].

use crate::control::params::{Gains, RangeError, SlipParams};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The `[slip]` table as a preset writes it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SlipTable {
    pub enabled: bool,
    pub mu: f64,
    pub eps: f64,
    pub t_para: f64,
    pub blend_s: f64,
}

/// A preset file.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Preset {
    pub gains: Gains,
    pub slip: SlipTable,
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
    #[error("preset {path}: {source}")]
    Range { path: String, source: RangeError },
}

impl Preset {
    pub fn new(gains: Gains, slip: SlipParams) -> Self {
        Preset {
            gains,
            slip: SlipTable {
                enabled: slip.enabled,
                mu: slip.mu,
                eps: slip.eps,
                t_para: slip.t_para_s,
                blend_s: slip.blend_s,
            },
        }
    }

    pub fn slip_params(&self) -> SlipParams {
        SlipParams {
            enabled: self.slip.enabled,
            mu: self.slip.mu,
            eps: self.slip.eps,
            t_para_s: self.slip.t_para,
            blend_s: self.slip.blend_s,
        }
    }

    pub fn to_toml(&self) -> String {
        format!(
            "# wlr-studio gain preset: the scenario format's [gains] and [slip] tables\n{}",
            toml::to_string(self).unwrap_or_default()
        )
    }

    /// Parses and validates preset text (`path` names it in errors).
    pub fn from_toml(text: &str, path: &Path) -> Result<Self, PresetError> {
        let shown = path.display().to_string();
        let p: Preset = toml::from_str(text).map_err(|e| PresetError::Parse {
            path: shown.clone(),
            message: e.to_string().lines().next().unwrap_or("").to_string(),
        })?;
        p.gains
            .validate("gains")
            .map_err(|source| PresetError::Range {
                path: shown.clone(),
                source,
            })?;
        p.slip_params()
            .validate("slip")
            .map_err(|source| PresetError::Range {
                path: shown,
                source,
            })?;
        Ok(p)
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
        let tmp = path.with_extension("partial");
        std::fs::write(&tmp, self.to_toml()).map_err(err)?;
        std::fs::rename(&tmp, path).map_err(err)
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

    #[test]
    fn a_preset_round_trips_and_is_a_scenario_fragment() {
        let g = Gains {
            lambda: 60.0,
            ..Default::default()
        };
        let p = Preset::new(g, SlipParams::with_mu(0.15));
        let text = p.to_toml();
        assert!(text.contains("[gains]") && text.contains("[slip]"));
        let back = Preset::from_toml(&text, Path::new("p.toml")).unwrap();
        assert_eq!(back, p);
        // the same tables load as part of a scenario
        let scenario = format!(
            "name = \"x\"\nduration_s = 1.0\n[ground]\nmu = 0.15\n[reference]\nheight_m = 1.14\nsegments = [{{to_mps = 1.0, over_s = 1.0}}]\n{text}"
        );
        let s = crate::scenario::Scenario::from_str(&scenario, Path::new("s.toml"), &[]).unwrap();
        assert_eq!(s.controller.gains.lambda, 60.0);
    }

    #[test]
    fn a_bad_preset_names_the_field() {
        let p = Preset::new(Gains::default(), SlipParams::with_mu(0.15));
        let text = p.to_toml().replace("t_para = 1.8", "t_para = -1.0");
        let e = Preset::from_toml(&text, Path::new("p.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("slip.t_para") && e.contains("(0, 60]"), "{e}");
    }
}

#[cfg(test)]
mod shipped {
    use super::*;

    /// `assets/presets/paper.toml` holds the code's defaults.
    #[test]
    fn the_shipped_preset_is_the_defaults() {
        let p = Preset::load(Path::new("assets/presets/paper.toml")).unwrap();
        assert_eq!(p.gains, Gains::default());
        assert_eq!(p.slip_params(), SlipParams::with_mu(1.0));
    }
}
