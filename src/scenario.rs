//! Scenario files (TOML): the robot, the ground, the reference, the gains and the slippage
//! settings of one run, with `--set key=value` overrides. Every key is documented in
//! docs/reference.md; anything unknown, mistyped or out of range is an error naming the field
//! and the allowed range, found before anything runs or is written.

use crate::control::params::{Range, RangeError};
use crate::control::trajectory::Segment;
use crate::model::description::{DescriptionError, RobotDescription, RobotOverrides};
use crate::model::import::{self, ImportOptions};
use crate::model::roles::Role;
use crate::registry::{FieldError, Settings};
use crate::world::FrictionPatch;
use serde::Deserialize;
use std::collections::BTreeMap;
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
    #[error("scenario {path}: {source}")]
    Param { path: String, source: FieldError },
    #[error("scenario {path}: {0}", path = .1)]
    Range(RangeError, String),
    #[error("--set {arg}: {message}")]
    Set { arg: String, message: String },
    #[error(transparent)]
    Robot(#[from] DescriptionError),
}

/// What a scenario file holds besides the registry's values (`crate::registry`), which are
/// taken out of the table first.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    name: String,
    #[serde(default)]
    ground: GroundTable,
    /// What is left of `[reference]` (its registry values and segments are read before): any
    /// key here is unknown.
    #[serde(default, rename = "reference")]
    _reference: EmptyTable,
    /// Scripted disturbances (`crate::events`).
    #[serde(default)]
    events: Vec<crate::events::EventToml>,
}

