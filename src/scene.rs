//! Plain draw data: what the renderer draws, built from the simulation's state. The first of
//! the two rendering stages (MuJoCo's `mjv_updateScene`): no GPU types here, and the renderer
//! never reads physics.
//!
//! Frames: world x forward, y left, z up; metres.

use crate::model::description::{RobotDescription, Shape};
use crate::model::leg::ContactForce;
use crate::model::meshes::TriMesh;
use crate::sensors::{LEFT, RIGHT};
use crate::sim::{leg_link, LegLink, Truth, TORSO_LINK};
use crate::world::Ground;
use glam::{Mat4, Quat, Vec3};
use std::sync::Arc;

/// Linear RGBA in [0, 1].
pub type Rgba = [f32; 4];

/// A solid primitive. Unit meshes scaled by the renderer: boxes by their half extents,
/// cylinders along their local z, cones with the apex at local +z.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Primitive {
    Box {
        half_extents: Vec3,
    },
    Cylinder {
        radius: f32,
        half_length: f32,
    },
    Sphere {
        radius: f32,
    },
    /// Apex at `height` along local +z, base of `radius` at local z = 0.
    Cone {
        radius: f32,
        height: f32,
    },
    /// The scene's mesh `index` ([`Scene::meshes`]), in its own frame and units (a visual's
    /// scale is in `world_from_local`).
    Mesh {
        index: u32,
    },
}

/// One solid in the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Solid {
    pub primitive: Primitive,
    pub world_from_local: Mat4,
    pub color: Rgba,
    /// Which pass draws it.
    pub layer: Layer,
    /// Casts a planar shadow on the ground.
    pub casts_shadow: bool,
}

/// How a solid is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layer {
    /// Lit, writing depth.
    Opaque,
    /// After the opaque solids and the ghost, blended, without writing depth (friction
    /// cones).
    Translucent,
    /// Robot A of an A/B comparison: after the opaque solids, its own nearest surface only
    /// (a depth pass of its own first), blended over what is behind it.
    Ghost,
}

/// A friction patch on the ground, tinted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundPatch {
    pub from_x_m: f32,
    pub to_x_m: f32,
    pub color: Rgba,
}

/// The camera: orbiting `target` at `distance_m`, looking along yaw (about +z, 0 looks along
/// +x) and pitched down by `pitch_rad`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    pub target: Vec3,
    pub yaw_rad: f32,
    pub pitch_rad: f32,
    pub distance_m: f32,
    pub fov_y_rad: f32,
}

impl Camera {
    /// The paper's side view (Fig. 5-6): from the robot's right, slightly above, robot moving
    /// to the right of the picture.
    pub fn side_view(target: Vec3) -> Self {
        Camera {
            target,
            yaw_rad: std::f32::consts::FRAC_PI_2,
            pitch_rad: 0.10,
            distance_m: 3.1,
            fov_y_rad: 40f32.to_radians(),
        }
    }

    /// The side view of a robot heading `heading_rad` (about +z): from its right.
    pub fn side_view_of(target: Vec3, heading_rad: f32) -> Self {
        let mut c = Camera::side_view(target);
        c.yaw_rad += heading_rad;
        c
    }

    /// The direction the camera looks in: yaw about +z from +x, pitched down by `pitch_rad`.
    pub fn forward(&self) -> Vec3 {
        let (sy, cy) = self.yaw_rad.sin_cos();
        let (sp, cp) = self.pitch_rad.sin_cos();
        Vec3::new(cy * cp, sy * cp, -sp)
    }

    /// Where the camera sits.
    pub fn eye(&self) -> Vec3 {
        self.target - self.distance_m * self.forward()
    }

    /// view_from_world.
    pub fn view(&self) -> Mat4 {
        glam::camera::rh::view::look_at_mat4(self.eye(), self.target, Vec3::Z)
    }

    /// clip_from_world for an image of `aspect` = width / height.
    pub fn view_proj(&self, aspect: f32) -> Mat4 {
        glam::camera::rh::proj::directx::perspective(self.fov_y_rad, aspect, 0.05, 200.0)
            * self.view()
    }

    /// Orbit by the given angles (rad); pitch kept between -10 and 85 degrees.
    pub fn orbit(&mut self, d_yaw_rad: f32, d_pitch_rad: f32) {
        self.yaw_rad += d_yaw_rad;
        self.pitch_rad = (self.pitch_rad + d_pitch_rad).clamp(-0.17, 1.48);
    }

