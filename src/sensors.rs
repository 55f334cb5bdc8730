//! What the robot measures (the paper's Section IV): an encoder at every joint, an IMU at the
//! torso's CoM and a 3-axis accelerometer at the bottom of each calf. Plain data: the
//! simulation fills it, the controller reads it; the controller never sees the engine's state.

use glam::{DQuat, DVec3};

/// Joint order everywhere (sensors, torques, trace): left leg then right, hip, knee, wheel.
pub const JOINT_NAMES: [&str; 6] = ["hip_l", "knee_l", "wheel_l", "hip_r", "knee_r", "wheel_r"];

/// Index of a leg's hip, knee and wheel joint in [`JOINT_NAMES`].
pub const fn joint_index(leg: usize, joint: usize) -> usize {
    3 * leg + joint
}
/// Legs, in [`JOINT_NAMES`] order.
pub const LEFT: usize = 0;
pub const RIGHT: usize = 1;
/// A leg's joints.
pub const HIP: usize = 0;
pub const KNEE: usize = 1;
pub const WHEEL: usize = 2;

/// One joint encoder: angle of the child relative to the parent about +y (rad, the wheel's
/// unwrapped) and its rate (rad/s).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Encoder {
    pub angle_rad: f64,
    pub rate_radps: f64,
}

/// The IMU at the torso's CoM.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Imu {
    /// Attitude: world_from_torso.
    pub world_from_torso: DQuat,
    /// Angular rate in the torso frame (rad/s).
    pub gyro_radps: DVec3,
    /// Specific force (acceleration minus gravity) in the torso frame (m/s^2): 9.81 up at rest.
    pub accel_mps2: DVec3,
}

impl Default for Imu {
    fn default() -> Self {
        Imu {
            world_from_torso: DQuat::IDENTITY,
            gyro_radps: DVec3::ZERO,
            accel_mps2: DVec3::ZERO,
        }
    }
}

/// One tick's readings.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Sensors {
    pub encoders: [Encoder; 6],
    pub imu: Imu,
    /// Each calf's accelerometer at the wheel axle: specific force in the crus frame (m/s^2).
    pub calf_accel_mps2: [DVec3; 2],
}
