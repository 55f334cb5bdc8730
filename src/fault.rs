//! Divergence named where it first appears, as MuJoCo's warnings name the bad quantity: the
//! stages of a tick in the order values flow through them, and the check of a stage's output
//! (a NaN, an infinity, or a magnitude past the stage's blow-up bound). `session::Session`
//! checks each stage's output as the tick produces it (the sensors here, the controller's
//! stages by `control::TickTrace::divergence`, the motors' torques here, the physics by
//! `sim`), so the first stage found bad is the one where the bad value was made, not one it
//! flowed into.
//!
//! A scripted `inject` event (`events::Action::Inject`) writes a NaN into one stage, for the
//! tests of these checks and for asking what a corrupted reading does.

use crate::sensors::Sensors;

/// The largest magnitude a controller value may take (MuJoCo's `mjMAXVAL`, 1e10): past it
/// the state has blown up whatever the units.
pub const MAX_VALUE: f64 = 1e10;
/// The physics' blow-up bounds: a body faster than 1 km/s, spinning faster than 10^4 rad/s
/// or farther than 1,000 km from the origin has left any motion a wheel-legged robot makes
/// (an hour at 10 m/s is 36 km; the wheels turn at most ~300 rad/s at their motors' limit).
pub const MAX_SPEED_MPS: f64 = 1e3;
pub const MAX_RATE_RADPS: f64 = 1e4;
pub const MAX_DISTANCE_M: f64 = 1e6;

/// A stage of the tick, in the order values flow through it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// The hardware model's measurement (noise, bias, quantisation, delay) of the sensors.
    Sensors,
    /// The state estimate from the sensors.
    Estimator,
    /// The trajectory generator, Eq. 27-30.
    Reference,
    /// The torso controller, Eq. 12-21.
    Torso,
    /// The heading loop (beyond the paper).
    Heading,
    /// The per-leg torque solver, Eq. 22.
    Legs,
    /// The commands clamped to the motors' limits.
    Limits,
    /// The slippage predictor's filtered contact estimate, Eq. 23-26.
    Predictor,
    /// The motor model between the commands and the joints.
    Motors,
    /// The physics engine's bodies.
    Physics,
}

impl Stage {
    pub const ALL: [Stage; 10] = [
        Stage::Sensors,
        Stage::Estimator,
        Stage::Reference,
        Stage::Torso,
        Stage::Heading,
        Stage::Legs,
        Stage::Limits,
        Stage::Predictor,
        Stage::Motors,
        Stage::Physics,
    ];

    /// Its name in scenario files (`inject = "estimator"`) and messages.
    pub fn name(self) -> &'static str {
        match self {
            Stage::Sensors => "sensors",
            Stage::Estimator => "estimator",
            Stage::Reference => "reference",
            Stage::Torso => "torso",
            Stage::Heading => "heading",
            Stage::Legs => "legs",
            Stage::Limits => "limits",
            Stage::Predictor => "predictor",
            Stage::Motors => "motors",
            Stage::Physics => "physics",
        }
    }

    /// What it is, for a message.
    pub fn describe(self) -> &'static str {
        match self {
            Stage::Sensors => "the sensors' measurement (hardware model)",
            Stage::Estimator => "the state estimator",
            Stage::Reference => "the trajectory generator (Eq. 27-30)",
            Stage::Torso => "the torso controller (Eq. 12-21)",
            Stage::Heading => "the heading loop",
            Stage::Legs => "the leg torque solver (Eq. 22)",
            Stage::Limits => "the torque limits",
            Stage::Predictor => "the slippage predictor (Eq. 23-26)",
            Stage::Motors => "the motor model",
            Stage::Physics => "the physics",
        }
    }

    pub fn from_name(name: &str) -> Option<Stage> {
        Stage::ALL.into_iter().find(|s| s.name() == name)
    }
}

/// Where a run first went wrong: the stage, the quantity and its value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Divergence {
    pub stage: Stage,
    /// The quantity, as the stage names it (`"pitch rate (rad/s)"`).
    pub what: &'static str,
    pub value: f64,
}

impl std::fmt::Display for Divergence {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let kind = if self.value.is_finite() {
            "blew up to"
        } else {
            "is"
        };
        write!(
            f,
            "in {} ({}): {} {kind} {:e}",
            self.stage.describe(),
            self.stage.name(),
            self.what,
            self.value
        )
    }
}

