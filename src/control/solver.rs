//! Torque solver, Eq. 22: tau = J^T W + C + K_g G-hat, one call per leg.
//!
//! Reads: the leg's joints (paper coordinates), its share of W_d, K_g, and the filtered wheel
//! axle acceleration for G-hat's base-acceleration part. Emits: (tau_1 wheel, tau_2 knee,
//! tau_3 hip) in N m, the paper's signs (which equal the URDF joints' signs: see `control`).
//!
//! Departure from the paper: K_g multiplies G-hat's gravity part only. The G_theta0'' part
//! (Eq. 10) assumes the legs turn with the wheel, while a rolling leg does the opposite, so
//! it feeds the wheel's own acceleration back into the wheel and diverges
//! (docs/paper-notes.md, Eq. 22); it is left out. The base-acceleration part G_a is computed
//! only when an axle acceleration is given; the controller gives none, since G_a with the
//! measured axle acceleration destabilised the ice run here, even low-passed.

use super::torso::Wrench;
use crate::model::leg::{self, LegJoints, LegParams};

/// The leg's share of W_d in the leg's plane: W = (f_x, f_y, n_z) with f_y up and n_z about
/// the leg plane's z, which points to the robot's right: n_z = -n_y. The one place the
/// torso's (x, z, about +y) axes become the leg's (x, y, about z).
pub fn leg_wrench(w_d: &Wrench, share: f64) -> [f64; 3] {
    [share * w_d.fx_n, share * w_d.fz_n, -share * w_d.ny_nm]
}

/// Eq. 22 for one leg. `axle_accel_mps2`, when given, feeds G_a (the controller passes
/// `None`: see the module's doc).
pub fn leg_torques(
    p: &LegParams,
    q: &LegJoints,
    w_leg: [f64; 3],
    k_g: f64,
    axle_accel_mps2: Option<f64>,
) -> [f64; 3] {
    let j = leg::jacobian(p, q);
    let jtw = leg::jacobian_transpose_times(&j, w_leg);
    let c = leg::coriolis(p, q);
    let g = leg::g_hat(p, q, axle_accel_mps2.unwrap_or(0.0), 0.0);
    std::array::from_fn(|i| jtw[i] + c[i] + k_g * (g.gravity[i] + g.base_accel[i]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn leg_wrench_maps_the_axes_once() {
        let w = Wrench {
            fx_n: 10.0,
            fz_n: 400.0,
            ny_nm: 3.0,
        };
        assert_eq!(leg_wrench(&w, 0.5), [5.0, 200.0, -1.5]);
    }

    #[test]
    fn torques_are_jtw_plus_c_plus_kg_gravity() {
        let p = crate::model::leg::TEST_LEG;
        let q = LegJoints {
            th01_rad: 1.0,
            th2_rad: 1.0,
            dth0_radps: -5.0,
            dth1_radps: 0.3,
            dth2_radps: -0.2,
        };
        let w = [12.0, 200.0, 1.0];
        let expect = leg::inverse_dynamics(&p, &q, [0.0; 3], 0.0, 0.0, w);
        let got = leg_torques(&p, &q, w, 1.0, None);
        for i in 0..3 {
            assert!((got[i] - expect[i]).abs() < 1e-12);
        }
        // K_g = 0 removes exactly the gravity part
        let g = leg::g_hat(&p, &q, 0.0, 0.0).gravity;
        let got0 = leg_torques(&p, &q, w, 0.0, None);
        for i in 0..3 {
            assert!((got[i] - got0[i] - g[i]).abs() < 1e-12);
        }
    }
}
