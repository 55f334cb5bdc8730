//! Sensors and motors like a real robot's, beyond the paper (which reads the state exactly at
//! every tick and commands ideal torque sources): the controller sees the IMU and the
//! encoders through their noise, bias, quantisation, sample rates and a measurement-to-torque
//! delay, and its torques reach the joints through the motors' limits, bandwidth and friction.
//! `sensors.profile = "ideal"` and `motors.profile = "ideal"` (the defaults) pass everything
//! through unchanged, bit for bit.
//!
//! Reads: the exact sensor readings the engine gives (`sensors::Sensors`), the commanded
//! torques and the joints' true rates. Emits: the readings the controller gets and the torques
//! the engine applies. Seeded by `sensors.seed`, so runs stay deterministic.
//!
//! The IMU's noise follows the standard continuous model (white noise of density N and a bias
//! random walk; e.g. the Kalibr IMU noise model): a sample at rate f has white noise of
//! standard deviation N sqrt(f), and the bias moves by sigma_b sqrt(dt) N(0, 1) each tick.

use crate::model::description::{JointLimit, RobotDescription};
use crate::sensors::{Encoder, Imu, Sensors};
use crate::world::{MotorParams, SensorParams};
use glam::{DQuat, DVec3};
use rand::{Rng, SeedableRng};
use std::collections::VecDeque;

/// Standard gravity (m/s^2): the IMU filter's reference magnitude.
const G_MPS2: f64 = 9.80665;
/// The IMU filter's correction gain (1/s): the accelerometer's tilt pulls the integrated
/// attitude with a time constant of 50 s (Mahony, Hamel and Pflimlin 2008, the proportional
/// term of their complementary filter on SO(3)), slow next to the controller's loops. The
/// gate below cannot tell a forward acceleration from a tilt (at 0.9 m/s^2 the specific force
/// is 0.04 m/s^2 above g, inside it, but tilted by 0.09 rad), so the pull is kept weak: at
/// 10 s the pitch estimate was off by 6 mrad on both paper scenarios, at 50 s by 1-2 mrad. The
/// gyro's angle random walk it holds down is then N / sqrt(2 k) = 1.2 mrad (BMI088), and its
/// bias walk adds 1e-5 rad over a run.
pub const ATTITUDE_GAIN_PER_S: f64 = 0.02;
/// The tilt correction applies only while the specific force is within this of g (m/s^2):
/// while the robot accelerates, the accelerometer's "down" is tilted by a/g and would pull
/// the attitude off (at 1.5 m/s^2 the specific force is 0.11 m/s^2 above g).
pub const ATTITUDE_GATE_MPS2: f64 = 0.05;
/// The encoders' rate is the quantised angle differenced over the sample period and low-passed
/// at this cut-off (Hz), as motor drivers' velocity filters do.
pub const ENCODER_RATE_CUTOFF_HZ: f64 = 100.0;
/// The Coulomb friction's sign is smoothed over this joint rate (rad/s): tanh(omega /
/// this), so a joint at rest is not kicked back and forth by an explicit step.
pub const COULOMB_SMOOTHING_RADPS: f64 = 0.01;

/// One robot's sensor and motor models, with their state.
#[derive(Debug, Clone)]
pub struct Hardware {
    sensors: SensorParams,
    motors: MotorParams,
    dt_s: f64,
    limits: [Option<JointLimit>; 6],
    rng: rand_chacha::ChaCha8Rng,
    imu_clock: SampleClock,
    enc_clock: SampleClock,
    gyro_bias: DVec3,
    accel_bias: DVec3,
    calf_bias: [DVec3; 2],
    /// The IMU's own attitude estimate and last sample.
    attitude: Option<DQuat>,
    imu_held: Imu,
    calf_held: [DVec3; 2],
    /// The encoders' last quantised angles, filtered rates and held readings.
    enc_last_q: Option<[f64; 6]>,
    enc_rate: [f64; 6],
    enc_held: [Encoder; 6],
    delayed: VecDeque<Sensors>,
    torque_nm: [f64; 6],
}

