//! Traction control, beyond the paper: the robot's lean mode damped, so that a ground more
//! slippery than the predictor assumes does not pump it into a spin-out.
//!
//! Reads: the legs' joints as the estimator sees them. Emits: a force added to W_d's f_x (N).
//!
//! The paper's predictor acts before the cone is left, on the friction it assumes. When the
//! ground gives less (the predictor's mu set too high, a patch), the reference planned on it
//! makes a wheel slip, and the slip and re-grip kick the robot's lean mode: the hips swinging
//! over the axles at 2-3 Hz, which the speed loop barely sees (f_x stays steady while the
//! demanded F/N swings by +-0.05 on mu = 0.1). Its swing then reaches the friction limit
//! every period; the stick-slip pumps it until a wheel spins out (about 120 m/s) or the
//! robot falls. Here f_x gets -`slip.lean_damping_ns_per_m` (default
//! [`DEFAULT_LEAN_DAMPING_NS_PER_M`]) times the rate of the hips' offset
//! ahead of the axles. By Eq. 22 the wheel torque is x f_y - y f_x (+ n_z) for the hip at
//! (x, y) over the axle, so a lower f_x raises the wheel's push while the hip swings ahead and
//! lowers it while it swings back: the swing is damped and its F/N peaks stay inside the
//! cone. It is zero in a steady lean, so speed tracking is unchanged.
//!
//! Measured and dropped (docs/results.md, "Friction envelope"), on the envelope grid with the
//! predictor's mu 30 % above the ground's (216 cells; 1 falls and 31 fail with the paper's
//! controller):
//! - capping a slipping wheel's torque, as cars' traction control does: the wheel torque is
//!   also what holds the leg about the axle (its reaction on the crus), and capped below
//!   what the posture needs the legs fold: 49 cells fell with a cap decaying from the slip's
//!   torque, 52 with a cap at 0.8 mu N r. A wheel that spins briefly gives that reaction;
//! - a friction belief lowered to the demanded |F|/N at a slip's onset (the predictor's cone
//!   and the acceleration bound following it): alone 1 fall and 29 failures; with this
//!   damping the grid passes with or without it, and on ice patches met while accelerating
//!   it made the slips worse (a mu = 0.2 patch met at 2.25 m/s^2: a fall, against a 0.12 s
//!   slip without it): its sudden lower reference kicks the lean mode again.
//!
//! `slip.traction = false` is the paper's behaviour.

use crate::model::leg::{self, LegJoints, LegParams};

/// The default lean damping, `slip.lean_damping_ns_per_m` (N s/m, on W_d's f_x per m/s of
/// the hips' mean rate ahead of the axles). Measured on both full envelope grids (432 cells;
/// docs/results.md, "Friction envelope"): at 10, 1 cell of the mismatched grid falls; from 15 to 30 every cell passes; at 40, 18 cells slip for over 0.3 s
/// (the damping's own force pushes F/N out of the cone), none falling. 25 is the middle of the
/// passing band.
/// On mu = 0.1 the hips swing at up to about 0.8 m/s: 20 N against the 25-30 N of f_x that
/// accelerates the robot there.
pub const DEFAULT_LEAN_DAMPING_NS_PER_M: f64 = 25.0;

/// The force added to W_d's f_x (N): -`damping_ns_per_m` times the mean over the legs of the
/// rate of the hip's forward offset from its axle.
pub fn lean_damping_n(
    legs: &[LegParams; 2],
    joints: [&LegJoints; 2],
    damping_ns_per_m: f64,
) -> f64 {
    let rate: f64 = (0..2)
        .map(|i| leg::hip_rate_in_wheel_mps(&legs[i], joints[i])[0])
        .sum::<f64>()
        / 2.0;
    -damping_ns_per_m * rate
}

/// The scissor damping `init` writes for the paper robot (N s/m; scaled by the torso's mass
/// for another, `control::scaling`): measured standing for 300 s, the paper robot's torque
/// chatter 21 N m/s against 571 without (`wlr-studio run assets/scenarios/paper_velocity.toml
/// --set duration_s=300.0 --set 'reference.segments=[{to_mps=0.0,over_s=1.0}]' --set
/// gains.scissor_damping_ns_per_m=12.5`); from 5 to 100 the 0.3x-length robot's growing 6 Hz
/// mode is gone.
pub const SCISSOR_DAMPING_NS_PER_M: f64 = 12.5;

