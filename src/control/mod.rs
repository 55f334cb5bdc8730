//! The whole-body controller (Xin et al. 2019, Section III, Fig. 3): estimator, torso
//! controller (Eq. 12-21), two torque solvers (Eq. 22), slippage predictor (Eq. 23-26) and
//! online trajectory generator (Eq. 27-30); beyond the paper, a roll term, a heading loop
//! ([`heading`]) and traction control ([`traction`]).
//!
//! Reads: [`Sensors`] each tick, the time, the tunable [`ControllerConfig`] (which the UI may
//! change between ticks). Emits: six joint torques in [`crate::sensors::JOINT_NAMES`] order
//! (N m about +y, on the child link; the parent gets the opposite) and a [`TickTrace`] of
//! everything it computed. No simulator, renderer or UI here.
//!
//! A tick runs its stages in order, each a function of its inputs and its own memory (the
//! estimator's, the generator's, the SMC's, the heading's, the predictor's filter): estimate
//! -> reference (the generator, on last tick's predictor flag; Eq. 30's height) -> torso
//! wrench (and traction's lean damping) -> heading -> leg torques (the two solvers and Eq. 11)
//! -> motor limits -> slip prediction (on the wrench just commanded) -> the flag for the next
//! tick.

pub mod estimator;
pub mod heading;
pub mod params;
pub mod scaling;
pub mod slip;
pub mod solver;
pub mod torso;
pub mod traction;
pub mod trajectory;

use crate::fault::{self, Divergence, Stage};
use crate::model::leg::{self, ContactForce};
use crate::model::RobotModel;
use crate::sensors::{joint_index, Sensors, HIP, KNEE, WHEEL};
use estimator::{Estimate, Estimator};
use heading::{HeadingMemory, HeadingOutput};
pub use params::{Gains, Range, RangeError, SlipParams};

use torso::{SmcMemory, TorsoOutput, TorsoReference};
use trajectory::{GeneratorSettings, Phase, Segment, SpeedReference, TrajectoryGenerator};

/// The reference's settings.
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceParams {
    /// Nominal torso CoM height (m).
    pub height_m: f64,
    /// The speed plan.
    pub segments: Vec<Segment>,
    /// L_max of Eq. 30: the leg's reach, hip to axle (m).
    pub leg_reach_m: f64,
}

/// Everything tunable the controller reads.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerConfig {
    pub gains: Gains,
    pub slip: SlipParams,
    pub reference: ReferenceParams,
}

/// One tick's record: what the controller saw, planned and commanded.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TickTrace {
    pub reference: TorsoReference,
    pub phase: Phase,
    pub a_max_mps2: f64,
    pub replanned: bool,
    pub decel_started: bool,
    pub height_replanned: bool,
    pub estimate: Estimate,
    pub torso: TorsoOutput,
    /// A commanded torque was clamped to its motor's limit this tick (`gains.torque_limits`).
    pub torque_limited: bool,
    /// Eq. 11's estimate per wheel as computed this tick, before the predictor's filter.
    pub contact_raw: [ContactForce; 2],
    /// Eq. 11's estimate per wheel, from the commanded wrench, low-passed at
    /// `slip.filter_hz`: what the predictor compares with the cone.
    pub contact_est: [ContactForce; 2],
    /// The predictor's flag (Eq. 26 broken at either wheel).
    pub slip_flag: bool,
    pub torques_nm: [f64; 6],
    /// The cap on x_bmax'' this tick (`trajectory::accel_bound`, m/s^2).
    pub a_bound_mps2: f64,
    /// Traction control's lean damping added to f_x (N; 0 when off, `traction`).
    pub lean_damping_n: f64,
    /// The settings this tick used that the traces show beside the signals: the predictor's
    /// mu and eps, the boundary layer Delta (m/s^2).
    pub mu_assumed: f64,
    pub eps: f64,
    pub boundary_layer_mps2: f64,
    /// Beyond the paper: the heading loop's reference, measurement and yaw moment.
    pub heading: HeadingOutput,
}

