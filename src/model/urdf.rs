//! A URDF as published or exported from CAD, read with `urdf-rs` and checked, its links joined
//! by fixed joints (and joints locked at an angle) merged into rigid bodies.
//!
//! What `urdf-rs` leaves to us, done here: the tree's shape (one root, one parent per link:
//! a link that is a child twice closes a chain), the inertias' sanity (finite, non-negative
//! mass, a positive-definite tensor when the mass is not zero), the inertial frame's rotation
//! (urdf-rs returns its `rpy` unapplied), and the merge: masses added, the centre of mass
//! weighted, the tensors rotated into the body's frame and moved to the merged CoM by the
//! parallel-axis theorem. A link with no `<inertial>` (urdf-rs gives zero mass) is a virtual
//! link: it adds nothing and is allowed.
//!
//! Frames: each body's frame is its root link's frame (the child frame of the movable joint
//! that leads to it, or the URDF's root link's).

use glam::{DAffine3, DMat3, DQuat, DVec3, EulerRot};
use std::collections::{BTreeMap, HashMap};

/// Why a URDF cannot be used, naming the link or joint.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum UrdfError {
    #[error("the URDF does not parse: {0}")]
    Parse(String),
    #[error("link `{0}`: {1}")]
    Link(String, String),
    #[error("joint `{0}`: {1}")]
    Joint(String, String),
    #[error("the URDF's links form no tree: {0}")]
    Tree(String),
    #[error("the URDF is not the paper's robot as it stands: {0}")]
    Model(String),
}

/// A URDF pose (`xyz`, `rpy`: roll about x, then pitch about y, then yaw about z, all about
/// the fixed axes) as a transform.
pub fn pose(p: &urdf_rs::Pose) -> DAffine3 {
    let [r, pi, y] = p.rpy.0;
    let q = DQuat::from_euler(EulerRot::ZYX, y, pi, r);
    DAffine3::from_rotation_translation(q, DVec3::from_array(p.xyz.0))
}

/// A link's or a merged body's mass properties in a frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassProperties {
    pub mass_kg: f64,
    /// The centre of mass (m).
    pub com_m: DVec3,
    /// The inertia tensor about the centre of mass, in the frame's axes (kg m^2).
    pub inertia_kgm2: DMat3,
}

impl MassProperties {
    pub const ZERO: MassProperties = MassProperties {
        mass_kg: 0.0,
        com_m: DVec3::ZERO,
        inertia_kgm2: DMat3::ZERO,
    };

    /// These properties seen from a frame in which their frame sits at `at`.
    pub fn moved(&self, at: DAffine3) -> MassProperties {
        let r = at.matrix3;
        MassProperties {
            mass_kg: self.mass_kg,
            com_m: at.transform_point3(self.com_m),
            inertia_kgm2: r * self.inertia_kgm2 * r.transpose(),
        }
    }

    /// Two bodies rigidly joined, both in the same frame: masses added, the CoM weighted, each
    /// tensor moved to the joint CoM by the parallel-axis theorem, I + m (|d|^2 E - d d^T).
    pub fn plus(&self, other: &MassProperties) -> MassProperties {
        // one side massless: the other as it is (no rounding from the weighted mean)
        if other.mass_kg == 0.0 {
            return *self;
        }
        if self.mass_kg == 0.0 {
            return *other;
        }
        let mass_kg = self.mass_kg + other.mass_kg;
        let com_m = (self.com_m * self.mass_kg + other.com_m * other.mass_kg) / mass_kg;
        let shifted = |p: &MassProperties| {
            let d = p.com_m - com_m;
            let outer = DMat3::from_cols(d * d.x, d * d.y, d * d.z);
            p.inertia_kgm2
                + (DMat3::from_diagonal(DVec3::splat(d.length_squared())) - outer) * p.mass_kg
        };
        MassProperties {
            mass_kg,
            com_m,
            inertia_kgm2: shifted(self) + shifted(other),
        }
    }
}

