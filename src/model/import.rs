//! A URDF's merged bodies ([`super::urdf`]) and joint roles ([`super::roles`]) turned into the
//! paper's robot ([`RobotDescription`]): a torso (the root body: everything above the hips)
//! and two legs of thigh, crus and wheel, whatever the file's frame conventions.
//!
//! The file's joints may turn about z in frames rotated by rpy, either way, with the legs bent
//! at zero: each leg joint's axis, turned into the torso's frame at the file's zero pose, must
//! lie along the torso's lateral axis y (the paper's leg is planar), and its sign gives the
//! joint's direction. Each leg link then gets a *canonical* frame, the paper's: its origin at
//! its proximal joint, its axes the torso's turned about y so that the next joint lies straight
//! below (z down the link). In those frames the legs hang straight down at zero angles, as the
//! simulator and the controller expect; a file's joint angle q maps to the canonical one as
//! `sign * q + offset` ([`JointMap`]). Masses, centres of mass and tensors are re-expressed in
//! the canonical frames (rotations only, so the shipped robot's values pass through bit for
//! bit).
//!
//! Shapes: the wheel's collision cylinder about its axle (the outermost, when a hub and a tire
//! are merged) is its contact shape and radius; the thigh and crus keep a collision cylinder
//! along them or an unrotated box, and the torso an unrotated box; otherwise a stand-in is
//! drawn in the collision view (a rod between the joints, a box about the torso's CoM), and
//! in place of the meshes where the link has none.

use super::description::{
    DescriptionError, JointLimit, LegDescription, Link, RobotDescription, Shape, Visual,
};
use super::meshes::{MeshLibrary, TriMesh};
use super::roles::{self, FoundBy, Role, Roles};
use super::urdf::{self, MassProperties, MergedRobot, MovingJoint, UrdfError};
use glam::{DAffine3, DMat3, DVec3};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A visual's mesh from the file name the URDF gives (as written): the mesh, or None where
/// meshes are not drawn (a robot read from text, with no folder to find them in).
pub type MeshLoader<'a> = dyn FnMut(&str) -> Result<Option<Arc<TriMesh>>, UrdfError> + 'a;

/// What the user adds to the file: joint roles (`--joint`, `[robot.joints]`) and joints held
/// at an angle (`--lock`, `[robot.locked]`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ImportOptions {
    pub joints: BTreeMap<Role, String>,
    /// Joint name, angle (rad; m for a prismatic joint).
    pub locked: BTreeMap<String, f64>,
    /// Folders holding packages, for `package://` mesh paths (`--package-path`).
    pub package_paths: Vec<PathBuf>,
}

/// How a file's joint angle maps to the paper's: `canonical = sign * file + offset`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointMap {
    pub sign: f64,
    pub offset_rad: f64,
}

/// The robot as understood: the paper's description and what led to it.
#[derive(Debug, Clone)]
pub struct Imported {
    pub description: RobotDescription,
    pub merged: MergedRobot,
    pub roles: Roles,
    /// Per leg (left, right), hip, knee, wheel.
    pub maps: [[JointMap; 3]; 2],
    /// The position limits in canonical angles (rad), None where the joint is continuous or
    /// its limits are unusable (lower >= upper: exporters write 0 0 for wheels).
    pub ranges_rad: [[Option<(f64, f64)>; 3]; 2],
    /// The links drawn as stand-ins (no usable collision primitive), by name.
    pub stand_ins: Vec<String>,
    /// Each mesh the file names, by link, found on disk (empty for a file read from text).
    pub meshes: Vec<(String, PathBuf)>,
}

/// Within this of the torso's lateral axis (rad, about 0.06 degrees), a leg joint's axis is
/// taken as that axis: CAD exports write pi/2 as 1.5708 (3.7e-6 rad off).
const AXIS_TOLERANCE_RAD: f64 = 1e-3;

/// Reads the URDF at `path` as the paper's robot; its errors name the file.
pub fn import_file(path: &Path, options: &ImportOptions) -> Result<Imported, DescriptionError> {
    let shown = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| DescriptionError::Io {
        path: shown.clone(),
        source,
    })?;
    let read = || -> Result<Imported, DescriptionError> {
        let robot = urdf::parse(&text)?;
        let meshes = super::meshes::resolve_all(&robot, path, &options.package_paths)?;
        let mut library = MeshLibrary::default();
        let mut load = |filename: &str| {
            let found = super::meshes::candidates(filename, path, &options.package_paths)
                .into_iter()
                .find(|p| p.is_file());
            // resolve_all found every one already
            let Some(found) = found else { return Ok(None) };
            library
                .get(&found)
                .map_err(|e| UrdfError::Model(e.to_string()))
        };
        Ok(Imported {
            meshes,
            ..import_drawn(&robot, options, &mut load)?
        })
    };
    read().map_err(|e| match e {
        DescriptionError::Urdf(source) => DescriptionError::InFile {
            path: shown,
            source,
        },
        other => other,
    })
}

