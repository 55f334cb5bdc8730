//! State estimator: the torso's forward speed, height and pitch from the robot's own sensors.
//!
//! Reads: [`Sensors`] (encoders, IMU, calf accelerometers). Emits: [`Estimate`], the torso's
//! state and each leg's joints in the paper's coordinates.
//!
//! - Pitch and its rate: the IMU's attitude (twist about +y) and gyro.
//! - Leg angles: crus absolute angle theta0 + theta1 = pi/2 - beta - q_hip - q_knee,
//!   theta2 = q_knee, theta1 = q_wheel (the URDF's joint angles about +y equal the paper's
//!   theta1..3 because the paper's chain runs the other way, wheel to torso, and its angles
//!   count about the leg plane's z = -y: the two sign flips cancel).
//! - Forward speed: a complementary filter of the IMU's integrated acceleration (short term;
//!   the horizontal velocity is integrated in the world and split along the heading, so a
//!   turn or a spin does not lose it) and wheel odometry with leg kinematics (long term, time constant
//!   [`ODOMETRY_BLEND_S`]). Odometry per leg: axle speed omega_wheel r (rolling without slip),
//!   plus the hip's velocity relative to the axle (Eq. 9's J), plus the CoM's relative to the
//!   hip (-z_1 cos(beta) beta' and, beyond the planar paper, the yaw rate times the hip's
//!   lateral offset). A leg whose odometry disagrees with the prediction by more
//!   than [`SLIP_GATE_MPS`] (the disagreement low-passed at [`SLIP_GATE_FILTER_HZ`], or by
//!   more than [`SLIP_GATE_FAST_MPS`] on one tick) is slipping and left out until it agrees
//!   again. Without that gate
//!   a slipping wheel reads as speed, the speed controller brakes, which (through Eq. 22's
//!   wheel row) spins the wheel faster: on ice that loop spun the wheels out in 20 ms.
//! - Height: wheel radius plus the hip's height over the axle minus z_1 cos(beta) (flat ground).
//! - Forward acceleration of the torso: the IMU's specific force rotated into the world, plus
//!   gravity. Of the axle: the calf accelerometer likewise.
//! - Joint accelerations: differences of encoder rates, one tick old, low-passed at
//!   [`JOINT_ACCEL_CUTOFF_HZ`].

use super::torso::TorsoState;
use crate::model::leg::{self, LegJoints};
use crate::model::RobotModel;
use crate::sensors::{joint_index, Sensors, HIP, KNEE, WHEEL};
use glam::{DQuat, DVec3};
use std::f64::consts::FRAC_PI_2;

/// One leg as the estimator sees it.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LegEstimate {
    pub joints: LegJoints,
    /// theta0'' + theta1'' (rad/s^2), one tick old.
    pub ddth01_radps2: f64,
    /// theta2'' (rad/s^2), one tick old.
    pub ddth2_radps2: f64,
    /// The wheel axle's forward acceleration a (m/s^2), from the calf accelerometer.
    pub axle_accel_mps2: f64,
    /// The axle's forward speed by odometry (m/s).
    pub axle_speed_mps: f64,
    /// The torso's forward speed by this leg's odometry (m/s).
    pub odometry_speed_mps: f64,
    /// This leg's odometry was rejected as slipping this tick.
    pub odometry_slipping: bool,
}

/// The estimator's output for one tick.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Estimate {
    pub torso: TorsoState,
    pub legs: [LegEstimate; 2],
    /// The IMU's attitude, decomposed once for the tick (the heading loop reads it too).
    pub attitude: super::heading::Attitude,
}

/// Time constant of the odometry correction in the speed filter (s).
pub const ODOMETRY_BLEND_S: f64 = 0.1;
/// Odometry further than this from the IMU's prediction, low-passed at
/// [`SLIP_GATE_FILTER_HZ`], is a slipping wheel (m/s).
pub const SLIP_GATE_MPS: f64 = 0.05;
/// The gate compares the innovation (odometry less prediction) low-passed at this cut-off
/// (Hz). With real encoders it is what makes the gate usable: one count of a 14-bit hip
/// encoder per 2 ms sample is a 0.19 rad/s rate step, about 0.19 m/s at the hip over the
/// axle, and a good wheel's raw odometry was 0.06 m/s rms (0.23 m/s at worst) from the truth:
/// the 0.05 m/s gate rejected it on two ticks in three and the speed estimate ran on the IMU
/// alone. With exact sensors it only delays the gate: a spin-out's first 7 ticks get in
/// ([`SLIP_GATE_FAST_MPS`] catches a gross one at once). The cut-off is a trade between the
/// two, measured: at 10 Hz the realistic profiles' good wheels' innovation peaks under
/// 0.028 m/s on the paper scenarios (20 Hz: 0.035-0.05, too near the gate); at 5 Hz a
/// stick-slip's first 10-odd ticks got into the estimate and 3 cells of the friction
/// envelope's mismatched grid fell (docs/results.md, "Friction envelope").
pub const SLIP_GATE_FILTER_HZ: f64 = 10.0;
/// Odometry further than this from the prediction on any one tick is slipping at once (m/s):
/// above the raw noise of real encoders' odometry (0.23 m/s at worst), well below a wheel
/// spinning out (metres per second within tens of ms).
pub const SLIP_GATE_FAST_MPS: f64 = 0.4;

