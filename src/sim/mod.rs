//! The simulated robot: a rapier3d world built from the [`RobotDescription`], stepped at a
//! fixed rate with commanded joint torques, producing [`Sensors`] readings and the engine's
//! true state (for metrics and drawing, never for the controller).
//!
//! Representation, chosen to pass the physics checks in `tests/physics.rs`:
//! - seven free rigid bodies joined by impulse revolute joints about +y (multibody joints gave
//!   wrong friction here: docs/tech-notes.md, section 3);
//! - cylinder wheels on a half-space ground (a cylinder on a cuboid drives itself);
//! - Coulomb friction per contact point; the contact's mu is the wheel collider's friction
//!   with the `Min` combine rule against a ground of friction 1e3, set every step from the
//!   friction patch under the wheel;
//! - joint torques: +tau on the child and -tau on the parent about the joint's world axis;
//! - no damping, no sleeping; only the wheels have colliders (against the ground), the other
//!   links' reaching the ground is a geometric test that ends the run ([`Sim::fall_check`]);
//! - rapier's solver at 2 substeps, each 1 PGS iteration and 1 stabilization pass, friction
//!   solved in both passes, the joints' impulses warm-started; no continuous collision
//!   detection (wheel-only colliders): the fewest iterations with every physics check within
//!   its bound and the wheels' slip unchanged ([`configure_solver`]; docs/benchmarks.md);
//! - rapier 0.36.1 vendored with two patches (vendor/rapier3d/WLR_PATCHES.md): the torques
//!   set without invalidating the solver's cached joint assembly, and the six joints solved in
//!   4-lane SIMD chunks instead of one by one.
//!
//! Frames: world x forward, y left, z up; gravity -z.

use crate::model::description::{LegDescription, Link, RobotDescription, Shape};
use crate::model::posture::balanced_posture;
use crate::model::{wrap_angle, GRAVITY_MPS2};
use crate::sensors::{joint_index, Encoder, Imu, Sensors, HIP, KNEE, WHEEL};
use glam::{DMat3, DQuat, DVec3, Quat, Vec3};
use rapier3d::prelude::*;

pub use crate::world::{FrictionPatch, Ground, SimParams};
use std::f64::consts::PI;

/// Where the robot starts: a posture and the torso's CoM height. The wheels touch the ground.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InitialPose {
    /// Joint angles in [`crate::sensors::JOINT_NAMES`] order (rad).
    pub joint_angles_rad: [f64; 6],
    /// The torso's CoM, world (m).
    pub torso_com_m: DVec3,
}

/// The engine's true contact force on one wheel, world frame (N).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct WheelContact {
    /// Forward friction force on the wheel (along its rolling direction: x until it turns).
    pub friction_n: f64,
    /// Lateral friction force on the wheel (to its left).
    pub lateral_n: f64,
    /// Normal (z) force on the wheel.
    pub normal_n: f64,
    pub in_contact: bool,
    /// Contact point's x (m), the mean of the contact points.
    pub point_x_m: f64,
}

/// Link names, in [`Truth::link_poses`] order: the torso, then the thigh, crus and wheel of the
/// left and the right leg.
pub const LINK_NAMES: [&str; 7] = [
    "torso", "thigh_l", "crus_l", "wheel_l", "thigh_r", "crus_r", "wheel_r",
];
/// The torso's index in [`Truth::link_poses`].
pub const TORSO_LINK: usize = 0;

/// A leg's links.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LegLink {
    Thigh = 0,
    Crus = 1,
    Wheel = 2,
}

/// The index in [`Truth::link_poses`] of leg `leg`'s (`sensors::LEFT`, `RIGHT`) link `part`.
pub const fn leg_link(leg: usize, part: LegLink) -> usize {
    1 + 3 * leg + part as usize
}

impl WheelContact {
    /// The forward friction and normal force, as the estimate's type.
    pub fn force(&self) -> crate::model::leg::ContactForce {
        crate::model::leg::ContactForce {
            friction_n: self.friction_n,
            normal_n: self.normal_n,
        }
    }
}

/// The engine's true state, for metrics and drawing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Truth {
    pub torso_com_m: DVec3,
    pub torso_vel_mps: DVec3,
    pub torso_accel_mps2: DVec3,
    pub world_from_torso: DQuat,
    pub pitch_rad: f64,
    /// Whole-robot CoM (m).
    pub com_m: DVec3,
    pub contacts: [WheelContact; 2],
    /// Wheel centre speed along its rolling direction minus omega r, per wheel (m/s): slip.
    pub slip_speed_mps: [f64; 2],
    /// Poses of the links, world: torso, then thigh, crus, wheel of the left and right leg.
    pub link_poses: [(DVec3, DQuat); 7],
}

impl Truth {
    /// The wheel axle of leg `leg` (`sensors::LEFT`, `RIGHT`; world, m).
    pub fn axle_m(&self, leg: usize) -> DVec3 {
        self.link_poses[leg_link(leg, LegLink::Wheel)].0
    }
}

/// What can go wrong at run time.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimFault {
    /// A NaN, an infinity or a blow-up, in the stage where it first appeared.
    #[error("diverged at tick {tick} (t = {t_s:.3} s) {at}")]
    Diverged {
        t_s: f64,
        tick: u64,
        at: crate::fault::Divergence,
    },
    #[error("the robot fell at t = {t_s:.3} s: {reason}")]
    Fell { t_s: f64, reason: String },
}

struct LegHandles {
    thigh: RigidBodyHandle,
    crus: RigidBodyHandle,
    wheel: RigidBodyHandle,
    wheel_collider: ColliderHandle,
}

/// The simulation.
pub struct Sim {
    world: PhysicsWorld,
    params: SimParams,
    ground: Ground,
    ground_collider: ColliderHandle,
    torso: RigidBodyHandle,
    legs: [LegHandles; 2],
    description: RobotDescription,
    torques_nm: [f64; 6],
    /// Extra force on the torso's CoM (N), world, for pushes.
    push_n: DVec3,
    /// A NaN to write into the torso's velocity after the next step ([`Sim::inject_nan`]).
    poisoned: bool,
    wheel_angle_rad: [f64; 2],
    wheel_raw_rad: [f64; 2],
    prev_torso_vel: DVec3,
    prev_axle_vel: [DVec3; 2],
    torso_accel_world: DVec3,
    axle_accel_world: [DVec3; 2],
    time_s: f64,
    steps: u64,
}

