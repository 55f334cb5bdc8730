//! Heading control, beyond the planar paper (like the roll term): a yaw loop by differential
//! wheel torque. The paper's controller is planar and nothing in it holds the yaw, so without
//! this loop the robot wanders off its line.
//!
//! Reads: the IMU only (`Sensors.imu`: the attitude world_from_torso and the gyro in the torso
//! frame) for the yaw and its rate; the yaw-rate reference (rad/s, +z: to the left; zero by
//! default), integrated into the heading reference; whether the estimator rejects a wheel's
//! odometry as slipping; the gains `kp_yaw`, `kd_yaw`, `ki_yaw`, `turn_feedforward`; the
//! legs' joints (the estimator's); the loop's memory (the unwrapped yaw, the heading
//! reference, the integral term).
//! Emits: the yaw moment M (N m about +z; PD on the heading and yaw-rate errors plus the
//! integral), as torques added to the six joints ([`joint_torques`]); while turning, the legs'
//! vertical forces that keep the robot from tipping outward ([`turn_lift_n`]); and the
//! heading signals for the trace.
//!
//! Sign: a wheel torque +tau about +y rolls the wheel forward (`estimator`: a wheel turning
//! +v/r about +y moves its axle at +v), so the ground pushes it forward by tau / r. The right
//! wheel sits at -y, the left at +y: + on the right wheel and - on the left is a moment
//! about +z (turns left).
//!
//! With `kp_yaw`, `kd_yaw`, `ki_yaw` 0 and `turn_feedforward` off the loop emits nothing: the
//! paper's planar controller.

use super::estimator::LegEstimate;
use super::params::Gains;
use crate::model::leg;
use crate::model::{wrap_angle, RobotModel};
use crate::sensors::{joint_index, Imu, HIP, KNEE, LEFT, RIGHT, WHEEL};
use glam::{DQuat, EulerRot};

/// Yaw of an attitude (rad, about +z, in (-pi, pi]): the first angle of its z-y-x Euler
/// decomposition (the estimator's roll is the last).
pub fn yaw_of(world_from_torso: DQuat) -> f64 {
    world_from_torso.to_euler(EulerRot::ZYX).0
}

/// The IMU's attitude as z-y-x Euler angles and the yaw rate, decomposed once a tick (the
/// estimator's yaw, forward direction and roll, and the heading loop, read the same one).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Attitude {
    /// [`yaw_of`] (rad).
    pub yaw_rad: f64,
    /// The z-y-x roll (rad).
    pub roll_rad: f64,
    /// The rate of [`yaw_of`] (rad/s) from the gyro in the torso frame: the z-y-x Euler rate
    /// (q sin(roll) + r cos(roll)) / cos(pitch).
    pub yaw_rate_radps: f64,
}

impl Attitude {
    pub fn of(imu: &Imu) -> Attitude {
        let (yaw, pitch, roll) = imu.world_from_torso.to_euler(EulerRot::ZYX);
        let w = imu.gyro_radps;
        Attitude {
            yaw_rad: yaw,
            roll_rad: roll,
            yaw_rate_radps: (w.y * roll.sin() + w.z * roll.cos()) / pitch.cos().max(1e-3),
        }
    }
}

/// The loop's memory: the yaw unwrapped across +-pi (so a turn of several revolutions is
/// tracked; `None` until the first tick), the heading reference, and the integral term's
/// moment (N m).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct HeadingMemory {
    yaw_rad: Option<f64>,
    yaw_ref_rad: f64,
    integral_nm: f64,
}

/// The integral term's bound (N m): 30 times the yaw disturbance it is there for (0.3 N m
/// on `paper_ice` at 3 m/s), far below what turns the robot.
pub const MAX_INTEGRAL_NM: f64 = 10.0;

/// What the loop computed in one tick.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct HeadingOutput {
    /// The heading reference (rad, unwrapped; the yaw at the first tick plus the integral of
    /// the yaw-rate reference).
    pub yaw_ref_rad: f64,
    pub yaw_rate_ref_radps: f64,
    /// The measured yaw (rad, unwrapped) and its rate (rad/s).
    pub yaw_rad: f64,
    pub yaw_rate_radps: f64,
    /// The yaw moment the legs apply to the torso (N m about +z).
    pub yaw_moment_nm: f64,
}

