//! Torso dynamics of the paper, Eq. 1-7: Newton-Euler of the torso driven by two virtual
//! actuators (the legs' wrenches at the hips) and gravity. Inertial frame: x forward, y left,
//! z up.

use glam::{DMat3, DVec3};

/// The torso's constant parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TorsoParams {
    /// m_b (kg).
    pub mass_kg: f64,
    /// The inertia tensor about the CoM, body frame (kg m^2); I_by is `.y_axis.y`.
    pub inertia_kgm2: DMat3,
    /// bP_i: the hips in the torso frame (m), left then right. z_1 is `hips_in_torso_m[0].z`.
    pub hips_in_torso_m: [DVec3; 2],
    /// g (m/s^2), positive.
    pub g_mps2: f64,
}

/// One leg's wrench on the torso at its hip, inertial frame (N, N m).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct HipWrench {
    pub force_n: DVec3,
    pub torque_nm: DVec3,
}

/// Eq. 2: the skew matrix P-hat of a vector, so that `skew(p) * f = p x f`.
pub fn skew(p: DVec3) -> DMat3 {
    DMat3::from_cols(
        DVec3::new(0.0, p.z, -p.y),
        DVec3::new(-p.z, 0.0, p.x),
        DVec3::new(p.y, -p.x, 0.0),
    )
}

/// Eq. 1: the resultant force and moment about the torso's CoM, inertial frame. The
/// attachment points bP_i are given in the body frame and rotated by `world_from_torso` first
/// (the paper leaves that rotation implicit: docs/paper-notes.md, Eq. 1-7).
pub fn resultant_wrench(
    p: &TorsoParams,
    world_from_torso: DMat3,
    hips: &[HipWrench; 2],
) -> (DVec3, DVec3) {
    let gravity = DVec3::new(0.0, 0.0, -p.mass_kg * p.g_mps2);
    let mut force = gravity;
    let mut moment = DVec3::ZERO;
    for (hip, bp) in hips.iter().zip(p.hips_in_torso_m) {
        force += hip.force_n;
        moment += skew(world_from_torso * bp) * hip.force_n + hip.torque_nm;
    }
    (force, moment)
}

/// Eq. 3-4 solved for the accelerations: P_b'' = F / m_b and
/// theta_b'' = I^-1 (N - theta_b' x I theta_b'), with I rotated into the inertial frame.
pub fn torso_acceleration(
    p: &TorsoParams,
    world_from_torso: DMat3,
    angvel_radps: DVec3,
    force_n: DVec3,
    moment_nm: DVec3,
) -> (DVec3, DVec3) {
    let i_world = world_from_torso * p.inertia_kgm2 * world_from_torso.transpose();
    let lin = force_n / p.mass_kg;
    let ang = i_world.inverse() * (moment_nm - angvel_radps.cross(i_world * angvel_radps));
    (lin, ang)
}

/// Eq. 5-7: the torso's state derivative x' = f(x) + B' u' + G_b for the state
/// x = (P_b, theta_b, P_b', theta_b') in the sagittal plane (x, z, pitch about +y) and the
/// input u' = the two hip wrenches. Small-angle attitude: theta_b' is the angular velocity.
pub fn state_derivative(p: &TorsoParams, x: [f64; 6], hips: &[HipWrench; 2]) -> [f64; 6] {
    let pitch = x[2];
    let r = DMat3::from_rotation_y(pitch);
    let (f, n) = resultant_wrench(p, r, hips);
    let (lin, ang) = torso_acceleration(p, r, DVec3::new(0.0, x[5], 0.0), f, n);
    [x[3], x[4], x[5], lin.x, lin.z, ang.y]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> TorsoParams {
        TorsoParams {
            mass_kg: 40.0,
            inertia_kgm2: DMat3::from_diagonal(DVec3::new(0.2667, 0.4333, 0.4333)),
            hips_in_torso_m: [DVec3::new(0.0, 0.15, -0.1), DVec3::new(0.0, -0.15, -0.1)],
            g_mps2: 9.81,
        }
    }

    #[test]
    fn skew_is_the_cross_product() {
        let a = DVec3::new(0.3, -1.2, 2.0);
        let b = DVec3::new(-0.7, 0.4, 1.1);
        assert!((skew(a) * b - a.cross(b)).length() < 1e-15);
    }

    #[test]
    fn legs_carrying_the_weight_hold_the_torso_still() {
        let p = params();
        let up = HipWrench {
            force_n: DVec3::new(0.0, 0.0, 20.0 * 9.81),
            torque_nm: DVec3::ZERO,
        };
        let x = state_derivative(&p, [0.0, 1.14, 0.0, 2.0, 0.0, 0.0], &[up, up]);
        assert_eq!(x[0], 2.0);
        for v in &x[3..] {
            assert!(v.abs() < 1e-12);
        }
    }

    /// A forward push at the hips, 0.1 m below the CoM, pitches the torso nose-up (negative
    /// about +y): moment = z_1 f_x about y, with z_1 = -0.1 m.
    #[test]
    fn a_forward_push_below_the_com_pitches_the_nose_up() {
        let p = params();
        let push = HipWrench {
            force_n: DVec3::new(50.0, 0.0, 20.0 * 9.81),
            torque_nm: DVec3::ZERO,
        };
        let (f, n) = resultant_wrench(&p, DMat3::IDENTITY, &[push, push]);
        assert!((f.x - 100.0).abs() < 1e-12 && f.z.abs() < 1e-9);
        assert!((n.y - (-0.1 * 100.0)).abs() < 1e-12, "n {n}");
        let x = state_derivative(&p, [0.0; 6], &[push, push]);
        assert!((x[3] - 2.5).abs() < 1e-12);
        assert!((x[5] - (-10.0 / 0.4333)).abs() < 1e-9);
    }

    /// Eq. 13's feedforward g m_b z_1 sin(beta) cancels the moment of the weight-bearing hip
    /// forces when the torso is pitched.
    #[test]
    fn gravity_moment_of_a_pitched_torso_is_eq13s_term() {
        let p = params();
        let beta: f64 = 0.2;
        let up = HipWrench {
            force_n: DVec3::new(0.0, 0.0, 20.0 * 9.81),
            torque_nm: DVec3::new(0.0, 0.5 * 9.81 * 40.0 * -0.1 * beta.sin(), 0.0),
        };
        let (_, n) = resultant_wrench(&p, DMat3::from_rotation_y(beta), &[up, up]);
        assert!(n.length() < 1e-12, "{n}");
    }
}