/// Beyond the paper: each leg's force added to its f_x (N, left, right): -`damping_ns_per_m`
/// times the rate of its hip's forward offset from its axle less the two legs' mean. They sum
/// to 0: the lean mode (the mean) is left to [`lean_damping_n`].
pub fn scissor_damping_n(
    legs: &[LegParams; 2],
    joints: [&LegJoints; 2],
    damping_ns_per_m: f64,
) -> [f64; 2] {
    let rate: [f64; 2] =
        std::array::from_fn(|i| leg::hip_rate_in_wheel_mps(&legs[i], joints[i])[0]);
    let mean = 0.5 * (rate[0] + rate[1]);
    std::array::from_fn(|i| -damping_ns_per_m * (rate[i] - mean))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Legs swinging opposite ways get opposite forces, each against its own swing; legs
    /// swinging together get none (that is the lean mode's).
    #[test]
    fn scissor_damping_opposes_only_the_difference() {
        let p = crate::model::leg::TEST_LEG;
        let q = |rate: f64| LegJoints {
            th01_rad: 100f64.to_radians(),
            th2_rad: -20f64.to_radians(),
            dth0_radps: rate,
            dth1_radps: -0.98 * rate,
            dth2_radps: 0.0,
        };
        // as in the lean test below: the crus turning towards forward swings the hip ahead
        let (a, b) = (q(-5.0), q(5.0));
        let [fa, fb] = scissor_damping_n(&[p, p], [&a, &b], 10.0);
        let ahead = leg::hip_rate_in_wheel_mps(&p, &a)[0];
        assert!(ahead > 0.0 && fa < 0.0 && fb > 0.0, "{ahead} {fa} {fb}");
        assert!((fa + fb).abs() < 1e-12);
        assert!((fa + 10.0 * ahead).abs() < 1e-9, "{fa} {ahead}");
        assert_eq!(scissor_damping_n(&[p, p], [&a, &a], 10.0), [0.0, 0.0]);
    }

    /// The hip swinging ahead of the axle gets f_x lowered, swinging back raised; a leg at rest
    /// gets nothing.
    #[test]
    fn lean_damping_opposes_the_hips_swing() {
        let p = crate::model::leg::TEST_LEG;
        // crus leaning back (from forward: 100 degrees), thigh forward; crus turning towards
        // forward (negative rate) swings the hip ahead
        let q = LegJoints {
            th01_rad: 100f64.to_radians(),
            th2_rad: -20f64.to_radians(),
            dth0_radps: -5.0,
            dth1_radps: 4.9,
            dth2_radps: 0.0,
        };
        let ahead = leg::hip_rate_in_wheel_mps(&p, &q)[0];
        assert!(ahead > 0.0, "{ahead}");
        let f = lean_damping_n(&[p, p], [&q, &q], DEFAULT_LEAN_DAMPING_NS_PER_M);
        assert!((f + DEFAULT_LEAN_DAMPING_NS_PER_M * ahead).abs() < 1e-12 && f < 0.0);
        let still = LegJoints {
            dth1_radps: 5.0,
            ..q
        };
        assert_eq!(
            lean_damping_n(&[p, p], [&still, &still], DEFAULT_LEAN_DAMPING_NS_PER_M),
            0.0
        );
        // the rate is the derivative of hip_in_wheel_m
        let h = 1e-7;
        let q2 = LegJoints {
            th01_rad: q.th01_rad + h * q.dth01_radps(),
            th2_rad: q.th2_rad + h * q.dth2_radps,
            ..q
        };
        let fd = (leg::hip_in_wheel_m(&p, &q2)[0] - leg::hip_in_wheel_m(&p, &q)[0]) / h;
        assert!((fd - ahead).abs() < 1e-5, "{fd} vs {ahead}");
    }
}
