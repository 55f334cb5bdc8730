//! `wlr-studio init URDF --out SCENARIO.toml`: a ready scenario for a robot of the engineer's
//! own, with nothing else to write: the robot's file, roles, locked joints and package paths
//! (relative to the scenario), a nominal height, a speed plan the wheels' motors can follow and
//! the defaults' gains carried over to this robot (`control::scaling`). The text is checked
//! by loading it as `run` will before anything is written.

use crate::control::params::Gains;
use crate::control::scaling::{
    scaled_gains, scaled_lean_damping, Plants, Ratio, Ratios, SCALED_GAINS,
};
use crate::control::traction::SCISSOR_DAMPING_NS_PER_M;
use crate::control::trajectory::MAX_JERK_MPS3;
use crate::model::description::RobotDescription;
use crate::model::description::{JointLimit, NOMINAL_HIP_HEIGHT_FRACTION};
use crate::model::import::{ImportOptions, Imported};
use crate::model::posture::balanced_posture;
use crate::model::roles::Role;
use crate::model::summary::outside_ranges;
use crate::output::relative_path;
use crate::scenario::Scenario;
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// The plan's peak speed as a share of the wheels' no-load speed (times r): where a DC
/// motor's torque-speed line leaves half the peak torque to accelerate and balance with.
pub const PEAK_SPEED_SHARE: f64 = 0.5;
/// The most a plan may ask (`--peak-mps`) as a share of the no-load speed: beyond it the
/// wheels have less than a fifth of their torque left.
pub const MAX_SPEED_SHARE: f64 = 0.8;
/// The plan's peak acceleration as a share of what the wheels' peak torque gives the whole
/// robot (2 tau / (m r)): half of it is gone at the peak speed, half of the rest is kept for
/// balancing and steering.
pub const TORQUE_SHARE: f64 = 0.25;
/// The paper's plan: 5 m/s, peaking at 2.5 m/s^2 (0 to 5 m/s in 3 s); a plan for another
/// robot asks no more, and ramps no faster: the speed error grows with the acceleration
/// (m_b a / ((1 + M / Delta) lambda) once on the sliding surface), so a ramp as long as the
/// paper's keeps the error as a share of the peak speed about the paper's. Measured: the paper
/// robot at 0.3 of its lengths (peak 1.35 m/s) ramped in 1.3 s missed by 6.0 % of its peak.
pub const PAPER_PEAK_MPS: f64 = 5.0;
pub const PAPER_PEAK_ACCEL_MPS2: f64 = 2.5;
pub const PAPER_RAMP_S: f64 = 3.0;
/// Standing still before the plan starts and after it ends (s), and at the peak speed (s).
pub const STAND_S: f64 = 1.0;
pub const HOLD_S: f64 = 2.0;

/// What `init` is asked.
#[derive(Debug, Clone, Default)]
pub struct InitRequest {
    pub urdf: PathBuf,
    pub out: PathBuf,
    pub import: ImportOptions,
    /// The plan's peak speed (m/s); default: [`PEAK_SPEED_SHARE`] of the wheels' top speed.
    pub peak_mps: Option<f64>,
    /// Replace an existing `out`.
    pub force: bool,
}