impl TickTrace {
    /// The tick's outputs checked stage by stage in the order [`Controller::tick`] runs
    /// them: the first stage whose output is bad is the one that made it, its inputs (the
    /// stages before) being good. A sum of several values stands for them all (a NaN or an
    /// infinity in one makes it so).
    pub fn divergence(&self) -> Option<Divergence> {
        let t = self;
        let (e, [l, r]) = (&t.estimate.torso, &t.estimate.legs);
        let estimate = [
            ("estimated speed (m/s)", e.speed_mps),
            ("estimated acceleration (m/s^2)", e.accel_mps2),
            ("estimated height (m)", e.height_m),
            ("estimated height rate (m/s)", e.height_rate_mps),
            ("estimated pitch (rad)", e.pitch_rad),
            ("estimated pitch rate (rad/s)", e.pitch_rate_radps),
            ("estimated roll (rad)", e.roll_rad),
            ("estimated roll rate (rad/s)", e.roll_rate_radps),
            ("estimated yaw (rad)", t.estimate.attitude.yaw_rad),
            (
                "estimated yaw rate (rad/s)",
                t.estimate.attitude.yaw_rate_radps,
            ),
            (
                "left leg's joint accelerations (rad/s^2)",
                l.ddth01_radps2 + l.ddth2_radps2,
            ),
            (
                "right leg's joint accelerations (rad/s^2)",
                r.ddth01_radps2 + r.ddth2_radps2,
            ),
            (
                "left axle's speed (m/s)",
                l.axle_speed_mps + l.axle_accel_mps2,
            ),
            (
                "right axle's speed (m/s)",
                r.axle_speed_mps + r.axle_accel_mps2,
            ),
        ];
        let reference = [
            ("reference speed (m/s)", t.reference.speed_mps),
            ("reference acceleration (m/s^2)", t.reference.accel_mps2),
            ("reference height (m)", t.reference.height_m),
        ];
        let w = &t.torso.w_d;
        let torso = [
            ("desired wrench (N, N m)", w.fx_n + w.fz_n + w.ny_nm),
            ("sliding variable s", t.torso.s),
            ("adaptive gain c_hat", t.torso.c_hat),
        ];
        let heading = [("yaw moment (N m)", t.heading.yaw_moment_nm)];
        let c = &t.contact_raw;
        let legs = [
            ("left contact estimate (N)", c[0].friction_n + c[0].normal_n),
            (
                "right contact estimate (N)",
                c[1].friction_n + c[1].normal_n,
            ),
        ];
        let c = &t.contact_est;
        let predictor = [
            (
                "left filtered contact estimate (N)",
                c[0].friction_n + c[0].normal_n,
            ),
            (
                "right filtered contact estimate (N)",
                c[1].friction_n + c[1].normal_n,
            ),
        ];
        fault::first_bad(Stage::Estimator, fault::MAX_VALUE, &estimate)
            .or_else(|| fault::first_bad(Stage::Reference, fault::MAX_VALUE, &reference))
            .or_else(|| fault::first_bad(Stage::Torso, fault::MAX_VALUE, &torso))
            .or_else(|| fault::first_bad(Stage::Heading, fault::MAX_VALUE, &heading))
            .or_else(|| fault::first_bad(Stage::Legs, fault::MAX_VALUE, &legs))
            .or_else(|| fault::check_torques(Stage::Limits, &t.torques_nm))
            .or_else(|| fault::first_bad(Stage::Predictor, fault::MAX_VALUE, &predictor))
    }
}

/// Beyond the paper (planar): the difference of the two legs' vertical forces that keeps the
/// torso level side to side, (left, right) in N. Positive roll (left side up) lowers the left
/// leg's force and raises the right's; the moment arm is the hips' lateral distance.
pub fn roll_correction(model: &RobotModel, gains: &Gains, torso: &torso::TorsoState) -> [f64; 2] {
    let track = model.hip_track_m().max(1e-3);
    let moment = gains.kp_roll * torso.roll_rad + gains.kd_roll * torso.roll_rate_radps;
    let df = moment / track;
    [-df, df]
}

/// The controller: constant model, tunable config, explicit memory.
#[derive(Debug, Clone)]
pub struct Controller {
    model: RobotModel,
    config: ControllerConfig,
    estimator: Estimator,
    smc: SmcMemory,
    trajectory: TrajectoryGenerator,
    flag: bool,
    heading: HeadingMemory,
    /// The yaw-rate reference steered by hand (rad/s), added to the plan's.
    steer_radps: f64,
    /// The predictor's low-pass on the contact forces (beyond the paper).
    contact_filter: slip::ContactFilter,
}

impl Controller {
    pub fn new(model: RobotModel, config: ControllerConfig) -> Self {
        let trajectory = TrajectoryGenerator::new(config.reference.segments.clone(), 0.0);
        let smc = SmcMemory {
            c_hat: config.gains.c0,
        };
        Controller {
            model,
            config,
            estimator: Estimator::default(),
            smc,
            trajectory,
            flag: false,
            heading: HeadingMemory::default(),
            steer_radps: 0.0,
            contact_filter: slip::ContactFilter::default(),
        }
    }