/// Reads URDF text as the paper's robot.
pub fn import_str(text: &str, options: &ImportOptions) -> Result<Imported, DescriptionError> {
    import(&urdf::parse(text)?, options)
}

/// The parsed file as the paper's robot: merged, roles found, each leg checked and turned into
/// canonical frames, the description validated; no meshes drawn.
pub fn import(
    robot: &urdf_rs::Robot,
    options: &ImportOptions,
) -> Result<Imported, DescriptionError> {
    import_drawn(robot, options, &mut |_| Ok(None))
}

/// [`import`], each link's visual meshes loaded by `load` and placed in its canonical frame.
pub fn import_drawn(
    robot: &urdf_rs::Robot,
    options: &ImportOptions,
    load: &mut MeshLoader<'_>,
) -> Result<Imported, DescriptionError> {
    let merged = urdf::merge(robot, &options.locked)?;
    let roles = roles::find(&merged, &options.joints)?;
    let extra: Vec<&str> = (0..merged.joints.len())
        .filter(|j| !roles.joints.contains(j))
        .map(|j| merged.joints[j].name.as_str())
        .collect();
    if !extra.is_empty() {
        return Err(UrdfError::Model(format!(
            "joints {} move but are none of the legs' hip, knee and wheel: lock each with \
                 --lock NAME=RAD or in the scenario's [robot.locked]",
            extra.join(", ")
        ))
        .into());
    }
    let mut stand_ins = Vec::new();
    let (left, right) = (
        leg(robot, &merged, &roles, 0, &mut stand_ins, load)?,
        leg(robot, &merged, &roles, 1, &mut stand_ins, load)?,
    );
    let mut torso = torso(robot, &merged, [&left.0, &right.0], &mut stand_ins);
    torso.visuals = visuals(robot, &merged.bodies[0], DAffine3::IDENTITY, load)?;
    let mut description = RobotDescription {
        torso,
        legs: [left.0, right.0],
    };
    drop_primitives_without_meshes(&mut description);
    description.validate()?;
    Ok(Imported {
        description,
        merged,
        roles,
        maps: [left.1, right.1],
        ranges_rad: [left.2, right.2],
        stand_ins,
        meshes: Vec::new(),
    })
}

type LegParts = (LegDescription, [JointMap; 3], [Option<(f64, f64)>; 3]);

/// One leg: its joints checked (a revolute chain torso, thigh, crus, wheel about the lateral
/// axis), its canonical frames, links, offsets, limits.
fn leg(
    robot: &urdf_rs::Robot,
    merged: &MergedRobot,
    roles: &Roles,
    i: usize,
    stand_ins: &mut Vec<String>,
    load: &mut MeshLoader<'_>,
) -> Result<LegParts, UrdfError> {
    let joint = |k: usize| &merged.joints[roles.joints[i * 3 + k]];
    let [hip, knee, wheel] = [joint(0), joint(1), joint(2)];
    check_chain(merged, i, [hip, knee, wheel])?;
    // each joint's (= its child body's) axes in the torso's at the file's zero pose
    let r_hip = hip.origin.matrix3;
    let r_knee = r_hip * knee.origin.matrix3;
    let r_wheel = r_knee * wheel.origin.matrix3;
    let mut sign = [0.0; 3];
    for (k, (j, r)) in [(hip, r_hip), (knee, r_knee), (wheel, r_wheel)]
        .into_iter()
        .enumerate()
    {
        sign[k] = lateral_sign(j, r * j.axis, Role::ALL[i * 3 + k])?;
    }
    // the next joint from each, in the torso's axes
    let to_knee = r_hip * knee.origin.translation;
    let to_wheel = r_knee * wheel.origin.translation;
    let (a_thigh, l2) = (
        f64::atan2(-to_knee.x, -to_knee.z),
        to_knee.x.hypot(to_knee.z),
    );
    let (a_crus, l1) = (
        f64::atan2(-to_wheel.x, -to_wheel.z),
        to_wheel.x.hypot(to_wheel.z),
    );
    let canon = |a: f64| DMat3::from_rotation_y(a);
    let (c_thigh, c_crus) = (canon(a_thigh), canon(a_crus));
    let body = |j: &MovingJoint, c: DMat3, r: DMat3| {
        (
            &merged.bodies[j.child],
            DAffine3::from_mat3(c.transpose() * r),
        )
    };
    let (thigh_b, thigh_x) = body(hip, c_thigh, r_hip);
    let (crus_b, crus_x) = body(knee, c_crus, r_knee);
    let (wheel_b, wheel_x) = body(wheel, c_crus, r_wheel);
    let knee_in_thigh_m = DVec3::new(0.0, to_knee.y, -l2);
    let wheel_in_crus_m = DVec3::new(0.0, to_wheel.y, -l1);
    let rod = |b: &urdf::Body, x: DAffine3, to: DVec3, stand_ins: &mut Vec<String>| {
        let mut link = link_of(b, x);
        rod_shape(robot, b, x, to, &mut link, stand_ins);
        link
    };
    let mut thigh = rod(thigh_b, thigh_x, knee_in_thigh_m, stand_ins);
    thigh.visuals = visuals(robot, thigh_b, thigh_x, load)?;
    let mut crus = rod(crus_b, crus_x, wheel_in_crus_m, stand_ins);
    crus.visuals = visuals(robot, crus_b, crus_x, load)?;
    let mut wheel_link = link_of(wheel_b, wheel_x);
    wheel_shape(robot, wheel_b, wheel_x, wheel, &mut wheel_link)?;
    wheel_link.visuals = visuals(robot, wheel_b, wheel_x, load)?;
    let offsets = [a_thigh, a_crus - a_thigh, 0.0];
    let maps: [JointMap; 3] = std::array::from_fn(|k| JointMap {
        sign: sign[k],
        offset_rad: offsets[k],
    });
    let [l_hip, l_knee, l_wheel] = [hip, knee, wheel].map(motor_limit);
    let ranges = std::array::from_fn(|k| range(joint(k), maps[k]));
    let description = LegDescription {
        thigh,
        crus,
        wheel: wheel_link,
        hip_in_torso_m: hip.origin.translation,
        knee_in_thigh_m,
        wheel_in_crus_m,
        limits: [l_hip?, l_knee?, l_wheel?],
    };
    Ok((description, maps, ranges))
}