    /// Zoom by a factor (> 1 moves away), kept between 0.5 m and 50 m.
    pub fn zoom(&mut self, factor: f32) {
        self.distance_m = (self.distance_m * factor).clamp(0.5, 50.0);
    }

    /// Pan the target in the view plane by fractions of the distance.
    pub fn pan(&mut self, right: f32, up: f32) {
        let v = self.view().inverse();
        let r = v.x_axis.truncate();
        let u = v.y_axis.truncate();
        self.target += (r * right + u * up) * self.distance_m;
    }
}

/// Where the follow camera looks: above the robot's CoM, at 0.6 m for the paper's robot and
/// in proportion for another ([`robot_scale`]).
pub fn follow_target(truth: &Truth, scale: f32) -> Vec3 {
    Vec3::new(truth.com_m.x as f32, truth.com_m.y as f32, 0.60 * scale)
}

/// The paper robot's leg and wheel, L1 + L2 + r (m): what the follow camera's framing is made
/// for.
pub const PAPER_ROBOT_SIZE_M: f64 = 1.15;

/// A robot's size against the paper's: its L1 + L2 + r over [`PAPER_ROBOT_SIZE_M`] (exactly 1
/// for the paper's robot). The follow camera's distance and height, and the Rerun eye's, are
/// scaled by it so that another robot fills the picture as the paper's does.
pub fn robot_scale(description: &RobotDescription) -> f32 {
    let leg = &description.legs[0];
    let size = leg.thigh_length_m() + leg.crus_length_m() + leg.wheel_radius_m();
    let s = size / PAPER_ROBOT_SIZE_M;
    if (s - 1.0).abs() < 1e-9 {
        1.0
    } else {
        s as f32
    }
}

/// The robot's heading (rad, about +z; the torso's z-y-x yaw), which the follow camera turns
/// with so that the side view stays beside the robot.
pub fn follow_heading_rad(truth: &Truth) -> f32 {
    truth.world_from_torso.to_euler(glam::EulerRot::ZYX).0 as f32
}

/// Everything the renderer draws.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    pub camera: Camera,
    /// Direction the light travels (towards the ground), normalised.
    pub light_dir: Vec3,
    pub light_color: Vec3,
    pub ambient: Vec3,
    pub solids: Vec<Solid>,
    /// The triangle meshes the solids' [`Primitive::Mesh`] index, each once (shared with the
    /// description: nothing is copied per frame).
    pub meshes: Vec<Arc<TriMesh>>,
    /// Ground colour and the tinted friction patches (at most [`MAX_PATCHES`] are drawn).
    pub ground_color: Rgba,
    pub patches: Vec<GroundPatch>,
    pub sky_color: Rgba,
}

/// Most friction patches the ground shader tints.
pub const MAX_PATCHES: usize = 8;

/// What the picture should show beyond the robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Overlays {
    pub contact_forces: bool,
    pub friction_cones: bool,
    pub com: bool,
    /// Newtons per metre of arrow.
    pub force_scale_n_per_m: f32,
    /// The collision shapes (what the simulation touches) instead of the file's meshes, for a
    /// robot that has meshes.
    pub collision_shapes: bool,
}

impl Default for Overlays {
    fn default() -> Self {
        Overlays {
            contact_forces: true,
            friction_cones: true,
            com: true,
            force_scale_n_per_m: 400.0,
            collision_shapes: false,
        }
    }
}

/// The friction state the cones are coloured by.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrictionView {
    /// The predictor's mu and eps.
    pub mu: f64,
    pub eps: f64,
    /// The controller's demanded contact force per wheel (Eq. 11).
    pub demanded: [ContactForce; 2],
}

/// Colours used by the scene, linear RGB.
pub mod palette {
    use super::Rgba;
    pub const TORSO: Rgba = [0.16, 0.32, 0.62, 1.0];
    pub const THIGH: Rgba = [0.78, 0.78, 0.80, 1.0];
    pub const CRUS: Rgba = [0.62, 0.63, 0.66, 1.0];
    pub const WHEEL: Rgba = [0.06, 0.06, 0.07, 1.0];
    pub const SPOKE: Rgba = [0.95, 0.62, 0.08, 1.0];
    pub const HUB: Rgba = [0.55, 0.55, 0.58, 1.0];
    pub const NORMAL_FORCE: Rgba = [0.10, 0.45, 0.95, 1.0];
    pub const FRICTION_FORCE: Rgba = [0.95, 0.20, 0.55, 1.0];
    pub const COM: Rgba = [0.98, 0.85, 0.10, 1.0];
    pub const COM_SHADOW: Rgba = [0.70, 0.55, 0.02, 1.0];
    pub const SUPPORT: Rgba = [0.10, 0.75, 0.35, 1.0];
    pub const GROUND: Rgba = [0.62, 0.64, 0.60, 1.0];
    pub const ICE: Rgba = [0.55, 0.80, 1.00, 1.0];
    pub const SKY: Rgba = [0.80, 0.86, 0.93, 1.0];
}

