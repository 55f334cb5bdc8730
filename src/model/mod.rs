//! The paper's model (Xin et al. 2019, Section II): the robot's description, the torso's
//! Newton-Euler dynamics (Eq. 1-7) and the leg's floating-base dynamics and contact force
//! (Eq. 8-11). Pure functions of constant parameters and state; no simulator, renderer or UI.

pub mod description;
pub mod leg;
pub mod torso;

pub use description::{JointLimit, RobotDescription, RobotOverrides};
pub use leg::{LegJoints, LegParams};
pub use torso::TorsoParams;

/// Standard gravity used everywhere (m/s^2).
pub const GRAVITY_MPS2: f64 = 9.81;

/// The controller's view of the robot: constants derived once from the description.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotModel {
    pub torso: TorsoParams,
    /// Left, right.
    pub legs: [LegParams; 2],
    /// The motors' limits (the URDF's `<limit effort velocity>`) per leg: hip, knee, wheel.
    pub limits: [[Option<JointLimit>; 3]; 2],
}

impl RobotModel {
    pub fn from_description(d: &RobotDescription) -> Self {
        let legs = std::array::from_fn(|i| {
            let l = &d.legs[i];
            LegParams {
                l1_m: l.crus_length_m(),
                l2_m: l.thigh_length_m(),
                m0_kg: l.wheel.mass_kg,
                m1_kg: l.crus.mass_kg,
                m2_kg: l.thigh.mass_kg,
                wheel_radius_m: l.wheel_radius_m(),
                g_mps2: GRAVITY_MPS2,
            }
        });
        RobotModel {
            torso: TorsoParams {
                mass_kg: d.torso.mass_kg,
                inertia_kgm2: d.torso.inertia_kgm2,
                hips_in_torso_m: [d.legs[0].hip_in_torso_m, d.legs[1].hip_in_torso_m],
                g_mps2: GRAVITY_MPS2,
            },
            legs,
            limits: [d.legs[0].limits, d.legs[1].limits],
        }
    }

    /// z_1: the hips' height in the torso frame (m), negative below the CoM.
    pub fn hip_z_in_torso_m(&self) -> f64 {
        0.5 * (self.torso.hips_in_torso_m[0].z + self.torso.hips_in_torso_m[1].z)
    }

    /// The hips' lateral distance (m): the moment arm of the legs' force differences (roll,
    /// heading).
    pub fn hip_track_m(&self) -> f64 {
        (self.torso.hips_in_torso_m[0].y - self.torso.hips_in_torso_m[1].y).abs()
    }

    /// Total mass (kg).
    pub fn total_mass_kg(&self) -> f64 {
        self.torso.mass_kg
            + self
                .legs
                .iter()
                .map(|l| l.m0_kg + l.m1_kg + l.m2_kg)
                .sum::<f64>()
    }
}
