//! The robot's description: the paper's torso and two legs, with their masses, lengths and
//! radii, read from a URDF ([`super::import`]; the shipped one is `assets/wlr.urdf`).
//!
//! Constant during a run (MuJoCo's `mjModel`, Drake's System structure): the simulation and the
//! controller's model are both built from one [`RobotDescription`], so an edit of the URDF (or a
//! scenario's `[robot]` override) changes both.
//!
//! Frames: ROS REP-103, x forward, y left, z up; every joint turns about +y, and at zero joint
//! angles each leg hangs straight down (the canonical frames of [`super::import`]).

use super::import::ImportOptions;
use super::meshes::TriMesh;
use super::urdf::UrdfError;
use glam::{DAffine3, DMat3, DVec3};
use std::path::Path;
use std::sync::Arc;

/// Why a robot description could not be loaded. Each message names the element or field and
/// the allowed range.
#[derive(Debug, thiserror::Error)]
pub enum DescriptionError {
    #[error("cannot read robot description {path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("robot description {path}: {source}")]
    InFile { path: String, source: UrdfError },
    #[error(transparent)]
    Urdf(#[from] UrdfError),
    #[error("robot description: {0}")]
    Invalid(String),
}

/// A solid shape, used for inertia, collision and drawing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// A box with these full side lengths along the link's x, y, z (metres).
    Box { size_m: DVec3 },
    /// A cylinder whose axis runs along the link's z after `rpy` (URDF convention).
    Cylinder { radius_m: f64, length_m: f64 },
    /// A sphere (a ball wheel, as some wheel bipeds' collision models give their tires).
    Sphere { radius_m: f64 },
}

/// One rigid link.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    pub name: String,
    pub mass_kg: f64,
    /// Centre of mass in the link frame (m).
    pub com_in_link_m: DVec3,
    /// The inertia tensor about the CoM, in the link frame (kg m^2): the URDF's `<inertia>`
    /// as given (merged and turned into this frame), or derived from the shape where a
    /// scenario's `[robot]` overrides the link's mass or length.
    pub inertia_kgm2: DMat3,
    pub shape: Shape,
    /// Where the shape sits in the link frame (m).
    pub shape_origin_m: DVec3,
    /// Whether the shape's axis is turned from z onto y (URDF `rpy="1.5708 0 0"`, the wheels).
    pub shape_axis_y: bool,
    /// What the file draws for this link (its `<visual>` meshes, merged bodies' included);
    /// empty where it draws none, and then `shape` is drawn. Drawing only: the simulation and
    /// the model never read it.
    pub visuals: Vec<Visual>,
}

/// One mesh of a link's look: shared with every other link and view that draws the same file.
#[derive(Debug, Clone, PartialEq)]
pub struct Visual {
    pub mesh: Arc<TriMesh>,
    /// The mesh's frame in the link's (canonical) frame, the URDF's `<mesh scale>` included.
    pub link_from_mesh: DAffine3,
    /// Linear RGBA: the visual's `<material><color>` (its own or the robot's named material),
    /// else a neutral grey.
    pub rgba: [f32; 4],
    /// A `<box>`, `<cylinder>` or `<sphere>` of the file made into triangles
    /// ([`super::meshes::TriMesh::of_primitive`]), not a mesh file: drawn beside a robot's
    /// meshes, left out of a robot with none (its collision shapes are drawn).
    pub primitive: bool,
}

/// One leg's links and joint offsets, in the order of the paper's chain
/// (wheel = link 0, crus = link 1, thigh = link 2).
#[derive(Debug, Clone, PartialEq)]
pub struct LegDescription {
    pub thigh: Link,
    pub crus: Link,
    pub wheel: Link,
    /// Hip joint in the torso frame: the paper's bP_i (m).
    pub hip_in_torso_m: DVec3,
    /// Knee joint in the thigh frame (m): its length is the thigh length L2.
    pub knee_in_thigh_m: DVec3,
    /// Wheel joint in the crus frame (m): its z is minus the crus length L1.
    pub wheel_in_crus_m: DVec3,
    /// The motors' limits from the joints' `<limit effort velocity>`, hip, knee, wheel (None
    /// where the URDF gives none). The realistic motor model applies them; the controller
    /// clamps its commands to them (`gains.torque_limits`).
    pub limits: [Option<JointLimit>; 3],
}