fn pose_matrix(pos: Vec3, rot: Quat) -> Mat4 {
    Mat4::from_rotation_translation(rot, pos)
}

fn solid(primitive: Primitive, world_from_local: Mat4, color: Rgba) -> Solid {
    Solid {
        primitive,
        world_from_local,
        color,
        layer: Layer::Opaque,
        casts_shadow: true,
    }
}

/// Linear blend from green (far inside the cone) to red (at or past mu - eps).
pub fn margin_color(ratio: f64, limit: f64) -> Rgba {
    let u = if limit > 0.0 {
        (ratio / limit).clamp(0.0, 1.0) as f32
    } else {
        1.0
    };
    // green -> yellow -> red
    let (r, g) = if u < 0.5 {
        (2.0 * u, 1.0)
    } else {
        (1.0, 2.0 * (1.0 - u))
    };
    [0.9 * r + 0.05, 0.8 * g + 0.05, 0.08, 0.30]
}

/// A rotation taking local +z onto `dir` (normalised, non-zero).
fn z_to(dir: Vec3) -> Quat {
    Quat::from_rotation_arc(Vec3::Z, dir.normalize())
}

/// An arrow from `from` along `vec` (m): shaft cylinder and cone head.
fn arrow(out: &mut Vec<Solid>, from: Vec3, vec: Vec3, radius: f32, color: Rgba) {
    let len = vec.length();
    if len < 1e-4 {
        return;
    }
    let dir = vec / len;
    let head = (radius * 4.0).min(0.5 * len);
    let shaft = len - head;
    let rot = z_to(dir);
    out.push(solid(
        Primitive::Cylinder {
            radius,
            half_length: 0.5 * shaft,
        },
        pose_matrix(from + dir * (0.5 * shaft), rot),
        color,
    ));
    out.push(solid(
        Primitive::Cone {
            radius: radius * 2.4,
            height: head,
        },
        pose_matrix(from + dir * shaft, rot),
        color,
    ));
}

/// Builds the scene of the robot in `truth` on `ground`, the camera following the robot (and
/// its heading) in the paper's side view unless `camera` is given.
pub fn build(
    description: &RobotDescription,
    truth: &Truth,
    ground: &Ground,
    friction: Option<&FrictionView>,
    overlays: &Overlays,
    camera: Option<Camera>,
) -> Scene {
    let mut solids = Vec::with_capacity(48);
    let mut meshes = Vec::new();
    let look = Look {
        meshes: &mut meshes,
        collision_shapes: overlays.collision_shapes,
    };
    push_robot(&mut solids, look, description, truth);
    let scale = robot_scale(description);
    push_contact_overlays(&mut solids, truth, friction, overlays, scale);
    if overlays.com {
        push_com(&mut solids, truth, scale);
    }
    let target = follow_target(truth, scale);
    let follow = || {
        let mut c = Camera::side_view_of(target, follow_heading_rad(truth));
        c.distance_m *= scale;
        c
    };
    Scene {
        camera: camera.unwrap_or_else(follow),
        light_dir: Vec3::new(0.35, 0.45, -1.0).normalize(),
        light_color: Vec3::splat(0.85),
        ambient: Vec3::splat(0.32),
        solids,
        meshes,
        ground_color: if ground.mu < 0.3 {
            palette::ICE
        } else {
            palette::GROUND
        },
        patches: ground_patches(ground),
        sky_color: palette::SKY,
    }
}

/// The ghost's tint (linear RGB) and opacity: a cool violet, unlike any of the robot's own
/// colours, at an opacity that keeps B visible through it.
pub const GHOST_TINT: Rgba = [0.50, 0.25, 0.95, 0.42];

/// How far the ghost is shifted to the side when asked (m, towards the side view's camera,
/// along the robot's right): beyond the robot's width (0.6 m), so the two do not overlap.
pub const GHOST_OFFSET_M: f32 = 0.9;