/// A standard normal sample (Box-Muller's cosine branch); the tuner's CMA-ES draws with it too.
pub fn standard_normal(rng: &mut impl Rng) -> f64 {
    let u1: f64 = 1.0 - rng.random::<f64>(); // (0, 1]: ln is finite
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

fn normal3(rng: &mut impl Rng) -> DVec3 {
    DVec3::new(
        standard_normal(rng),
        standard_normal(rng),
        standard_normal(rng),
    )
}

/// A sample clock: samples at `rate_hz` on a control tick of `dt_s` (every tick at 0 or at a
/// rate at or above the tick's), the first at the first tick; at 400 Hz on 1 kHz the samples
/// fall 3, 2, 3, 2 ticks apart.
#[derive(Debug, Clone, Copy)]
struct SampleClock {
    per_tick: f64,
    phase: f64,
}

impl SampleClock {
    fn new(rate_hz: f64, dt_s: f64) -> Self {
        let per_tick = if rate_hz <= 0.0 {
            1.0
        } else {
            (rate_hz * dt_s).min(1.0)
        };
        SampleClock {
            per_tick,
            phase: 1.0,
        }
    }

    fn every_tick(&self) -> bool {
        self.per_tick >= 1.0
    }

    /// Whether this tick takes a sample.
    fn tick(&mut self) -> bool {
        if self.phase >= 1.0 - 1e-9 {
            self.phase -= 1.0;
            self.phase += self.per_tick;
            true
        } else {
            self.phase += self.per_tick;
            false
        }
    }
}

impl Hardware {
    pub fn new(
        robot: &RobotDescription,
        sensors: SensorParams,
        motors: MotorParams,
        dt_s: f64,
    ) -> Self {
        let limits = std::array::from_fn(|k| robot.legs[k / 3].limits[k % 3]);
        Hardware {
            sensors,
            motors,
            dt_s,
            limits,
            rng: rand_chacha::ChaCha8Rng::seed_from_u64(sensors.seed as u64),
            imu_clock: SampleClock::new(sensors.imu_rate_hz, dt_s),
            enc_clock: SampleClock::new(sensors.encoder_rate_hz, dt_s),
            gyro_bias: DVec3::ZERO,
            accel_bias: DVec3::ZERO,
            calf_bias: [DVec3::ZERO; 2],
            attitude: None,
            imu_held: Imu::default(),
            calf_held: [DVec3::ZERO; 2],
            enc_last_q: None,
            enc_rate: [0.0; 6],
            enc_held: [Encoder::default(); 6],
            delayed: VecDeque::new(),
            torque_nm: [0.0; 6],
        }
    }

    /// The sensor and motor settings in use.
    pub fn params(&self) -> (SensorParams, MotorParams) {
        (self.sensors, self.motors)
    }

    /// New settings while running (the window's profiles and values apply live): the sample
    /// clocks restart, the noise is reseeded when the seed changes, the biases, the IMU's
    /// attitude and the motors' torques carry on.
    pub fn set_params(&mut self, sensors: SensorParams, motors: MotorParams) {
        if sensors != self.sensors {
            if sensors.seed != self.sensors.seed {
                self.rng = rand_chacha::ChaCha8Rng::seed_from_u64(sensors.seed as u64);
            }
            self.imu_clock = SampleClock::new(sensors.imu_rate_hz, self.dt_s);
            self.enc_clock = SampleClock::new(sensors.encoder_rate_hz, self.dt_s);
            if self.sensors_ideal() {
                // from exact readings: the filter and the encoders start from the truth
                self.attitude = None;
                self.enc_last_q = None;
                self.delayed.clear();
            }
            self.sensors = sensors;
        }
        self.motors = motors;
    }

    fn sensors_ideal(&self) -> bool {
        let s = &self.sensors;
        s.gyro_noise == 0.0
            && s.gyro_bias_walk == 0.0
            && s.accel_noise == 0.0
            && s.accel_bias_walk == 0.0
            && s.encoder_cpr == 0
            && self.imu_clock.every_tick()
            && self.enc_clock.every_tick()
            && s.delay_ticks == 0
    }

    fn motors_ideal(&self) -> bool {
        let m = &self.motors;
        !m.limits && m.bandwidth_hz == 0.0 && m.viscous_nm_s_per_rad == 0.0 && m.coulomb_nm == 0.0
    }

    /// What the controller reads this tick, given the engine's exact readings.
    pub fn measure(&mut self, exact: &Sensors) -> Sensors {
        if self.sensors_ideal() {
            return *exact;
        }
        self.walk_biases();
        if self.imu_clock.tick() {
            self.sample_imu(exact);
        }
        if self.enc_clock.tick() {
            self.sample_encoders(exact);
        }
        let now = Sensors {
            encoders: self.enc_held,
            imu: self.imu_held,
            calf_accel_mps2: self.calf_held,
        };
        self.delayed.push_back(now);
        while self.delayed.len() > self.sensors.delay_ticks + 1 {
            self.delayed.pop_front();
        }
        // the reading of `delay_ticks` ticks ago (the oldest there is, in the first ticks)
        self.delayed[0]
    }

    /// The IMU's and the calves' biases walk every tick.
    fn walk_biases(&mut self) {
        let s = self.sensors;
        let rng = &mut self.rng;
        let walk = self.dt_s.sqrt();
        self.gyro_bias += normal3(rng) * s.gyro_bias_walk * walk;
        self.accel_bias += normal3(rng) * s.accel_bias_walk * walk;
        for b in &mut self.calf_bias {
            *b += normal3(rng) * s.accel_bias_walk * walk;
        }
    }

    /// An IMU sample (gyro, accelerometer, the calves' accelerometers, with bias and noise)
    /// and the IMU's own attitude filter stepped, held until the next sample.
    fn sample_imu(&mut self, exact: &Sensors) {
        let s = self.sensors;
        let rng = &mut self.rng;
        let f_hz = self.imu_clock.per_tick / self.dt_s;
        let gyro =
            exact.imu.gyro_radps + self.gyro_bias + normal3(rng) * s.gyro_noise * f_hz.sqrt();
        let accel =
            exact.imu.accel_mps2 + self.accel_bias + normal3(rng) * s.accel_noise * f_hz.sqrt();
        for (i, held) in self.calf_held.iter_mut().enumerate() {
            *held = exact.calf_accel_mps2[i]
                + self.calf_bias[i]
                + normal3(rng) * s.accel_noise * f_hz.sqrt();
        }
        // the IMU's own attitude: started from the true one (a filter that has converged
        // while the robot stood), then the gyro integrated and the accelerometer's tilt
        // fed back while it measures gravity alone
        let q = *self.attitude.get_or_insert(exact.imu.world_from_torso);
        let mut w = gyro;
        if (accel.length() - G_MPS2).abs() < ATTITUDE_GATE_MPS2 {
            let up_measured = accel.normalize();
            let up_predicted = q.inverse() * DVec3::Z;
            w += up_measured.cross(up_predicted) * ATTITUDE_GAIN_PER_S;
        }
        let step = w / f_hz;
        let q = (q * DQuat::from_scaled_axis(step)).normalize();
        self.attitude = Some(q);
        self.imu_held = Imu {
            world_from_torso: q,
            gyro_radps: gyro,
            accel_mps2: accel,
        };
    }

    /// An encoder sample: angles quantised to the counts, rates from their differences
    /// through a first-order filter, held until the next sample.
    fn sample_encoders(&mut self, exact: &Sensors) {
        let s = self.sensors;
        let sample_s = self.dt_s / self.enc_clock.per_tick;
        let quantum = if s.encoder_cpr > 0 {
            std::f64::consts::TAU / s.encoder_cpr as f64
        } else {
            0.0
        };
        let q: [f64; 6] = std::array::from_fn(|k| {
            let a = exact.encoders[k].angle_rad;
            if quantum > 0.0 {
                (a / quantum).round() * quantum
            } else {
                a
            }
        });
        let alpha = 1.0 - (-std::f64::consts::TAU * ENCODER_RATE_CUTOFF_HZ * sample_s).exp();
        match self.enc_last_q {
            Some(last) => {
                for k in 0..6 {
                    let raw = (q[k] - last[k]) / sample_s;
                    self.enc_rate[k] += alpha * (raw - self.enc_rate[k]);
                }
            }
            None => self.enc_rate = std::array::from_fn(|k| exact.encoders[k].rate_radps),
        }
        self.enc_last_q = Some(q);
        self.enc_held = std::array::from_fn(|k| Encoder {
            angle_rad: q[k],
            rate_radps: self.enc_rate[k],
        });
    }

    /// The torques the joints get for the commanded ones, given the joints' true rates.
    pub fn actuate(&mut self, commanded_nm: [f64; 6], rates_radps: [f64; 6]) -> [f64; 6] {
        if self.motors_ideal() {
            // the lag starts from here when the motors turn realistic while running
            self.torque_nm = commanded_nm;
            return commanded_nm;
        }
        let m = self.motors;
        let alpha = if m.bandwidth_hz > 0.0 {
            1.0 - (-std::f64::consts::TAU * m.bandwidth_hz * self.dt_s).exp()
        } else {
            1.0
        };
        std::array::from_fn(|k| {
            let w = rates_radps[k];
            let mut tau = commanded_nm[k];
            if let (true, Some(l)) = (m.limits, self.limits[k]) {
                tau = l.clamp(tau, w);
            }
            self.torque_nm[k] += alpha * (tau - self.torque_nm[k]);
            self.torque_nm[k]
                - m.viscous_nm_s_per_rad * w
                - m.coulomb_nm * (w / COULOMB_SMOOTHING_RADPS).tanh()
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::Profile;

    fn robot() -> RobotDescription {
        RobotDescription::paper()
    }

    fn still() -> Sensors {
        let mut s = Sensors::default();
        s.imu.accel_mps2 = DVec3::new(0.0, 0.0, G_MPS2);
        s
    }

    #[test]
    fn the_ideal_profiles_pass_everything_through() {
        let mut h = Hardware::new(&robot(), SensorParams::IDEAL, MotorParams::IDEAL, 1e-3);
        let mut s = still();
        s.encoders[1].angle_rad = 0.123456789;
        assert_eq!(h.measure(&s), s);
        let tau = [1.0, -2.0, 3.0, 4.0, 5.0, -6.0];
        assert_eq!(h.actuate(tau, [10.0; 6]), tau);
    }

    #[test]
    fn gyro_noise_has_the_datasheet_density() {
        let p = SensorParams {
            imu_rate_hz: 0.0,
            gyro_bias_walk: 0.0,
            delay_ticks: 0,
            ..SensorParams::REALISTIC
        };
        let mut h = Hardware::new(&robot(), p, MotorParams::IDEAL, 1e-3);
        let n = 20000;
        let var = (0..n)
            .map(|_| h.measure(&still()).imu.gyro_radps.x.powi(2))
            .sum::<f64>()
            / n as f64;
        // sigma = N sqrt(f) = 2.44e-4 * sqrt(1000) = 7.7e-3 rad/s; 20000 samples estimate the
        // variance within 2 % (1 sigma: sqrt(2/n) = 1 %)
        let expected = p.gyro_noise.powi(2) * 1000.0;
        assert!((var / expected - 1.0).abs() < 0.03, "{var} vs {expected}");
    }

    #[test]
    fn readings_are_sampled_held_delayed_and_quantised() {
        let p = SensorParams {
            gyro_noise: 0.0,
            gyro_bias_walk: 0.0,
            accel_noise: 0.0,
            accel_bias_walk: 0.0,
            ..SensorParams::REALISTIC
        };
        let mut h = Hardware::new(&robot(), p, MotorParams::IDEAL, 1e-3);
        let mut got = Vec::new();
        for k in 0..12 {
            let mut s = still();
            s.imu.gyro_radps.x = k as f64;
            s.encoders[0].angle_rad = 0.001 * k as f64;
            got.push(h.measure(&s));
        }
        // 400 Hz IMU at 1 kHz: samples at ticks 0, 3, 5, 8, 10 (2.5 ticks apart on
        // average), each held, and read 2 ticks late
        let gyro: Vec<f64> = got.iter().map(|s| s.imu.gyro_radps.x).collect();
        assert_eq!(gyro, [0., 0., 0., 0., 0., 3., 3., 5., 5., 5., 8., 8.]);
        // 16384 counts per revolution: angles on the grid of 2 pi / 16384
        let quantum = std::f64::consts::TAU / 16384.0;
        for s in &got {
            let c = s.encoders[0].angle_rad / quantum;
            assert!((c - c.round()).abs() < 1e-9);
        }
    }

    #[test]
    fn motors_limit_lag_and_rub() {
        let m = MotorParams {
            profile: Profile::Realistic,
            ..MotorParams::REALISTIC
        };
        let mut h = Hardware::new(&robot(), SensorParams::IDEAL, m, 1e-3);
        // a step to 1000 N m at rest: clamped to the URDF's 300, reached through the 100 Hz
        // lag (63 % in 1.6 ms), less the friction of a joint at rest (0)
        let mut tau = [0.0; 6];
        for _ in 0..50 {
            tau = h.actuate([1000.0; 6], [0.0; 6]);
        }
        assert!((tau[0] - 300.0).abs() < 1e-6, "{tau:?}");
        let mut h = Hardware::new(&robot(), SensorParams::IDEAL, m, 1e-3);
        let first = h.actuate([100.0; 6], [0.0; 6])[0];
        let expected = 100.0 * (1.0 - (-std::f64::consts::TAU * 100.0 * 1e-3).exp());
        assert!((first - expected).abs() < 1e-9);
        // driving a wheel at half its no-load speed (30 of 60 rad/s) leaves half the torque;
        // viscous and Coulomb friction take 0.1 * 30 + 0.5 N m
        let mut h = Hardware::new(&robot(), SensorParams::IDEAL, m, 1e-3);
        for _ in 0..100 {
            tau = h.actuate([1000.0; 6], [30.0; 6]);
        }
        assert!((tau[2] - (150.0 - 3.0 - 0.5)).abs() < 1e-6, "{tau:?}");
        // braking gets the full torque
        for _ in 0..100 {
            tau = h.actuate([-1000.0; 6], [30.0; 6]);
        }
        assert!((tau[2] - (-300.0 - 3.5)).abs() < 1e-6, "{tau:?}");
    }
}