/// A motor's limits: its peak torque and its no-load speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimit {
    pub effort_nm: f64,
    pub velocity_radps: f64,
}

impl JointLimit {
    /// The weaker of two motors in each limit: the smaller peak torque and no-load speed (what
    /// two wheels' motors can do together).
    pub fn weaker(self, other: JointLimit) -> JointLimit {
        JointLimit {
            effort_nm: self.effort_nm.min(other.effort_nm),
            velocity_radps: self.velocity_radps.min(other.velocity_radps),
        }
    }

    /// `tau_nm` within what the motor gives at `rate_radps`: the linear torque-speed curve of
    /// a DC motor when driving (torque along the motion: the peak falls from `effort` at rest
    /// to 0 at `velocity`), the full `effort` when braking.
    pub fn clamp(&self, tau_nm: f64, rate_radps: f64) -> f64 {
        let peak = if tau_nm * rate_radps > 0.0 {
            self.effort_nm * (1.0 - rate_radps.abs() / self.velocity_radps).max(0.0)
        } else {
            self.effort_nm
        };
        tau_nm.clamp(-peak, peak)
    }
}

impl LegDescription {
    /// Thigh length L2 (m): hip to knee.
    pub fn thigh_length_m(&self) -> f64 {
        self.knee_in_thigh_m.z.abs()
    }
    /// Crus length L1 (m): knee to wheel axle, in the sagittal plane.
    pub fn crus_length_m(&self) -> f64 {
        self.wheel_in_crus_m.z.abs()
    }
    /// Wheel radius r (m).
    pub fn wheel_radius_m(&self) -> f64 {
        match self.wheel.shape {
            Shape::Cylinder { radius_m, .. } | Shape::Sphere { radius_m } => radius_m,
            Shape::Box { size_m } => size_m.z / 2.0,
        }
    }
}

/// The whole robot: a torso and two legs (index 0 left, 1 right).
#[derive(Debug, Clone, PartialEq)]
pub struct RobotDescription {
    pub torso: Link,
    pub legs: [LegDescription; 2],
}

/// Values a scenario's `[robot]` table may override (all optional).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RobotOverrides {
    pub torso_mass_kg: Option<f64>,
    pub thigh_mass_kg: Option<f64>,
    pub crus_mass_kg: Option<f64>,
    pub wheel_mass_kg: Option<f64>,
    pub thigh_length_m: Option<f64>,
    pub crus_length_m: Option<f64>,
    pub wheel_radius_m: Option<f64>,
}

/// Solid box inertia about its centre (kg m^2).
pub fn box_inertia(mass_kg: f64, size_m: DVec3) -> DVec3 {
    let (x2, y2, z2) = (size_m.x.powi(2), size_m.y.powi(2), size_m.z.powi(2));
    DVec3::new(y2 + z2, x2 + z2, x2 + y2) * (mass_kg / 12.0)
}

/// Solid cylinder inertia about its centre, axis along z (kg m^2).
pub fn cylinder_inertia_z(mass_kg: f64, radius_m: f64, length_m: f64) -> DVec3 {
    let t = mass_kg * (3.0 * radius_m * radius_m + length_m * length_m) / 12.0;
    DVec3::new(t, t, 0.5 * mass_kg * radius_m * radius_m)
}

impl Link {
    fn recompute_inertia(&mut self) {
        self.inertia_kgm2 = DMat3::from_diagonal(match self.shape {
            Shape::Box { size_m } => box_inertia(self.mass_kg, size_m),
            Shape::Cylinder { radius_m, length_m } => {
                let i = cylinder_inertia_z(self.mass_kg, radius_m, length_m);
                if self.shape_axis_y {
                    DVec3::new(i.x, i.z, i.y)
                } else {
                    i
                }
            }
            Shape::Sphere { radius_m } => DVec3::splat(0.4 * self.mass_kg * radius_m * radius_m),
        });
    }
}

/// The rest pose's hips above the axles, as a fraction of the leg's length L1 + L2: the legs
/// bent enough to move both ways (the paper's robot: 0.8 m of 1.0).
pub const NOMINAL_HIP_HEIGHT_FRACTION: f64 = 0.8;