fn v3(v: DVec3) -> Vec3 {
    v.as_vec3()
}
fn d3(v: Vec3) -> DVec3 {
    v.as_dvec3()
}
fn dq(q: Quat) -> DQuat {
    q.as_dquat()
}

/// Collision groups: the ground is group 1, the robot group 2; robot parts touch only the ground.
fn robot_groups() -> InteractionGroups {
    InteractionGroups::new(Group::GROUP_2, Group::GROUP_1, InteractionTestMode::And)
}

fn link_collider(link: &Link) -> ColliderBuilder {
    let builder = match link.shape {
        Shape::Box { size_m } => ColliderBuilder::cuboid(
            size_m.x as f32 / 2.0,
            size_m.y as f32 / 2.0,
            size_m.z as f32 / 2.0,
        ),
        Shape::Cylinder { radius_m, length_m } => {
            if link.shape_axis_y {
                // rapier's cylinders run along +y: the wheels
                ColliderBuilder::cylinder(length_m as f32 / 2.0, radius_m as f32)
            } else {
                ColliderBuilder::capsule_z(
                    ((length_m / 2.0 - radius_m).max(0.0)) as f32,
                    radius_m as f32,
                )
            }
        }
        Shape::Sphere { radius_m } => ColliderBuilder::ball(radius_m as f32),
    };
    builder
        .translation(v3(link.shape_origin_m))
        .density(0.0)
        .collision_groups(robot_groups())
        .friction(0.5)
        .friction_combine_rule(CoefficientCombineRule::Min)
}

/// A link's mass properties in rapier's: a diagonal tensor as its principal moments in the
/// link's axes, a full one through rapier's eigen-decomposition (its principal frame).
fn mass_properties(link: &Link) -> MassProperties {
    let (com, m, i) = (
        v3(link.com_in_link_m),
        link.mass_kg as f32,
        link.inertia_kgm2,
    );
    let diagonal = DVec3::new(i.x_axis.x, i.y_axis.y, i.z_axis.z);
    if DMat3::from_diagonal(diagonal) == i {
        MassProperties::new(com, m, v3(diagonal))
    } else {
        MassProperties::with_inertia_matrix(com, m, i.as_mat3())
    }
}

fn body_for(link: &Link, pos: DVec3, rot: DQuat) -> RigidBodyBuilder {
    RigidBodyBuilder::dynamic()
        .pose(Pose::from_parts(v3(pos), rot.as_quat()))
        .additional_mass_properties(mass_properties(link))
        .can_sleep(false)
        .linear_damping(0.0)
        .angular_damping(0.0)
}

/// Rapier's joint-colour size from which a colour's joints are solved in 4-lane SIMD
/// chunks: 1 with the vendored patch (the robot's six joints come in colours of two to four),
/// upstream's 64 with the `unpatched-rapier` feature (every joint solved one by one).
pub const MIN_PARALLEL_COLOR_JOINTS: usize = if cfg!(feature = "unpatched-rapier") {
    64
} else {
    1
};

/// The solver settings of [`SimParams`] in rapier's parameters, with the ones the robot always
/// uses: Coulomb friction, no continuous collision detection (the only pairs are the wheels on
/// a half-space, which nothing tunnels through) and the SIMD joint threshold.
pub fn configure_solver(ip: &mut IntegrationParameters, params: &SimParams) {
    ip.dt = params.dt_s as f32;
    ip.num_solver_iterations = params.solver_iterations;
    ip.num_internal_pgs_iterations = params.pgs_iterations;
    ip.num_internal_stabilization_iterations = params.stabilization_iterations;
    ip.warmstart_joints = params.warmstart_joints;
    ip.friction_in_bias_pass = params.friction_in_bias_pass;
    ip.friction_model = FrictionModel::Coulomb;
    ip.max_ccd_substeps = 0;
    ip.min_parallel_color_joints = MIN_PARALLEL_COLOR_JOINTS;
}

/// The index in `Sim::bodies` of joint k's parent body (`JOINT_NAMES` order): the torso for a
/// hip, the body before the child otherwise.
fn joint_parent(k: usize) -> usize {
    if k % 3 == HIP {
        0
    } else {
        k
    }
}

/// The ground: a fixed half-space at z = 0 whose collider meets the wheels only (group 1
/// against 2), its friction the wheels' own (the Min rule).
fn insert_ground(world: &mut PhysicsWorld) -> ColliderHandle {
    let ground_body = world.insert_body(RigidBodyBuilder::fixed());
    world.insert_collider(
        ColliderBuilder::halfspace(rapier3d::na::Unit::new_unchecked(Vector::Z))
            .friction(1.0e3)
            .friction_combine_rule(CoefficientCombineRule::Min)
            .collision_groups(InteractionGroups::new(
                Group::GROUP_1,
                Group::GROUP_2,
                InteractionTestMode::And,
            )),
        Some(ground_body),
    )
}