/// A refusal: what was asked and why, for exit status 2.
#[derive(Debug, thiserror::Error)]
pub enum InitError {
    #[error(transparent)]
    Robot(#[from] crate::model::description::DescriptionError),
    #[error("{0}")]
    Refused(String),
    #[error("the scenario init wrote does not load (a bug): {0}")]
    Check(#[from] crate::scenario::ScenarioError),
    #[error("cannot write {path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
}

/// The speed plan: 0 for [`STAND_S`], up to `peak_mps` over `ramp_s`, held for [`HOLD_S`],
/// back to 0 over `ramp_s`, standing for [`STAND_S`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plan {
    pub peak_mps: f64,
    pub ramp_s: f64,
    /// The ramps' peak acceleration (m/s^2): the cubic speed profile's 1.5 v / T.
    pub peak_accel_mps2: f64,
    /// The wheels' top speed (no-load speed times r; m/s), where their motors have limits.
    pub wheel_top_mps: Option<f64>,
    /// The acceleration the wheels' peak torque gives the whole robot, 2 tau / (m r) (m/s^2).
    pub wheel_accel_mps2: Option<f64>,
}

impl Plan {
    pub fn duration_s(&self) -> f64 {
        2.0 * STAND_S + HOLD_S + 2.0 * self.ramp_s
    }
}

/// The plan for robot `d` (module docs): the peak speed asked, or [`PEAK_SPEED_SHARE`] of the
/// wheels' top speed; the peak acceleration [`TORQUE_SHARE`] of what their torque gives, at most
/// the paper's; the ramp as long as both and the generator's jerk bound
/// (`trajectory::MAX_JERK_MPS3`) need and at least the paper's, rounded up to 0.1 s. A peak speed beyond
/// [`MAX_SPEED_SHARE`] of the top speed is refused.
pub fn speed_plan(d: &RobotDescription, peak_mps: Option<f64>) -> Result<Plan, InitError> {
    let leg = &d.legs[0];
    let r = leg.wheel_radius_m();
    let limit = d
        .legs
        .iter()
        .filter_map(|l| l.limits[2])
        .reduce(JointLimit::weaker);
    let wheel_top_mps = limit.map(|l| l.velocity_radps * r);
    let wheel_accel_mps2 = limit.map(|l| 2.0 * l.effort_nm / (d.total_mass_kg() * r));
    let most = wheel_top_mps.map_or(4.0 * PAPER_PEAK_MPS, |v| MAX_SPEED_SHARE * v);
    let peak = match peak_mps {
        Some(v) if !(v > 0.0 && v <= most) => {
            return Err(InitError::Refused(format!(
                "--peak-mps = {v} is out of range: allowed (0, {most:.3}]{}",
                wheel_top_mps.map_or(String::new(), |top| format!(
                    " ({MAX_SPEED_SHARE} of the wheels' top speed {top:.3} m/s: their motors \
                     turn at most {:.1} rad/s at r = {r:.4} m, and have less than a fifth \
                     of their torque left beyond it)",
                    top / r
                ))
            )))
        }
        Some(v) => v,
        None => wheel_top_mps.map_or(PAPER_PEAK_MPS, |v| {
            (PEAK_SPEED_SHARE * v).min(PAPER_PEAK_MPS)
        }),
    };
    let accel = wheel_accel_mps2.map_or(PAPER_PEAK_ACCEL_MPS2, |a| {
        (TORQUE_SHARE * a).min(PAPER_PEAK_ACCEL_MPS2)
    });
    // the cubic speed profile peaks at 1.5 v / T in acceleration and 6 v / T^2 in jerk
    let ramp = (1.5 * peak / accel)
        .max((6.0 * peak / MAX_JERK_MPS3).sqrt())
        .max(PAPER_RAMP_S);
    // (less a hair: 2.7 computed as 2.7000000000000002 stays 2.7)
    let ramp_s = (ramp * 10.0 - 1e-9).ceil() / 10.0;
    Ok(Plan {
        peak_mps: peak,
        ramp_s,
        peak_accel_mps2: 1.5 * peak / ramp_s,
        wheel_top_mps,
        wheel_accel_mps2,
    })
}

/// A value with 4 significant digits, as TOML (always with a decimal point).
fn sig4(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x:.1}");
    }
    let decimals = (3 - x.abs().log10().floor() as i32).max(1) as usize;
    format!("{x:.decimals$}")
}

/// The scenario's text for the imported robot `r`, `urdf` and `package_paths` as the
/// scenario's folder sees them. Also returns the plan and the rest pose's range problems.
pub fn scenario_text(
    r: &Imported,
    name: &str,
    urdf: &str,
    package_paths: &[String],
    request: &InitRequest,
) -> Result<(String, Plan, Vec<String>), InitError> {
    let d = &r.description;
    let plan = speed_plan(d, request.peak_mps)?;
    let (height_m, hips_m) = (d.nominal_height_m(), d.nominal_hip_height_m());
    let (q, _) = balanced_posture(d, hips_m);
    let outside = outside_ranges(r, &q);
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Written by `wlr-studio init` for {urdf}: the robot stands at its nominal height, drives \
         the plan below and stops.\n# Gains: the defaults (tuned on the paper's 48 kg robot) \
         carried over with each loop's bandwidth and damping ratio kept (README, \"Your own \
         robot\").\nname = {name:?}\nurdf = {urdf:?}\nduration_s = {:.1}\n",
        plan.duration_s()
    );
    robot_table(&mut s, r, package_paths, request);
    let _ = writeln!(s, "[ground]\nmu = 1.0\n");
    plan_table(&mut s, &plan, height_m, hips_m, &outside);
    gains_tables(&mut s, d);
    Ok((s, plan, outside))
}