/// A link's own mass properties in its frame, checked: a finite, non-negative mass; with mass,
/// a symmetric positive-definite tensor (its leading minors positive).
fn link_mass(link: &urdf_rs::Link) -> Result<MassProperties, UrdfError> {
    let bad = |why: String| UrdfError::Link(link.name.clone(), why);
    let inertial = &link.inertial;
    let m = inertial.mass.value;
    if !m.is_finite() || m < 0.0 {
        return Err(bad(format!("mass {m} kg: it must be a finite number >= 0")));
    }
    let i = &inertial.inertia;
    let values = [i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz];
    if values.iter().any(|v| !v.is_finite()) {
        return Err(bad(format!(
            "inertia {values:?}: every entry must be finite"
        )));
    }
    let tensor = DMat3::from_cols(
        DVec3::new(i.ixx, i.ixy, i.ixz),
        DVec3::new(i.ixy, i.iyy, i.iyz),
        DVec3::new(i.ixz, i.iyz, i.izz),
    );
    let minors = [i.ixx, i.ixx * i.iyy - i.ixy * i.ixy, tensor.determinant()];
    if m > 0.0 && minors.iter().any(|&d| d <= 0.0) {
        return Err(bad(format!(
            "inertia (ixx {}, iyy {}, izz {}, ixy {}, ixz {}, iyz {}) is not positive definite",
            i.ixx, i.iyy, i.izz, i.ixy, i.ixz, i.iyz
        )));
    }
    let own = MassProperties {
        mass_kg: m,
        com_m: DVec3::ZERO,
        inertia_kgm2: if m > 0.0 { tensor } else { DMat3::ZERO },
    };
    Ok(own.moved(pose(&inertial.origin)))
}

/// A rigid body: links joined by fixed joints.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// Its root link's name (its frame's).
    pub name: String,
    /// Its links, root first, each with its pose in the body's frame.
    pub links: Vec<(String, DAffine3)>,
    pub mass: MassProperties,
}

/// A joint that moves: between two bodies, in the parent body's frame.
#[derive(Debug, Clone, PartialEq)]
pub struct MovingJoint {
    pub name: String,
    pub kind: urdf_rs::JointType,
    /// Indices into [`MergedRobot::bodies`].
    pub parent: usize,
    pub child: usize,
    /// The child body's frame in the parent body's at the joint's zero.
    pub origin: DAffine3,
    /// The axis, unit length, in the child's (= the joint's) frame.
    pub axis: DVec3,
    pub limit: urdf_rs::JointLimit,
}

/// The robot as rigid bodies and the joints that move between them.
#[derive(Debug, Clone, PartialEq)]
pub struct MergedRobot {
    /// The root body first.
    pub bodies: Vec<Body>,
    pub joints: Vec<MovingJoint>,
}

/// Parses URDF text.
pub fn parse(text: &str) -> Result<urdf_rs::Robot, UrdfError> {
    urdf_rs::read_from_string(text).map_err(|e| UrdfError::Parse(e.to_string()))
}

/// Reads `text` and merges it ([`merge`]) with no joint locked.
pub fn read_merged(text: &str) -> Result<MergedRobot, UrdfError> {
    merge(&parse(text)?, &BTreeMap::new())
}

/// Whether `joint` is merged: a fixed joint, or one `locked` at an angle.
fn is_merged(joint: &urdf_rs::Joint, locked: &BTreeMap<String, f64>) -> bool {
    joint.joint_type == urdf_rs::JointType::Fixed || locked.contains_key(&joint.name)
}

/// The child's frame in the parent's: the joint's origin, then (a locked joint) its motion
/// at the locked value, a turn about the axis (rad) or a slide along it (m).
fn joint_pose(joint: &urdf_rs::Joint, locked: &BTreeMap<String, f64>) -> DAffine3 {
    let origin = pose(&joint.origin);
    let Some(&q) = locked.get(&joint.name) else {
        return origin;
    };
    let axis = DVec3::from_array(joint.axis.xyz.0).normalize_or_zero();
    match joint.joint_type {
        urdf_rs::JointType::Prismatic => origin * DAffine3::from_translation(axis * q),
        _ => origin * DAffine3::from_axis_angle(axis, q),
    }
}

/// The links' tree: each link's parent joint and child joints (indices into the file's), and
/// its root.
struct Tree<'a> {
    index: HashMap<&'a str, usize>,
    parent_of: Vec<Option<usize>>,
    children: Vec<Vec<usize>>,
    root: usize,
}