/// One leg's thigh, crus and wheel at the joint angles `q_rad` (hip, knee, wheel) below a
/// torso at `torso_pose`, joined by revolute joints about the link frames' y, the wheel's
/// collider with the ground's friction under its axle.
fn insert_leg(
    world: &mut PhysicsWorld,
    torso: RigidBodyHandle,
    (torso_pos, torso_rot): (DVec3, DQuat),
    leg: &LegDescription,
    [q_hip, q_knee, q_wheel]: [f64; 3],
    ground: &Ground,
) -> LegHandles {
    let hip_pos = torso_pos + torso_rot * leg.hip_in_torso_m;
    let thigh_rot = torso_rot * DQuat::from_rotation_y(q_hip);
    let knee_pos = hip_pos + thigh_rot * leg.knee_in_thigh_m;
    let crus_rot = thigh_rot * DQuat::from_rotation_y(q_knee);
    let axle_pos = knee_pos + crus_rot * leg.wheel_in_crus_m;
    let wheel_rot = crus_rot * DQuat::from_rotation_y(q_wheel);
    let thigh = world.insert_body(body_for(&leg.thigh, hip_pos, thigh_rot));
    let crus = world.insert_body(body_for(&leg.crus, knee_pos, crus_rot));
    let wheel = world.insert_body(body_for(&leg.wheel, axle_pos, wheel_rot));
    let wheel_collider = world.insert_collider(
        link_collider(&leg.wheel).friction(ground.mu_at(axle_pos.x) as f32),
        Some(wheel),
    );
    let joint = |a1: DVec3| {
        RevoluteJointBuilder::new(Vector::Y)
            .local_anchor1(v3(a1))
            .local_anchor2(Vec3::ZERO)
            .contacts_enabled(false)
    };
    world.insert_impulse_joint(torso, thigh, joint(leg.hip_in_torso_m));
    world.insert_impulse_joint(thigh, crus, joint(leg.knee_in_thigh_m));
    world.insert_impulse_joint(crus, wheel, joint(leg.wheel_in_crus_m));
    LegHandles {
        thigh,
        crus,
        wheel,
        wheel_collider,
    }
}

impl Sim {
    /// Builds the world with the robot standing in `pose` on `ground`.
    pub fn new(
        description: &RobotDescription,
        ground: Ground,
        pose: InitialPose,
        params: SimParams,
    ) -> Self {
        let mut world = PhysicsWorld::new();
        world.gravity = Vec3::new(0.0, 0.0, -GRAVITY_MPS2 as f32);
        configure_solver(&mut world.integration_parameters, &params);

        let ground_collider = insert_ground(&mut world);
        let torso_rot = DQuat::IDENTITY;
        let torso_pos = pose.torso_com_m - torso_rot * description.torso.com_in_link_m;
        let torso = world.insert_body(body_for(&description.torso, torso_pos, torso_rot));
        let mut make_leg = |i: usize, leg: &LegDescription| {
            let q = [HIP, KNEE, WHEEL].map(|j| pose.joint_angles_rad[joint_index(i, j)]);
            insert_leg(&mut world, torso, (torso_pos, torso_rot), leg, q, &ground)
        };
        let legs = [
            make_leg(0, &description.legs[0]),
            make_leg(1, &description.legs[1]),
        ];
        let mut sim = Sim {
            world,
            params,
            ground,
            ground_collider,
            torso,
            legs,
            description: description.clone(),
            torques_nm: [0.0; 6],
            push_n: DVec3::ZERO,
            poisoned: false,
            wheel_angle_rad: [0.0; 2],
            wheel_raw_rad: [0.0; 2],
            prev_torso_vel: DVec3::ZERO,
            prev_axle_vel: [DVec3::ZERO; 2],
            torso_accel_world: DVec3::ZERO,
            axle_accel_world: [DVec3::ZERO; 2],
            time_s: 0.0,
            steps: 0,
        };
        for i in 0..2 {
            sim.wheel_raw_rad[i] = sim.relative_angle(sim.legs[i].crus, sim.legs[i].wheel);
            sim.wheel_angle_rad[i] = sim.wheel_raw_rad[i];
        }
        // The vendored force setter never wakes a body: that is right only while none sleeps.
        for h in sim.bodies() {
            let b = &sim.world.bodies[h];
            assert!(
                b.activation().normalized_linear_threshold < 0.0 && !b.is_sleeping(),
                "the robot's bodies must not be able to sleep"
            );
        }
        sim
    }

    /// The standing start used by every scenario: hips at the height that puts the torso's
    /// CoM at `torso_height_m`, balanced over the wheels, wheels touching the ground.
    pub fn standing(
        description: &RobotDescription,
        ground: Ground,
        torso_height_m: f64,
        params: SimParams,
    ) -> Self {
        Self::new(
            description,
            ground,
            Self::standing_pose(description, torso_height_m),
            params,
        )
    }

    /// The pose [`Sim::standing`] uses.
    pub fn standing_pose(description: &RobotDescription, torso_height_m: f64) -> InitialPose {
        let leg = &description.legs[0];
        let r = leg.wheel_radius_m();
        let z1 = description.z1_m();
        let hip_height = torso_height_m - r + z1;
        let (angles, dx) = balanced_posture(description, hip_height);
        // the torso's CoM ahead of the hips (the paper's robot: 0)
        let torso_ahead_m = -description.hip_from_com_m(0).x;
        let (l1, l2) = (leg.crus_length_m(), leg.thigh_length_m());
        let h = hip_height.min(0.999 * (l1 + l2));
        InitialPose {
            joint_angles_rad: angles,
            torso_com_m: DVec3::new(dx + torso_ahead_m, 0.0, r + h - z1),
        }
    }

    /// Sets the clock back to t = 0 (after a settling phase), keeping the state.
    pub fn restart_clock(&mut self) {
        self.steps = 0;
        self.time_s = 0.0;
    }

    pub fn params(&self) -> SimParams {
        self.params
    }
    pub fn time_s(&self) -> f64 {
        self.time_s
    }
    pub fn steps(&self) -> u64 {
        self.steps
    }
    pub fn description(&self) -> &RobotDescription {
        &self.description
    }
    pub fn ground(&self) -> &Ground {
        &self.ground
    }
    /// Changes the ground's friction (applied from the next step).
    pub fn set_ground(&mut self, ground: Ground) {
        self.ground = ground;
    }

    /// Commands joint torques (N m) in [`crate::sensors::JOINT_NAMES`] order, held until the
    /// next call.
    pub fn set_torques(&mut self, torques_nm: [f64; 6]) {
        self.torques_nm = torques_nm;
    }

    /// Locks the torso's rotation (a test rig: "the robot held upright"), or frees it.
    pub fn hold_torso_upright(&mut self, hold: bool) {
        self.world.bodies[self.torso].lock_rotations(hold, true);
    }

    /// A force on the torso's CoM (N, world), held until changed; zero to release.
    /// A NaN in the torso's velocity at the end of the next step (a scripted `inject` event,
    /// for the divergence checks' tests), as a divergence inside the engine would appear.
    /// Found here: a NaN set before the step, as a velocity or a force, does not survive
    /// rapier's step (its solver rewrites the bodies' velocities), which is why the
    /// controller's and the motors' outputs are checked before they reach it.
    pub fn inject_nan(&mut self) {
        self.poisoned = true;
    }