fn robot_table(s: &mut String, r: &Imported, package_paths: &[String], request: &InitRequest) {
    let _ = writeln!(s, "[robot]");
    let paths: Vec<String> = package_paths.iter().map(|p| format!("{p:?}")).collect();
    let _ = writeln!(s, "package_paths = [{}]\n", paths.join(", "));
    let _ = writeln!(s, "[robot.joints]  # {}", r.roles_found_by());
    for role in Role::ALL {
        let _ = writeln!(s, "{} = {:?}", role.key(), r.joint(role).name);
    }
    if !request.import.locked.is_empty() {
        let _ = writeln!(s, "\n[robot.locked]  # rad, merged as fixed joints");
        for (joint, q) in &request.import.locked {
            let _ = writeln!(s, "{joint:?} = {q}");
        }
    }
    let _ = writeln!(s);
}

fn plan_table(s: &mut String, plan: &Plan, height_m: f64, hips_m: f64, outside: &[String]) {
    let limits = match (plan.wheel_top_mps, plan.wheel_accel_mps2) {
        (Some(v), Some(a)) => format!(
            "the wheels' motors: top speed {v:.3} m/s (no-load speed x r), their peak torque \
             gives {a:.2} m/s^2"
        ),
        _ => "the wheels' motors have no limits in the URDF: the paper's plan".into(),
    };
    let _ = writeln!(
        s,
        "[reference]\n# the hips {hips_m:.3} m above the axles ({NOMINAL_HIP_HEIGHT_FRACTION} of \
         L1 + L2){}\nheight_m = {}\n# peak {} m/s, peak acceleration {:.2} m/s^2; {limits}\n\
         segments = [\n  {{ to_mps = 0.0, over_s = {STAND_S:.1} }},\n  {{ to_mps = {}, over_s = \
         {:.1} }},\n  {{ to_mps = {}, over_s = {HOLD_S:.1} }},\n  {{ to_mps = 0.0, over_s = \
         {:.1} }},\n  {{ to_mps = 0.0, over_s = {STAND_S:.1} }},\n]\n",
        if outside.is_empty() {
            String::new()
        } else {
            format!("; OUTSIDE the range of {}", outside.join(", "))
        },
        sig4(height_m),
        sig4(plan.peak_mps),
        plan.peak_accel_mps2,
        sig4(plan.peak_mps),
        plan.ramp_s,
        sig4(plan.peak_mps),
        plan.ramp_s,
    );
}

/// `[gains]` and `[slip]`: each scaled value with its formula.
fn gains_tables(s: &mut String, d: &RobotDescription) {
    let (from, to) = (Plants::paper(), Plants::of(d));
    // the defaults with the scissor mode damped (the defaults leave it at the paper's 0)
    let base = Gains {
        scissor_damping_ns_per_m: SCISSOR_DAMPING_NS_PER_M,
        ..Gains::DEFAULT
    };
    let g = scaled_gains(&base, &from, &to);
    let ratios = Ratios { from, to };
    let _ = writeln!(
        s,
        "[gains]\n# each = the default x this robot's plant / the paper robot's (control::scaling); \
         lambda, boundary_layer and the rest keep the defaults"
    );
    for (key, field, ratio) in SCALED_GAINS {
        let (mut value, mut default) = (g, base);
        let _ = writeln!(
            s,
            "{key} = {}  # {} {}",
            sig4(*field(&mut value)),
            *field(&mut default),
            ratios.describe(ratio, sig4)
        );
    }
    let lean = crate::control::traction::DEFAULT_LEAN_DAMPING_NS_PER_M;
    let _ = writeln!(
        s,
        "\n[slip]\nenabled = true\nlean_damping_ns_per_m = {}  # {lean} {}",
        sig4(scaled_lean_damping(lean, &from, &to)),
        ratios.describe(Ratio::TorsoMass, sig4)
    );
}