/// The leg's three joints: revolute (or continuous), hanging from the torso in a chain.
fn check_chain(merged: &MergedRobot, i: usize, joints: [&MovingJoint; 3]) -> Result<(), UrdfError> {
    let root = &merged.bodies[0].name;
    let mut parent = 0;
    for (k, j) in joints.into_iter().enumerate() {
        let role = Role::ALL[i * 3 + k].key();
        match j.kind {
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {}
            ref other => {
                return Err(UrdfError::Joint(
                    j.name.clone(),
                    format!("the {role} is {other:?}: the paper's leg needs revolute joints")
                        .to_lowercase(),
                ))
            }
        }
        if j.parent != parent {
            let expected = &merged.bodies[parent].name;
            let what = if k == 0 {
                format!("the torso (the root body `{root}`)")
            } else {
                format!("the body `{expected}` that the leg's previous joint moves")
            };
            return Err(UrdfError::Joint(
                j.name.clone(),
                format!("as {role} it must hang from {what}"),
            ));
        }
        parent = j.child;
    }
    Ok(())
}

/// +1 or -1: the direction of `axis` (the joint's, in the torso's frame) along the lateral
/// axis y; an error naming the joint where it is not that axis.
fn lateral_sign(joint: &MovingJoint, axis: DVec3, role: Role) -> Result<f64, UrdfError> {
    if axis.x.hypot(axis.z) > AXIS_TOLERANCE_RAD {
        return Err(UrdfError::Joint(
            joint.name.clone(),
            format!(
                "as {} it turns about ({:.3}, {:.3}, {:.3}) in the torso's frame at the zero pose, \
                 not the lateral axis y: the paper's leg is planar (pitch joints only); a joint \
                 that is not a pitch joint must be locked (--lock NAME=RAD)",
                role.key(),
                axis.x,
                axis.y,
                axis.z
            ),
        ));
    }
    Ok(axis.y.signum())
}

/// A body's mass properties in its canonical frame (`x`: the body's frame in the canonical).
fn link_of(b: &urdf::Body, x: DAffine3) -> Link {
    let m: MassProperties = b.mass.moved(x);
    // a diagonal tensor stays the diagonal it was read as (its zeros turned by an identity
    // may come out as -0.0; the shipped robot's bits stay the same)
    let i = m.inertia_kgm2;
    let off = [
        i.x_axis.y, i.x_axis.z, i.y_axis.z, i.y_axis.x, i.z_axis.x, i.z_axis.y,
    ];
    let inertia_kgm2 = if off.iter().all(|&v| v == 0.0) {
        DMat3::from_diagonal(DVec3::new(i.x_axis.x, i.y_axis.y, i.z_axis.z))
    } else {
        i
    };
    Link {
        name: b.name.clone(),
        mass_kg: m.mass_kg,
        com_in_link_m: m.com_m,
        inertia_kgm2,
        // set by the caller
        shape: Shape::Box {
            size_m: DVec3::ZERO,
        },
        shape_origin_m: DVec3::ZERO,
        shape_axis_y: false,
        visuals: Vec::new(),
    }
}

