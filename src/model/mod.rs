//! The paper's model (Xin et al. 2019, Section II): the robot's description, the torso's
//! Newton-Euler dynamics (Eq. 1-7) and the leg's floating-base dynamics and contact force
//! (Eq. 8-11). Pure functions of constant parameters and state; no simulator, renderer or UI.

pub mod description;
pub mod import;
pub mod leg;
pub mod meshes;
pub mod posture;
pub mod roles;
pub mod summary;
pub mod torso;
pub mod urdf;

pub use description::{JointLimit, RobotDescription, RobotOverrides};
pub use leg::{LegJoints, LegParams, LinkMass};
pub use torso::TorsoParams;

/// Standard gravity used everywhere (m/s^2).
pub const GRAVITY_MPS2: f64 = 9.81;

/// The angle `a_rad` wrapped into (-pi, pi] (rad): the one wrap of the estimator, the heading
/// controller, the simulator's wheel angles and the traces. `%` is exact in floating point, so
/// an angle already in the range comes back unchanged, and each wrapped one with one rounding.
pub fn wrap_angle(a_rad: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let a = a_rad % TAU;
    if a > PI {
        a - TAU
    } else if a <= -PI {
        a + TAU
    } else {
        a
    }
}

/// A leg link's mass distribution in the leg plane ([`LinkMass`]) from its description: its
/// canonical frame has its origin at the distal end of the paper's chain (the knee for the
/// crus, the hip for the thigh) and z down the link, so the CoM sits `length + z` from the
/// proximal joint along the link and `-x` across it (counter-clockwise in the leg plane, x
/// forward and up); the inertia about the lateral axis is the tensor's yy.
pub fn link_mass(link: &description::Link, length_m: f64) -> LinkMass {
    let c = link.com_in_link_m;
    LinkMass::from_com(
        length_m + c.z,
        -c.x,
        link.mass_kg,
        link.inertia_kgm2.y_axis.y,
    )
}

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
            let (l1, l2) = (l.crus_length_m(), l.thigh_length_m());
            LegParams {
                l1_m: l1,
                l2_m: l2,
                m0_kg: l.wheel.mass_kg,
                m1_kg: l.crus.mass_kg,
                m2_kg: l.thigh.mass_kg,
                crus: link_mass(&l.crus, l1),
                thigh: link_mass(&l.thigh, l2),
                wheel_radius_m: l.wheel_radius_m(),
                g_mps2: GRAVITY_MPS2,
            }
        });
        RobotModel {
            torso: TorsoParams {
                mass_kg: d.torso.mass_kg,
                inertia_kgm2: d.torso.inertia_kgm2,
                hips_in_torso_m: [d.hip_from_com_m(0), d.hip_from_com_m(1)],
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

#[cfg(test)]
mod tests {
    use super::wrap_angle;
    use std::f64::consts::{PI, TAU};

    #[test]
    fn wrap_keeps_angles_in_minus_pi_to_pi() {
        assert!((wrap_angle(3.5) - (3.5 - TAU)).abs() < 1e-12);
        assert!((wrap_angle(-3.5) - (TAU - 3.5)).abs() < 1e-12);
        assert_eq!(wrap_angle(PI), PI);
        assert_eq!(wrap_angle(-PI), PI);
        assert!((wrap_angle(7.0 * TAU + 0.25) - 0.25).abs() < 1e-9);
        // an angle in range comes back bit for bit, negative ones included
        for a in [-3.0, -0.1, -1e-300, 0.0, 1e-9, 3.1] {
            assert_eq!(wrap_angle(a).to_bits(), a.to_bits(), "{a}");
        }
    }
}
