//! One running robot: a scenario's simulation and controller wired together, ticked at the
//! physics rate. Shared by the headless runner, the benchmark and the window, so all three
//! run the same loop.
//!
//! A tick: read the sensors and the engine's truth, run the controller, command its torques,
//! step the physics, read the contact forces of that step. Faults (a NaN or a blow-up, named
//! in the stage where it first appeared; a fall) are returned, never panicked on.

use crate::control::trajectory::Segment;
use crate::control::{Controller, TickTrace};
use crate::events::Script;
use crate::fault::{self, Divergence, Stage};
use crate::hardware::Hardware;
use crate::model::RobotModel;
use crate::registry::{self, Apply, ParamId};
use crate::scenario::Scenario;
use crate::sensors::{Sensors, LEFT, RIGHT};
use crate::sim::{Sim, SimFault, Truth};
use crate::world::FrictionPatch;
use glam::DVec3;

/// The record of one tick.
#[derive(Debug, Clone, Copy)]
pub struct TickRecord {
    /// Time at which the controller ran (s); the physics then stepped to `t_s + dt_s`.
    pub t_s: f64,
    pub control: TickTrace,
    /// The engine's state at `t_s`, paired with `control` of the same instant (see
    /// [`Session::step`]); its contact forces are those of the step that followed.
    pub truth: Truth,
    /// Joint rates the torques worked against (rad/s), for the powers.
    pub joint_rates_radps: [f64; 6],
}

/// A scenario's simulation and controller.
pub struct Session {
    pub scenario: Scenario,
    pub sim: Sim,
    pub controller: Controller,
    /// The sensors and motors between them (exact and ideal in the paper's setting).
    pub hardware: Hardware,
    /// The scenario's scripted disturbances, as they play.
    script: Script,
    /// A force held on the torso's CoM (N, world): the window's drag, or a `drag` event. The
    /// tick applies it with the script's pushes.
    pub external_push_n: DVec3,
    /// A NaN to inject at the next tick from outside the script (the window's and the
    /// soak's fault injection, [`Session::inject`]).
    inject_next: Option<Stage>,
}

/// How long the robot stands before t = 0 (s): the wheels settle into the ground contact and
/// the joints into their load, so a run starts from rest rather than from a contact transient
/// (which fired the slippage predictor in the first tick). Not recorded.
pub const SETTLE_S: f64 = 0.3;

impl Session {
    pub fn new(scenario: Scenario) -> Self {
        let settle = scenario.settings.controller.clone();
        Self::settled_by(scenario, &settle)
    }

    /// A session on `scenario` whose robot settles before t = 0 under the controller settings
    /// `settle` rather than its own: robot A of an A/B pair starts from B's state exactly
    /// (`ab`), its own controller taking over at t = 0.
    pub fn settled_by(scenario: Scenario, settle: &crate::control::ControllerConfig) -> Self {
        let config = scenario.settings.controller.clone();
        let ground = scenario.settings.ground.clone();
        let (sim, controller) = Self::start(&scenario, ground, config, settle);
        Session {
            hardware: Self::hardware_of(&scenario),
            script: Script::new(&scenario.settings.events),
            scenario,
            sim,
            controller,
            external_push_n: DVec3::ZERO,
            inject_next: None,
        }
    }

    /// The scenario's sensor and motor models, fresh (their noise from its seed). The
    /// settling before t = 0 reads exact sensors: the IMU's filter has converged by then.
    fn hardware_of(scenario: &Scenario) -> Hardware {
        let s = &scenario.settings;
        Hardware::new(&scenario.description, s.sensors, s.motors, s.sim.dt_s)
    }

    /// The robot standing still at t = 0: built at `settle`'s height, then held by a
    /// controller with `settle`'s settings and a zero speed plan for [`SETTLE_S`], then handed
    /// to a fresh controller with `config`.
    fn start(
        scenario: &Scenario,
        ground: crate::world::Ground,
        config: crate::control::ControllerConfig,
        settle: &crate::control::ControllerConfig,
    ) -> (Sim, Controller) {
        let model = RobotModel::from_description(&scenario.description);
        let mut sim = Sim::standing(
            &scenario.description,
            ground,
            settle.reference.height_m,
            scenario.settings.sim,
        );
        let mut hold_config = settle.clone();
        hold_config.reference.segments.clear();
        hold_config.slip.enabled = false;
        let mut hold = Controller::new(model, hold_config);
        let dt = scenario.settings.sim.dt_s;
        let settle_steps = (SETTLE_S / dt).round() as u64;
        for _ in 0..settle_steps {
            let sensors = sim.sensors();
            let trace = hold.tick(sim.time_s(), dt, &sensors);
            sim.set_torques(trace.torques_nm);
            if sim.step().is_err() {
                break;
            }
        }
        sim.restart_clock();
        (sim, Controller::new(model, config))
    }