impl RobotDescription {
    /// The rest pose's hips above the axles (m): [`NOMINAL_HIP_HEIGHT_FRACTION`] of the left
    /// leg's L1 + L2.
    pub fn nominal_hip_height_m(&self) -> f64 {
        let leg = &self.legs[0];
        NOMINAL_HIP_HEIGHT_FRACTION * (leg.thigh_length_m() + leg.crus_length_m())
    }

    /// The torso's CoM above the ground (m) with the hips at [`Self::nominal_hip_height_m`]
    /// above the axles: the nominal height `init` writes, which `Sim::standing_pose` inverts.
    pub fn nominal_height_m(&self) -> f64 {
        self.nominal_hip_height_m() + self.legs[0].wheel_radius_m() - self.z1_m()
    }

    /// Every link: the torso, then each leg's thigh, crus and wheel (left leg first).
    pub fn links(&self) -> impl Iterator<Item = &Link> {
        std::iter::once(&self.torso)
            .chain(self.legs.iter().flat_map(|l| [&l.thigh, &l.crus, &l.wheel]))
    }

    /// Loads the URDF at `path` with the default [`ImportOptions`].
    pub fn from_urdf_file(path: &Path) -> Result<Self, DescriptionError> {
        Ok(super::import::import_file(path, &ImportOptions::default())?.description)
    }

    /// The robot that ships in `assets/wlr.urdf` (compiled in, so tests and the benchmark need
    /// no working directory).
    pub fn paper() -> Self {
        Self::from_urdf_str(include_str!("../../assets/wlr.urdf"))
            .expect("assets/wlr.urdf is valid (checked by a test)")
    }

    /// Reads URDF text (any wheel biped: [`super::import`]) with the roles found by name or
    /// from the tree and no joint locked.
    pub fn from_urdf_str(text: &str) -> Result<Self, DescriptionError> {
        Ok(super::import::import_str(text, &ImportOptions::default())?.description)
    }

    /// Applies a scenario's `[robot]` overrides; the inertias of the links they change are
    /// derived from the new masses and shapes (the others stay the file's).
    pub fn with_overrides(mut self, o: &RobotOverrides) -> Result<Self, DescriptionError> {
        if let Some(m) = o.torso_mass_kg {
            self.torso.mass_kg = m;
            self.torso.recompute_inertia();
        }
        for leg in &mut self.legs {
            if let Some(m) = o.thigh_mass_kg {
                leg.thigh.mass_kg = m;
            }
            if let Some(m) = o.crus_mass_kg {
                leg.crus.mass_kg = m;
            }
            if let Some(m) = o.wheel_mass_kg {
                leg.wheel.mass_kg = m;
            }
            if let Some(l) = o.thigh_length_m {
                set_rod_length(&mut leg.thigh, &mut leg.knee_in_thigh_m, l);
            }
            if let Some(l) = o.crus_length_m {
                set_rod_length(&mut leg.crus, &mut leg.wheel_in_crus_m, l);
            }
            if let Some(r) = o.wheel_radius_m {
                if let Shape::Cylinder { radius_m, .. } | Shape::Sphere { radius_m } =
                    &mut leg.wheel.shape
                {
                    *radius_m = r;
                }
            }
            let changed = [
                o.thigh_mass_kg.or(o.thigh_length_m),
                o.crus_mass_kg.or(o.crus_length_m),
                o.wheel_mass_kg.or(o.wheel_radius_m),
            ];
            for (l, c) in [&mut leg.thigh, &mut leg.crus, &mut leg.wheel]
                .into_iter()
                .zip(changed)
            {
                if c.is_some() {
                    l.recompute_inertia();
                }
            }
        }
        self.validate()?;
        Ok(self)
    }

    pub(crate) fn validate(&self) -> Result<(), DescriptionError> {
        for l in self.links() {
            validate_link(l)?;
        }
        for leg in &self.legs {
            for (joint, at) in [
                ("hip", leg.hip_in_torso_m),
                ("knee", leg.knee_in_thigh_m),
                ("wheel", leg.wheel_in_crus_m),
            ] {
                let what = format!("joint `{joint}` of `{}` <origin xyz>", leg.thigh.name);
                finite_within(what, at, 10.0)?;
            }
            let thigh = format!("thigh length of `{}` (m)", leg.thigh.name);
            check(thigh, leg.thigh_length_m(), 0.0, 10.0)?;
            let crus = format!("crus length of `{}` (m)", leg.crus.name);
            check(crus, leg.crus_length_m(), 0.0, 10.0)?;
            let wheel = format!("wheel radius of `{}` (m)", leg.wheel.name);
            check(wheel, leg.wheel_radius_m(), 0.0, 5.0)?;
        }
        Ok(())
    }