/// The tree checked: every joint's links known, one parent per link, one root.
fn tree(robot: &urdf_rs::Robot) -> Result<Tree<'_>, UrdfError> {
    let index: HashMap<&str, usize> = robot
        .links
        .iter()
        .enumerate()
        .map(|(i, l)| (l.name.as_str(), i))
        .collect();
    let mut parent_of: Vec<Option<usize>> = vec![None; robot.links.len()];
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); robot.links.len()];
    for (j, joint) in robot.joints.iter().enumerate() {
        let find = |name: &str| {
            index.get(name).copied().ok_or_else(|| {
                UrdfError::Joint(
                    joint.name.clone(),
                    format!("its link `{name}` is not in the file"),
                )
            })
        };
        let (p, c) = (find(&joint.parent.link)?, find(&joint.child.link)?);
        if let Some(other) = parent_of[c] {
            return Err(UrdfError::Tree(format!(
                "link `{}` is the child of joints `{}` and `{}`: a closed chain, which the \
                 controller's model cannot take",
                robot.links[c].name, robot.joints[other].name, joint.name
            )));
        }
        parent_of[c] = Some(j);
        children[p].push(j);
    }
    let roots: Vec<usize> = (0..robot.links.len())
        .filter(|&l| parent_of[l].is_none())
        .collect();
    let [root] = roots[..] else {
        let names: Vec<&str> = roots
            .iter()
            .map(|&l| robot.links[l].name.as_str())
            .collect();
        return Err(UrdfError::Tree(format!(
            "{} links have no parent ({}): one root is needed",
            names.len(),
            names.join(", ")
        )));
    };
    Ok(Tree {
        index,
        parent_of,
        children,
        root,
    })
}

/// Each locked joint is in the file and held at a finite value.
fn check_locked(robot: &urdf_rs::Robot, locked: &BTreeMap<String, f64>) -> Result<(), UrdfError> {
    for (name, q) in locked {
        let Some(j) = robot.joints.iter().find(|j| &j.name == name) else {
            let moving: Vec<&str> = robot
                .joints
                .iter()
                .filter(|j| j.joint_type != urdf_rs::JointType::Fixed)
                .map(|j| j.name.as_str())
                .collect();
            return Err(UrdfError::Joint(
                name.clone(),
                format!(
                    "it is locked but not in the file; its moving joints: {}",
                    moving.join(", ")
                ),
            ));
        };
        if !q.is_finite() {
            return Err(UrdfError::Joint(
                j.name.clone(),
                format!("locked at {q}: the value must be a finite number"),
            ));
        }
    }
    Ok(())
}

/// The links' tree checked (every joint's links known, one parent per link, one root) and
/// its fixed joints merged, with the joints in `locked` (name, angle in rad or travel in m)
/// held at those values and merged as fixed ones.
pub fn merge(
    robot: &urdf_rs::Robot,
    locked: &BTreeMap<String, f64>,
) -> Result<MergedRobot, UrdfError> {
    check_locked(robot, locked)?;
    let Tree {
        index,
        parent_of,
        children,
        root,
    } = tree(robot)?;
    let mut merged = MergedRobot {
        bodies: Vec::new(),
        joints: Vec::new(),
    };
    // depth first from the root: (link, its body, its pose in the body)
    let mut stack = vec![(root, None::<(usize, DAffine3)>)];
    let mut seen = 0;
    while let Some((link, from)) = stack.pop() {
        seen += 1;
        let l = &robot.links[link];
        let own = link_mass(l)?;
        let (body, at) = match from {
            // a fixed joint's child: part of the parent's body
            Some((body, at))
                if parent_of[link].is_some_and(|j| is_merged(&robot.joints[j], locked)) =>
            {
                (body, at)
            }
            _ => {
                let b = merged.bodies.len();
                merged.bodies.push(Body {
                    name: l.name.clone(),
                    links: Vec::new(),
                    mass: MassProperties::ZERO,
                });
                if let (Some((parent_body, at)), Some(j)) = (from, parent_of[link]) {
                    merged
                        .joints
                        .push(moving_joint(&robot.joints[j], parent_body, b, at)?);
                }
                (b, DAffine3::IDENTITY)
            }
        };
        let b = &mut merged.bodies[body];
        b.links.push((l.name.clone(), at));
        b.mass = b.mass.plus(&own.moved(at));
        for &j in &children[link] {
            let joint = &robot.joints[j];
            let child = index[joint.child.link.as_str()];
            stack.push((child, Some((body, at * joint_pose(joint, locked)))));
        }
    }
    if seen != robot.links.len() {
        return Err(UrdfError::Tree(
            "some links are not reached from the root".into(),
        ));
    }
    Ok(merged)
}