/// Robot A of an A/B comparison, drawn into `scene` as a ghost: its links in
/// [`ghost_colour`], on the ghost layer, casting no shadow,
/// shifted sideways by [`GHOST_OFFSET_M`] when `offset` is asked for (to the right of B's
/// heading, towards the side view's camera); its meshes, or its collision shapes where
/// `overlays` shows those (as B is drawn).
pub fn add_ghost(
    scene: &mut Scene,
    description: &RobotDescription,
    a: &Truth,
    (heading_rad, offset): (f32, bool),
    overlays: &Overlays,
) {
    let mut robot = Vec::with_capacity(24);
    let look = Look {
        meshes: &mut scene.meshes,
        collision_shapes: overlays.collision_shapes,
    };
    push_robot(&mut robot, look, description, a);
    let shift = if offset {
        let (s, c) = heading_rad.sin_cos();
        // the robot's right: -y rotated by the heading
        Vec3::new(s, -c, 0.0) * GHOST_OFFSET_M
    } else {
        Vec3::ZERO
    };
    let to = Mat4::from_translation(shift);
    scene.solids.extend(robot.into_iter().map(|s| Solid {
        world_from_local: to * s.world_from_local,
        color: ghost_colour(s.color),
        layer: Layer::Ghost,
        casts_shadow: false,
        ..s
    }));
}

/// A link's colour on the ghost: [`GHOST_TINT`] with a quarter of the link's own colour mixed
/// in (so the links stay told apart), at the tint's opacity. The window, the screenshots and
/// the Rerun stream's robot A share it.
pub fn ghost_colour(own: Rgba) -> Rgba {
    let mut color = GHOST_TINT;
    for (k, c) in color.iter_mut().take(3).enumerate() {
        *c = 0.75 * *c + 0.25 * own[k];
    }
    color
}

/// A link's shape as a primitive and its pose in the link's frame.
fn link_local(link: &crate::model::description::Link) -> (Primitive, Mat4) {
    let (prim, rot) = match link.shape {
        Shape::Box { size_m } => (
            Primitive::Box {
                half_extents: (size_m * 0.5).as_vec3(),
            },
            Quat::IDENTITY,
        ),
        Shape::Cylinder { radius_m, length_m } => (
            Primitive::Cylinder {
                radius: radius_m as f32,
                half_length: (length_m * 0.5) as f32,
            },
            if link.shape_axis_y {
                Quat::from_rotation_x(std::f32::consts::FRAC_PI_2)
            } else {
                Quat::IDENTITY
            },
        ),
        Shape::Sphere { radius_m } => (
            Primitive::Sphere {
                radius: radius_m as f32,
            },
            Quat::IDENTITY,
        ),
    };
    (
        prim,
        Mat4::from_rotation_translation(rot, link.shape_origin_m.as_vec3()),
    )
}

/// How the robot is drawn: the scene's meshes to add to, and whether the collision shapes
/// are drawn instead of the file's meshes.
struct Look<'a> {
    meshes: &'a mut Vec<Arc<TriMesh>>,
    collision_shapes: bool,
}

impl Look<'_> {
    /// A link's visuals at `world` (the link's pose), each mesh added to the scene once;
    /// false where the link has none or the collision shapes are asked for.
    fn push_visuals(
        &mut self,
        solids: &mut Vec<Solid>,
        link: &crate::model::description::Link,
        world: Mat4,
    ) -> bool {
        if self.collision_shapes || link.visuals.is_empty() {
            return false;
        }
        for v in &link.visuals {
            let index = match self.meshes.iter().position(|m| Arc::ptr_eq(m, &v.mesh)) {
                Some(i) => i,
                None => {
                    self.meshes.push(v.mesh.clone());
                    self.meshes.len() - 1
                }
            };
            let local = Mat4::from(v.link_from_mesh.as_affine3a());
            solids.push(solid(
                Primitive::Mesh {
                    index: index as u32,
                },
                world * local,
                v.rgba,
            ));
        }
        true
    }
}