impl HeadingOutput {
    /// The heading error, measured minus reference (rad).
    pub fn error_rad(&self) -> f64 {
        self.yaw_rad - self.yaw_ref_rad
    }
}

/// The torques the loop adds, in [`crate::sensors::JOINT_NAMES`] order (N m about +y), for the
/// legs as the estimator sees them (`legs`):
/// - the yaw moment M as ground forces +-F = +-M / track on the wheels (right +), each made
///   by the leg as a rigid lever: by virtual work, a joint's torque is F times the joint's height above the contact point
///   (wheel r, knee r + L_crus sin(theta01), hip r + the hip's height over the axle), so the
///   wheel pushes the ground and the knee and hip carry the moment up to the torso, where the
///   two legs' cancel. A wheel torque alone tilted the legs (one forward, one back) instead
///   of turning the robot.
pub fn joint_torques(model: &RobotModel, out: &HeadingOutput, legs: &[LegEstimate; 2]) -> [f64; 6] {
    let track = model.hip_track_m().max(1e-3);
    let yaw_moment_nm = out.yaw_moment_nm;
    let mut tau = [0.0; 6];
    for (i, sign) in [(LEFT, -1.0), (RIGHT, 1.0)] {
        let p = &model.legs[i];
        let q = &legs[i].joints;
        let force_n = sign * yaw_moment_nm / track;
        let knee_height_m = p.wheel_radius_m + p.l1_m * q.th01_rad.sin();
        let hip_height_m = p.wheel_radius_m + leg::hip_in_wheel_m(p, q)[1];
        tau[joint_index(i, WHEEL)] = force_n * p.wheel_radius_m;
        tau[joint_index(i, KNEE)] = force_n * knee_height_m;
        tau[joint_index(i, HIP)] = force_n * hip_height_m;
    }
    tau
}

/// Turning at the yaw-rate reference `yaw_rate_radps` and forward speed `speed_mps`, the
/// wheels' lateral friction accelerates the robot towards the turn's centre below its CoM and
/// tips it outward. The feedforward that cancels the moment, m a h with a = v psi'_ref summed
/// over the torso (at `height_m`) and the legs (at half of it), as the legs' vertical forces
/// (left, right) in N (the outer leg pushes more: the roll term's convention); 0 when
/// `gains.turn_feedforward` is off.
pub fn turn_lift_n(
    model: &RobotModel,
    gains: &Gains,
    speed_mps: f64,
    yaw_rate_radps: f64,
    height_m: f64,
) -> [f64; 2] {
    if !gains.turn_feedforward {
        return [0.0; 2];
    }
    let legs_kg = model.total_mass_kg() - model.torso.mass_kg;
    let moment = speed_mps * yaw_rate_radps * height_m * (model.torso.mass_kg + 0.5 * legs_kg);
    let df = moment / model.hip_track_m().max(1e-3);
    let mut out = [0.0; 2];
    out[LEFT] = -df;
    out[RIGHT] = df;
    out
}

/// PD on the heading error plus the rate error, and the integral term `integral_nm`: the yaw
/// moment (N m) that turns the robot back towards its reference.
pub fn yaw_moment(gains: &Gains, error_rad: f64, rate_error_radps: f64, integral_nm: f64) -> f64 {
    -(gains.kp_yaw * error_rad + gains.kd_yaw * rate_error_radps) + integral_nm
}

/// One step of the integral term: -ki e dt added, kept within +-[`MAX_INTEGRAL_NM`]. A PD
/// alone leaves the error d / k_p of a steady yaw disturbance d, and at speed v an error e is
/// a drift of v e: 0.6 mrad at 3 m/s is 11 cm a minute.
pub fn integrate(integral_nm: f64, gains: &Gains, error_rad: f64, dt_s: f64) -> f64 {
    (integral_nm - gains.ki_yaw * error_rad * dt_s).clamp(-MAX_INTEGRAL_NM, MAX_INTEGRAL_NM)
}

/// The largest heading error the loop acts on (rad); the reference is dragged along beyond it.
/// After a spin (a wheel slipping on ice turns the robot by tens of degrees, which the loop
/// cannot stop: see below) the robot comes back by at most this, not by the whole spin,
/// whose correction on ice made it fall.
pub const MAX_ERROR_RAD: f64 = 0.1;