/// The joint accelerations (differences of encoder rates) are low-passed at this cut-off (Hz)
/// before Eq. 11 uses them. With exact rates it changes little (a 8 ms lag on signals of a
/// few Hz); with real encoders it is what keeps Eq. 11 usable: one count of a 14-bit encoder
/// differenced twice over 2 ms is a 190 rad/s^2 spike, which put the demanded F/N at 1.4 and
/// fired the slippage predictor at once (docs/results.md, "Sensors and motors").
pub const JOINT_ACCEL_CUTOFF_HZ: f64 = 20.0;

/// The estimator's memory: last tick's rates (for the joint accelerations), the filtered
/// accelerations, and velocity.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Estimator {
    prev: Option<[[f64; 2]; 2]>,
    accel_lp: [[f64; 2]; 2],
    /// The torso's horizontal velocity, world (m/s).
    velocity_mps: Option<DVec3>,
    /// Each leg's innovation (odometry less the prediction, m/s), low-passed at
    /// [`SLIP_GATE_FILTER_HZ`].
    innovation_lp_mps: [f64; 2],
}

/// Pitch about +y of an attitude (the twist about +y), in (-pi, pi].
pub fn pitch_of(world_from_torso: DQuat) -> f64 {
    let q = world_from_torso;
    crate::model::wrap_angle(2.0 * q.y.atan2(q.w))
}

impl Estimator {
    pub fn reset(&mut self) {
        self.prev = None;
        self.accel_lp = [[0.0; 2]; 2];
        self.velocity_mps = None;
        self.innovation_lp_mps = [0.0; 2];
    }

    /// A NaN in the velocity estimate (`Controller::inject_nan`).
    pub fn inject_nan(&mut self) {
        self.velocity_mps = Some(DVec3::NAN);
    }

    pub fn update(&mut self, model: &RobotModel, s: &Sensors, dt_s: f64) -> Estimate {
        let g = model.torso.g_mps2;
        let gravity = DVec3::new(0.0, 0.0, -g);
        let beta = pitch_of(s.imu.world_from_torso);
        let beta_rate = s.imu.gyro_radps.y;
        let torso_accel_world = s.imu.world_from_torso * s.imu.accel_mps2 + gravity;
        // forward is along the heading (beyond the planar paper: the robot may turn)
        let attitude = super::heading::Attitude::of(&s.imu);
        let yaw = attitude.yaw_rad;
        let forward = DVec3::new(yaw.cos(), yaw.sin(), 0.0);
        let torso_accel_fwd = torso_accel_world.dot(forward);

        let torso = TorsoReading {
            beta,
            beta_rate,
            sin_cos_beta: beta.sin_cos(),
            yaw_rate: attitude.yaw_rate_radps,
            forward,
            gravity,
            z1: model.hip_z_in_torso_m(),
        };
        let mut legs = [LegEstimate::default(); 2];
        let mut height = 0.0;
        let mut height_rate = 0.0;
        let mut rates = [[0.0; 2]; 2];
        for (i, leg_est) in legs.iter_mut().enumerate() {
            let leg = self.leg(model, s, i, &torso, dt_s);
            (*leg_est, rates[i]) = (leg.estimate, leg.rates);
            height += leg.height_m;
            height_rate += leg.height_rate_mps;
        }
        self.prev = Some(rates);
        let speed = self.fuse_speed(&mut legs, torso_accel_world, forward, dt_s);
        Estimate {
            torso: TorsoState {
                speed_mps: speed,
                accel_mps2: torso_accel_fwd,
                height_m: height / 2.0,
                height_rate_mps: height_rate / 2.0,
                pitch_rad: beta,
                pitch_rate_radps: beta_rate,
                roll_rad: attitude.roll_rad,
                roll_rate_radps: s.imu.gyro_radps.x,
            },
            legs,
            attitude,
        }
    }