    pub fn set_push(&mut self, force_n: DVec3) {
        self.push_n = force_n;
    }

    /// The force on the torso's CoM of the last step (N, world): the pushes and the drag.
    pub fn push_n(&self) -> DVec3 {
        self.push_n
    }

    fn body(&self, h: RigidBodyHandle) -> &RigidBody {
        &self.world.bodies[h]
    }

    /// The angle of `child` relative to `parent` about +y (twist), in (-pi, pi].
    fn relative_angle(&self, parent: RigidBodyHandle, child: RigidBodyHandle) -> f64 {
        let rel = dq(*self.body(parent).rotation()).inverse() * dq(*self.body(child).rotation());
        let a = 2.0 * rel.y.atan2(rel.w);
        wrap_angle(a)
    }

    fn relative_rate(&self, parent: RigidBodyHandle, child: RigidBodyHandle) -> f64 {
        let axis = dq(*self.body(parent).rotation()) * DVec3::Y;
        (d3(self.body(child).angvel()) - d3(self.body(parent).angvel())).dot(axis)
    }

    /// The seven bodies: the torso, then each leg's thigh, crus and wheel. Joint k
    /// (`JOINT_NAMES` order) turns body k + 1 against body [`joint_parent`]`(k)`.
    fn bodies(&self) -> [RigidBodyHandle; 7] {
        let l = &self.legs;
        [
            self.torso, l[0].thigh, l[0].crus, l[0].wheel, l[1].thigh, l[1].crus, l[1].wheel,
        ]
    }

    /// Each joint's (parent, child) bodies, in `JOINT_NAMES` order.
    fn joint_pairs(&self) -> [(RigidBodyHandle, RigidBodyHandle); 6] {
        let b = self.bodies();
        std::array::from_fn(|k| (b[joint_parent(k)], b[k + 1]))
    }

    fn axle_velocity(&self, i: usize) -> DVec3 {
        d3(self.body(self.legs[i].wheel).translation())
            .into_velocity_of(self.body(self.legs[i].wheel))
    }

    /// Wheel `i`'s rolling direction (horizontal) and axle (world): x and y until the robot
    /// turns.
    fn wheel_frame(&self, i: usize) -> (DVec3, DVec3) {
        let axle = dq(*self.body(self.legs[i].wheel).rotation()) * DVec3::Y;
        (axle.cross(DVec3::Z).normalize_or(DVec3::X), axle)
    }

    /// One physics step of `dt_s` with the commanded torques.
    pub fn step(&mut self) -> Result<(), SimFault> {
        // friction under each wheel, from the patch it is on
        for i in 0..2 {
            let x = self.body(self.legs[i].wheel).translation().x as f64;
            let mu = self.ground.mu_at(x) as f32;
            let h = self.legs[i].wheel_collider;
            // read without `&mut`: rapier's `colliders[h]` and `get_mut` both push the collider
            // onto its modified list, which the broad and narrow phases then re-examine; so
            // the mutable borrow is taken only when the patch's mu differs.
            let current = self.world.colliders.get(h).map(|c| c.friction());
            if current != Some(mu) {
                if let Some(c) = self.world.colliders.get_mut(h) {
                    c.set_friction(mu);
                }
            }
        }
        // each body's torque summed here, in the joints' order, then written once with the
        // push on the torso (bodies[0]). Through the vendored rapier's
        // `set_user_force_and_torque`, which does not mark the bodies modified: through
        // `bodies[h]` every step's new torques made rapier rebuild its joint assembly and
        // contact graph each step (vendor/rapier3d/WLR_PATCHES.md). The robot never sleeps, so
        // no body needs waking.
        let bodies = self.bodies();
        let mut torque = [Vec3::ZERO; 7];
        for k in 0..6 {
            let (parent, child) = (joint_parent(k), k + 1);
            let axis = *self.body(bodies[parent]).rotation() * Vec3::Y;
            let tau = self.torques_nm[k] as f32;
            torque[child] += axis * tau;
            torque[parent] += axis * -tau;
        }
        for (k, (h, t)) in bodies.into_iter().zip(torque).enumerate() {
            let force = if k == 0 { v3(self.push_n) } else { Vec3::ZERO };
            let dynamic = self
                .world
                .bodies
                .set_user_force_and_torque(h, force, t, false);
            debug_assert!(dynamic, "the robot's links are dynamic bodies");
        }

        self.prev_torso_vel = d3(self.body(self.torso).linvel());
        self.prev_axle_vel = [self.axle_velocity(0), self.axle_velocity(1)];
        self.world.step();
        if std::mem::take(&mut self.poisoned) {
            self.world.bodies[self.torso].set_linvel(Vec3::NAN, false);
        }
        self.steps += 1;
        self.time_s = self.steps as f64 * self.params.dt_s;

        let dt = self.params.dt_s;
        self.torso_accel_world = (d3(self.body(self.torso).linvel()) - self.prev_torso_vel) / dt;
        for i in 0..2 {
            self.axle_accel_world[i] = (self.axle_velocity(i) - self.prev_axle_vel[i]) / dt;
            let raw = self.relative_angle(self.legs[i].crus, self.legs[i].wheel);
            self.wheel_angle_rad[i] += wrap_angle(raw - self.wheel_raw_rad[i]);
            self.wheel_raw_rad[i] = raw;
        }
        if let Some(at) = self.blow_up() {
            // the tick that stepped into it: its time, as the other stages' faults give theirs
            let tick = self.steps - 1;
            return Err(SimFault::Diverged {
                t_s: tick as f64 * self.params.dt_s,
                tick,
                at,
            });
        }
        Ok(())
    }