/// One tick of `dt_s`: integrates the heading reference by `yaw_rate_ref_radps` (from the
/// first tick's yaw, within [`MAX_ERROR_RAD`] of the yaw), unwraps the IMU's yaw, and returns
/// the yaw moment. While `slipping` (a wheel's odometry rejected by the estimator) there is
/// none: a slipping wheel cannot steer, more torque only spins it faster.
pub fn heading(
    gains: &Gains,
    attitude: &Attitude,
    yaw_rate_ref_radps: f64,
    slipping: bool,
    memory: &mut HeadingMemory,
    dt_s: f64,
) -> HeadingOutput {
    let measured = attitude.yaw_rad;
    let yaw = match memory.yaw_rad {
        None => {
            memory.yaw_ref_rad = measured;
            measured
        }
        Some(prev) => {
            memory.yaw_ref_rad += yaw_rate_ref_radps * dt_s;
            prev + wrap_angle(measured - prev)
        }
    };
    memory.yaw_rad = Some(yaw);
    // the reference stays within MAX_ERROR_RAD of the yaw (dragged along beyond it)
    memory.yaw_ref_rad = yaw - (yaw - memory.yaw_ref_rad).clamp(-MAX_ERROR_RAD, MAX_ERROR_RAD);
    let rate = attitude.yaw_rate_radps;
    let error = yaw - memory.yaw_ref_rad;
    let integral = memory.integral_nm;
    if yaw_rate_ref_radps == 0.0 && !slipping {
        // held while turning: the lag behind a turning reference is no disturbance, and
        // integrated it overshoots the turn's end
        memory.integral_nm = integrate(integral, gains, error, dt_s);
    }
    HeadingOutput {
        yaw_ref_rad: memory.yaw_ref_rad,
        yaw_rate_ref_radps,
        yaw_rad: yaw,
        yaw_rate_radps: rate,
        yaw_moment_nm: if slipping {
            0.0
        } else {
            yaw_moment(gains, error, rate - yaw_rate_ref_radps, integral)
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{RobotDescription, RobotModel};
    use glam::DVec3;
    use std::f64::consts::TAU;

    fn imu(yaw: f64, pitch: f64, gyro: DVec3) -> Imu {
        Imu {
            world_from_torso: DQuat::from_euler(EulerRot::ZYX, yaw, pitch, 0.0),
            gyro_radps: gyro,
            ..Imu::default()
        }
    }

    fn imu_at(yaw: f64, pitch: f64, gyro: DVec3) -> DQuat {
        imu(yaw, pitch, gyro).world_from_torso
    }

    /// One 1 ms tick, gripping, yawed `yaw_rad` and turning at `rate_radps` about z, with the
    /// yaw-rate reference `ref_radps`.
    fn tick(
        g: &Gains,
        mem: &mut HeadingMemory,
        yaw_rad: f64,
        rate_radps: f64,
        ref_radps: f64,
    ) -> HeadingOutput {
        let gyro = DVec3::new(0.0, 0.0, rate_radps);
        let attitude = Attitude::of(&imu(yaw_rad, 0.0, gyro));
        heading(g, &attitude, ref_radps, false, mem, 0.001)
    }

    fn gains(kp: f64, kd: f64, ki: f64) -> Gains {
        Gains {
            kp_yaw: kp,
            kd_yaw: kd,
            ki_yaw: ki,
            ..Gains::default()
        }
    }

    #[test]
    fn yaw_and_its_rate_come_from_the_imu() {
        assert!((yaw_of(imu_at(0.4, 0.03, DVec3::ZERO)) - 0.4).abs() < 1e-12);
        assert!((yaw_of(imu_at(-3.0, 0.0, DVec3::ZERO)) + 3.0).abs() < 1e-12);
        // pitched by 0.3 rad, a gyro about the torso's z turns the yaw by r / cos(pitch)
        let rate = |i: Imu| Attitude::of(&i).yaw_rate_radps;
        let r = rate(imu(0.0, 0.3, DVec3::new(0.0, 0.0, 0.5)));
        assert!((r - 0.5 / 0.3f64.cos()).abs() < 1e-12, "{r}");
        assert!(rate(imu(1.0, 0.0, DVec3::new(0.0, 0.7, 0.0))).abs() < 1e-12);
    }

    /// The reference starts at the first tick's yaw and integrates the rate reference; the
    /// yaw is unwrapped through +-pi, so a turn past pi is no error.
    #[test]
    fn the_reference_integrates_and_the_yaw_unwraps() {
        let mut mem = HeadingMemory::default();
        let g = gains(0.0, 0.0, 0.0);
        let first = tick(&g, &mut mem, 0.2, 0.0, 0.5);
        // 0.2 rad through a quaternion and back: equal to rounding (1e-12)
        assert!(
            (first.yaw_ref_rad - 0.2).abs() < 1e-12,
            "{}",
            first.yaw_ref_rad
        );
        assert_eq!(first.error_rad(), 0.0);
        let mut out = first;
        for k in 1..=2000 {
            // the robot turning with it, 0.05 rad behind
            let yaw = 0.15 + 0.5e-3 * k as f64;
            out = tick(&g, &mut mem, yaw, 0.0, 0.5);
        }
        assert!((out.yaw_ref_rad - 1.2).abs() < 1e-9, "{}", out.yaw_ref_rad);
        assert!((out.error_rad() + 0.05).abs() < 1e-9);
        // measured at 3.1 then -3.1 (wrapped): unwrapped 2 pi - 3.1
        let mut mem = HeadingMemory::default();
        tick(&g, &mut mem, 3.1, 0.0, 0.0);
        let o = tick(&g, &mut mem, -3.1, 0.0, 0.0);
        assert!((o.yaw_rad - (TAU - 3.1)).abs() < 1e-9, "{}", o.yaw_rad);
        assert_eq!(o.yaw_moment_nm, 0.0, "gains 0: the paper's, no moment");
    }

    /// Worked on paper: kp 50, kd 10, yawed 0.01 rad left of the reference and turning left
    /// at 0.02 rad/s: M = -(50 * 0.01 + 10 * 0.02) = -0.7 N m.
    #[test]
    fn pd_on_the_heading_and_rate_errors() {
        let mut mem = HeadingMemory::default();
        let g = gains(50.0, 10.0, 0.0);
        tick(&g, &mut mem, 0.0, 0.0, 0.0);
        let o = tick(&g, &mut mem, 0.01, 0.02, 0.0);
        assert!((o.yaw_moment_nm + 0.7).abs() < 1e-12, "{}", o.yaw_moment_nm);
        // a rate reference equal to the rate leaves only the heading term
        let o = tick(&g, &mut mem, 0.01, 0.02, 0.02);
        assert!((o.yaw_moment_nm + 50.0 * o.error_rad()).abs() < 1e-12);
    }

    /// The integral term: -ki e dt a tick, bounded, and held while the reference turns.
    #[test]
    fn the_integral_removes_a_steady_error_and_is_bounded() {
        let g = gains(0.0, 0.0, 200.0);
        assert!((integrate(0.0, &g, 0.01, 0.001) + 0.002).abs() < 1e-15);
        assert_eq!(integrate(9.999, &g, -1.0, 0.1), MAX_INTEGRAL_NM);
        let mut mem = HeadingMemory::default();
        tick(&g, &mut mem, 0.0, 0.0, 0.0);
        let mut o = tick(&g, &mut mem, 0.01, 0.0, 0.0);
        for _ in 0..1000 {
            o = tick(&g, &mut mem, 0.01, 0.0, 0.0);
        }
        // 1 s of 0.01 rad: -200 * 0.01 * 1 = -2 N m (the first tick's integral is not yet used)
        assert!((o.yaw_moment_nm + 2.0).abs() < 1e-9, "{}", o.yaw_moment_nm);
        let held = tick(&g, &mut mem, 0.01, 0.0, 0.5);
        let again = tick(&g, &mut mem, 0.01, 0.0, 0.5);
        assert_eq!(
            held.yaw_moment_nm, again.yaw_moment_nm,
            "held while turning"
        );
    }

    /// The sign against the frames and joints: the ground force on each wheel is its torque
    /// over r (a wheel torque +tau about +y rolls it forward), at the wheel's lateral
    /// position, the hip's y; the yaw moment about +z is sum(-y F). It equals the loop's
    /// moment, and for a robot yawed or turning left of its reference it turns the robot back.
    /// Each joint's torque is F times its height above the contact (virtual work: a joint
    /// about +y turning by dq moves the contact back by its height dq).
    #[test]
    fn the_wheels_turn_the_robot_back_through_rigid_legs() {
        let model = RobotModel::from_description(&RobotDescription::paper());
        let hips = model.torso.hips_in_torso_m;
        assert!(hips[LEFT].y > 0.0 && hips[RIGHT].y < 0.0, "left is +y");
        let mut legs = [LegEstimate::default(); 2];
        for l in &mut legs {
            // 27 degrees from vertical, the stance of the paper scenarios
            l.joints.th01_rad = (90.0f64 - 27.0).to_radians();
            l.joints.th2_rad = 54f64.to_radians();
        }
        let mut mem = HeadingMemory::default();
        let g = Gains::default();
        assert!(g.kp_yaw > 0.0 && g.kd_yaw > 0.0);
        tick(&g, &mut mem, 0.0, 0.0, 0.0);
        for (yaw, rate) in [(0.01, 0.0), (0.0, 0.05), (-0.02, 0.0)] {
            let o = tick(&g, &mut mem, yaw, rate, 0.0);
            let tau = joint_torques(&model, &o, &legs);
            let moment: f64 = [LEFT, RIGHT]
                .iter()
                .map(|&w| -hips[w].y * tau[joint_index(w, WHEEL)] / model.legs[w].wheel_radius_m)
                .sum();
            assert!((moment - o.yaw_moment_nm).abs() < 1e-9, "{moment} {o:?}");
            assert!(
                moment * (yaw + rate) < 0.0,
                "yaw {yaw} rate {rate}: moment {moment}"
            );
            for w in [LEFT, RIGHT] {
                let p = &model.legs[w];
                let f = tau[joint_index(w, WHEEL)] / p.wheel_radius_m;
                // knee 0.15 + 0.5 cos(27 deg) above the ground, hip 0.15 + 1.0 cos(27 deg)
                let knee = 0.15 + 0.5 * 27f64.to_radians().cos();
                assert!((tau[joint_index(w, KNEE)] - f * knee).abs() < 1e-9);
                assert!((tau[joint_index(w, HIP)] - f * (knee + knee - 0.15)).abs() < 1e-9);
            }
        }
        // a slipping wheel: no moment
        let attitude = Attitude::of(&imu(0.05, 0.0, DVec3::ZERO));
        let o = heading(&g, &attitude, 0.0, true, &mut mem, 0.001);
        assert_eq!(o.yaw_moment_nm, 0.0);
        assert_eq!(joint_torques(&model, &o, &legs), [0.0; 6]);
        // a spin of 1 rad: the reference is dragged to within MAX_ERROR_RAD
        let o = tick(&g, &mut mem, 1.0, 0.0, 0.0);
        assert!((o.error_rad() - MAX_ERROR_RAD).abs() < 1e-12, "{o:?}");
    }

    /// Turning left at 2 m/s and 0.5 rad/s (a = 1 m/s^2 to the left), the right (outer) leg
    /// pushes more by m a h / track: torso at h = 1.14 m, legs at half of it.
    #[test]
    fn the_turn_feedforward_lifts_the_outer_leg() {
        let model = RobotModel::from_description(&RobotDescription::paper());
        let g = Gains::default();
        assert!(g.turn_feedforward);
        let legs_kg = model.total_mass_kg() - model.torso.mass_kg;
        let moment = 1.0 * 1.14 * (model.torso.mass_kg + 0.5 * legs_kg);
        let f = turn_lift_n(&model, &g, 2.0, 0.5, 1.14);
        assert!(
            (f[RIGHT] - moment / model.hip_track_m()).abs() < 1e-9,
            "{f:?}"
        );
        assert_eq!(f[LEFT], -f[RIGHT]);
        let off = Gains {
            turn_feedforward: false,
            ..g
        };
        assert_eq!(turn_lift_n(&model, &off, 2.0, 0.5, 1.14), [0.0; 2]);
    }
}