/// The speed plan, `reference.segments`.
#[derive(Debug, Deserialize)]
struct PlanPart {
    reference: ReferenceTable,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct EmptyTable {}

/// The robot: `urdf` and `[robot]`, read before the rest (defaults depend on the legs).
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RobotPart {
    /// URDF path, relative to the scenario file; default: the shipped `assets/wlr.urdf`.
    urdf: Option<String>,
    #[serde(default)]
    robot: RobotTable,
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
    /// Joint roles by name, for a URDF whose names say nothing: `left_hip = "lf0_Joint"`.
    #[serde(default)]
    joints: BTreeMap<String, String>,
    /// Joints held at an angle (rad) and merged as fixed ones: `abad_l = 0.0`.
    #[serde(default)]
    locked: BTreeMap<String, f64>,
    /// Folders holding ROS packages for `package://` meshes, relative to the scenario file.
    #[serde(default)]
    package_paths: Vec<String>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct GroundTable {
    #[serde(default)]
    patch: Vec<FrictionPatch>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ReferenceTable {
    segments: Vec<Segment>,
}

/// A validated scenario, ready to run.
#[derive(Debug, Clone)]
pub struct Scenario {
    pub name: String,
    pub description: RobotDescription,
    /// Every tunable value (the registry's), the speed plan and the ground's patches.
    pub settings: Settings,
    /// Where it was read from.
    pub source: PathBuf,
}

/// A field's error from serde, its path and first line, for the file `shown`.
fn field_error(shown: &str, e: serde_path_to_error::Error<toml::de::Error>) -> ScenarioError {
    ScenarioError::Field {
        path: shown.to_string(),
        field: e.path().to_string(),
        message: e
            .into_inner()
            .to_string()
            .lines()
            .next()
            .unwrap_or("")
            .trim()
            .to_string(),
    }
}

/// Takes `urdf` and `[robot]` out of the scenario's table: the robot they describe (the
/// paper's when no `urdf` is named, a relative path anchored at the scenario's folder), with
/// the `[robot]` overrides applied.
fn take_robot(table: &mut toml::Table, path: &Path) -> Result<RobotDescription, ScenarioError> {
    let shown = path.display().to_string();
    let mut robot_table = toml::Table::new();
    for key in ["urdf", "robot"] {
        if let Some(v) = table.remove(key) {
            robot_table.insert(key.into(), v);
        }
    }
    let robot: RobotPart = serde_path_to_error::deserialize(toml::Value::Table(robot_table))
        .map_err(|e| field_error(&shown, e))?;
    robot
        .robot
        .validate()
        .map_err(|e| ScenarioError::Range(e, shown.clone()))?;
    let folder = path.parent().unwrap_or(Path::new("."));
    let mut options = ImportOptions {
        locked: robot.robot.locked.clone(),
        package_paths: robot
            .robot
            .package_paths
            .iter()
            .map(|p| folder.join(p))
            .collect(),
        ..Default::default()
    };
    for (key, name) in &robot.robot.joints {
        let role = Role::parse(key).map_err(|message| ScenarioError::Field {
            path: shown.clone(),
            field: format!("robot.joints.{key}"),
            message,
        })?;
        options.joints.insert(role, name.clone());
    }
    let description = match &robot.urdf {
        Some(u) => import::import_file(&folder.join(u), &options)?.description,
        None if options == ImportOptions::default() => RobotDescription::paper(),
        None => import::import_str(include_str!("../assets/wlr.urdf"), &options)?.description,
    };
    let r = &robot.robot;
    Ok(description.with_overrides(&RobotOverrides {
        torso_mass_kg: r.torso_mass_kg,
        thigh_mass_kg: r.thigh_mass_kg,
        crus_mass_kg: r.crus_mass_kg,
        wheel_mass_kg: r.wheel_mass_kg,
        thigh_length_m: r.thigh_length_m,
        crus_length_m: r.crus_length_m,
        wheel_radius_m: r.wheel_radius_m,
    })?)
}

/// Takes `reference.segments` out of the scenario's table, parsed (its error reported after
/// the registry's values').
fn take_plan(
    table: &mut toml::Table,
) -> Result<PlanPart, serde_path_to_error::Error<toml::de::Error>> {
    let mut reference = toml::Table::new();
    if let Some(segments) = table
        .get_mut("reference")
        .and_then(|r| r.as_table_mut())
        .and_then(|r| r.remove("segments"))
    {
        reference.insert("segments".into(), segments);
    }
    let mut plan_table = toml::Table::new();
    plan_table.insert("reference".into(), toml::Value::Table(reference));
    serde_path_to_error::deserialize(toml::Value::Table(plan_table))
}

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
        let field_err = |e| field_error(&shown, e);
        let err = |e: RangeError| ScenarioError::Range(e, shown.clone());
        // the robot first: the leg reach's default depends on it
        let description = take_robot(&mut table, path)?;
        // the speed plan next: the registry's plan keys (`reference.target_mps`, ...) name
        // its first segment
        let plan = take_plan(&mut table);
        let segments = plan
            .as_ref()
            .map(|p| p.reference.segments.clone())
            .unwrap_or_default();
        let no_plan = segments.is_empty();
        // the registry's values (whose errors come first, in the registry's order), then the
        // plan's, then what is left
        let mut settings = Settings::from_table_with_plan(&mut table, &description, segments)
            .map_err(|source| ScenarioError::Param {
                path: shown.clone(),
                source,
            })?;
        plan.map_err(field_err)?;
        if no_plan {
            return Err(err(RangeError {
                field: "reference.segments".into(),
                value: "[]".into(),
                range: "a list of at least one { to_mps, over_s }".into(),
            }));
        }
        let file: ScenarioFile =
            serde_path_to_error::deserialize(toml::Value::Table(table)).map_err(field_err)?;
        settings.ground.patches = file.ground.patch;
        settings.events = crate::events::from_toml(file.events).map_err(err)?;
        check(&settings, &description).map_err(err)?;
        Ok(Scenario {
            name: file.name,
            description,
            settings,
            source: path.to_path_buf(),
        })
    }

    /// The largest |speed| the reference asks for (m/s).
    pub fn peak_reference_speed_mps(&self) -> f64 {
        self.settings
            .controller
            .reference
            .segments
            .iter()
            .map(|s| s.to_mps.abs())
            .fold(0.0, f64::max)
    }

    /// The last segment's target speed (m/s).
    pub fn final_target_mps(&self) -> f64 {
        self.settings
            .controller
            .reference
            .segments
            .last()
            .map_or(0.0, |s| s.to_mps)
    }

    /// The number of control ticks in the run.
    pub fn steps(&self) -> u64 {
        (self.settings.duration_s / self.settings.sim.dt_s).round() as u64
    }
}

impl RobotTable {
    fn validate(&self) -> Result<(), RangeError> {
        for (name, v) in [
            ("robot.torso_mass_kg", self.torso_mass_kg),
            ("robot.thigh_mass_kg", self.thigh_mass_kg),
            ("robot.crus_mass_kg", self.crus_mass_kg),
            ("robot.wheel_mass_kg", self.wheel_mass_kg),
        ] {
            if let Some(v) = v {
                Range::open_min(0.0, 10000.0).check(name, v)?;
            }
        }
        for (name, v) in [
            ("robot.thigh_length_m", self.thigh_length_m),
            ("robot.crus_length_m", self.crus_length_m),
            ("robot.wheel_radius_m", self.wheel_radius_m),
        ] {
            if let Some(v) = v {
                Range::open_min(0.0, 10.0).check(name, v)?;
            }
        }
        Ok(())
    }
}

pub use crate::events::MAX_YAW_RATE_RADPS;

/// What the registry's ranges cannot know: the patches, the plan, and the heights the legs
/// can reach.
/// The checks a scenario's settings pass, for this robot: the registry's (ranges, the rules
/// between values, the events) and the plan's (its segments, the patches, a height the legs
/// reach). The window's changes pass the same ones (`live`), so that whatever it runs a file
/// can say.
pub fn check(s: &Settings, robot: &RobotDescription) -> Result<(), RangeError> {
    crate::registry::validate(s)?;
    validate_plan(s, robot)
}

fn validate_plan(s: &Settings, robot: &RobotDescription) -> Result<(), RangeError> {
    crate::events::check_patches("ground.patch", &s.ground.patches)?;
    crate::events::check_segments("reference.segments", &s.controller.reference.segments)?;
    let leg = &robot.legs[0];
    let reach = leg.thigh_length_m() + leg.crus_length_m();
    let rr = leg.wheel_radius_m();
    let z1 = robot.z1_m();
    // The torso's CoM must be reachable: between a deep crouch and straight legs.
    Range::open_min(rr + 0.2 * reach - z1, rr + 0.999 * reach - z1)
        .check("reference.height_m", s.controller.reference.height_m)?;
    Range::open_min(0.2 * reach, reach)
        .check("reference.leg_reach_m", s.controller.reference.leg_reach_m)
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
        let c = &s.settings.controller;
        assert_eq!(c.gains, crate::control::params::Gains::default());
        assert!(c.slip.enabled);
        assert!((c.slip.eps - 0.2).abs() < 1e-12);
        assert_eq!(s.settings.sim.dt_s, 0.001);
        assert!((c.reference.leg_reach_m - 0.95).abs() < 1e-12);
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
        assert_eq!(s.settings.ground.mu, 0.15);
        assert_eq!(s.settings.duration_s, 3.0);
        assert_eq!(
            s.settings.controller.reference.segments,
            vec![Segment {
                to_mps: 3.0,
                over_s: 2.0,
                yaw_rate_radps: 0.0
            }]
        );
        assert!(!s.settings.controller.slip.enabled);
        assert_eq!(s.description.torso.mass_kg, 30.0);
        // eps follows the overridden mu
        assert!((s.settings.controller.slip.eps - 0.03).abs() < 1e-12);
    }