    /// Leg `i`'s hip from the torso's CoM, in the torso frame (m): the paper's bP_i (its
    /// torso frame is at the CoM; a URDF's root frame need not be).
    pub fn hip_from_com_m(&self, i: usize) -> DVec3 {
        self.legs[i].hip_in_torso_m - self.torso.com_in_link_m
    }

    /// z_1: the left hip's height from the torso's CoM (m), negative below it.
    pub fn z1_m(&self) -> f64 {
        self.hip_from_com_m(0).z
    }

    /// Total mass (kg).
    pub fn total_mass_kg(&self) -> f64 {
        self.torso.mass_kg
            + self
                .legs
                .iter()
                .map(|l| l.thigh.mass_kg + l.crus.mass_kg + l.wheel.mass_kg)
                .sum::<f64>()
    }

    /// The torso's full side lengths (m).
    pub fn torso_size_m(&self) -> DVec3 {
        match self.torso.shape {
            Shape::Box { size_m } => size_m,
            Shape::Cylinder { radius_m, length_m } => {
                DVec3::new(2.0 * radius_m, 2.0 * radius_m, length_m)
            }
            Shape::Sphere { radius_m } => DVec3::splat(2.0 * radius_m),
        }
    }
}

/// Changes a rod-like link's length: the shape, its centre, the CoM and the distal joint follow.
fn set_rod_length(link: &mut Link, distal_joint: &mut DVec3, length_m: f64) {
    if let Shape::Cylinder { length_m: l, .. } = &mut link.shape {
        *l = length_m;
    }
    link.shape_origin_m.z = -length_m / 2.0;
    link.com_in_link_m.z = -length_m / 2.0;
    distal_joint.z = -length_m;
}

/// `v` finite and in (lo, hi], or an error naming `what` and the range.
fn check(what: String, v: f64, lo: f64, hi: f64) -> Result<(), DescriptionError> {
    if v.is_finite() && v > lo && v <= hi {
        Ok(())
    } else {
        Err(DescriptionError::Invalid(format!(
            "{what} = {v} is out of range: allowed ({lo}, {hi}]"
        )))
    }
}

/// `v` finite with each coordinate within +-`bound` m, or an error naming `what`.
fn finite_within(what: String, v: DVec3, bound: f64) -> Result<(), DescriptionError> {
    if v.is_finite() && v.abs().max_element() <= bound {
        Ok(())
    } else {
        Err(DescriptionError::Invalid(format!(
            "{what} = {v} is out of range: allowed finite, each coordinate within +-{bound} m"
        )))
    }
}