/// Each collision primitive of a body's links, posed in the canonical frame.
fn collisions<'a>(
    robot: &'a urdf_rs::Robot,
    b: &'a urdf::Body,
    x: DAffine3,
) -> impl Iterator<Item = (&'a urdf_rs::Geometry, DAffine3)> + 'a {
    b.links.iter().flat_map(move |(name, at)| {
        robot
            .links
            .iter()
            .filter(move |l| &l.name == name)
            .flat_map(|l| l.collision.iter())
            .map(move |c| (&c.geometry, x * *at * urdf::pose(&c.origin)))
    })
}

/// Each visual of a body's links, posed in the canonical frame (`x`: the body's frame in the
/// canonical), with its scale and colour: its mesh, or its box, cylinder or sphere made into
/// triangles (kept only where the robot has a mesh: [`drop_primitives_without_meshes`]).
fn visuals(
    robot: &urdf_rs::Robot,
    b: &urdf::Body,
    x: DAffine3,
    load: &mut MeshLoader<'_>,
) -> Result<Vec<Visual>, UrdfError> {
    let mut out = Vec::new();
    for (name, at) in &b.links {
        for l in robot.links.iter().filter(|l| &l.name == name) {
            for v in &l.visual {
                let (mesh, scale, primitive) = match &v.geometry {
                    urdf_rs::Geometry::Mesh { filename, scale } => {
                        let Some(mesh) = load(filename).map_err(|e| match e {
                            UrdfError::Model(m) => UrdfError::Link(l.name.clone(), m),
                            other => other,
                        })?
                        else {
                            continue;
                        };
                        let scale = scale
                            .as_ref()
                            .map_or(DVec3::ONE, |s| DVec3::from_array(s.0));
                        (mesh, scale, false)
                    }
                    g => match TriMesh::of_primitive(g) {
                        Some(m) => (Arc::new(m), DVec3::ONE, true),
                        None => continue,
                    },
                };
                out.push(Visual {
                    mesh,
                    link_from_mesh: x * *at * urdf::pose(&v.origin) * DAffine3::from_scale(scale),
                    rgba: material_rgba(robot, v.material.as_ref()),
                    primitive,
                });
            }
        }
    }
    Ok(out)
}

/// A robot with no mesh visual is drawn by its collision shapes (as the paper's robot, whose
/// visuals are its collision shapes): its box, cylinder and sphere visuals are dropped. Beside
/// meshes (a CAD export's sensor box, a lidar's cylinder) they are kept and drawn.
fn drop_primitives_without_meshes(d: &mut RobotDescription) {
    if d.links().flat_map(|l| &l.visuals).any(|v| !v.primitive) {
        return;
    }
    d.torso.visuals.clear();
    for leg in &mut d.legs {
        for link in [&mut leg.thigh, &mut leg.crus, &mut leg.wheel] {
            link.visuals.clear();
        }
    }
}

/// A visual's colour: its material's `<color rgba>`, or the robot's material of that name,
/// else a neutral grey; turned from sRGB (as the file's values are meant, and as RViz shows
/// them) into the renderer's linear RGB.
pub fn material_rgba(robot: &urdf_rs::Robot, material: Option<&urdf_rs::Material>) -> [f32; 4] {
    let color = material.and_then(|m| {
        m.color.clone().or_else(|| {
            robot
                .materials
                .iter()
                .find(|n| n.name == m.name)
                .and_then(|n| n.color.clone())
        })
    });
    let Some(c) = color else {
        return [0.45, 0.46, 0.48, 1.0];
    };
    let linear = |v: f64| {
        let v = v.clamp(0.0, 1.0);
        (if v <= 0.04045 {
            v / 12.92
        } else {
            ((v + 0.055) / 1.055).powf(2.4)
        }) as f32
    };
    [
        linear(c.rgba.0[0]),
        linear(c.rgba.0[1]),
        linear(c.rgba.0[2]),
        c.rgba.0[3].clamp(0.0, 1.0) as f32,
    ]
}

fn along(v: DVec3, axis: DVec3) -> bool {
    (v - axis).length() < AXIS_TOLERANCE_RAD
}

/// The wheel's contact shape: the largest collision cylinder about the axle (its axis along
/// the canonical y, its centre on the axle) or sphere centred on the axle (a ball wheel;
/// of a cylinder and a sphere of one radius, the cylinder), or an error naming the wheel's
/// joint.
fn wheel_shape(
    robot: &urdf_rs::Robot,
    b: &urdf::Body,
    x: DAffine3,
    joint: &MovingJoint,
    link: &mut Link,
) -> Result<(), UrdfError> {
    let best = collisions(robot, b, x)
        .filter_map(|(g, at)| {
            let on_axle = at.translation.x.hypot(at.translation.z) < 1e-6;
            match *g {
                urdf_rs::Geometry::Cylinder { radius, length } => {
                    let axis = at.matrix3 * DVec3::Z;
                    ((along(axis, DVec3::Y) || along(axis, -DVec3::Y)) && on_axle).then_some((
                        Shape::Cylinder {
                            radius_m: radius,
                            length_m: length,
                        },
                        at.translation,
                    ))
                }
                urdf_rs::Geometry::Sphere { radius } => {
                    on_axle.then_some((Shape::Sphere { radius_m: radius }, at.translation))
                }
                _ => None,
            }
        })
        .max_by(|a, b| {
            let radius = |s: &Shape| match *s {
                Shape::Cylinder { radius_m, .. } | Shape::Sphere { radius_m } => radius_m,
                Shape::Box { .. } => 0.0,
            };
            let cylinder = |s: &Shape| matches!(s, Shape::Cylinder { .. });
            radius(&a.0)
                .total_cmp(&radius(&b.0))
                .then(cylinder(&a.0).cmp(&cylinder(&b.0)))
        });
    let Some((shape, origin)) = best else {
        return Err(UrdfError::Joint(
            joint.name.clone(),
            format!(
                "its wheel (body `{}`) has no collision cylinder about the axle nor sphere on \
                 it: the contact with the ground needs one (<collision><geometry><cylinder>, \
                 its axis along the joint's, or <sphere>, centred on the joint's axis)",
                b.name
            ),
        ));
    };
    link.shape = shape;
    link.shape_origin_m = origin;
    link.shape_axis_y = true;
    Ok(())
}

/// A thigh's or crus' drawn shape: a collision cylinder along the link (canonical z) or an
/// unrotated box, else a rod from the joint to `to` (the next joint) recorded as a stand-in.
fn rod_shape(
    robot: &urdf_rs::Robot,
    b: &urdf::Body,
    x: DAffine3,
    to: DVec3,
    link: &mut Link,
    stand_ins: &mut Vec<String>,
) {
    let found = collisions(robot, b, x).find_map(|(g, at)| primitive(g, at, true));
    let (shape, origin) = found.unwrap_or_else(|| {
        stand_ins.push(b.name.clone());
        let length_m = to.length();
        let radius_m = (0.06 * length_m).clamp(0.005, 0.04);
        (Shape::Cylinder { radius_m, length_m }, to / 2.0)
    });
    link.shape = shape;
    link.shape_origin_m = origin;
}

/// A cylinder along z (`cylinders`) or an unrotated box, posed at `at`, as our shape and its
/// centre.
fn primitive(g: &urdf_rs::Geometry, at: DAffine3, cylinders: bool) -> Option<(Shape, DVec3)> {
    let unrotated = (at.matrix3 - DMat3::IDENTITY)
        .to_cols_array()
        .iter()
        .all(|d| d.abs() < 1e-9);
    match *g {
        urdf_rs::Geometry::Cylinder { radius, length }
            if cylinders && along(at.matrix3 * DVec3::Z, DVec3::Z) =>
        {
            Some((
                Shape::Cylinder {
                    radius_m: radius,
                    length_m: length,
                },
                at.translation,
            ))
        }
        urdf_rs::Geometry::Box { ref size } if unrotated => Some((
            Shape::Box {
                size_m: DVec3::from_array(size.0),
            },
            at.translation,
        )),
        _ => None,
    }
}

/// The torso: the root body, its shape an unrotated collision box, else a stand-in box about
/// its CoM as wide as the hips are apart.
fn torso(
    robot: &urdf_rs::Robot,
    merged: &MergedRobot,
    legs: [&LegDescription; 2],
    stand_ins: &mut Vec<String>,
) -> Link {
    let b = &merged.bodies[0];
    let mut link = link_of(b, DAffine3::IDENTITY);
    let found =
        collisions(robot, b, DAffine3::IDENTITY).find_map(|(g, at)| primitive(g, at, false));
    let (shape, origin) = found.unwrap_or_else(|| {
        stand_ins.push(b.name.clone());
        let track = (legs[0].hip_in_torso_m.y - legs[1].hip_in_torso_m.y).abs();
        let drop = (link.com_in_link_m.z - legs[0].hip_in_torso_m.z).abs();
        let size_m = DVec3::new(track.max(0.05), track.max(0.05), (2.0 * drop).max(0.05));
        (Shape::Box { size_m }, link.com_in_link_m)
    });
    link.shape = shape;
    link.shape_origin_m = origin;
    link
}

/// The motor's limits from `<limit effort velocity>`: None where the file gives none (both
/// 0, urdf-rs's default, or infinite); an error naming the joint for a negative, NaN or
/// too large value.
fn motor_limit(j: &MovingJoint) -> Result<Option<JointLimit>, UrdfError> {
    let (effort, velocity) = (j.limit.effort, j.limit.velocity);
    let unset = |v: f64| v == 0.0 || v == f64::INFINITY;
    if unset(effort) && unset(velocity) {
        return Ok(None);
    }
    for (attr, v) in [("effort", effort), ("velocity", velocity)] {
        if !(v.is_finite() && v > 0.0 && v <= 1e6) {
            return Err(UrdfError::Joint(
                j.name.clone(),
                format!("<limit {attr}> = {v} is out of range: allowed (0, 1e6]"),
            ));
        }
    }
    Ok(Some(JointLimit {
        effort_nm: effort,
        velocity_radps: velocity,
    }))
}

/// A revolute joint's position range in canonical angles, None for a continuous joint or
/// unusable limits (lower >= upper, infinite).
fn range(j: &MovingJoint, map: JointMap) -> Option<(f64, f64)> {
    let (lo, hi) = (j.limit.lower, j.limit.upper);
    let usable =
        j.kind == urdf_rs::JointType::Revolute && lo.is_finite() && hi.is_finite() && lo < hi;
    usable.then(|| {
        let (a, b) = (
            map.sign * lo + map.offset_rad,
            map.sign * hi + map.offset_rad,
        );
        (a.min(b), a.max(b))
    })
}

impl Imported {
    /// How the roles were found, for the summary.
    pub fn roles_found_by(&self) -> &'static str {
        match self.roles.found_by {
            FoundBy::Names => "by name",
            FoundBy::Structure => "from the tree (two chains of three joints)",
        }
    }

    /// The joint with role `r`.
    pub fn joint(&self, r: Role) -> &MovingJoint {
        &self.merged.joints[self.roles.joints[r.leg() * 3 + r.joint()]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    /// A wheel biped as CAD exports them: a base with a fixed plate, joint axes along z in
    /// frames turned by rpy (the left leg's axes +z, the right's -z), the thigh pointing
    /// forward and down at zero (3-4-5 triangles: the knee 0.3 m ahead of and 0.4 m below the
    /// hip, the wheel 0.3 m behind and 0.4 m below the knee), a hub and a tire merged by a
    /// fixed joint. `hip_extra` goes between the base and each hip (an abduction joint).
    fn cad_robot(knee_type: &str, tire: bool, hip_extra: bool) -> String {
        let mut s = String::from(
            r#"<robot name="cad"><link name="base_link"><inertial><mass value="6"/>
               <inertia ixx="0.05" iyy="0.04" izz="0.06" ixy="0" ixz="0" iyz="0"/></inertial>
               <collision><geometry><box size="0.3 0.4 0.1"/></geometry></collision></link>
               <link name="plate"><inertial><origin xyz="0 0 0.1"/><mass value="0.5"/>
               <inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
               <joint name="plate_fix" type="fixed"><parent link="base_link"/><child link="plate"/></joint>"#,
        );
        for (side, y, axis) in [("l", 0.2, "0 0 1"), ("r", -0.2, "0 0 -1")] {
            let mut hip_parent = "base_link".to_string();
            if hip_extra {
                s += &format!(
                    r#"<link name="abad_{side}"><inertial><mass value="0.2"/><inertia ixx="0.0001" iyy="0.0001" izz="0.0001" ixy="0" ixz="0" iyz="0"/></inertial></link>
                       <joint name="abad_{side}_joint" type="revolute"><parent link="base_link"/><child link="abad_{side}"/>
                       <origin xyz="0 {y} 0"/><axis xyz="1 0 0"/><limit lower="-0.5" upper="0.5" effort="10" velocity="10"/></joint>"#
                );
                hip_parent = format!("abad_{side}");
            }
            let hip_y = if hip_extra { 0.0 } else { y };
            s += &format!(
                r#"<link name="thigh_{side}"><inertial><origin xyz="0.15 0.2 0"/><mass value="0.8"/>
                   <inertia ixx="0.001" iyy="0.002" izz="0.003" ixy="0" ixz="0" iyz="0"/></inertial></link>
                   <link name="calf_{side}"><inertial><origin xyz="-0.15 0.2 0"/><mass value="0.6"/>
                   <inertia ixx="0.001" iyy="0.001" izz="0.002" ixy="0" ixz="0" iyz="0"/></inertial></link>
                   <link name="wheel_{side}"><inertial><mass value="0.4"/>
                   <inertia ixx="0.0005" iyy="0.0005" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
                   <collision><geometry><cylinder radius="0.05" length="0.03"/></geometry></collision></link>
                   <joint name="{side}_hip_joint" type="revolute"><parent link="{hip_parent}"/><child link="thigh_{side}"/>
                     <origin xyz="0 {hip_y} -0.05" rpy="-1.5707963267948966 0 0"/><axis xyz="{axis}"/>
                     <limit lower="-1" upper="0.5" effort="20" velocity="15"/></joint>
                   <joint name="{side}_knee_joint" type="{knee_type}"><parent link="thigh_{side}"/><child link="calf_{side}"/>
                     <origin xyz="0.3 0.4 0"/><axis xyz="{axis}"/><limit lower="-2" upper="2" effort="20" velocity="15"/></joint>
                   <joint name="{side}_wheel_joint" type="revolute"><parent link="calf_{side}"/><child link="wheel_{side}"/>
                     <origin xyz="-0.3 0.4 0"/><axis xyz="{axis}"/><limit lower="0" upper="0" effort="4" velocity="40"/></joint>"#
            );
            if tire {
                s += &format!(
                    r#"<link name="tire_{side}"><inertial><mass value="0.2"/>
                       <inertia ixx="0.0004" iyy="0.0004" izz="0.0008" ixy="0" ixz="0" iyz="0"/></inertial>
                       <collision><geometry><cylinder radius="0.1" length="0.04"/></geometry></collision></link>
                       <joint name="tire_{side}_fix" type="fixed"><parent link="wheel_{side}"/><child link="tire_{side}"/></joint>"#
                );
            }
        }
        s + "</robot>"
    }

    fn close(a: f64, b: f64) -> bool {
        // 1e-12: a few roundings of numbers of order 1
        (a - b).abs() < 1e-12
    }

    /// The paper's quantities, by hand from the file: L2 = L1 = 0.5 (3-4-5), the thigh's
    /// canonical zero -atan(0.3/0.4), the knee's 2 atan(0.3/0.4), the right leg's signs -1,
    /// the wheel radius the tire's, the torso the base and the plate, each link's CoM at its
    /// middle (canonical (0, 0, -0.25)), the thigh's inertia about the lateral axis its izz.
    #[test]
    fn a_cad_style_robot_becomes_the_papers_legs() {
        let r = import_str(
            &cad_robot("revolute", true, false),
            &ImportOptions::default(),
        )
        .unwrap();
        let d = &r.description;
        assert_eq!(r.roles.found_by, FoundBy::Names);
        assert!(close(d.torso.mass_kg, 6.5));
        assert!(close(d.torso.com_in_link_m.z, 0.5 * 0.1 / 6.5));
        let a = (0.3f64 / 0.4).atan();
        for (i, leg) in d.legs.iter().enumerate() {
            assert!(close(leg.thigh_length_m(), 0.5) && close(leg.crus_length_m(), 0.5));
            assert_eq!(leg.wheel_radius_m(), 0.1, "the tire's, not the hub's");
            assert!(close(leg.wheel.mass_kg, 0.6));
            let y = if i == 0 { 0.2 } else { -0.2 };
            assert!((leg.hip_in_torso_m - DVec3::new(0.0, y, -0.05)).length() < 1e-12);
            for link in [&leg.thigh, &leg.crus] {
                let off = (link.com_in_link_m - DVec3::new(0.0, 0.0, -0.25)).length();
                assert!(off < 1e-12, "{}: {:?}", link.name, link.com_in_link_m);
            }
            assert!(close(leg.thigh.inertia_kgm2.y_axis.y, 0.003));
            let sign = if i == 0 { 1.0 } else { -1.0 };
            let m = r.maps[i];
            assert_eq!([m[0].sign, m[1].sign, m[2].sign], [sign; 3]);
            assert!(close(m[0].offset_rad, -a) && close(m[1].offset_rad, 2.0 * a));
            // the wheel's 0 0 limits: continuous; the hip's range mapped and ordered
            assert_eq!(r.ranges_rad[i][2], None);
            let (lo, hi) = r.ranges_rad[i][0].unwrap();
            let expect = if i == 0 {
                (-1.0 - a, 0.5 - a)
            } else {
                (-0.5 - a, 1.0 - a)
            };
            assert!(close(lo, expect.0) && close(hi, expect.1), "{lo} {hi}");
            let wheel = leg.limits[2].unwrap();
            assert_eq!((wheel.effort_nm, wheel.velocity_radps), (4.0, 40.0));
        }
        assert!(r.stand_ins.contains(&"thigh_l".to_string()));
        let total = d.total_mass_kg();
        assert!(close(total, 6.5 + 2.0 * (0.8 + 0.6 + 0.6)), "{total}");
        assert!(FRAC_PI_2 > a);
    }

    /// tests/fixtures/cad-biped.urdf against values worked out by hand from its text: the
    /// 3-4-5 legs (0.2 m), the tire's radius, the torso's CoM from the base and the battery
    /// (x (4.2 0.01 - 0.9 0.02) / 5.1, z (4.2 0.04 + 0.9 0.12) / 5.1), z_1, and the links' CoMs
    /// projected on the legs' directions (thigh (0.6, -0.8), crus (-0.6, -0.8) in x, z) and
    /// across them.
    #[test]
    fn the_cad_fixture_has_its_hand_computed_parameters() {
        let text = include_str!("../../tests/fixtures/cad-biped.urdf");
        let d = import_str(text, &ImportOptions::default())
            .unwrap()
            .description;
        let near = |a: f64, b: f64| (a - b).abs() < 1e-12;
        let com = d.torso.com_in_link_m;
        assert!(near(com.x, (4.2 * 0.01 - 0.9 * 0.02) / 5.1), "{com}");
        assert!(near(com.z, (4.2 * 0.04 + 0.9 * 0.12) / 5.1), "{com}");
        assert!(near(d.z1_m(), -0.03 - com.z));
        for leg in &d.legs {
            assert!(near(leg.thigh_length_m(), 0.2) && near(leg.crus_length_m(), 0.2));
            assert_eq!(leg.wheel_radius_m(), 0.08);
            let (t, c) = (leg.thigh.com_in_link_m, leg.crus.com_in_link_m);
            // thigh CoM (0.05, -0.09) from the hip in x, z: 0.102 along, -0.014 across
            assert!(near(t.z, -0.102) && near(t.x, -0.014), "thigh {t}");
            // crus CoM (-0.07, -0.07) from the knee: 0.098 along, -0.014 across
            assert!(near(c.z, -0.098) && near(c.x, -0.014), "crus {c}");
        }
    }

    /// An abduction joint left free is named with how to lock it; locked, the robot imports
    /// with the abduction link merged into the torso.
    #[test]
    fn a_fourth_joint_must_be_locked() {
        let text = cad_robot("revolute", true, true);
        let e = import_str(&text, &ImportOptions::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("abad_l_joint") && e.contains("--lock"), "{e}");
        let locked = ImportOptions {
            locked: [("abad_l_joint", 0.0), ("abad_r_joint", 0.0)]
                .into_iter()
                .map(|(n, q)| (n.to_string(), q))
                .collect(),
            ..Default::default()
        };
        let r = import_str(&text, &locked).unwrap();
        assert!(close(r.description.torso.mass_kg, 6.9));
        assert!(close(r.description.legs[1].hip_in_torso_m.y, -0.2));
        // locked at an angle, the hip's axis leaves the lateral axis: named
        let tilted = ImportOptions {
            locked: [("abad_l_joint", 0.3), ("abad_r_joint", 0.0)]
                .into_iter()
                .map(|(n, q)| (n.to_string(), q))
                .collect(),
            ..Default::default()
        };
        let e = import_str(&text, &tilted).unwrap_err().to_string();
        assert!(
            e.contains("l_hip_joint") && e.contains("lateral axis"),
            "{e}"
        );
    }

    /// Each file the controller cannot use is an error naming the joint or link.
    #[test]
    fn unusable_robots_name_the_joint_or_link() {
        let o = ImportOptions::default();
        let e = import_str(&cad_robot("prismatic", true, false), &o)
            .unwrap_err()
            .to_string();
        assert!(e.contains("l_knee_joint") && e.contains("prismatic"), "{e}");
        // no tire: the hub is the wheel (r 0.05); no collision at all: named
        let r = import_str(&cad_robot("revolute", false, false), &o).unwrap();
        assert_eq!(r.description.legs[0].wheel_radius_m(), 0.05);
        let bare = cad_robot("revolute", false, false).replace(
            r#"<collision><geometry><cylinder radius="0.05" length="0.03"/></geometry></collision>"#,
            "",
        );
        let e = import_str(&bare, &o).unwrap_err().to_string();
        assert!(
            e.contains("l_wheel_joint") && e.contains("collision cylinder"),
            "{e}"
        );
        // a ball tire (r 0.1) on the axle is the wheel; a ball beside the axle is no wheel
        let tire = r#"<cylinder radius="0.1" length="0.04"/>"#;
        let ball = cad_robot("revolute", true, false).replace(tire, r#"<sphere radius="0.1"/>"#);
        let r = import_str(&ball, &o).unwrap();
        assert_eq!(
            r.description.legs[0].wheel.shape,
            Shape::Sphere { radius_m: 0.1 }
        );
        let hub = r#"<collision><geometry><cylinder radius="0.05" length="0.03"/></geometry></collision>"#;
        let beside = ball.replace(hub, "").replace(
            r#"<collision><geometry><sphere"#,
            r#"<collision><origin xyz="0.02 0 0"/><geometry><sphere"#,
        );
        let e = import_str(&beside, &o).unwrap_err().to_string();
        assert!(e.contains("l_wheel_joint") && e.contains("sphere"), "{e}");
        // a knee about the forward axis
        let rolled = cad_robot("revolute", true, false).replacen(
            r#"<origin xyz="0.3 0.4 0"/><axis xyz="0 0 1"/>"#,
            r#"<origin xyz="0.3 0.4 0"/><axis xyz="1 0 0"/>"#,
            1,
        );
        let e = import_str(&rolled, &o).unwrap_err().to_string();
        assert!(
            e.contains("l_knee_joint") && e.contains("lateral axis"),
            "{e}"
        );
        let nan = cad_robot("revolute", true, false).replacen(
            r#"ixx="0.001" iyy="0.002""#,
            r#"ixx="nan" iyy="0.002""#,
            1,
        );
        let e = import_str(&nan, &o).unwrap_err().to_string();
        assert!(e.contains("thigh_l") && e.contains("finite"), "{e}");
        let e = import_str("<robot name=\"x\"><link name=\"a\"/></robot>", &o)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("no joint found for left_hip") && e.contains("--joint"),
            "{e}"
        );
    }
}