/// The first of `values` that is not finite or whose magnitude passes `bound`.
pub fn first_bad(stage: Stage, bound: f64, values: &[(&'static str, f64)]) -> Option<Divergence> {
    values
        .iter()
        .find(|(_, v)| v.is_nan() || v.abs() > bound)
        .map(|&(what, value)| Divergence { stage, what, value })
}

/// The measured sensors: every encoder, the IMU's attitude, gyro and accelerometer, the
/// calves' accelerometers. A vector is checked as the sum of its components (a NaN or an
/// infinity in any one makes the sum so; the value shown is then the sum).
pub fn check_sensors(s: &Sensors) -> Option<Divergence> {
    const ENC: [[&str; 2]; 6] = [
        [
            "left hip encoder angle (rad)",
            "left hip encoder rate (rad/s)",
        ],
        [
            "left knee encoder angle (rad)",
            "left knee encoder rate (rad/s)",
        ],
        [
            "left wheel encoder angle (rad)",
            "left wheel encoder rate (rad/s)",
        ],
        [
            "right hip encoder angle (rad)",
            "right hip encoder rate (rad/s)",
        ],
        [
            "right knee encoder angle (rad)",
            "right knee encoder rate (rad/s)",
        ],
        [
            "right wheel encoder angle (rad)",
            "right wheel encoder rate (rad/s)",
        ],
    ];
    let enc = s.encoders.iter().zip(ENC).find_map(|(e, [a, r])| {
        first_bad(
            Stage::Sensors,
            MAX_VALUE,
            &[(a, e.angle_rad), (r, e.rate_radps)],
        )
    });
    let q = s.imu.world_from_torso;
    let (g, a) = (s.imu.gyro_radps, s.imu.accel_mps2);
    let (l, r) = (s.calf_accel_mps2[0], s.calf_accel_mps2[1]);
    enc.or_else(|| {
        first_bad(
            Stage::Sensors,
            MAX_VALUE,
            &[
                ("IMU attitude quaternion", q.x + q.y + q.z + q.w),
                ("IMU gyro (rad/s)", g.x + g.y + g.z),
                ("IMU accelerometer (m/s^2)", a.x + a.y + a.z),
                ("left calf accelerometer (m/s^2)", l.x + l.y + l.z),
                ("right calf accelerometer (m/s^2)", r.x + r.y + r.z),
            ],
        )
    })
}

/// Six joint torques (N m), in the joints' order: the commanded (`Limits`) or the applied
/// (`Motors`).
pub fn check_torques(stage: Stage, torques_nm: &[f64; 6]) -> Option<Divergence> {
    const NAMES: [&str; 6] = [
        "left hip torque (N m)",
        "left knee torque (N m)",
        "left wheel torque (N m)",
        "right hip torque (N m)",
        "right knee torque (N m)",
        "right wheel torque (N m)",
    ];
    let values: [(&'static str, f64); 6] = std::array::from_fn(|k| (NAMES[k], torques_nm[k]));
    first_bad(stage, MAX_VALUE, &values)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_bad_value_is_named_and_nan_and_blow_ups_both_count() {
        let ok = [("a", 1.0), ("b", -1e9)];
        assert_eq!(first_bad(Stage::Torso, MAX_VALUE, &ok), None);
        let nan = [("a", 1.0), ("b", f64::NAN), ("c", f64::INFINITY)];
        let d = first_bad(Stage::Torso, MAX_VALUE, &nan).unwrap();
        assert_eq!((d.stage, d.what), (Stage::Torso, "b"));
        assert!(d.to_string().contains("torso controller") && d.to_string().contains("b is NaN"));
        let big = [("speed", 2e3)];
        let d = first_bad(Stage::Physics, MAX_SPEED_MPS, &big).unwrap();
        assert_eq!(
            d.to_string(),
            "in the physics (physics): speed blew up to 2e3"
        );
        assert_eq!(
            first_bad(Stage::Physics, MAX_SPEED_MPS, &[("v", -1e3)]),
            None
        );
    }

    #[test]
    fn names_round_trip() {
        for s in Stage::ALL {
            assert_eq!(Stage::from_name(s.name()), Some(s));
        }
        assert_eq!(Stage::from_name("Physics"), None);
    }
}