/// The torso and both legs' links at their poses in `truth`: their meshes where the file has
/// them, else their shapes, each wheel with its spokes.
fn push_robot(
    solids: &mut Vec<Solid>,
    mut look: Look<'_>,
    description: &RobotDescription,
    truth: &Truth,
) {
    let (torso_pos, torso_rot) = truth.link_poses[TORSO_LINK];
    let torso_m = pose_matrix(torso_pos.as_vec3(), torso_rot.as_quat());
    if !look.push_visuals(solids, &description.torso, torso_m) {
        let (p, local) = link_local(&description.torso);
        solids.push(solid(p, torso_m * local, palette::TORSO));
    }
    for (i, leg) in description.legs.iter().enumerate() {
        for (part, link, color) in [
            (LegLink::Thigh, &leg.thigh, palette::THIGH),
            (LegLink::Crus, &leg.crus, palette::CRUS),
            (LegLink::Wheel, &leg.wheel, palette::WHEEL),
        ] {
            let (pos, rot) = truth.link_poses[leg_link(i, part)];
            let world = pose_matrix(pos.as_vec3(), rot.as_quat());
            if look.push_visuals(solids, link, world) {
                continue;
            }
            let (p, local) = link_local(link);
            solids.push(solid(p, world * local, color));
            if part == LegLink::Wheel {
                push_spokes(solids, world, leg.wheel_radius_m() as f32, link);
            }
        }
    }
}

/// Whether the robot has any meshes to draw (the window offers the collision toggle then).
pub fn description_has_visuals(description: &RobotDescription) -> bool {
    description.links().any(|l| !l.visuals.is_empty())
}

/// Two crossed bars and a hub just outside each face of a wheel at `world`, turning with it.
fn push_spokes(
    solids: &mut Vec<Solid>,
    world: Mat4,
    r: f32,
    link: &crate::model::description::Link,
) {
    let half_w = match link.shape {
        Shape::Cylinder { length_m, .. } => (length_m * 0.5) as f32,
        Shape::Box { size_m } => (size_m.y * 0.5) as f32,
        // a ball has no flat face to carry them: they would float beside it
        Shape::Sphere { .. } => return,
    };
    for side in [-1.0f32, 1.0] {
        for k in 0..2 {
            let a = k as f32 * std::f32::consts::FRAC_PI_2;
            let bar = Mat4::from_rotation_y(a)
                * Mat4::from_translation(Vec3::new(0.0, side * (half_w + 0.004), 0.0));
            solids.push(solid(
                Primitive::Box {
                    half_extents: Vec3::new(0.92 * r, 0.004, 0.018),
                },
                world * bar,
                palette::SPOKE,
            ));
        }
        solids.push(solid(
            Primitive::Cylinder {
                radius: 0.035,
                half_length: 0.006,
            },
            world
                * Mat4::from_rotation_translation(
                    Quat::from_rotation_x(std::f32::consts::FRAC_PI_2),
                    Vec3::new(0.0, side * (half_w + 0.008), 0.0),
                ),
            palette::HUB,
        ));
    }
}

/// At each wheel in contact: its friction cone coloured by the margin, and the contact force's
/// normal and friction arrows, as `overlays` asks; sized for the paper's robot and by `scale`
/// ([`robot_scale`]) for another, so that they keep their size beside it.
fn push_contact_overlays(
    solids: &mut Vec<Solid>,
    truth: &Truth,
    friction: Option<&FrictionView>,
    overlays: &Overlays,
    scale: f32,
) {
    for (w, c) in truth.contacts.iter().enumerate() {
        if !c.in_contact || c.normal_n <= 0.0 {
            continue;
        }
        let axle = truth.axle_m(w);
        let at = Vec3::new(
            if c.point_x_m.is_finite() {
                c.point_x_m as f32
            } else {
                axle.x as f32
            },
            axle.y as f32,
            0.0,
        );
        // overlays sit just outside the wheel's face, so the wheel does not hide them
        let outward = Vec3::new(0.0, axle.y.signum() as f32 * 0.05 * scale, 0.0);
        if let (true, Some(f)) = (overlays.friction_cones, friction) {
            solids.push(friction_cone(f, w, at + outward, scale));
        }
        if overlays.contact_forces {
            let s = 1.0 / overlays.force_scale_n_per_m;
            let base = at + outward * 1.3;
            arrow(
                solids,
                base,
                Vec3::new(0.0, 0.0, c.normal_n as f32 * s),
                0.012 * scale,
                palette::NORMAL_FORCE,
            );
            arrow(
                solids,
                base + Vec3::Z * 0.01 * scale,
                Vec3::new(c.friction_n as f32 * s, 0.0, 0.0),
                0.012 * scale,
                palette::FRICTION_FORCE,
            );
        }
    }
}