    /// The first body whose position, velocity or angular velocity is not finite or past
    /// the physics' blow-up bounds (`fault::MAX_*`), after a step: the torso, then each leg's
    /// thigh, crus and wheel, left first.
    fn blow_up(&self) -> Option<crate::fault::Divergence> {
        use crate::fault::{first_bad, Stage, MAX_DISTANCE_M, MAX_RATE_RADPS, MAX_SPEED_MPS};
        const LABELS: [[&str; 3]; 7] = [
            [
                "torso position (m)",
                "torso velocity (m/s)",
                "torso angular velocity (rad/s)",
            ],
            [
                "left thigh position (m)",
                "left thigh velocity (m/s)",
                "left thigh angular velocity (rad/s)",
            ],
            [
                "left crus position (m)",
                "left crus velocity (m/s)",
                "left crus angular velocity (rad/s)",
            ],
            [
                "left wheel position (m)",
                "left wheel velocity (m/s)",
                "left wheel angular velocity (rad/s)",
            ],
            [
                "right thigh position (m)",
                "right thigh velocity (m/s)",
                "right thigh angular velocity (rad/s)",
            ],
            [
                "right crus position (m)",
                "right crus velocity (m/s)",
                "right crus angular velocity (rad/s)",
            ],
            [
                "right wheel position (m)",
                "right wheel velocity (m/s)",
                "right wheel angular velocity (rad/s)",
            ],
        ];
        let [l, r] = &self.legs;
        let bodies = [
            self.torso, l.thigh, l.crus, l.wheel, r.thigh, r.crus, r.wheel,
        ];
        bodies.iter().zip(LABELS).find_map(|(&h, [p, v, w])| {
            let b = self.body(h);
            first_bad(
                Stage::Physics,
                MAX_DISTANCE_M,
                &[(p, b.translation().length() as f64)],
            )
            .or_else(|| {
                first_bad(
                    Stage::Physics,
                    MAX_SPEED_MPS,
                    &[(v, b.linvel().length() as f64)],
                )
            })
            .or_else(|| {
                first_bad(
                    Stage::Physics,
                    MAX_RATE_RADPS,
                    &[(w, b.angvel().length() as f64)],
                )
            })
        })
    }

    /// The robot's sensors now.
    pub fn sensors(&self) -> Sensors {
        let g = DVec3::new(0.0, 0.0, -GRAVITY_MPS2);
        let torso = self.body(self.torso);
        let world_from_torso = dq(*torso.rotation());
        let mut encoders = [Encoder::default(); 6];
        for (k, (parent, child)) in self.joint_pairs().into_iter().enumerate() {
            let angle = if k % 3 == WHEEL {
                self.wheel_angle_rad[k / 3]
            } else {
                self.relative_angle(parent, child)
            };
            encoders[k] = Encoder {
                angle_rad: angle,
                rate_radps: self.relative_rate(parent, child),
            };
        }
        let calf_accel_mps2 = std::array::from_fn(|i| {
            let crus_rot = dq(*self.body(self.legs[i].crus).rotation());
            crus_rot.inverse() * (self.axle_accel_world[i] - g)
        });
        Sensors {
            encoders,
            imu: Imu {
                world_from_torso,
                gyro_radps: world_from_torso.inverse() * d3(torso.angvel()),
                accel_mps2: world_from_torso.inverse() * (self.torso_accel_world - g),
            },
            calf_accel_mps2,
        }
    }

    /// The engine's contact force on wheel `i` over the last step.
    pub fn wheel_contact(&self, i: usize) -> WheelContact {
        let wheel_collider = self.legs[i].wheel_collider;
        let Some(pair) = self
            .world
            .narrow_phase
            .contact_pair(self.ground_collider, wheel_collider)
        else {
            return WheelContact::default();
        };
        let wheel_is_first = pair.collider1 == wheel_collider;
        let dt = self.params.dt_s;
        let mut force_on_first = DVec3::ZERO;
        let mut xsum = 0.0;
        let mut n = 0usize;
        for m in pair.solver_manifolds() {
            // The solver pushes body 1 along force_dir1 = -normal and applies the friction
            // impulse in the basis (t1, force_dir1 x t1) built from force_dir1 alone
            // (rapier's compute_tangent_contact_directions): rebuilt here.
            let force_dir1 = -d3(m.data.normal);
            let t1 = orthonormal_vector(force_dir1);
            let t2 = force_dir1.cross(t1);
            for p in &m.points {
                if p.data.impulse == 0.0 && p.data.tangent_impulse.norm() == 0.0 {
                    continue;
                }
                let ti = p.data.tangent_impulse;
                force_on_first +=
                    force_dir1 * p.data.impulse as f64 + t1 * ti[0] as f64 + t2 * ti[1] as f64;
                let world_pt = if wheel_is_first {
                    self.body(self.legs[i].wheel).position() * p.local_p1
                } else {
                    self.body(self.legs[i].wheel).position() * p.local_p2
                };
                xsum += world_pt.x as f64;
                n += 1;
            }
        }
        let f = if wheel_is_first {
            force_on_first / dt
        } else {
            -force_on_first / dt
        };
        let (forward, _) = self.wheel_frame(i);
        WheelContact {
            friction_n: f.dot(forward),
            lateral_n: f.dot(DVec3::Z.cross(forward)),
            normal_n: f.z,
            in_contact: n > 0 && f.z > 0.0,
            point_x_m: if n > 0 { xsum / n as f64 } else { f64::NAN },
        }
    }

    /// The engine's true state now, with the contact forces of the last step.
    pub fn truth(&self) -> Truth {
        Truth {
            contacts: [self.wheel_contact(0), self.wheel_contact(1)],
            ..self.truth_without_contacts()
        }
    }