    /// Leg `i` from its encoders and the torso's pitch `beta` (rad) and its rate: the joints in
    /// the paper's angles (Fig. 2), their accelerations low-passed at
    /// [`JOINT_ACCEL_CUTOFF_HZ`], the axle's acceleration from the calf's accelerometer, the
    /// odometry, and the torso's height over this wheel.
    fn leg(
        &mut self,
        model: &RobotModel,
        s: &Sensors,
        i: usize,
        torso: &TorsoReading,
        dt_s: f64,
    ) -> LegReading {
        let p = &model.legs[i];
        let TorsoReading {
            beta,
            beta_rate,
            sin_cos_beta: (sb, cb),
            yaw_rate,
            forward,
            gravity,
            z1,
        } = *torso;
        let hip = s.encoders[joint_index(i, HIP)];
        let knee = s.encoders[joint_index(i, KNEE)];
        let wheel = s.encoders[joint_index(i, WHEEL)];
        let dth01 = -beta_rate - hip.rate_radps - knee.rate_radps;
        let joints = LegJoints {
            th01_rad: FRAC_PI_2 - beta - hip.angle_rad - knee.angle_rad,
            th2_rad: knee.angle_rad,
            dth0_radps: dth01 - wheel.rate_radps,
            dth1_radps: wheel.rate_radps,
            dth2_radps: knee.rate_radps,
        };
        let (dd01, dd2) = match self.prev {
            Some(prev) => {
                let a = 1.0 - (-std::f64::consts::TAU * JOINT_ACCEL_CUTOFF_HZ * dt_s).exp();
                let raw = [
                    (dth01 - prev[i][0]) / dt_s,
                    (knee.rate_radps - prev[i][1]) / dt_s,
                ];
                for (f, r) in self.accel_lp[i].iter_mut().zip(raw) {
                    *f += a * (r - *f);
                }
                (self.accel_lp[i][0], self.accel_lp[i][1])
            }
            None => (0.0, 0.0),
        };
        let hip_rel = leg::hip_in_wheel_m(p, &joints);
        let hip_rel_rate = leg::hip_rate_in_wheel_mps(p, &joints);
        let axle_speed = -joints.dth0_radps * p.wheel_radius_m;
        let world_from_crus =
            s.imu.world_from_torso * DQuat::from_rotation_y(hip.angle_rad + knee.angle_rad);
        let axle_accel = (world_from_crus * s.calf_accel_mps2[i] + gravity).dot(forward);
        // turning, the hips move at the CoM's speed -+ yaw rate x their lateral offset
        let odometry = axle_speed + hip_rel_rate[0] - z1 * cb * beta_rate
            + yaw_rate * model.torso.hips_in_torso_m[i].y;
        LegReading {
            estimate: LegEstimate {
                joints,
                ddth01_radps2: dd01,
                ddth2_radps2: dd2,
                axle_accel_mps2: axle_accel,
                axle_speed_mps: axle_speed,
                odometry_speed_mps: odometry,
                odometry_slipping: false,
            },
            rates: [dth01, knee.rate_radps],
            height_m: p.wheel_radius_m + hip_rel[1] - z1 * cb,
            height_rate_mps: hip_rel_rate[1] + z1 * sb * beta_rate,
        }
    }