/// A movable joint between bodies: `at` is the joint's frame in the parent body.
fn moving_joint(
    joint: &urdf_rs::Joint,
    parent: usize,
    child: usize,
    at: DAffine3,
) -> Result<MovingJoint, UrdfError> {
    let axis = DVec3::from_array(joint.axis.xyz.0);
    if !axis.is_finite() || axis.length() < 1e-9 {
        return Err(UrdfError::Joint(
            joint.name.clone(),
            format!(
                "axis {:?}: it must be a non-zero finite vector",
                joint.axis.xyz.0
            ),
        ));
    }
    Ok(MovingJoint {
        name: joint.name.clone(),
        kind: joint.joint_type.clone(),
        parent,
        child,
        origin: at,
        axis: axis.normalize(),
        limit: joint.limit.clone(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: DMat3, b: DMat3) -> bool {
        // 1e-12 kg m^2: rounding of a few products of numbers near 1
        (a - b).to_cols_array().iter().all(|d| d.abs() < 1e-12)
    }

    fn box_inertia(m: f64, s: DVec3) -> DMat3 {
        DMat3::from_diagonal(
            DVec3::new(
                s.y * s.y + s.z * s.z,
                s.x * s.x + s.z * s.z,
                s.x * s.x + s.y * s.y,
            ) * (m / 12.0),
        )
    }

    /// Two boxes of 1 x 1 x 1 m and 2 kg each, side by side along x and joined by a fixed
    /// joint, merge into one 2 x 1 x 1 m box of 4 kg (its CoM where they touch); a third link
    /// with no inertial (a sensor frame) adds nothing.
    #[test]
    fn two_boxes_merge_into_one() {
        let i = box_inertia(2.0, DVec3::ONE);
        let inertial = |x: f64| {
            format!(
                r#"<inertial><origin xyz="{x} 0 0"/><mass value="2"/><inertia ixx="{}" iyy="{}" izz="{}" ixy="0" ixz="0" iyz="0"/></inertial>"#,
                i.x_axis.x, i.y_axis.y, i.z_axis.z
            )
        };
        let text = format!(
            r#"<robot name="r"><link name="a">{}</link><link name="b">{}</link><link name="imu"/>
               <joint name="ab" type="fixed"><parent link="a"/><child link="b"/><origin xyz="1 0 0"/></joint>
               <joint name="ai" type="fixed"><parent link="a"/><child link="imu"/><origin xyz="0 0 0.3"/></joint></robot>"#,
            inertial(0.0),
            inertial(0.0)
        );
        let m = read_merged(&text).unwrap();
        assert_eq!(m.bodies.len(), 1);
        assert!(m.joints.is_empty());
        let b = &m.bodies[0].mass;
        assert_eq!(b.mass_kg, 4.0);
        assert!((b.com_m - DVec3::new(0.5, 0.0, 0.0)).length() < 1e-15);
        assert!(close(
            b.inertia_kgm2,
            box_inertia(4.0, DVec3::new(2.0, 1.0, 1.0))
        ));
    }

    /// A box's inertial turned by rpy: its tensor in the link's frame is the turned one (a box
    /// long along x turned a quarter about z is long along y).
    #[test]
    fn an_inertial_turned_by_rpy_is_turned() {
        let i = box_inertia(3.0, DVec3::new(0.6, 0.2, 0.1));
        let text = format!(
            r#"<robot name="r"><link name="a"><inertial><origin rpy="0 0 1.5707963267948966"/><mass value="3"/><inertia ixx="{}" iyy="{}" izz="{}" ixy="0" ixz="0" iyz="0"/></inertial></link></robot>"#,
            i.x_axis.x, i.y_axis.y, i.z_axis.z
        );
        let m = read_merged(&text).unwrap();
        assert!(close(
            m.bodies[0].mass.inertia_kgm2,
            box_inertia(3.0, DVec3::new(0.2, 0.6, 0.1))
        ));
    }

    /// A revolute joint starts a body of its own; its origin is in the parent body's frame,
    /// through a fixed joint's offset.
    #[test]
    fn a_revolute_joint_starts_a_body_at_its_origin() {
        let text = r#"<robot name="r"><link name="base"/><link name="plate"/><link name="thigh"/>
            <joint name="fix" type="fixed"><parent link="base"/><child link="plate"/><origin xyz="0 0.2 0"/></joint>
            <joint name="hip" type="revolute"><parent link="plate"/><child link="thigh"/><origin xyz="0 0 -0.1"/><axis xyz="0 0 2"/>
              <limit lower="-1" upper="1" effort="30" velocity="10"/></joint></robot>"#;
        let m = read_merged(text).unwrap();
        assert_eq!(m.bodies.len(), 2);
        let j = &m.joints[0];
        assert_eq!((j.name.as_str(), j.parent, j.child), ("hip", 0, 1));
        assert!((j.origin.translation - DVec3::new(0.0, 0.2, -0.1)).length() < 1e-15);
        assert_eq!(j.axis, DVec3::Z);
        assert_eq!(j.limit.effort, 30.0);
    }

    /// What the controller cannot use is named: a closed chain, two roots, a negative mass, a
    /// tensor that is not positive definite, a zero axis.
    #[test]
    fn bad_files_name_the_link_or_joint() {
        let two_parents = r#"<robot name="r"><link name="a"/><link name="b"/><link name="c"/>
            <joint name="j1" type="revolute"><parent link="a"/><child link="c"/><axis xyz="0 1 0"/><limit effort="1" velocity="1"/></joint>
            <joint name="j2" type="revolute"><parent link="b"/><child link="c"/><axis xyz="0 1 0"/><limit effort="1" velocity="1"/></joint>
            <joint name="j3" type="fixed"><parent link="a"/><child link="b"/></joint></robot>"#;
        let e = read_merged(two_parents).unwrap_err().to_string();
        assert!(e.contains("closed chain") && e.contains("`c`"), "{e}");
        let two_roots = r#"<robot name="r"><link name="a"/><link name="b"/></robot>"#;
        let e = read_merged(two_roots).unwrap_err().to_string();
        assert!(e.contains("2 links have no parent"), "{e}");
        let inertial = |m: &str, ixx: &str| {
            format!(
                r#"<robot name="r"><link name="torso"><inertial><mass value="{m}"/><inertia ixx="{ixx}" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link></robot>"#
            )
        };
        let e = read_merged(&inertial("-1", "1")).unwrap_err().to_string();
        assert!(e.contains("link `torso`") && e.contains(">= 0"), "{e}");
        let e = read_merged(&inertial("1", "-0.5")).unwrap_err().to_string();
        assert!(
            e.contains("link `torso`") && e.contains("positive definite"),
            "{e}"
        );
        let zero_axis = r#"<robot name="r"><link name="a"/><link name="b"/>
            <joint name="knee" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 0"/><limit effort="1" velocity="1"/></joint></robot>"#;
        let e = read_merged(zero_axis).unwrap_err().to_string();
        assert!(e.contains("joint `knee`") && e.contains("axis"), "{e}");
    }

    /// The shipped robot reads: a torso and two legs of three moving joints each.
    #[test]
    fn the_shipped_robot_reads_as_seven_bodies() {
        let text = std::fs::read_to_string("assets/wlr.urdf").unwrap();
        let m = read_merged(&text).unwrap();
        assert_eq!((m.bodies.len(), m.joints.len()), (7, 6));
        let total: f64 = m.bodies.iter().map(|b| b.mass.mass_kg).sum();
        let paper = crate::model::description::RobotDescription::paper().total_mass_kg();
        assert!((total - paper).abs() < 1e-12, "{total} vs {paper}");
    }
}