    /// [`Sim::truth`] with its contact forces left at their default: for a record read before
    /// a step, whose contacts are that step's impulses, read after it (`Session::step`).
    pub fn truth_without_contacts(&self) -> Truth {
        let torso = self.body(self.torso);
        let world_from_torso = dq(*torso.rotation());
        let pose = |h: RigidBodyHandle| {
            let b = self.body(h);
            (d3(b.translation()), dq(*b.rotation()))
        };
        let mut link_poses = [pose(self.torso); 7];
        let mut com = d3(torso.center_of_mass()) * self.description.torso.mass_kg;
        let mut mass = self.description.torso.mass_kg;
        let mut slip = [0.0; 2];
        for (i, leg) in self.legs.iter().enumerate() {
            let d = &self.description.legs[i];
            for (part, (h, link)) in [
                (LegLink::Thigh, (leg.thigh, &d.thigh)),
                (LegLink::Crus, (leg.crus, &d.crus)),
                (LegLink::Wheel, (leg.wheel, &d.wheel)),
            ] {
                link_poses[leg_link(i, part)] = pose(h);
                com += d3(self.body(h).center_of_mass()) * link.mass_kg;
                mass += link.mass_kg;
            }
            let w = self.body(leg.wheel);
            let (forward, axle) = self.wheel_frame(i);
            slip[i] = d3(w.linvel()).dot(forward) - d3(w.angvel()).dot(axle) * d.wheel_radius_m();
        }
        let c = d3(torso.center_of_mass());
        Truth {
            torso_com_m: c,
            torso_vel_mps: d3(torso.linvel()),
            torso_accel_mps2: self.torso_accel_world,
            world_from_torso,
            pitch_rad: crate::control::estimator::pitch_of(world_from_torso),
            com_m: com / mass,
            contacts: Default::default(),
            slip_speed_mps: slip,
            link_poses,
        }
    }

    /// Whether the robot has fallen: torso tilted past 60 degrees, or its CoM below the
    /// wheel's top, or a link other than a wheel touching the ground.
    ///
    /// Reads the torso's pose alone (not the whole [`Sim::truth`]: it runs after every tick of
    /// every run, and the contacts' read-back was a few percent of a sweep's run).
    pub fn fall_check(&self) -> Result<(), SimFault> {
        let torso = self.body(self.torso);
        let pitch_rad = crate::control::estimator::pitch_of(dq(*torso.rotation()));
        let torso_com_z_m = torso.center_of_mass().z as f64;
        let r = self.description.legs[0].wheel_radius_m();
        if pitch_rad.abs() > PI / 3.0 {
            return Err(SimFault::Fell {
                t_s: self.time_s,
                reason: format!("torso pitched {:.1} degrees", pitch_rad.to_degrees()),
            });
        }
        if torso_com_z_m < 2.0 * r {
            return Err(SimFault::Fell {
                t_s: self.time_s,
                reason: format!("torso CoM down to {:.3} m", torso_com_z_m),
            });
        }
        for (link, h) in self.touching_links() {
            let b = self.body(h);
            if lowest_point_z_m(link, d3(b.translation()), dq(*b.rotation())) <= 0.0 {
                return Err(SimFault::Fell {
                    t_s: self.time_s,
                    reason: format!("{} touched the ground", link.name),
                });
            }
        }
        Ok(())
    }

    /// The links other than the wheels, with their bodies: the torso, thighs and cruses.
    fn touching_links(&self) -> [(&Link, RigidBodyHandle); 5] {
        let (d, l) = (&self.description, &self.legs);
        [
            (&d.torso, self.torso),
            (&d.legs[0].thigh, l[0].thigh),
            (&d.legs[0].crus, l[0].crus),
            (&d.legs[1].thigh, l[1].thigh),
            (&d.legs[1].crus, l[1].crus),
        ]
    }
}

/// The height of the lowest point of `link`'s shape (m, world) with the link frame at `pos`,
/// `rot`: a box's lowest corner; a cylinder along y (a wheel's shape) at its rim; any other
/// cylinder as the capsule the engine used to give these links (its ends rounded).
///
/// Only the wheels have colliders. The other links' contact with the ground ends the run
/// (`fall_check`), so they need no contact forces, only this test: as colliders against the
/// half-space (whose bounding box overlaps everything) they took five of the seven narrow-phase
/// pairs every step, about 8 % of it (docs/benchmarks.md).
fn lowest_point_z_m(link: &Link, pos: DVec3, rot: DQuat) -> f64 {
    let centre = pos + rot * link.shape_origin_m;
    match link.shape {
        Shape::Box { size_m } => {
            // the lowest corner: the half sizes along each axis's downward component
            let h = size_m / 2.0;
            let down = (rot * DVec3::X).z.abs() * h.x
                + (rot * DVec3::Y).z.abs() * h.y
                + (rot * DVec3::Z).z.abs() * h.z;
            centre.z - down
        }
        Shape::Cylinder { radius_m, length_m } if link.shape_axis_y => {
            let axis_z = (rot * DVec3::Y).z;
            centre.z - length_m / 2.0 * axis_z.abs() - radius_m * (1.0 - axis_z * axis_z).sqrt()
        }
        Shape::Cylinder { radius_m, length_m } => {
            let half = (length_m / 2.0 - radius_m).max(0.0);
            centre.z - half * (rot * DVec3::Z).z.abs() - radius_m
        }
        Shape::Sphere { radius_m } => centre.z - radius_m,
    }
}

/// The window's torso drag: a horizontal spring on the torso's CoM, 400 N per metre of the
/// pointer's travel, so that a drag across a fifth of a 2 m wide view (0.4 m) pulls with
/// 160 N, a third of the robot's weight: enough to tip it, not to throw it.
pub const DRAG_STIFFNESS_N_PER_M: f64 = 400.0;

/// The drag spring's force (N, world) for the pointer's travel `travel_m` (m, world) since the
/// drag began; only its horizontal part pulls.
pub fn drag_force_n(travel_m: DVec3) -> DVec3 {
    DVec3::new(travel_m.x, travel_m.y, 0.0) * DRAG_STIFFNESS_N_PER_M
}

/// rapier's `OrthonormalBasis::orthonormal_vector` (Pixar's branchless basis), in f64.
fn orthonormal_vector(v: DVec3) -> DVec3 {
    let sign = 1f64.copysign(v.z);
    let a = -1.0 / (sign + v.z);
    let b = v.x * v.y * a;
    DVec3::new(b, sign + v.y * v.y * a, -v.y)
}