/// Reads the robot, writes the scenario (checked by loading it first; an existing file only
/// with `force`) and returns what to tell the engineer.
pub fn init(request: &InitRequest) -> Result<String, InitError> {
    let imported = crate::model::import::import_file(&request.urdf, &request.import)?;
    let folder = match request.out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if !folder.is_dir() {
        return Err(InitError::Refused(format!(
            "--out {}: the folder {} does not exist",
            request.out.display(),
            folder.display()
        )));
    }
    if request.out.exists() && !request.force {
        return Err(InitError::Refused(format!(
            "--out {} exists: give --force to replace it",
            request.out.display()
        )));
    }
    let io = |path: &Path| {
        let path = path.display().to_string();
        move |source| InitError::Io { path, source }
    };
    let urdf = relative_path(&folder, &request.urdf).map_err(io(&request.urdf))?;
    let mut packages = Vec::new();
    for p in &request.import.package_paths {
        packages.push(relative_path(&folder, p).map_err(io(p))?);
    }
    let name = request
        .urdf
        .file_stem()
        .map_or("robot".into(), |s| s.to_string_lossy().into_owned());
    let (text, plan, outside) = scenario_text(&imported, &name, &urdf, &packages, request)?;
    // checked as `run` reads it, from where it will be
    Scenario::from_str(&text, &request.out, &[])?;
    let tmp = request.out.with_extension("toml.part");
    std::fs::write(&tmp, &text).map_err(io(&tmp))?;
    std::fs::rename(&tmp, &request.out).map_err(io(&request.out))?;
    let mut said = format!(
        "wrote {}: {name}, {:.3} kg; height {:.3} m; plan to {} m/s and back, peak acceleration \
         {:.2} m/s^2, {:.1} s",
        request.out.display(),
        imported.description.total_mass_kg(),
        imported.description.nominal_height_m(),
        sig4(plan.peak_mps),
        plan.peak_accel_mps2,
        plan.duration_s()
    );
    if !outside.is_empty() {
        let _ = write!(
            said,
            "\nwarning: the rest pose is outside the range of {}",
            outside.join(", ")
        );
    }
    Ok(said)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_paper_robots_plan_is_within_its_motors_and_the_papers_own() {
        let p = speed_plan(&RobotDescription::paper(), None).unwrap();
        // 60 rad/s x 0.15 m = 9 m/s top; half is 4.5 m/s, under the paper's 5
        assert!((p.wheel_top_mps.unwrap() - 9.0).abs() < 1e-12);
        assert!((p.peak_mps - 4.5).abs() < 1e-12);
        // 300 N m gives 83 m/s^2: the paper's 2.5 m/s^2 bounds it (1.5 x 4.5 / 2.5 = 2.7 s),
        // and the paper's 3 s ramp
        assert_eq!(p.ramp_s, 3.0);
        assert!(p.peak_accel_mps2 <= PAPER_PEAK_ACCEL_MPS2 + 1e-12);
    }

    #[test]
    fn a_peak_speed_beyond_the_wheels_is_refused_with_the_range() {
        let d = RobotDescription::paper();
        assert_eq!(speed_plan(&d, Some(7.2)).unwrap().peak_mps, 7.2);
        let e = speed_plan(&d, Some(7.3)).unwrap_err().to_string();
        assert!(
            e.contains("--peak-mps = 7.3") && e.contains("(0, 7.200]"),
            "{e}"
        );
        assert!(e.contains("60.0 rad/s"), "{e}");
        assert!(speed_plan(&d, Some(0.0)).is_err() && speed_plan(&d, Some(f64::NAN)).is_err());
    }

    #[test]
    fn weak_wheels_lengthen_the_ramp() {
        let mut d = RobotDescription::paper();
        for leg in &mut d.legs {
            leg.limits[2] = Some(crate::model::description::JointLimit {
                effort_nm: 3.0,
                velocity_radps: 60.0,
            });
        }
        let p = speed_plan(&d, None).unwrap();
        // 2 x 3 / (48 x 0.15) = 0.833 m/s^2, a quarter of it 0.208: 4.5 m/s takes 32.4 s
        assert!((p.wheel_accel_mps2.unwrap() - 0.8333333333333334).abs() < 1e-12);
        assert_eq!(p.ramp_s, 32.4);
        assert!(p.peak_accel_mps2 <= TORQUE_SHARE * p.wheel_accel_mps2.unwrap() + 1e-12);
    }

    #[test]
    fn four_significant_digits() {
        assert_eq!(sig4(510.00000000000006), "510.0");
        assert_eq!(sig4(15.299999999999999), "15.30");
        assert_eq!(sig4(0.0246123), "0.02461");
        assert_eq!(sig4(4000.0), "4000.0");
    }
}