    /// The torso's forward speed (m/s): the horizontal velocity integrated from the IMU in the
    /// world, pulled toward the mean odometry of the wheels not flagged as slipping (each
    /// leg's `odometry_slipping` set here), over [`ODOMETRY_BLEND_S`]. The first tick takes
    /// the odometry's mean.
    fn fuse_speed(
        &mut self,
        legs: &mut [LegEstimate; 2],
        torso_accel_world: DVec3,
        forward: DVec3,
        dt_s: f64,
    ) -> f64 {
        let left = DVec3::new(-forward.y, forward.x, 0.0);
        let (speed, lateral) = match self.velocity_mps {
            None => (
                0.5 * (legs[0].odometry_speed_mps + legs[1].odometry_speed_mps),
                0.0,
            ),
            Some(prev) => {
                // the horizontal velocity integrates in the world, then splits along the heading
                let v = prev + torso_accel_world * dt_s;
                let (predicted, lateral) = (v.dot(forward), v.dot(left));
                let mut sum = 0.0;
                let mut n = 0;
                let a = 1.0 - (-std::f64::consts::TAU * SLIP_GATE_FILTER_HZ * dt_s).exp();
                for (l, lp) in legs.iter_mut().zip(&mut self.innovation_lp_mps) {
                    let innovation = l.odometry_speed_mps - predicted;
                    *lp += a * (innovation - *lp);
                    l.odometry_slipping =
                        lp.abs() > SLIP_GATE_MPS || innovation.abs() > SLIP_GATE_FAST_MPS;
                    if !l.odometry_slipping {
                        sum += l.odometry_speed_mps;
                        n += 1;
                    }
                }
                if n > 0 {
                    // a rolling wheel does not slide sideways: the lateral speed decays too
                    let k = (dt_s / ODOMETRY_BLEND_S).min(1.0);
                    (
                        predicted + k * (sum / n as f64 - predicted),
                        lateral * (1.0 - k),
                    )
                } else {
                    (predicted, lateral)
                }
            }
        };
        let v = forward * speed + left * lateral;
        self.velocity_mps = Some(DVec3::new(v.x, v.y, 0.0));
        speed
    }
}

/// What every leg's estimate reads of the torso, computed once a tick: the pitch `beta` (rad),
/// its rate and its sine and cosine, the yaw rate, the heading's forward axis, gravity in the
/// world and the hips' height in the torso's frame, z1 (m).
#[derive(Clone, Copy)]
struct TorsoReading {
    beta: f64,
    beta_rate: f64,
    sin_cos_beta: (f64, f64),
    yaw_rate: f64,
    forward: DVec3,
    gravity: DVec3,
    z1: f64,
}

/// One leg's share of an estimate: its [`LegEstimate`], the rates the next tick
/// differentiates, and the torso's height over this wheel and its rate.
struct LegReading {
    estimate: LegEstimate,
    rates: [f64; 2],
    height_m: f64,
    height_rate_mps: f64,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::RobotDescription;
    use crate::sensors::Encoder;

    /// A standing robot at the 27-degree stance: height r + 2 L cos(27 deg) - z_1, no speed.
    #[test]
    fn standing_posture_gives_the_kinematic_height() {
        let model = RobotModel::from_description(&RobotDescription::paper());
        let a = 27f64.to_radians();
        let mut s = Sensors::default();
        s.imu.accel_mps2 = DVec3::new(0.0, 0.0, 9.81);
        for leg in 0..2 {
            s.encoders[joint_index(leg, HIP)] = Encoder {
                angle_rad: -a,
                rate_radps: 0.0,
            };
            s.encoders[joint_index(leg, KNEE)] = Encoder {
                angle_rad: 2.0 * a,
                rate_radps: 0.0,
            };
            s.calf_accel_mps2[leg] =
                DQuat::from_rotation_y(a).inverse() * DVec3::new(0.0, 0.0, 9.81);
        }
        let e = Estimator::default().update(&model, &s, 0.001);
        let expect = 0.15 + 2.0 * 0.5 * a.cos() + 0.1;
        assert!(
            (e.torso.height_m - expect).abs() < 1e-12,
            "{}",
            e.torso.height_m
        );
        assert_eq!(e.torso.speed_mps, 0.0);
        assert!(e.torso.accel_mps2.abs() < 1e-12);
        assert!(e.legs[0].axle_accel_mps2.abs() < 1e-12);
        assert!((e.legs[1].joints.th01_rad - (FRAC_PI_2 - a)).abs() < 1e-12);
    }

    /// Rolling forward with a rigid posture: the wheel turns +v/r about +y; the estimate is v.
    #[test]
    fn rolling_wheel_gives_forward_speed() {
        let model = RobotModel::from_description(&RobotDescription::paper());
        let mut s = Sensors::default();
        for leg in 0..2 {
            s.encoders[joint_index(leg, WHEEL)].rate_radps = 2.0 / 0.15;
        }
        let e = Estimator::default().update(&model, &s, 0.001);
        assert!((e.torso.speed_mps - 2.0).abs() < 1e-12);
        assert!(
            e.legs[0].joints.dth0_radps < 0.0,
            "rolling forward: theta0' < 0"
        );
    }

    #[test]
    fn pitch_is_the_twist_about_y() {
        assert!((pitch_of(DQuat::from_rotation_y(0.3)) - 0.3).abs() < 1e-12);
        assert!((pitch_of(DQuat::from_rotation_y(-2.0)) + 2.0).abs() < 1e-12);
    }
}