    /// The plan's registry keys name its first segment, in a file or by `--set`, whichever
    /// order the file gives them in; the rest of the plan is kept.
    #[test]
    fn the_plan_keys_name_the_first_segment() {
        let two = MIN.replace(
            "segments = [ { to_mps = 1.0, over_s = 1.0 } ]",
            "target_mps = 2.5\nsegments = [ { to_mps = 1.0, over_s = 1.0 }, { to_mps = 0.0, over_s = 4.0 } ]",
        );
        let s = load(&two, &["reference.ramp_s=3"]).unwrap();
        let plan = &s.settings.controller.reference.segments;
        assert_eq!((plan[0].to_mps, plan[0].over_s), (2.5, 3.0));
        assert_eq!((plan[1].to_mps, plan[1].over_s), (0.0, 4.0));
        assert_eq!(s.settings.get(crate::registry::ids::TARGET_MPS), 2.5);
        let e = load(MIN, &["reference.ramp_s=0"]).unwrap_err().to_string();
        assert!(
            e.contains("reference.ramp_s") && e.contains("(0, 3600]"),
            "{e}"
        );
        let e = load(MIN, &["reference.segments=[]"])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("reference.segments") && e.contains("at least one"),
            "{e}"
        );
        let e = load(MIN, &["reference.segmentz=1"])
            .unwrap_err()
            .to_string();
        assert!(e.contains("segmentz") && e.contains("unknown field"), "{e}");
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
        assert!(
            e.contains("slip.eps") && e.contains("[0, slip.mu) = [0, 1)"),
            "{e}"
        );
        let e = load(MIN, &["gains.c0=500"]).unwrap_err().to_string();
        assert!(e.contains("gains.c0"), "{e}");
        let e = load(MIN, &["ground.mu"]).unwrap_err().to_string();
        assert!(e.contains("KEY=VALUE"), "{e}");
    }
}