/// A link's mass, every shape size (not only the wheels' radius: parry's shapes assert their
/// sizes positive; found by `tests/properties.rs`, a NaN wheel width panicked in parry3d) and
/// its origins.
fn validate_link(l: &Link) -> Result<(), DescriptionError> {
    let name = &l.name;
    check(format!("link `{name}` mass (kg)"), l.mass_kg, 0.0, 1e4)?;
    match l.shape {
        Shape::Box { size_m } => {
            for (axis, v) in ["x", "y", "z"].into_iter().zip(size_m.to_array()) {
                check(format!("link `{name}` <box size> {axis} (m)"), v, 0.0, 10.0)?;
            }
        }
        Shape::Cylinder { radius_m, length_m } => {
            check(
                format!("link `{name}` <cylinder radius> (m)"),
                radius_m,
                0.0,
                10.0,
            )?;
            check(
                format!("link `{name}` <cylinder length> (m)"),
                length_m,
                0.0,
                10.0,
            )?;
        }
        Shape::Sphere { radius_m } => {
            check(
                format!("link `{name}` <sphere radius> (m)"),
                radius_m,
                0.0,
                10.0,
            )?;
        }
    }
    let com = format!("link `{name}` <inertial><origin xyz>");
    finite_within(com, l.com_in_link_m, 10.0)?;
    let shape = format!("link `{name}` <collision><origin xyz>");
    finite_within(shape, l.shape_origin_m, 10.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_limit_is_the_torque_speed_curve_driving_and_the_peak_braking() {
        let l = JointLimit {
            effort_nm: 300.0,
            velocity_radps: 60.0,
        };
        // at rest, the peak either way
        assert_eq!(l.clamp(500.0, 0.0), 300.0);
        assert_eq!(l.clamp(-500.0, 0.0), -300.0);
        // driving at half the no-load speed: half the peak
        assert_eq!(l.clamp(500.0, 30.0), 150.0);
        assert_eq!(l.clamp(-500.0, -30.0), -150.0);
        // braking at that speed: the full peak
        assert_eq!(l.clamp(-500.0, 30.0), -300.0);
        // beyond the no-load speed no driving torque at all; inside the curve, unchanged
        assert_eq!(l.clamp(10.0, 90.0), 0.0);
        assert_eq!(l.clamp(-10.0, 90.0), -10.0);
        assert_eq!(l.clamp(42.0, 10.0), 42.0);
    }

    /// The shipped URDF's `<inertia>` elements, read as given, are its shapes' solid-body
    /// tensors to the last bit (written at full precision), so that the loader that reads
    /// them changed no trace of the paper's robot.
    #[test]
    fn the_shipped_inertias_are_the_shapes_exactly() {
        let d = RobotDescription::paper();
        for link in d.links() {
            let mut derived = link.clone();
            derived.recompute_inertia();
            assert_eq!(
                link.inertia_kgm2,
                derived.inertia_kgm2,
                "link `{}`: the file's vs the shape's {:?}",
                link.name,
                derived.inertia_kgm2.to_cols_array()
            );
        }
    }

    #[test]
    fn shipped_urdf_has_the_papers_numbers() {
        let d = RobotDescription::paper();
        assert_eq!(d.torso.mass_kg, 40.0);
        assert_eq!(d.torso_size_m(), DVec3::new(0.3, 0.2, 0.2));
        for leg in &d.legs {
            assert_eq!(leg.thigh_length_m(), 0.5);
            assert_eq!(leg.crus_length_m(), 0.5);
            assert_eq!(leg.wheel_radius_m(), 0.15);
            assert_eq!(leg.wheel.mass_kg, 2.0);
            assert_eq!(leg.hip_in_torso_m.z, -0.1);
        }
        assert!((d.total_mass_kg() - 48.0).abs() < 1e-12);
        // Wheel: solid cylinder about its axle (y): m r^2 / 2.
        assert!((d.legs[0].wheel.inertia_kgm2.y_axis.y - 0.0225).abs() < 1e-12);
    }

    #[test]
    fn motor_limits_come_from_the_urdf_and_bad_ones_are_refused() {
        let d = RobotDescription::paper();
        let hip = d.legs[0].limits[0].unwrap();
        let wheel = d.legs[1].limits[2].unwrap();
        assert_eq!((hip.effort_nm, hip.velocity_radps), (300.0, 30.0));
        assert_eq!((wheel.effort_nm, wheel.velocity_radps), (300.0, 60.0));
        let text = include_str!("../../assets/wlr.urdf");
        let bad = text.replacen("effort=\"300\"", "effort=\"-5\"", 1);
        let e = RobotDescription::from_urdf_str(&bad)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("<limit effort> = -5 is out of range: allowed (0, 1e6]"),
            "{e}"
        );
    }

    #[test]
    fn overrides_change_lengths_and_inertias() {
        let d = RobotDescription::paper()
            .with_overrides(&RobotOverrides {
                thigh_length_m: Some(0.6),
                wheel_radius_m: Some(0.2),
                ..Default::default()
            })
            .unwrap();
        assert_eq!(d.legs[1].thigh_length_m(), 0.6);
        assert_eq!(d.legs[1].thigh.com_in_link_m.z, -0.3);
        assert!((d.legs[0].wheel.inertia_kgm2.y_axis.y - 0.5 * 2.0 * 0.04).abs() < 1e-12);
    }

    #[test]
    fn bad_urdf_names_the_element() {
        let text = include_str!("../../assets/wlr.urdf")
            .replace("<mass value=\"40.0\"/>", "<mass value=\"-4\"/>");
        let e = RobotDescription::from_urdf_str(&text)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("link `torso`") && e.contains("mass -4") && e.contains(">= 0"),
            "{e}"
        );
        let e = RobotDescription::from_urdf_str("<robot>")
            .unwrap_err()
            .to_string();
        assert!(e.contains("does not parse"), "{e}");
    }
}
