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
    /// Rapier's solver iterations (substeps): 2 (with friction in the bias pass and the
    /// joints warm-started) is the fewest that passes every physics check and both envelope
    /// grids (docs/benchmarks.md, "Levers").
    pub solver_iterations: usize,
    /// PGS iterations inside each substep.
    pub pgs_iterations: usize,
    /// Rapier's stabilization (unbiased) passes after each substep. 0 leaves the position
    /// corrections' velocities in the bodies: faster, but the wheels' numerical slip two to
    /// three times larger (docs/benchmarks.md, "Levers").
    pub stabilization_iterations: usize,
    /// Solve friction in the biased pass too, not in the stabilization pass alone (rapier's
    /// default, false): without it, at 2 substeps the resting robot creeps faster than the
    /// physics tests' bound of 1 mm/s (docs/benchmarks.md, "Levers").
    pub friction_in_bias_pass: bool,
    /// Warm-start the joint impulses from the last step.
    pub warmstart_joints: bool,
}

impl Default for SimParams {
    fn default() -> Self {
        SimParams {
            dt_s: 0.001,
            solver_iterations: 2,
            pgs_iterations: 1,
            stabilization_iterations: 1,
            friction_in_bias_pass: true,
            warmstart_joints: true,
        }
    }
}

/// How close to real hardware the simulated sensors and motors are: `Ideal` is the paper's
/// setting (exact readings at every tick, ideal torque sources), `Realistic` selects the
/// shipped datasheet values ([`SensorParams::REALISTIC`], [`MotorParams::REALISTIC`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Profile {
    #[default]
    Ideal,
    Realistic,
}

impl Profile {
    /// The names the scenario files use, by index.
    pub const NAMES: &'static [&'static str] = &["ideal", "realistic"];
}

/// The simulated sensors' imperfections. All zero (and the rates 0: every tick) is exact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorParams {
    pub profile: Profile,
    /// Gyro white noise density (rad/s/sqrt(Hz)).
    pub gyro_noise: f64,
    /// Gyro bias random walk (rad/s/sqrt(s)).
    pub gyro_bias_walk: f64,
    /// Accelerometer white noise density (m/s^2/sqrt(Hz)), the IMU's and the calves'.
    pub accel_noise: f64,
    /// Accelerometer bias random walk (m/s^2/sqrt(s)).
    pub accel_bias_walk: f64,
    /// Joint encoders' counts per revolution (0: exact angles).
    pub encoder_cpr: usize,
    /// The IMU's output data rate (Hz; 0: every control tick).
    pub imu_rate_hz: f64,
    /// The encoders' sample rate (Hz; 0: every control tick).
    pub encoder_rate_hz: f64,
    /// Control ticks from measurement to torque.
    pub delay_ticks: usize,
    /// The noise's seed.
    pub seed: usize,
}

impl SensorParams {
    /// Exact readings at every tick: the paper's setting.
    pub const IDEAL: SensorParams = SensorParams {
        profile: Profile::Ideal,
        gyro_noise: 0.0,
        gyro_bias_walk: 0.0,
        accel_noise: 0.0,
        accel_bias_walk: 0.0,
        encoder_cpr: 0,
        imu_rate_hz: 0.0,
        encoder_rate_hz: 0.0,
        delay_ticks: 0,
        seed: 1,
    };

    /// A Bosch BMI088 IMU (datasheet BST-BMI088-DS001: gyro noise density 0.014 deg/s/sqrt(Hz),
    /// bias stability 2 deg/h; accelerometer noise density 175 ug/sqrt(Hz)) read at its 400 Hz
    /// output data rate, and 14-bit magnetic joint encoders (ams AS5047P datasheet: 16384
    /// counts per revolution) read at 500 Hz over the motor bus, 2 ms from measurement to
    /// torque. The datasheet gives bias stability, not a random walk: the walks here spread
    /// it over 100 s (2 deg/h = 9.7e-6 rad/s, over sqrt(100 s): 9.7e-7 rad/s/sqrt(s); the
    /// accelerometer's 40 ug drift likewise: 3.9e-5 m/s^2/sqrt(s)).
    pub const REALISTIC: SensorParams = SensorParams {
        profile: Profile::Realistic,
        gyro_noise: 0.014 * std::f64::consts::PI / 180.0,
        gyro_bias_walk: 9.7e-7,
        accel_noise: 175e-6 * 9.80665,
        accel_bias_walk: 3.9e-5,
        encoder_cpr: 16384,
        imu_rate_hz: 400.0,
        encoder_rate_hz: 500.0,
        delay_ticks: 2,
        seed: 1,
    };

    pub fn of(profile: Profile) -> SensorParams {
        match profile {
            Profile::Ideal => Self::IDEAL,
            Profile::Realistic => Self::REALISTIC,
        }
    }
}

impl Default for SensorParams {
    fn default() -> Self {
        Self::IDEAL
    }
}

/// The simulated motors' dynamics, applied in the simulation only (the controller commands
/// torques as if the motors were ideal).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorParams {
    pub profile: Profile,
    /// Apply the URDF's torque and speed limits (`<limit effort velocity>`): the torque a
    /// motor gives falls linearly from `effort` at rest to 0 at `velocity` when driving, and
    /// is `effort` when braking.
    pub limits: bool,
    /// First-order torque bandwidth (Hz; 0: instantaneous).
    pub bandwidth_hz: f64,
    /// Joint viscous friction (N m s/rad).
    pub viscous_nm_s_per_rad: f64,
    /// Joint Coulomb friction (N m).
    pub coulomb_nm: f64,
}

impl MotorParams {
    /// Ideal torque sources: the paper's setting.
    pub const IDEAL: MotorParams = MotorParams {
        profile: Profile::Ideal,
        limits: false,
        bandwidth_hz: 0.0,
        viscous_nm_s_per_rad: 0.0,
        coulomb_nm: 0.0,
    };

    /// Geared brushless actuators: the URDF's limits (300 N m, 30 rad/s at hip and knee,
    /// 60 rad/s at the wheels), a torque bandwidth of 100 Hz (a current loop of about 1 kHz
    /// behind a gear and its compliance), and joint friction of 0.1 N m s/rad and 0.5 N m (the
    /// order measured on quasi-direct-drive actuators such as the MIT Mini Cheetah's: Katz,
    /// MIT thesis 2018). Assumed, not a datasheet: no motor is named by the paper.
    pub const REALISTIC: MotorParams = MotorParams {
        profile: Profile::Realistic,
        limits: true,
        bandwidth_hz: 100.0,
        viscous_nm_s_per_rad: 0.1,
        coulomb_nm: 0.5,
    };

    pub fn of(profile: Profile) -> MotorParams {
        match profile {
            Profile::Ideal => Self::IDEAL,
            Profile::Realistic => Self::REALISTIC,
        }
    }
}

impl Default for MotorParams {
    fn default() -> Self {
        Self::IDEAL
    }
}
