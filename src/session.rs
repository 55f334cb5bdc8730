//! One running robot: a scenario's simulation and controller wired together, ticked at the
//! physics rate. Shared by the headless runner, the benchmark and the window, so all three
//! run the same loop.
//!
//! A tick: read the sensors, run the controller, command its torques, step the physics,
//! read the engine's truth. Faults (a NaN, a fall) are returned, never panicked on.

use crate::control::{Controller, TickTrace};
use crate::model::RobotModel;
use crate::scenario::Scenario;
use crate::sim::{Sim, SimFault, Truth};

/// The record of one tick.
#[derive(Debug, Clone, Copy)]
pub struct TickRecord {
    /// Time at which the controller ran (s); the physics then stepped to `t_s + dt_s`.
    pub t_s: f64,
    pub control: TickTrace,
    /// The engine's state after the step.
    pub truth: Truth,
    /// Joint rates the torques worked against (rad/s), for the powers.
    pub joint_rates_radps: [f64; 6],
}

/// A scenario's simulation and controller.
pub struct Session {
    pub scenario: Scenario,
    pub sim: Sim,
    pub controller: Controller,
}

impl Session {
    pub fn new(scenario: Scenario) -> Self {
        let sim = Sim::standing(
            &scenario.description,
            scenario.ground.clone(),
            scenario.controller.reference.height_m,
            scenario.sim,
        );
        let controller = Controller::new(
            RobotModel::from_description(&scenario.description),
            scenario.controller.clone(),
        );
        Session {
            scenario,
            sim,
            controller,
        }
    }

    /// Restarts from the scenario's start, keeping the controller's current gains and
    /// settings.
    pub fn reset(&mut self) {
        let config = self.controller.config().clone();
        let ground = self.sim.ground().clone();
        self.sim = Sim::standing(
            &self.scenario.description,
            ground,
            config.reference.height_m,
            self.scenario.sim,
        );
        self.controller = Controller::new(*self.controller.model(), config);
    }

    /// One tick without reading the engine's truth (the benchmark's loop).
    pub fn step_fast(&mut self) -> Result<(), SimFault> {
        let dt = self.sim.params().dt_s;
        let sensors = self.sim.sensors();
        let trace = self.controller.tick(self.sim.time_s(), dt, &sensors);
        self.sim.set_torques(trace.torques_nm);
        self.sim.step()
    }

    /// One tick, recorded.
    pub fn step(&mut self) -> Result<TickRecord, SimFault> {
        let t_s = self.sim.time_s();
        let dt = self.sim.params().dt_s;
        let sensors = self.sim.sensors();
        let control = self.controller.tick(t_s, dt, &sensors);
        self.sim.set_torques(control.torques_nm);
        self.sim.step()?;
        let truth = self.sim.truth();
        let joint_rates_radps = std::array::from_fn(|k| sensors.encoders[k].rate_radps);
        Ok(TickRecord {
            t_s,
            control,
            truth,
            joint_rates_radps,
        })
    }
}