    /// Restarts from the scenario's start with its settings as they are now (the live
    /// simulation keeps `scenario.settings` up to date with every change, so a reset keeps the
    /// edited gains and ground, and applies the values that apply on reset).
    pub fn reset(&mut self) {
        let settle = self.scenario.settings.controller.clone();
        self.reset_settled_by(&settle);
    }

    /// [`Session::reset`], the robot settling under `settle` (see [`Session::settled_by`]).
    pub fn reset_settled_by(&mut self, settle: &crate::control::ControllerConfig) {
        let config = self.scenario.settings.controller.clone();
        let ground = self.scenario.settings.ground.clone();
        let (sim, controller) = Self::start(&self.scenario, ground, config, settle);
        self.sim = sim;
        self.controller = controller;
        self.hardware = Self::hardware_of(&self.scenario);
        self.script = Script::new(&self.scenario.settings.events);
        // an injection asked for before the reset belongs to the run that ended
        self.inject_next = None;
    }

    /// Makes `changed` settings (already in `scenario.settings`) take effect where the
    /// registry's `Apply` column says: the controller's gains, the speed plan (restarted from
    /// the current reference with its new first segment), the ground, the sensor and motor
    /// models; values that apply on reset wait for it ([`Session::reset`] reads the settings).
    pub fn apply_settings(&mut self, changed: &[ParamId]) {
        let places: Vec<Apply> = changed.iter().map(|id| id.param().apply).collect();
        let s = &self.scenario.settings;
        for place in [
            Apply::Controller,
            Apply::Plan,
            Apply::Ground,
            Apply::Hardware,
        ] {
            if !places.contains(&place) {
                continue;
            }
            match place {
                Apply::Controller => {
                    let segments = self.controller.config().reference.segments.clone();
                    let cfg = self.controller.config_mut();
                    *cfg = s.controller.clone();
                    cfg.reference.segments = segments;
                }
                Apply::Plan => {
                    let t_s = self.sim.time_s();
                    let segments = s.controller.reference.segments.clone();
                    self.controller.set_segments(segments, t_s);
                }
                Apply::Ground => self.sim.set_ground(s.ground.clone()),
                Apply::Hardware => self.hardware.set_params(s.sensors, s.motors),
                Apply::Reset => {}
            }
        }
    }

    /// The disturbances of this tick: the script's events due (sets applied as a slider
    /// would, the ground's mu ramped, a NaN injected into a memory) and the push on the
    /// torso, the script's and the external one together. Returns the stage this tick must
    /// corrupt later (the sensors' reading, the motors' torques, the physics' state after the
    /// sensors read it), when one is due.
    fn disturb(&mut self) -> Option<Stage> {
        if self.script.is_empty() && self.inject_next.is_none() {
            self.sim.set_push(self.external_push_n);
            return None;
        }
        let mut due = self.script.tick(self.sim.time_s(), self.sim.ground().mu);
        due.inject = due.inject.or(self.inject_next.take());
        if let Some(segments) = due.plan.take() {
            self.set_plan(segments);
        }
        if let Some(patches) = due.patches.take() {
            self.set_patches(patches);
        }
        if let Some(f) = due.drag_n {
            self.external_push_n = f;
        }
        if let Some(r) = due.steer_radps {
            self.steer(r);
        }
        for (id, v) in due.sets {
            // checked in this order when the scenario was read (`events::validate`); a live
            // change since may refuse it, and then the value stays as it is
            if let Ok(changed) = registry::set(&mut self.scenario.settings, id, v) {
                self.apply_settings(&changed);
            }
        }
        if let Some(mu) = due.ground_mu {
            let mut ground = self.sim.ground().clone();
            ground.mu = mu;
            self.sim.set_ground(ground);
        }
        self.sim.set_push(self.external_push_n + due.push_n);
        match due.inject {
            Some(stage @ (Stage::Estimator | Stage::Torso)) => {
                self.controller.inject_nan(stage);
                None
            }
            other => other,
        }
    }

    /// A new speed plan from now (the window's plan editor, a `plan` event): the plan restarts
    /// from the current reference.
    pub fn set_plan(&mut self, segments: Vec<Segment>) {
        let t_s = self.sim.time_s();
        self.scenario.settings.controller.reference.segments = segments.clone();
        self.controller.set_segments(segments, t_s);
    }

