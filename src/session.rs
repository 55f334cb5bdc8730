//! One running robot: a scenario's simulation and controller wired together, ticked at the
//! physics rate. Shared by the headless runner, the benchmark and the window, so all three
//! run the same loop.
//!
//! A tick: read the sensors and the engine's truth, run the controller, command its torques,
//! step the physics, read the contact forces of that step. Faults (a NaN, a fall) are returned, never panicked on.

use crate::control::{Controller, TickTrace};
use crate::hardware::Hardware;
use crate::model::RobotModel;
use crate::scenario::Scenario;
use crate::sensors::{LEFT, RIGHT};
use crate::sim::{Sim, SimFault, Truth};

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
}

/// How long the robot stands before t = 0 (s): the wheels settle into the ground contact and
/// the joints into their load, so a run starts from rest rather than from a contact transient
/// (which fired the slippage predictor in the first tick). Not recorded.
pub const SETTLE_S: f64 = 0.3;

impl Session {
    pub fn new(scenario: Scenario) -> Self {
        let config = scenario.settings.controller.clone();
        let ground = scenario.settings.ground.clone();
        let (sim, controller) = Self::start(&scenario, ground, config);
        Session {
            hardware: Self::hardware_of(&scenario),
            scenario,
            sim,
            controller,
        }
    }

    /// The scenario's sensor and motor models, fresh (their noise from its seed). The
    /// settling before t = 0 reads exact sensors: the IMU's filter has converged by then.
    fn hardware_of(scenario: &Scenario) -> Hardware {
        let s = &scenario.settings;
        Hardware::new(&scenario.description, s.sensors, s.motors, s.sim.dt_s)
    }

    /// The robot standing still at t = 0: built, then held by the controller with a zero
    /// speed plan for [`SETTLE_S`], then handed to a fresh controller with `config`.
    fn start(
        scenario: &Scenario,
        ground: crate::world::Ground,
        config: crate::control::ControllerConfig,
    ) -> (Sim, Controller) {
        let model = RobotModel::from_description(&scenario.description);
        let mut sim = Sim::standing(
            &scenario.description,
            ground,
            config.reference.height_m,
            scenario.settings.sim,
        );
        let mut hold_config = config.clone();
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
        let config = self.scenario.settings.controller.clone();
        let ground = self.scenario.settings.ground.clone();
        let (sim, controller) = Self::start(&self.scenario, ground, config);
        self.sim = sim;
        self.controller = controller;
        self.hardware = Self::hardware_of(&self.scenario);
    }

    /// One tick without reading the engine's truth (the benchmark's loop).
    pub fn step_fast(&mut self) -> Result<(), SimFault> {
        let dt = self.sim.params().dt_s;
        let exact = self.sim.sensors();
        let sensors = self.hardware.measure(&exact);
        let trace = self.controller.tick(self.sim.time_s(), dt, &sensors);
        let rates = std::array::from_fn(|k| exact.encoders[k].rate_radps);
        let applied = self.hardware.actuate(trace.torques_nm, rates);
        self.sim.set_torques(applied);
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
        let dt = self.sim.params().dt_s;
        let exact = self.sim.sensors();
        let sensors = self.hardware.measure(&exact);
        let mut truth = self.sim.truth_without_contacts();
        let control = self.controller.tick(t_s, dt, &sensors);
        let joint_rates_radps = std::array::from_fn(|k| exact.encoders[k].rate_radps);
        let applied = self.hardware.actuate(control.torques_nm, joint_rates_radps);
        self.sim.set_torques(applied);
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