    pub fn model(&self) -> &RobotModel {
        &self.model
    }
    pub fn config(&self) -> &ControllerConfig {
        &self.config
    }
    /// Gains and settings, editable between ticks. A new speed plan takes effect through
    /// [`Controller::set_segments`].
    pub fn config_mut(&mut self) -> &mut ControllerConfig {
        &mut self.config
    }
    /// Replaces the speed plan from time `t_s` on, starting at the current reference speed.
    pub fn set_segments(&mut self, segments: Vec<Segment>, t_s: f64) {
        self.config.reference.segments = segments.clone();
        self.trajectory.set_segments(segments, t_s);
    }

    /// Steers by hand: a yaw-rate reference (rad/s, +z: left) added to the plan's until set
    /// back to 0.
    pub fn set_steer(&mut self, yaw_rate_radps: f64) {
        self.steer_radps = yaw_rate_radps;
    }

    /// Writes a NaN into a stage's memory (a scripted `inject` event, for the divergence
    /// checks' tests): the estimator's velocity estimate, or the torso controller's c_hat.
    /// Other stages have no memory to corrupt here.
    pub fn inject_nan(&mut self, stage: Stage) {
        match stage {
            Stage::Estimator => self.estimator.inject_nan(),
            Stage::Torso => self.smc.c_hat = f64::NAN,
            _ => {}
        }
    }

    /// One control tick at time `t_s`: the stages in the order of the module's header, each a
    /// function of its inputs and its own memory.
    pub fn tick(&mut self, t_s: f64, dt_s: f64, sensors: &Sensors) -> TickTrace {
        let (model, cfg) = (&self.model, &self.config);
        let est = self.estimator.update(model, sensors, dt_s);
        let plan = reference_stage(model, cfg, &mut self.trajectory, self.flag, &est, t_s, dt_s);
        let (torso, lean_damping_n) =
            torso_stage(model, cfg, &est, &plan.reference, &mut self.smc, dt_s);
        // heading (beyond the paper): the plan's yaw rate plus the steering
        let yaw_rate_ref = self.trajectory.current().map_or(0.0, |g| g.yaw_rate_radps);
        let heading = heading::heading(
            &cfg.gains,
            &est.attitude,
            yaw_rate_ref + self.steer_radps,
            est.legs.iter().any(|l| l.odometry_slipping),
            &mut self.heading,
            dt_s,
        );
        let (torques, contact_raw) = leg_stage(model, &cfg.gains, &est, &torso, &heading);
        let (torques_nm, torque_limited) = limit_stage(model, &cfg.gains, torques, sensors);
        // beyond the paper: the predictor reads the estimate low-passed (`slip::DEFAULT_FILTER_HZ`)
        let contact_est = self
            .contact_filter
            .update(contact_raw, cfg.slip.filter_hz, dt_s);
        self.flag = slip::predict_slip(&contact_est, cfg.slip.mu, cfg.slip.eps);
        TickTrace {
            reference: plan.reference,
            phase: plan.speed.phase,
            a_max_mps2: plan.speed.a_max_mps2,
            replanned: plan.speed.replanned,
            decel_started: plan.speed.decel_started,
            height_replanned: plan.height_replanned,
            estimate: est,
            torso,
            contact_est,
            contact_raw,
            slip_flag: self.flag,
            torques_nm,
            torque_limited,
            a_bound_mps2: plan.a_bound_mps2,
            lean_damping_n,
            mu_assumed: cfg.slip.mu,
            eps: cfg.slip.eps,
            boundary_layer_mps2: cfg.gains.boundary_layer,
            heading,
        }
    }
}

/// The reference stage's output: the torso's reference and what the generator did.
struct Plan {
    reference: TorsoReference,
    speed: SpeedReference,
    height_replanned: bool,
    a_bound_mps2: f64,
}

/// The reference: the trajectory generator (Eq. 27-29) on last tick's predictor flag, and the
/// height lowered where the leg cannot reach (Eq. 30, on the hip's height over the axle: the
/// paper's y_b, docs/departures.md).
fn reference_stage(
    model: &RobotModel,
    cfg: &ControllerConfig,
    generator: &mut TrajectoryGenerator,
    flag: bool,
    est: &Estimate,
    t_s: f64,
    dt_s: f64,
) -> Plan {
    let z1 = model.hip_z_in_torso_m();
    let r = 0.5 * (model.legs[0].wheel_radius_m + model.legs[1].wheel_radius_m);
    let hip_nominal = cfg.reference.height_m - r + z1;
    let g = model.torso.g_mps2;
    let a_bound_mps2 = trajectory::accel_bound(
        cfg.slip.mu,
        cfg.slip.eps,
        g,
        hip_nominal,
        cfg.reference.leg_reach_m,
    );
    let settings = GeneratorSettings {
        a_bound_mps2,
        x_bmax_share: cfg.slip.x_bmax_share,
        proactive: cfg.slip.proactive,
        blend_s: cfg.slip.blend_s,
        t_para_s: cfg.slip.t_para_s,
        replanning: cfg.slip.enabled,
    };
    let speed = generator.update(t_s, dt_s, flag, est.torso.accel_mps2, &settings);
    let (hip_height, height_replanned) =
        trajectory::replan_height(hip_nominal, speed.accel_mps2, g, cfg.reference.leg_reach_m);
    let reference = TorsoReference {
        speed_mps: speed.speed_mps,
        accel_mps2: speed.accel_mps2,
        height_m: hip_height + r - z1,
    };
    Plan {
        reference,
        speed,
        height_replanned,
        a_bound_mps2,
    }
}