    /// The ground's friction patches replaced (the window's patch editor, a `patches` event);
    /// the ground's own mu stays what it is now, ramped or not.
    pub fn set_patches(&mut self, patches: Vec<FrictionPatch>) {
        self.scenario.settings.ground.patches = patches.clone();
        let mut ground = self.sim.ground().clone();
        ground.patches = patches;
        self.sim.set_ground(ground);
    }

    /// A yaw-rate reference (rad/s, + left) added to the plan's from now (the window's
    /// steering keys, a `steer` event), within [`crate::events::MAX_YAW_RATE_RADPS`].
    pub fn steer(&mut self, yaw_rate_radps: f64) {
        let max = crate::events::MAX_YAW_RATE_RADPS;
        self.controller.set_steer(yaw_rate_radps.clamp(-max, max));
    }

    /// A push on the torso's CoM from the next tick for `for_s` (the window's): it plays as a
    /// scripted push does, on the same ticks.
    pub fn push(&mut self, force_n: DVec3, for_s: f64) {
        self.script.push_now(self.sim.time_s(), force_n, for_s);
    }

    /// Writes a NaN into `stage` at the next tick (one of `events::INJECTABLE`; the others do
    /// nothing), as a scripted `inject` event would: the run then stops with the divergence.
    pub fn inject(&mut self, stage: Stage) {
        self.inject_next = Some(stage);
    }

    /// The fault of a stage's output found bad, at this tick.
    fn diverged(&self, bad: Option<Divergence>) -> Result<(), SimFault> {
        match bad {
            None => Ok(()),
            Some(at) => Err(SimFault::Diverged {
                t_s: self.sim.time_s(),
                tick: self.sim.steps(),
                at,
            }),
        }
    }

    /// The tick's first half, shared by [`Session::step`] and [`Session::step_fast`]: the
    /// disturbances, the sensors measured, the controller's tick, the torques through the
    /// motors and into the physics (not yet stepped), each stage's output checked as it
    /// comes (`fault`): a NaN or a blow-up is named where it first appeared.
    fn control(&mut self) -> Result<(Sensors, TickTrace, [f64; 6]), SimFault> {
        let inject = self.disturb();
        let dt = self.sim.params().dt_s;
        let exact = self.sim.sensors();
        let mut sensors = self.hardware.measure(&exact);
        if inject == Some(Stage::Sensors) {
            sensors.imu.gyro_radps.y = f64::NAN;
        }
        self.diverged(fault::check_sensors(&sensors))?;
        let control = self.controller.tick(self.sim.time_s(), dt, &sensors);
        self.diverged(control.divergence())?;
        let rates = std::array::from_fn(|k| exact.encoders[k].rate_radps);
        let mut applied = self.hardware.actuate(control.torques_nm, rates);
        if inject == Some(Stage::Motors) {
            applied[0] = f64::NAN;
        }
        self.diverged(fault::check_torques(Stage::Motors, &applied))?;
        self.sim.set_torques(applied);
        if inject == Some(Stage::Physics) {
            self.sim.inject_nan();
        }
        Ok((exact, control, rates))
    }

    /// One tick without reading the engine's truth (the benchmark's loop).
    pub fn step_fast(&mut self) -> Result<(), SimFault> {
        self.control()?;
        self.sim.step()
    }

    /// One tick, recorded. The record pairs quantities of one instant: the reference and
    /// estimate computed at `t_s` with the engine's state read before the step, which is the
    /// state the sensors measured at `t_s` (read after it, the state would be `dt` ahead of
    /// its reference and the speed error off by |a_ref| dt). Contact forces are an exception,
    /// being impulses over a step: they are read after it, the forces that the torques
    /// commanded at `t_s` produced, which is what Eq. 11 estimates from the commanded wrench.
    pub fn step(&mut self) -> Result<TickRecord, SimFault> {
        let t_s = self.sim.time_s();
        let mut truth = self.sim.truth_without_contacts();
        let (_, control, joint_rates_radps) = self.control()?;
        self.sim.step()?;
        truth.contacts = [LEFT, RIGHT].map(|leg| self.sim.wheel_contact(leg));
        Ok(TickRecord {
            t_s,
            control,
            truth,
            joint_rates_radps,
        })
    }

    /// The scene of the robot after `rec`'s tick (drawn by the screenshots and the window):
    /// the engine's truth, the ground, the cones against the predictor's mu and eps.
    pub fn scene(&self, rec: &TickRecord) -> crate::scene::Scene {
        crate::scene::build(
            &self.scenario.description,
            &rec.truth,
            self.sim.ground(),
            Some(&crate::scene::FrictionView {
                mu: rec.control.mu_assumed,
                eps: rec.control.eps,
                demanded: rec.control.contact_est,
            }),
            &crate::scene::Overlays::default(),
            None,
        )
    }
}