/// Wheel `w`'s friction cone with its apex at `apex`, coloured by the demanded force's margin,
/// its height times `scale`.
fn friction_cone(f: &FrictionView, w: usize, apex: Vec3, scale: f32) -> Solid {
    let d = &f.demanded[w];
    let ratio = if d.normal_n > 0.0 {
        d.friction_n.abs() / d.normal_n
    } else {
        f64::INFINITY
    };
    // tall enough to read on ice, no wider than the wheel on dry ground
    let h = (0.25 / f.mu as f32).min(0.5) * scale;
    Solid {
        primitive: Primitive::Cone {
            radius: h * f.mu as f32,
            height: h,
        },
        // apex at the contact, opening upwards: local +z points down
        world_from_local: pose_matrix(
            apex + Vec3::Z * h,
            Quat::from_rotation_x(std::f32::consts::PI),
        ),
        color: margin_color(ratio, f.mu - f.eps),
        layer: Layer::Translucent,
        casts_shadow: false,
    }
}

/// The CoM as a sphere beside the robot, its projection on the ground, the support point below
/// the axles and a plumb line between them; sized for the paper's robot and by `scale` for
/// another.
fn push_com(solids: &mut Vec<Solid>, truth: &Truth, scale: f32) {
    let com = truth.com_m.as_vec3();
    // drawn 0.16 m to the robot's right, towards the side view's camera
    let heading = follow_heading_rad(truth);
    let aside = 0.16 * scale * Vec3::new(heading.sin(), -heading.cos(), 0.0);
    solids.push(solid(
        Primitive::Sphere {
            radius: 0.045 * scale,
        },
        Mat4::from_translation(com + aside),
        palette::COM,
    ));
    // its projection on the ground, and the support point below the axles
    let support = 0.5 * (truth.axle_m(LEFT) + truth.axle_m(RIGHT)).as_vec3();
    let mut flat = |at: Vec3, color: Rgba, radius: f32| {
        let mut s = solid(
            Primitive::Cylinder {
                radius,
                half_length: 0.003,
            },
            Mat4::from_translation(Vec3::new(at.x, at.y, 0.004) + aside),
            color,
        );
        s.casts_shadow = false;
        solids.push(s);
    };
    flat(com, palette::COM_SHADOW, 0.035 * scale);
    flat(support, palette::SUPPORT, 0.025 * scale);
    // a thin plumb line from the CoM to the ground
    let mut line = solid(
        Primitive::Cylinder {
            radius: 0.004 * scale,
            half_length: 0.5 * com.z,
        },
        Mat4::from_translation(Vec3::new(com.x, com.y, 0.5 * com.z) + aside),
        palette::COM_SHADOW,
    );
    line.casts_shadow = false;
    solids.push(line);
}

/// The ground's friction patches (at most [`MAX_PATCHES`]), the more slippery the bluer.
fn ground_patches(ground: &Ground) -> Vec<GroundPatch> {
    ground
        .patches
        .iter()
        .take(MAX_PATCHES)
        .map(|p| {
            let t = (p.mu / ground.mu).clamp(0.0, 1.0) as f32;
            let c = palette::ICE;
            let g = palette::GROUND;
            GroundPatch {
                from_x_m: p.from_m.min(p.to_m) as f32,
                to_x_m: p.from_m.max(p.to_m) as f32,
                color: [
                    c[0] + (g[0] - c[0]) * t,
                    c[1] + (g[1] - c[1]) * t,
                    c[2] + (g[2] - c[2]) * t,
                    1.0,
                ],
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn side_view_looks_along_plus_y_with_x_to_the_right() {
        let c = Camera::side_view(Vec3::new(1.0, 0.0, 0.6));
        let eye = c.eye();
        assert!(eye.y < -3.0 && (eye.x - 1.0).abs() < 1e-4, "{eye}");
        let v = c.view();
        // +x in the world is +x (right) in view space
        let right = v.transform_vector3(Vec3::X);
        assert!(right.x > 0.99, "{right}");
    }

    /// Turned by a heading, the side view still looks at the robot from its right: along its
    /// left axis.
    #[test]
    fn the_side_view_turns_with_the_heading() {
        let heading = 0.7f32;
        let c = Camera::side_view_of(Vec3::ZERO, heading);
        let left = Vec3::new(-heading.sin(), heading.cos(), 0.0);
        let f = c.forward();
        let along = f.dot(left) / f.truncate().length();
        assert!(along > 0.9999, "{f}");
    }

    #[test]
    fn margin_colour_goes_green_to_red() {
        let far = margin_color(0.0, 0.12);
        let edge = margin_color(0.12, 0.12);
        assert!(far[1] > 0.8 && far[0] < 0.1);
        assert!(edge[0] > 0.9 && edge[1] < 0.1);
    }
}