/// The torso's wrench (Eq. 12-21) and, beyond the paper, traction control's damping of the
/// lean mode added to f_x (`traction`; N, 0 when off).
fn torso_stage(
    model: &RobotModel,
    cfg: &ControllerConfig,
    est: &Estimate,
    reference: &TorsoReference,
    smc: &mut SmcMemory,
    dt_s: f64,
) -> (TorsoOutput, f64) {
    let mut out = torso::torso_wrench(&model.torso, &cfg.gains, &est.torso, reference, smc, dt_s);
    let lean_damping_n = if cfg.slip.traction {
        let joints = [&est.legs[0].joints, &est.legs[1].joints];
        traction::lean_damping_n(&model.legs, joints, cfg.slip.lean_damping_ns_per_m)
    } else {
        0.0
    };
    out.w_d.fx_n += lean_damping_n;
    (out, lean_damping_n)
}

/// The two torque solvers (Eq. 22) on half the wrench each, with the roll correction, the
/// scissor damping and the heading's turn lift and yaw torques added; and Eq. 11's contact force per wheel from the
/// wrench commanded. Torques in [`crate::sensors::JOINT_NAMES`] order.
fn leg_stage(
    model: &RobotModel,
    gains: &Gains,
    est: &Estimate,
    torso: &TorsoOutput,
    heading_out: &HeadingOutput,
) -> ([f64; 6], [ContactForce; 2]) {
    let turn_n = heading::turn_lift_n(
        model,
        gains,
        est.torso.speed_mps,
        heading_out.yaw_rate_ref_radps,
        est.torso.height_m,
    );
    let roll_force_n = roll_correction(model, gains, &est.torso);
    // None at 0 (the default): the paper's wrench bit for bit
    let scissor_n = (gains.scissor_damping_ns_per_m > 0.0).then(|| {
        let joints = [&est.legs[0].joints, &est.legs[1].joints];
        traction::scissor_damping_n(&model.legs, joints, gains.scissor_damping_ns_per_m)
    });
    let mut torques = [0.0; 6];
    let mut contact = [ContactForce::default(); 2];
    for (i, leg_est) in est.legs.iter().enumerate() {
        let p = &model.legs[i];
        let mut w_leg = solver::leg_wrench(&torso.w_d, 0.5);
        if let Some(f) = scissor_n {
            w_leg[0] += f[i];
        }
        w_leg[1] += roll_force_n[i] + turn_n[i];
        let tau = solver::leg_torques(p, &leg_est.joints, w_leg, gains.k_g, None);
        torques[joint_index(i, WHEEL)] = tau[0];
        torques[joint_index(i, KNEE)] = tau[1];
        torques[joint_index(i, HIP)] = tau[2];
        contact[i] = leg::contact_force(
            p,
            &leg_est.joints,
            leg_est.axle_accel_mps2,
            leg_est.ddth01_radps2,
            leg_est.ddth2_radps2,
            [w_leg[0], w_leg[1]],
        );
    }
    let heading_nm = heading::joint_torques(model, heading_out, &est.legs);
    (std::array::from_fn(|k| torques[k] + heading_nm[k]), contact)
}

/// Beyond the paper: each torque clamped to its motor's limit at the joint's speed
/// (`gains.torque_limits`), and whether any was.
fn limit_stage(
    model: &RobotModel,
    gains: &Gains,
    mut torques: [f64; 6],
    sensors: &Sensors,
) -> ([f64; 6], bool) {
    let mut limited = false;
    if gains.torque_limits {
        for (k, tau) in torques.iter_mut().enumerate() {
            if let Some(limit) = model.limits[k / 3][k % 3] {
                let clamped = limit.clamp(*tau, sensors.encoders[k].rate_radps);
                limited |= clamped != *tau;
                *tau = clamped;
            }
        }
    }
    (torques, limited)
}
