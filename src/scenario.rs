//! Scenario files (TOML): the robot, the ground, the reference, the gains and the slippage
//! settings of one run, with `--set key=value` overrides. Every key is documented in the
//! README; anything unknown, mistyped or out of range is an error naming the field and the
//! allowed range, found before anything runs or is written.

use crate::control::params::{
    Gains, Range, RangeError, SlipParams, DEFAULT_EPS_FRACTION_OF_MU, DEFAULT_T_PARA_S,
};
use crate::control::trajectory::Segment;
use crate::control::{ControllerConfig, ReferenceParams};
use crate::model::description::{DescriptionError, RobotDescription, RobotOverrides};
use crate::sim::{FrictionPatch, Ground, SimParams};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// Why a scenario cannot run.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    #[error("cannot read scenario {path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("scenario {path} is not valid TOML: {message}")]
    Syntax { path: String, message: String },
    #[error("scenario {path}: field `{field}`: {message}")]
    Field {
        path: String,
        field: String,
        message: String,
    },
    #[error("scenario {path}: {0}", path = .1)]
    Range(RangeError, String),
    #[error("--set {arg}: {message}")]
    Set { arg: String, message: String },
    #[error(transparent)]
    Robot(#[from] DescriptionError),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    name: String,
    duration_s: f64,
    /// URDF path, relative to the scenario file; default: the shipped `assets/wlr.urdf`.
    urdf: Option<String>,
    #[serde(default)]
    robot: RobotTable,
    ground: GroundTable,
    reference: ReferenceTable,
    #[serde(default)]
    gains: Gains,
    #[serde(default)]
    slip: SlipTable,
    #[serde(default)]
    sim: SimTable,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RobotTable {
    torso_mass_kg: Option<f64>,
    thigh_mass_kg: Option<f64>,
    crus_mass_kg: Option<f64>,
    wheel_mass_kg: Option<f64>,
    thigh_length_m: Option<f64>,
    crus_length_m: Option<f64>,
    wheel_radius_m: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct GroundTable {
    mu: f64,
    #[serde(default)]
    patch: Vec<FrictionPatch>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ReferenceTable {
    height_m: f64,
    segments: Vec<Segment>,
    leg_reach_m: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct SlipTable {
    enabled: bool,
    eps: Option<f64>,
    t_para: f64,
    mu: Option<f64>,
    blend_s: f64,
}

impl Default for SlipTable {
    fn default() -> Self {
        SlipTable {
            enabled: true,
            eps: None,
            t_para: DEFAULT_T_PARA_S,
            mu: None,
            blend_s: crate::control::trajectory::DEFAULT_BLEND_S,
        }
    }
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct SimTable {
    dt_s: Option<f64>,
    solver_iterations: Option<usize>,
    pgs_iterations: Option<usize>,
    warmstart_joints: Option<bool>,
}

/// A validated scenario, ready to run.
#[derive(Debug, Clone)]
pub struct Scenario {
    pub name: String,
    pub duration_s: f64,
    pub description: RobotDescription,
    pub ground: Ground,
    pub controller: ControllerConfig,
    pub sim: SimParams,
    /// Where it was read from.
    pub source: PathBuf,
}

/// The leg reach L_max of Eq. 30 as a fraction of L1 + L2, when not given.
pub const DEFAULT_LEG_REACH_FRACTION: f64 = 0.95;

impl Scenario {
    /// Reads `path` and applies `sets` (each `key=value`, value in TOML syntax).
    pub fn load(path: &Path, sets: &[String]) -> Result<Scenario, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io {
            path: path.display().to_string(),
            source,
        })?;
        Self::from_str(&text, path, sets)
    }

    /// Parses scenario text; `path` names it in errors and anchors a relative `urdf`.
    pub fn from_str(text: &str, path: &Path, sets: &[String]) -> Result<Scenario, ScenarioError> {
        let shown = path.display().to_string();
        let mut table: toml::Table =
            text.parse()
                .map_err(|e: toml::de::Error| ScenarioError::Syntax {
                    path: shown.clone(),
                    message: e.to_string().trim().replace('\n', " "),
                })?;
        for arg in sets {
            apply_set(&mut table, arg)?;
        }
        let file: ScenarioFile = serde_path_to_error::deserialize(toml::Value::Table(table))
            .map_err(|e| {
                let field = e.path().to_string();
                ScenarioError::Field {
                    path: shown.clone(),
                    field,
                    message: e
                        .into_inner()
                        .to_string()
                        .lines()
                        .next()
                        .unwrap_or("")
                        .trim()
                        .to_string(),
                }
            })?;
        file.validate(path)
            .map_err(|e| ScenarioError::Range(e, shown.clone()))?;
        let description = match &file.urdf {
            Some(u) => {
                let p = path.parent().unwrap_or(Path::new(".")).join(u);
                RobotDescription::from_urdf_file(&p)?
            }
            None => RobotDescription::paper(),
        };
        let r = &file.robot;
        let description = description.with_overrides(&RobotOverrides {
            torso_mass_kg: r.torso_mass_kg,
            thigh_mass_kg: r.thigh_mass_kg,
            crus_mass_kg: r.crus_mass_kg,
            wheel_mass_kg: r.wheel_mass_kg,
            thigh_length_m: r.thigh_length_m,
            crus_length_m: r.crus_length_m,
            wheel_radius_m: r.wheel_radius_m,
        })?;
        let leg = &description.legs[0];
        let reach = leg.thigh_length_m() + leg.crus_length_m();
        let rr = leg.wheel_radius_m();
        let z1 = leg.hip_in_torso_m.z;
        let err = |e: RangeError| ScenarioError::Range(e, shown.clone());
        // The torso's CoM must be reachable: between a deep crouch and straight legs.
        Range::open_min(rr + 0.2 * reach - z1, rr + 0.999 * reach - z1)
            .check("reference.height_m", file.reference.height_m)
            .map_err(err)?;
        let leg_reach_m = file
            .reference
            .leg_reach_m
            .unwrap_or(DEFAULT_LEG_REACH_FRACTION * reach);
        Range::open_min(0.2 * reach, reach)
            .check("reference.leg_reach_m", leg_reach_m)
            .map_err(err)?;
        let mu_assumed = file.slip.mu.unwrap_or(file.ground.mu);
        let slip = SlipParams {
            enabled: file.slip.enabled,
            mu: mu_assumed,
            eps: file
                .slip
                .eps
                .unwrap_or(DEFAULT_EPS_FRACTION_OF_MU * mu_assumed),
            t_para_s: file.slip.t_para,
            blend_s: file.slip.blend_s,
        };
        slip.validate("slip").map_err(err)?;
        let defaults = SimParams::default();
        Ok(Scenario {
            name: file.name,
            duration_s: file.duration_s,
            description,
            ground: Ground {
                mu: file.ground.mu,
                patches: file.ground.patch,
            },
            controller: ControllerConfig {
                gains: file.gains,
                slip,
                reference: ReferenceParams {
                    height_m: file.reference.height_m,
                    segments: file.reference.segments,
                    leg_reach_m,
                },
            },
            sim: SimParams {
                dt_s: file.sim.dt_s.unwrap_or(defaults.dt_s),
                solver_iterations: file
                    .sim
                    .solver_iterations
                    .unwrap_or(defaults.solver_iterations),
                pgs_iterations: file.sim.pgs_iterations.unwrap_or(defaults.pgs_iterations),
                warmstart_joints: file
                    .sim
                    .warmstart_joints
                    .unwrap_or(defaults.warmstart_joints),
            },
            source: path.to_path_buf(),
        })
    }

    /// The largest |speed| the reference asks for (m/s).
    pub fn peak_reference_speed_mps(&self) -> f64 {
        self.controller
            .reference
            .segments
            .iter()
            .map(|s| s.to_mps.abs())
            .fold(0.0, f64::max)
    }

    /// The last segment's target speed (m/s).
    pub fn final_target_mps(&self) -> f64 {
        self.controller
            .reference
            .segments
            .last()
            .map_or(0.0, |s| s.to_mps)
    }
}

impl ScenarioFile {
    fn validate(&self, _path: &Path) -> Result<(), RangeError> {
        Range::open_min(0.0, 3600.0).check("duration_s", self.duration_s)?;
        let r = &self.robot;
        for (name, v) in [
            ("robot.torso_mass_kg", r.torso_mass_kg),
            ("robot.thigh_mass_kg", r.thigh_mass_kg),
            ("robot.crus_mass_kg", r.crus_mass_kg),
            ("robot.wheel_mass_kg", r.wheel_mass_kg),
        ] {
            if let Some(v) = v {
                Range::open_min(0.0, 10000.0).check(name, v)?;
            }
        }
        for (name, v) in [
            ("robot.thigh_length_m", r.thigh_length_m),
            ("robot.crus_length_m", r.crus_length_m),
            ("robot.wheel_radius_m", r.wheel_radius_m),
        ] {
            if let Some(v) = v {
                Range::open_min(0.0, 10.0).check(name, v)?;
            }
        }
        Range::open_min(0.0, 10.0).check("ground.mu", self.ground.mu)?;
        for (i, p) in self.ground.patch.iter().enumerate() {
            Range::open_min(0.0, 10.0).check(&format!("ground.patch[{i}].mu"), p.mu)?;
            Range::closed(-1e6, 1e6).check(&format!("ground.patch[{i}].from_m"), p.from_m)?;
            Range::closed(p.from_m, 1e6)
                .check(&format!("ground.patch[{i}].to_m (>= from_m)"), p.to_m)?;
        }
        if self.reference.segments.is_empty() {
            return Err(RangeError {
                field: "reference.segments".into(),
                value: "[]".into(),
                range: "a list of at least one { to_mps, over_s }".into(),
            });
        }
        for (i, s) in self.reference.segments.iter().enumerate() {
            Range::closed(-20.0, 20.0)
                .check(&format!("reference.segments[{i}].to_mps"), s.to_mps)?;
            Range::open_min(0.0, 3600.0)
                .check(&format!("reference.segments[{i}].over_s"), s.over_s)?;
        }
        self.gains.validate("gains")?;
        if let Some(mu) = self.slip.mu {
            Range::open_min(0.0, 10.0).check("slip.mu", mu)?;
        }
        if let Some(dt) = self.sim.dt_s {
            Range::closed(1e-4, 0.01).check("sim.dt_s", dt)?;
        }
        if let Some(n) = self.sim.solver_iterations {
            Range::closed(1.0, 64.0).check("sim.solver_iterations", n as f64)?;
        }
        if let Some(n) = self.sim.pgs_iterations {
            Range::closed(1.0, 64.0).check("sim.pgs_iterations", n as f64)?;
        }
        Ok(())
    }
}

/// Applies one `--set key=value` to the parsed table. The key is dotted (`ground.mu`,
/// `duration_s`); the value is TOML (`0.3`, `false`, `[{to_mps=3.0,over_s=2.0}]`).
fn apply_set(table: &mut toml::Table, arg: &str) -> Result<(), ScenarioError> {
    let set_err = |message: String| ScenarioError::Set {
        arg: arg.to_string(),
        message,
    };
    let (key, value) = arg
        .split_once('=')
        .ok_or_else(|| set_err("expected KEY=VALUE, e.g. ground.mu=0.3".into()))?;
    let key = key.trim();
    if key.is_empty() || key.split('.').any(|k| k.is_empty()) {
        return Err(set_err(format!("`{key}` is not a dotted key")));
    }
    let parsed: toml::Table = format!("v = {value}").parse().map_err(|_| {
        set_err(format!(
            "`{value}` is not a TOML value (strings need quotes)"
        ))
    })?;
    let value = parsed["v"].clone();
    let parts: Vec<&str> = key.split('.').collect();
    let mut cur = table;
    for part in &parts[..parts.len() - 1] {
        let entry = cur
            .entry(part.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        cur = entry
            .as_table_mut()
            .ok_or_else(|| set_err(format!("`{part}` is not a table")))?;
    }
    cur.insert(parts[parts.len() - 1].to_string(), value);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const MIN: &str = r#"
name = "t"
duration_s = 2.0
[ground]
mu = 1.0
[reference]
height_m = 1.14
segments = [ { to_mps = 1.0, over_s = 1.0 } ]
"#;

    fn load(text: &str, sets: &[&str]) -> Result<Scenario, ScenarioError> {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        Scenario::from_str(text, Path::new("t.toml"), &sets)
    }

    #[test]
    fn defaults_fill_what_is_left_out() {
        let s = load(MIN, &[]).unwrap();
        assert_eq!(s.controller.gains, Gains::default());
        assert!(s.controller.slip.enabled);
        assert!((s.controller.slip.eps - 0.2).abs() < 1e-12);
        assert_eq!(s.sim.dt_s, 0.001);
        assert!((s.controller.reference.leg_reach_m - 0.95).abs() < 1e-12);
    }

    #[test]
    fn set_overrides_nested_and_top_level_keys() {
        let s = load(
            MIN,
            &[
                "ground.mu=0.15",
                "duration_s=3",
                "reference.segments=[{to_mps=3.0,over_s=2.0}]",
                "slip.enabled=false",
                "robot.torso_mass_kg=30",
            ],
        )
        .unwrap();
        assert_eq!(s.ground.mu, 0.15);
        assert_eq!(s.duration_s, 3.0);
        assert_eq!(
            s.controller.reference.segments,
            vec![Segment {
                to_mps: 3.0,
                over_s: 2.0
            }]
        );
        assert!(!s.controller.slip.enabled);
        assert_eq!(s.description.torso.mass_kg, 30.0);
        // eps follows the overridden mu
        assert!((s.controller.slip.eps - 0.03).abs() < 1e-12);
    }

    #[test]
    fn errors_name_the_field() {
        let e = load(MIN, &["gains.lambdaa=3"]).unwrap_err().to_string();
        assert!(e.contains("lambdaa") && e.contains("unknown field"), "{e}");
        let e = load(MIN, &["gains.lambda=\"x\""]).unwrap_err().to_string();
        assert!(
            e.contains("gains.lambda") && e.contains("invalid type"),
            "{e}"
        );
        let e = load(MIN, &["slip.eps=1.5"]).unwrap_err().to_string();
        assert!(e.contains("slip.eps") && e.contains("[0, mu)"), "{e}");
        let e = load(MIN, &["gains.c0=500"]).unwrap_err().to_string();
        assert!(e.contains("gains.c0"), "{e}");
        let e = load(MIN, &["ground.mu"]).unwrap_err().to_string();
        assert!(e.contains("KEY=VALUE"), "{e}");
    }
}