trait IntoVelocityOf {
    fn into_velocity_of(self, body: &RigidBody) -> DVec3;
}
impl IntoVelocityOf for DVec3 {
    fn into_velocity_of(self, body: &RigidBody) -> DVec3 {
        d3(body.velocity_at_point(v3(self)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    fn link(shape: Shape, shape_axis_y: bool) -> Link {
        Link {
            name: "l".into(),
            mass_kg: 1.0,
            com_in_link_m: DVec3::ZERO,
            inertia_kgm2: DMat3::IDENTITY,
            shape,
            shape_origin_m: DVec3::new(0.0, 0.0, -0.25),
            shape_axis_y,
            visuals: vec![],
        }
    }

    /// The lowest points of a box, a capsule and a wheel-like cylinder, upright and turned.
    #[test]
    fn lowest_points_of_the_shapes() {
        let at = DVec3::new(0.3, 0.1, 1.0);
        let b = link(
            Shape::Box {
                size_m: DVec3::new(0.2, 0.4, 0.1),
            },
            false,
        );
        // upright: the centre 0.25 below the frame, half the height below it
        let z = lowest_point_z_m(&b, at, DQuat::IDENTITY);
        assert!((z - (1.0 - 0.25 - 0.05)).abs() < 1e-12, "{z}");
        // turned 90 degrees about y: the shape's offset now along x, its x side vertical
        let q = DQuat::from_rotation_y(FRAC_PI_2);
        let z = lowest_point_z_m(&b, at, q);
        assert!((z - (1.0 - 0.1)).abs() < 1e-12, "{z}");
        // 45 degrees about x: a corner down, y and z half sides each times cos 45
        let q = DQuat::from_rotation_x(PI / 4.0);
        let z = lowest_point_z_m(&b, at, q);
        let expect = 1.0 - 0.25 * (PI / 4.0).cos() - (0.2 + 0.05) * (PI / 4.0).cos();
        assert!((z - expect).abs() < 1e-12, "{z} against {expect}");

        // a capsule of length 0.5, radius 0.03: its segment 0.44 long
        let c = link(
            Shape::Cylinder {
                radius_m: 0.03,
                length_m: 0.5,
            },
            false,
        );
        let z = lowest_point_z_m(&c, at, DQuat::IDENTITY);
        assert!((z - (1.0 - 0.25 - 0.22 - 0.03)).abs() < 1e-12, "{z}");
        let z = lowest_point_z_m(&c, at, DQuat::from_rotation_y(FRAC_PI_2));
        assert!((z - (1.0 - 0.03)).abs() < 1e-12, "{z}");

        // a wheel: radius 0.15, width 0.04, axis along y: its rim
        let w = link(
            Shape::Cylinder {
                radius_m: 0.15,
                length_m: 0.04,
            },
            true,
        );
        let z = lowest_point_z_m(&w, at, DQuat::IDENTITY);
        assert!((z - (1.0 - 0.25 - 0.15)).abs() < 1e-12, "{z}");
        // lying flat (axis vertical): half its width down
        let q = DQuat::from_rotation_x(FRAC_PI_2);
        let z = lowest_point_z_m(&w, at, q);
        let centre_z = at.z + (q * w.shape_origin_m).z;
        assert!((z - (centre_z - 0.02)).abs() < 1e-12, "{z}");
    }

    /// A finite state past the physics' bounds is a divergence too (MuJoCo's "bad qvel"),
    /// named by the body and quantity: the left wheel at 2 km/s (the torso is checked first
    /// and is fine), and a NaN force on the torso.
    #[test]
    fn a_blow_up_and_a_nan_in_the_bodies_are_named() {
        let d = RobotDescription::paper();
        let ground = Ground {
            mu: 1.0,
            patches: vec![],
        };
        let mut sim = Sim::standing(&d, ground, 1.14, SimParams::default());
        assert_eq!(sim.step(), Ok(()));
        assert_eq!(sim.blow_up(), None);
        // set after the step, as the step itself would have left it (one set before a step
        // does not survive it: rapier's solver rewrites the velocities)
        let wheel = sim.legs[0].wheel;
        sim.world.bodies[wheel].set_linvel(Vec3::new(2000.0, 0.0, 0.0), false);
        let at = sim.blow_up().expect("2 km/s passed the physics' check");
        assert_eq!(
            (at.stage, at.what),
            (crate::fault::Stage::Physics, "left wheel velocity (m/s)")
        );
        assert!(at.value > crate::fault::MAX_SPEED_MPS && at.value.is_finite());
        let mut sim = Sim::standing(&d, sim.ground().clone(), 1.14, SimParams::default());
        sim.inject_nan();
        let Err(SimFault::Diverged { at, .. }) = sim.step() else {
            panic!("a NaN velocity passed the physics' check");
        };
        assert!(at.what.starts_with("torso") && at.value.is_nan(), "{at}");
    }

    /// The robot with no joint torques, its torso held level, folds its legs until a link
    /// other than a wheel reaches the ground: the fall check names it at the first tick any
    /// such link is at or below the ground, and none was before.
    #[test]
    fn a_folding_robot_is_caught_when_a_link_reaches_the_ground() {
        let d = RobotDescription::paper();
        let ground = Ground {
            mu: 1.0,
            patches: vec![],
        };
        let mut sim = Sim::standing(&d, ground, 1.14, SimParams::default());
        sim.hold_torso_upright(true);
        assert_eq!(sim.fall_check(), Ok(()));
        let lowest = |sim: &Sim| {
            sim.touching_links()
                .map(|(l, h)| {
                    let b = sim.body(h);
                    lowest_point_z_m(l, d3(b.translation()), dq(*b.rotation()))
                })
                .into_iter()
                .fold(f64::INFINITY, f64::min)
        };
        let mut before = lowest(&sim);
        let mut fault = None;
        for _ in 0..3000 {
            assert!(
                before > 0.0,
                "a link below the ground unreported: {before} m"
            );
            sim.step().expect("finite");
            if let Err(f) = sim.fall_check() {
                fault = Some(f);
                break;
            }
            before = lowest(&sim);
        }
        let Some(SimFault::Fell { t_s, reason }) = fault else {
            panic!("no fall in 3 s: {fault:?}");
        };
        assert!(reason.ends_with("touched the ground"), "{reason} at {t_s}");
        let now = lowest(&sim);
        assert!(now <= 0.0, "{now} m at {t_s} s");
        assert!(
            t_s > 0.1,
            "at {t_s} s: the standing robot is above the ground"
        );
    }

    /// The six joints solved in SIMD chunks (the vendored patch sets `min_parallel_color_joints`
    /// to 1) move the robot as the scalar path (upstream's 64) does, to float rounding: the
    /// robot held upright, its legs held by a PD on the encoders, driven forward and back by
    /// the wheels for 1.5 s, a rolling run with both wheel contacts in play.
    #[test]
    fn simd_solved_joints_match_the_scalar_path() {
        fn run(min_parallel_color_joints: usize) -> Vec<[f64; 3]> {
            let d = RobotDescription::paper();
            let ground = Ground {
                mu: 1.0,
                patches: vec![],
            };
            let mut sim = Sim::standing(&d, ground, 1.14, SimParams::default());
            sim.world.integration_parameters.min_parallel_color_joints = min_parallel_color_joints;
            sim.hold_torso_upright(true);
            let hold: [f64; 6] = std::array::from_fn(|k| sim.sensors().encoders[k].angle_rad);
            let mut trace = Vec::new();
            for step in 0..1500 {
                let t = step as f64 * 1e-3;
                let e = sim.sensors().encoders;
                let torques = std::array::from_fn(|k| {
                    if k % 3 == WHEEL {
                        4.0 * (4.0 * t).sin()
                    } else {
                        300.0 * (hold[k] - e[k].angle_rad) - 10.0 * e[k].rate_radps
                    }
                });
                sim.set_torques(torques);
                sim.step().expect("finite");
                for h in sim.bodies() {
                    trace.push(d3(sim.body(h).translation()).to_array());
                }
            }
            trace
        }
        let (simd, scalar) = (run(1), run(64));
        let travel = simd.iter().map(|p| p[0].abs()).fold(0.0, f64::max);
        assert!(
            travel > 0.05,
            "the robot rolled {travel} m: the test drives nothing"
        );
        let worst = simd
            .iter()
            .zip(&scalar)
            .flat_map(|(a, b)| (0..3).map(move |i| (a[i] - b[i]).abs()))
            .fold(0.0, f64::max);
        // f32 positions of ~1 m carry 1.2e-7 m rounding; the two paths sum the joints'
        // impulses in different orders, so they part by a few ulps a step, which the stable
        // held rig does not amplify. 1e-5 m is ~100 ulps: a wrong lane or a joint solved
        // twice moves a body by millimetres.
        assert!(worst < 1e-5, "SIMD and scalar joints part by {worst} m");
    }

    /// The vendored rapier's `RigidBodySet::set_user_force_and_torque` (vendor/rapier3d,
    /// WLR_PATCHES.md) gives bit for bit what resetting and adding through `bodies[h]` gives,
    /// although only the latter marks the bodies modified and so rebuilds the solver's joint
    /// assembly and contact graph every step: the cached ones the former keeps are right. A
    /// three-link chain on two revolute joints, its last link a wheel on the ground, driven by
    /// torques and a push that change every step.
    #[test]
    fn forces_set_without_marking_bodies_modified_give_the_same_motion() {
        fn chain(untracked: bool) -> Vec<[f32; 7]> {
            let mut world = PhysicsWorld::new();
            world.gravity = Vec3::new(0.0, 0.0, -9.81);
            // the robot's solver settings, so the branch it takes every step is compared
            configure_solver(&mut world.integration_parameters, &SimParams::default());
            let ground = world.insert_body(RigidBodyBuilder::fixed());
            let ground_collider = world.insert_collider(
                ColliderBuilder::halfspace(rapier3d::na::Unit::new_unchecked(Vector::Z)),
                Some(ground),
            );
            let at = |z: f32| RigidBodyBuilder::dynamic().translation(Vec3::new(0.0, 0.0, z));
            let links = [
                world.insert_body(at(0.9).additional_mass(2.0)),
                world.insert_body(at(0.5).additional_mass(1.0)),
                world.insert_body(at(0.1).additional_mass(0.5)),
            ];
            // a wheel of radius 0.1 m about y (rapier's cylinder axis), as the robot's are
            let wheel = world.insert_collider(ColliderBuilder::cylinder(0.02, 0.1), Some(links[2]));
            // the links 0.4 m apart, each joint half way between
            let anchor = Vec3::new(0.0, 0.0, -0.2);
            for pair in links.windows(2) {
                world.insert_impulse_joint(
                    pair[0],
                    pair[1],
                    RevoluteJointBuilder::new(Vector::Y)
                        .local_anchor1(anchor)
                        .local_anchor2(-anchor)
                        .contacts_enabled(false),
                );
            }
            let mut poses = Vec::new();
            let mut contact_steps = 0;
            for step in 0..400 {
                let t = step as f32 * 1e-3;
                let tau = [0.0, 3.0 * (7.0 * t).sin(), -1.5 * (5.0 * t).cos()];
                let push = Vec3::new(20.0 * (3.0 * t).sin(), 0.0, 0.0);
                for (k, h) in links.into_iter().enumerate() {
                    let torque = Vec3::Y * tau[k];
                    let force = if k == 0 { push } else { Vec3::ZERO };
                    if untracked {
                        assert!(world
                            .bodies
                            .set_user_force_and_torque(h, force, torque, false));
                    } else {
                        let b = &mut world.bodies[h];
                        b.reset_forces(false);
                        b.reset_torques(false);
                        b.add_force(force, false);
                        b.add_torque(torque, false);
                    }
                }
                world.step();
                let pair = world.narrow_phase.contact_pair(ground_collider, wheel);
                contact_steps += pair.is_some_and(|p| !p.solver_manifolds().is_empty()) as usize;
                for h in links {
                    let b = &world.bodies[h];
                    let (p, q) = (b.translation(), b.rotation());
                    poses.push([p.x, p.y, p.z, q.x, q.y, q.z, q.w]);
                }
            }
            // a fixed body is refused
            assert!(!world
                .bodies
                .set_user_force_and_torque(ground, Vec3::X, Vec3::ZERO, false));
            // the contact graph was in play: the wheel stood on the ground most of the run
            assert!(contact_steps > 200, "{contact_steps} steps in contact");
            poses
        }
        let (tracked, untracked) = (chain(false), chain(true));
        // the chain moved (the test drives something) and both ways agree to the bit
        assert!((tracked[tracked.len() - 3][0] - tracked[0][0]).abs() > 1e-3);
        assert_eq!(tracked, untracked);
    }
}
