//! Plain data of the simulated world, free of the physics engine: the ground (its friction
//! and friction patches) and the simulation's settings. The scenario, the UI and the scene
//! read these; only `sim` turns them into a rapier world.

/// A stretch of ground with its own friction (ice), between two x positions.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrictionPatch {
    pub from_m: f64,
    pub to_m: f64,
    pub mu: f64,
}

/// The ground: a flat plane at z = 0 with friction mu, and optional patches.
#[derive(Debug, Clone, PartialEq)]
pub struct Ground {
    pub mu: f64,
    pub patches: Vec<FrictionPatch>,
}

impl Ground {
    /// The friction coefficient at forward position `x_m` (the last matching patch wins).
    pub fn mu_at(&self, x_m: f64) -> f64 {
        self.patches
            .iter()
            .rev()
            .find(|p| x_m >= p.from_m.min(p.to_m) && x_m <= p.from_m.max(p.to_m))
            .map_or(self.mu, |p| p.mu)
    }
}

/// Simulation settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimParams {
    /// Physics step (s); the controller ticks once per step.
    pub dt_s: f64,
    /// Rapier's solver iterations (substeps): 3 is the fewest that passes every physics check
    /// (README, "Benchmark").
    pub solver_iterations: usize,
    /// PGS iterations inside each substep.
    pub pgs_iterations: usize,
    /// Warm-start the joint impulses from the last step.
    pub warmstart_joints: bool,
}

impl Default for SimParams {
    fn default() -> Self {
        SimParams {
            dt_s: 0.001,
            solver_iterations: 3,
            pgs_iterations: 1,
            warmstart_joints: false,
        }
    }
}
